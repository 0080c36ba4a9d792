// The one PNG writer: what it writes decodes (through OpenCV, an independent reader) to the same
// pixels for every supported layout, the bytes repeat, and bad views and paths are errors.

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "fge/core/error.h"
#include "fge/core/png.h"
#include "support/error_of.h"

namespace {

cv::Mat decode(const std::string& bytes) {
  return cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data())),
                      cv::IMREAD_UNCHANGED);
}

bool same_pixels(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

cv::Mat random_mat(int rows, int cols, int type, int seed) {
  cv::Mat m(rows, cols, type);
  cv::RNG rng(static_cast<std::uint64_t>(seed));
  rng.fill(m, cv::RNG::UNIFORM, 0, CV_MAT_DEPTH(type) == CV_16U ? 65536 : 256);
  return m;
}

TEST(Png, EveryLayoutDecodesToTheSamePixels) {
  for (int type : {CV_8UC1, CV_16UC1, CV_8UC3, CV_8UC4, CV_16UC3}) {
    const cv::Mat m = random_mat(7, 13, type, type);
    for (auto filter : {fge::png::Filter::adaptive, fge::png::Filter::none}) {
      const std::string bytes = fge::png::encode(fge::png::view_of(m), "test image", filter);
      EXPECT_TRUE(same_pixels(decode(bytes), m)) << "type " << type;
      EXPECT_EQ(bytes, fge::png::encode(fge::png::view_of(m), "test image", filter)) << "bytes must repeat";
    }
  }
}

TEST(Png, RowsWithPaddingAreReadByTheirStride) {
  const cv::Mat big = random_mat(20, 30, CV_16UC1, 3);
  const cv::Mat roi = big(cv::Rect(5, 4, 11, 9));  // step > cols * 2
  ASSERT_GT(roi.step, static_cast<std::size_t>(roi.cols) * 2);
  EXPECT_TRUE(same_pixels(decode(fge::png::encode(fge::png::view_of(roi), "roi")), roi.clone()));
}

TEST(Png, BadViewsAndPathsAreErrorsNamingThem) {
  const cv::Mat m = random_mat(4, 4, CV_8UC1, 1);
  fge::png::View v = fge::png::view_of(m);
  auto message = [](const fge::png::View& view) {
    return fge::test_support::error_of([&] { fge::png::encode(view, "the image"); });
  };
  const std::vector<std::pair<const char*, void (*)(fge::png::View&)>> bad_views = {
      {"2 channels", [](fge::png::View& w) { w.channels = 2; }},
      {"32-bit channels", [](fge::png::View& w) { w.bit_depth = 32; }},
      {"no width", [](fge::png::View& w) { w.width = 0; }},
      {"rows shorter than the width", [](fge::png::View& w) { w.stride = 3; }},
  };
  for (const auto& [name, spoil] : bad_views) {
    fge::png::View w = v;
    spoil(w);
    EXPECT_NE(message(w).find("the image"), std::string::npos) << name << ": " << message(w);
  }
  const std::string bad = (std::filesystem::temp_directory_path() / "fge_png_test_no_such_dir" / "x.png").string();
  try {
    fge::png::write(bad, v);
    ADD_FAILURE() << "writing into a missing folder must fail";
  } catch (const fge::Error& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
}

}  // namespace
