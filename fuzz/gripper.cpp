// Gripper descriptions (pipeline/gripper.h): load_gripper, then what the pipeline does with one:
// its masks at a pitch, and the outline drawn on the overlay. Mask-pair PNGs named "contact.png"
// and "collision.png" exist beside the fuzzed file (see the seeds). A description that loads must
// survive a JSON round trip unchanged (grasps.json records it to reproduce a result).

#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "fge/pipeline/gripper.h"
#include "fge/core/png.h"
#include "fuzz_input.h"

namespace {

void write_mask(const std::string& name, const std::vector<std::vector<int>>& rows) {
  cv::Mat m(static_cast<int>(rows.size()), static_cast<int>(rows[0].size()), CV_8UC1);
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) m.at<std::uint8_t>(y, x) = rows[y][x] ? 255 : 0;
  fge::png::write(fge::fuzz::scratch_dir() + "/" + name, fge::png::view_of(m));
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  write_mask("contact.png", {{0, 0, 0, 0, 0}, {0, 1, 1, 1, 0}, {0, 1, 1, 1, 0}, {0, 1, 1, 1, 0}, {0, 0, 0, 0, 0}});
  write_mask("collision.png", {{1, 0, 0, 0, 1}, {1, 0, 0, 0, 1}, {1, 0, 0, 0, 1}, {1, 0, 0, 0, 1}, {1, 0, 0, 0, 1}});
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fge::fuzz::write_scratch("gripper.json", data, size);
  fge::fuzz::expect_only_fge_errors([&] {
    using namespace fge::pipeline;
    const GripperDescription g = load_gripper(path);
    const nlohmann::json j = to_json(g);
    fge::fuzz::require(to_json(gripper_from_json(j, "round trip")) == j, "gripper survives a JSON round trip");
    // 1 mm/px and masks of at most 129 px keep one input's work bounded; 4 orientations.
    const GripperModel model = build_gripper_model(g, 1.0, 4, 129);
    fge::fuzz::require(model.orientations() == 4 && model.contact.size() == 4, "one contact mask per orientation");
    for (double theta : model.thetas) gripper_outline(model, theta);
  });
  return 0;
}
