// Gripper models: mask geometry against analytic areas, the angle convention (ALGORITHM.md
// section 8) with asymmetric masks, symmetry, and every malformed input ending in fge::Error.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "fge/core/error.h"
#include "fge/pipeline/gripper.h"
#include "fge/pipeline/gripper_type.h"
#include "fge/pipeline/grippers/mask_pair.h"
#include "fge/pipeline/grippers/three_finger.h"
#include "fge/pipeline/grippers/two_finger.h"
#include "fge/pipeline/grippers/vacuum.h"

namespace fge::pipeline {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// A fresh folder per test for PNGs and gripper files.
fs::path scratch_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("fge_gripper_test_" + name + "_" +
                                                    std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

GripperDescription two_finger(double opening = 24, double width = 10, double thickness = 5) {
  return two_finger_gripper({.opening_mm = opening, .finger_width_mm = width, .finger_thickness_mm = thickness}, 15,
                            "test_two_finger");
}

GripperDescription vacuum(double diameter = 10) { return vacuum_gripper({.pad_diameter_mm = diameter}, "test_vacuum"); }

GripperDescription three_finger(bool opening) {
  const ThreeFingerDimensions d{.opening_mm = 20, .finger_width_mm = 4, .finger_thickness_mm = 4,
                                .contact_band_mm = opening ? 3.0 : 0.0};
  return opening ? three_finger_opening_gripper(d, 10, "test_three_finger")
                 : three_finger_closing_gripper(d, 10, "test_three_finger");
}

int count(const kernels::Mask& m) {
  int n = 0;
  for (auto b : m.pixels()) n += b;
  return n;
}

// Offsets (dx, dy) from the anchor of every set pixel.
std::vector<std::pair<int, int>> set_offsets(const kernels::Mask& m) {
  std::vector<std::pair<int, int>> out;
  for (int y = 0; y < m.height(); ++y)
    for (int x = 0; x < m.width(); ++x)
      if (m(x, y)) out.emplace_back(x - m.width() / 2, y - m.height() / 2);
  return out;
}

bool at(const kernels::Mask& m, int dx, int dy) {
  const int x = m.width() / 2 + dx, y = m.height() / 2 + dy;
  return x >= 0 && y >= 0 && x < m.width() && y < m.height() && m(x, y) != 0;
}

// |rasterised - analytic| within half a pixel of band along the perimeter (plus a corner term).
void expect_area(int pixels, double area_mm2, double perimeter_mm, double pitch, const std::string& what) {
  const double analytic = area_mm2 / (pitch * pitch);
  const double tolerance = 0.5 * perimeter_mm / pitch + 2.0;
  EXPECT_NEAR(pixels, analytic, tolerance) << what;
}

void write_png(const fs::path& path, const cv::Mat& image) { ASSERT_TRUE(cv::imwrite(path.string(), image)); }

// `action` must throw an fge::Error whose input is `input`.
template <class Action>
void expect_error_input(Action&& action, const std::string& input) {
  try {
    action();
    ADD_FAILURE() << "no error; expected one naming " << input;
  } catch (const Error& e) {
    EXPECT_EQ(e.input(), input) << e.what();
  }
}

// ---------------------------------------------------------------------------------------------
// Geometry.

TEST(GripperModel, Two_finger_areas_match_the_rectangles_at_many_angles) {
  for (double pitch : {0.5, 0.55, 0.6, 1.3}) {
    GripperDescription g = two_finger();
    g.period_rad = 2 * std::numbers::pi;
    const GripperModel m = build_gripper_model(g, pitch, 36);
    ASSERT_EQ(m.orientations(), 36);
    for (int i = 0; i < m.orientations(); ++i) {
      const std::string what = "pitch " + std::to_string(pitch) + " orientation " + std::to_string(i);
      expect_area(count(m.contact[i]), 24.0 * 10.0, 2 * (24.0 + 10.0), pitch, "contact " + what);
      expect_area(count(m.collision[i]), 2 * 5.0 * 10.0, 4 * (5.0 + 10.0), pitch, "collision " + what);
      EXPECT_EQ(m.contact_area[i], count(m.contact[i]));
      EXPECT_EQ(m.contact_threshold[i], 1);
    }
  }
}

TEST(GripperModel, Vacuum_area_matches_the_disk_and_threshold_is_the_full_pad) {
  for (double pitch : {0.25, 0.5, 0.55, 0.6, 1.0}) {
    for (double diameter : {5.0, 10.0, 23.0}) {
      const GripperModel m = build_gripper_model(vacuum(diameter), pitch, 8);
      EXPECT_FALSE(m.has_collision());
      for (int i = 0; i < m.orientations(); ++i) {
        const double r = diameter / 2;
        expect_area(count(m.contact[i]), std::numbers::pi * r * r, 2 * std::numbers::pi * r, pitch, "vacuum");
        EXPECT_EQ(m.contact_threshold[i], m.contact_area[i]);
      }
    }
  }
}

TEST(GripperModel, Vacuum_contact_ratio_gives_a_rounded_up_threshold) {
  GripperDescription g = vacuum(10);
  g.contact_ratio = 0.9;
  const GripperModel m = build_gripper_model(g, 0.5, 1);
  EXPECT_EQ(m.contact_threshold[0], static_cast<int>(std::ceil(0.9 * m.contact_area[0] - 1e-9)));
  EXPECT_LT(m.contact_threshold[0], m.contact_area[0]);
}

TEST(GripperModel, Multi_finger_threshold_is_contact_min_count) {
  GripperDescription g = two_finger();
  g.contact_min_count = 7;
  const GripperModel m = build_gripper_model(g, 0.55, 4);
  for (int t : m.contact_threshold) EXPECT_EQ(t, 7);
}

TEST(GripperModel, Three_finger_areas_match_disk_annulus_and_finger_boxes) {
  const double pitch = 0.25;
  for (bool opening : {false, true}) {
    const GripperDescription g = three_finger(opening);
    const GripperModel m = build_gripper_model(g, pitch, 10);
    ASSERT_TRUE(m.has_collision());
    for (int i = 0; i < m.orientations(); ++i) {
      if (!opening) {
        expect_area(count(m.contact[i]), std::numbers::pi * 100.0, 2 * std::numbers::pi * 10.0, pitch, "closing contact disk");
      } else {
        const double ri = 10.0, ro = 13.0;
        expect_area(count(m.contact[i]), std::numbers::pi * (ro * ro - ri * ri), 2 * std::numbers::pi * (ro + ri), pitch, "opening annulus");
      }
      expect_area(count(m.collision[i]), 3 * 4.0 * 4.0, 3 * 16.0, pitch, "three fingers");
    }
  }
}

TEST(GripperModel, Three_finger_closing_fingers_surround_the_contact_disk) {
  const GripperModel m = build_gripper_model(three_finger(false), 0.5, 3);
  // Finger 0 at theta = 0 lies on +x, centred at (opening + thickness) / 2 = 12 mm = 24 px.
  EXPECT_TRUE(at(m.collision[0], 24, 0));
  EXPECT_FALSE(at(m.collision[0], -24, 0));
  EXPECT_TRUE(at(m.contact[0], 0, 0));
  EXPECT_FALSE(at(m.contact[0], 24, 0));
}

TEST(GripperModel, Three_finger_opening_fingers_sit_inside_the_contact_annulus) {
  const GripperModel m = build_gripper_model(three_finger(true), 0.5, 3);
  // Closed fingers: outer faces on the 10 mm radius, so finger 0 spans 6..10 mm on +x.
  EXPECT_TRUE(at(m.collision[0], 16, 0));     // 8 mm
  EXPECT_FALSE(at(m.collision[0], 22, 0));    // 11 mm: the wall
  EXPECT_TRUE(at(m.contact[0], 23, 0));       // 11.5 mm, inside the 10..13 mm band
  EXPECT_FALSE(at(m.contact[0], 0, 0));       // the hole itself is not contact
  EXPECT_FALSE(at(m.collision[0], 0, 0));     // fingers do not reach the centre
}

TEST(GripperModel, Masks_are_odd_centred_and_share_one_size) {
  std::vector<GripperDescription> grippers = {two_finger(), vacuum(), three_finger(false),
                                              three_finger(true)};
  for (const GripperDescription& g : grippers) {
    for (int n : {1, 3, 8, 13}) {
      const GripperModel m = build_gripper_model(g, 0.55, n);
      const int side = m.contact[0].width();
      EXPECT_EQ(side % 2, 1);
      EXPECT_EQ(m.radius_px(), (side - 1) / 2);
      for (int i = 0; i < n; ++i) {
        EXPECT_EQ(m.contact[i].width(), side);
        EXPECT_EQ(m.contact[i].height(), side);
        if (m.has_collision()) {
          EXPECT_EQ(m.collision[i].width(), side);
          EXPECT_EQ(m.collision[i].height(), side);
        }
      }
      // Tight: some mask reaches the border of the common square.
      int reach = 0;
      for (const auto* stack : {&m.contact, &m.collision})
        for (const auto& mask : *stack)
          for (auto [dx, dy] : set_offsets(mask)) reach = std::max({reach, std::abs(dx), std::abs(dy)});
      EXPECT_EQ(reach, m.radius_px()) << g.type;
      // Centred: the anchor is in the contact region for all these grippers but the opening one.
      if (g.type != "three_finger_opening") {
        for (int i = 0; i < n; ++i) EXPECT_TRUE(at(m.contact[i], 0, 0));
      }
    }
  }
}

TEST(GripperModel, Contact_and_collision_never_share_a_pixel) {
  GripperDescription g = two_finger(24, 10, 5);
  // At 0.5 mm/px the inner finger faces fall exactly on pixel centres at theta = 0.
  for (double pitch : {0.5, 0.55, 1.0}) {
    const GripperModel m = build_gripper_model(g, pitch, 16);
    for (int i = 0; i < m.orientations(); ++i)
      for (std::size_t k = 0; k < m.contact[i].pixels().size(); ++k)
        ASSERT_FALSE(m.contact[i].pixels()[k] && m.collision[i].pixels()[k]) << "orientation " << i;
  }
}

// The collision margin: H_c holds the pixel centres within the margin of a finger (rounded
// corners), never a pixel of the gap; 0 is the bare fingers.
TEST(GripperModel, Collision_margin_grows_the_finger_footprints_but_not_into_the_gap) {
  const double pitch = 0.5;
  GripperDescription bare = two_finger(24, 10, 5);
  bare.collision_margin_mm = 0.0;
  GripperDescription grown = bare;
  grown.collision_margin_mm = 0.6;
  const GripperModel b = build_gripper_model(bare, pitch, 2);  // thetas 0, pi/2
  const GripperModel m = build_gripper_model(grown, pitch, 2);
  // Fingers at theta 0: |gx| in [12, 17] mm = [24, 34] px, |gy| <= 5 mm = 10 px.
  EXPECT_TRUE(at(b.collision[0], 34, 0));
  EXPECT_FALSE(at(b.collision[0], 35, 0));
  EXPECT_TRUE(at(m.collision[0], 35, 0));    // 0.5 mm beyond the outer face
  EXPECT_TRUE(at(m.collision[0], -35, 0));
  EXPECT_FALSE(at(m.collision[0], 36, 0));   // 1.0 mm beyond
  EXPECT_FALSE(at(b.collision[0], 30, 11));
  EXPECT_TRUE(at(m.collision[0], 30, 11));   // 0.5 mm beside the finger
  EXPECT_TRUE(at(m.collision[0], 30, -11));
  EXPECT_FALSE(at(m.collision[0], 30, 12));
  EXPECT_FALSE(at(m.collision[0], 35, 11));  // the corner is round: 0.71 mm away
  EXPECT_TRUE(at(m.collision[0], 24, 11));   // beside the inner face, outside the gap
  EXPECT_FALSE(at(m.collision[0], 23, 0));   // the gap stays contact
  EXPECT_TRUE(at(m.contact[0], 23, 0));
  EXPECT_EQ(set_offsets(m.contact[0]), set_offsets(b.contact[0]));
  EXPECT_EQ(m.contact_area, b.contact_area);
  // Every bare collision pixel stays one.
  for (int i = 0; i < 2; ++i)
    for (auto [dx, dy] : set_offsets(b.collision[i])) EXPECT_TRUE(at(m.collision[i], dx, dy)) << dx << "," << dy;
  // The same at theta pi/2 (fingers along y).
  EXPECT_TRUE(at(m.collision[1], 0, 35));
  EXPECT_FALSE(at(b.collision[1], 0, 35));
}

TEST(GripperModel, Collision_margin_keeps_contact_and_collision_apart_for_every_type) {
  const fs::path folder = fs::path(FGE_SOURCE_DIR) / "grippers";
  std::vector<GripperDescription> grippers = {two_finger(24, 10, 5), three_finger(false), three_finger(true),
                                              load_gripper((folder / "mask_pair.json").string())};
  for (GripperDescription g : grippers) {
    for (double pitch : {0.5, 0.55, 1.0}) {
      g.collision_margin_mm = 0.0;
      const GripperModel b = build_gripper_model(g, pitch, 8);
      g.collision_margin_mm = 1.2 * pitch;  // more than a pixel: every region grows at every angle
      const GripperModel m = build_gripper_model(g, pitch, 8);
      for (int i = 0; i < m.orientations(); ++i) {
        const std::string what = g.type + " pitch " + std::to_string(pitch) + " orientation " + std::to_string(i);
        EXPECT_GT(count(m.collision[i]), count(b.collision[i])) << what;
        EXPECT_EQ(count(m.contact[i]), count(b.contact[i])) << what;
        for (auto [dx, dy] : set_offsets(b.collision[i])) EXPECT_TRUE(at(m.collision[i], dx, dy)) << what;
        // The pixels the margin adds are never contact pixels (a three-finger opening gripper's
        // bare finger corners do reach into its annulus; those stay as they were).
        for (auto [dx, dy] : set_offsets(m.contact[i]))
          if (!at(b.collision[i], dx, dy)) ASSERT_FALSE(at(m.collision[i], dx, dy)) << what;
      }
    }
  }
}

TEST(GripperModel, Two_finger_at_theta_zero_closes_along_x) {
  const double pitch = 0.5;
  const GripperModel m = build_gripper_model(two_finger(24, 10, 5), pitch, 2);  // thetas 0, pi/2
  ASSERT_DOUBLE_EQ(m.thetas[0], 0.0);
  // Fingers: 12..17 mm on each side along x = 24..34 px; 5 mm = 10 px either side of the axis in y.
  for (auto [dx, dy] : set_offsets(m.collision[0])) {
    EXPECT_GE(std::abs(dx), 24);
    EXPECT_LE(std::abs(dx), 34);
    EXPECT_LE(std::abs(dy), 10);
  }
  EXPECT_TRUE(at(m.collision[0], 30, 0));
  EXPECT_TRUE(at(m.collision[0], -30, 0));
  EXPECT_FALSE(at(m.collision[0], 0, 30));
  EXPECT_FALSE(at(m.collision[0], 0, -30));
  // The gap between the fingers is the contact region, its long side along x.
  for (auto [dx, dy] : set_offsets(m.contact[0])) {
    EXPECT_LT(std::abs(dx), 24);
    EXPECT_LT(std::abs(dy), 10);
  }
  EXPECT_TRUE(at(m.contact[0], 23, 0));
  EXPECT_TRUE(at(m.contact[0], -23, 0));
  EXPECT_FALSE(at(m.contact[0], 0, 12));
}

TEST(GripperModel, Two_finger_at_theta_half_pi_closes_along_y) {
  const GripperModel m = build_gripper_model(two_finger(24, 10, 5), 0.5, 2);
  ASSERT_DOUBLE_EQ(m.thetas[1], std::numbers::pi / 2);
  for (auto [dx, dy] : set_offsets(m.collision[1])) {
    EXPECT_GE(std::abs(dy), 24);
    EXPECT_LE(std::abs(dx), 10);
  }
  EXPECT_TRUE(at(m.collision[1], 0, 30));
  EXPECT_TRUE(at(m.collision[1], 0, -30));
  EXPECT_FALSE(at(m.collision[1], 30, 0));
  EXPECT_TRUE(at(m.contact[1], 0, 23));
  EXPECT_FALSE(at(m.contact[1], 12, 0));
}

TEST(GripperModel, Thetas_are_period_times_i_over_n) {
  struct Case {
    GripperDescription g;
    double period;
  };
  std::vector<Case> cases = {{two_finger(), std::numbers::pi},
                             {vacuum(), 2 * std::numbers::pi},
                             {three_finger(false), 2 * std::numbers::pi / 3},
                             {three_finger(true), 2 * std::numbers::pi / 3}};
  GripperDescription declared = two_finger();
  declared.period_rad = 2 * std::numbers::pi;
  cases.push_back({declared, 2 * std::numbers::pi});
  for (const Case& c : cases) {
    for (int n : {1, 2, 8, 12}) {
      const GripperModel m = build_gripper_model(c.g, 0.55, n);
      ASSERT_EQ(m.orientations(), n);
      ASSERT_EQ(m.contact.size(), static_cast<std::size_t>(n));
      ASSERT_EQ(m.contact_area.size(), static_cast<std::size_t>(n));
      ASSERT_EQ(m.contact_threshold.size(), static_cast<std::size_t>(n));
      EXPECT_DOUBLE_EQ(m.description.period_rad, c.period);
      for (int i = 0; i < n; ++i) EXPECT_DOUBLE_EQ(m.thetas[i], c.period * i / n);
    }
  }
}

TEST(GripperModel, Symmetric_grippers_repeat_after_their_period) {
  // Two-finger: a half turn maps the gripper onto itself.
  GripperDescription g = two_finger(24, 10, 5);
  g.period_rad = 2 * std::numbers::pi;
  for (double pitch : {0.5, 0.55}) {
    const GripperModel full = build_gripper_model(g, pitch, 16);
    for (int i = 0; i < 8; ++i) {
      EXPECT_EQ(full.contact[i], full.contact[i + 8]) << i;
      EXPECT_EQ(full.collision[i], full.collision[i + 8]) << i;
    }
    // And the default period pi gives the first half of the full turn.
    const GripperModel half = build_gripper_model(two_finger(24, 10, 5), pitch, 8);
    for (int i = 0; i < 8; ++i) {
      EXPECT_EQ(half.contact[i], full.contact[i]);
      EXPECT_EQ(half.collision[i], full.collision[i]);
    }
  }
  // Three-finger: a third of a turn.
  GripperDescription t = three_finger(false);
  t.period_rad = 2 * std::numbers::pi;
  const GripperModel three = build_gripper_model(t, 0.5, 12);
  for (int i = 0; i < 4; ++i) {
    // 120 degrees is not exact in floating point: allow a boundary pixel or two (0 here with glibc).
    for (int k : {4, 8}) {
      int differ = 0;
      for (std::size_t p = 0; p < three.collision[i].pixels().size(); ++p)
        differ += three.collision[i].pixels()[p] != three.collision[i + k].pixels()[p];
      for (std::size_t p = 0; p < three.contact[i].pixels().size(); ++p)
        differ += three.contact[i].pixels()[p] != three.contact[i + k].pixels()[p];
      EXPECT_LE(differ, 4) << i << " vs " << i + k;
    }
  }
  // Vacuum: a disk is the same at every angle.
  const GripperModel pad = build_gripper_model(vacuum(10), 0.5, 16);
  for (int i = 1; i < 16; ++i) EXPECT_EQ(pad.contact[i], pad.contact[0]) << i;
}

TEST(GripperModel, Building_is_deterministic) {
  const GripperModel a = build_gripper_model(two_finger(), 0.55, 8);
  const GripperModel b = build_gripper_model(two_finger(), 0.55, 8);
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(a.contact[i], b.contact[i]);
    EXPECT_EQ(a.collision[i], b.collision[i]);
  }
}

TEST(GripperModel, Bad_build_arguments_throw) {
  EXPECT_THROW(build_gripper_model(two_finger(), 0.55, 0), Error);
  EXPECT_THROW(build_gripper_model(two_finger(), 0.55, -3), Error);
  EXPECT_THROW(build_gripper_model(two_finger(), 0.0, 8), Error);
  EXPECT_THROW(build_gripper_model(two_finger(), -0.5, 8), Error);
  EXPECT_THROW(build_gripper_model(two_finger(), std::nan(""), 8), Error);
  EXPECT_THROW(build_gripper_model(two_finger(), INFINITY, 8), Error);
  expect_error_input([] { build_gripper_model(two_finger(), 0.0, 8); }, "pitch_mm");
  expect_error_input([] { build_gripper_model(two_finger(), 0.5, 0); }, "orientations");
  // Huge gripper for the pitch, or a smaller cap.
  EXPECT_THROW(build_gripper_model(two_finger(900, 100, 50), 0.1, 8), Error);
  EXPECT_THROW(build_gripper_model(two_finger(), 0.55, 8, 31), Error);
  EXPECT_NO_THROW(build_gripper_model(two_finger(), 0.55, 8, 200));
  // Smaller than a pixel: an empty contact region is an error, not a silent zero.
  // (A disk always holds its centre pixel; a thin annulus between pixel rings holds none.)
  const GripperDescription tiny = three_finger_opening_gripper(
      {.opening_mm = 0.6, .finger_width_mm = 0.1, .finger_thickness_mm = 0.1, .contact_band_mm = 0.2}, 10);
  expect_error_input([&] { build_gripper_model(tiny, 1.0, 1); }, "gripper 'three_finger_opening'");
  // Invalid descriptions built in code are rejected too, by the builders and by the model.
  expect_error_input([] { two_finger(24, -1, 5); }, "gripper 'test_two_finger': finger_width_mm");
  GripperDescription bad = two_finger();
  bad.set_parameters(TwoFingerDimensions{.opening_mm = 24, .finger_width_mm = -1, .finger_thickness_mm = 5});
  expect_error_input([&] { build_gripper_model(bad, 0.5, 8); }, "gripper 'test_two_finger': finger_width_mm");
  bad = vacuum();
  bad.contact_ratio = 1.5;
  expect_error_input([&] { build_gripper_model(bad, 0.5, 8); }, "gripper 'test_vacuum': contact_ratio");
  // Parameters of another type, or none.
  bad = vacuum();
  bad.type = "two_finger";
  bad.target = TargetFunction::multi_finger;
  expect_error_input([&] { build_gripper_model(bad, 0.5, 8); }, "gripper 'test_vacuum'");
  bad.parameters.reset();
  expect_error_input([&] { build_gripper_model(bad, 0.5, 8); }, "gripper 'test_vacuum'");
  bad = vacuum();
  bad.type = "no_such_type";
  expect_error_input([&] { build_gripper_model(bad, 0.5, 8); }, "gripper type 'no_such_type'");
}

// ---------------------------------------------------------------------------------------------
// Mask pairs.

TEST(GripperMaskPair, A_pixel_at_plus_x_rotated_by_half_pi_lands_up) {
  const fs::path dir = scratch_dir("sign");
  cv::Mat contact = cv::Mat::zeros(5, 5, CV_8U);
  contact.at<std::uint8_t>(2, 4) = 255;  // row 2 (centre), column 4: +2 px along x
  write_png(dir / "contact.png", contact);
  const GripperDescription g = mask_pair_gripper({.contact_png = (dir / "contact.png").string(), .collision_png = "", .mask_pitch_mm = 0.5}, 0,
                                                 "sign");
  ASSERT_EQ(g.target, TargetFunction::vacuum);
  const GripperModel m = build_gripper_model(g, 0.5, 4);  // 0, pi/2, pi, 3 pi/2
  ASSERT_EQ(m.contact_area, (std::vector<std::int32_t>{1, 1, 1, 1}));
  EXPECT_TRUE(at(m.contact[0], 2, 0));
  EXPECT_TRUE(at(m.contact[1], 0, -2));  // up: counter-clockwise as displayed
  EXPECT_TRUE(at(m.contact[2], -2, 0));
  EXPECT_TRUE(at(m.contact[3], 0, 2));
  EXPECT_EQ(m.radius_px(), 2);

  // The analytic shapes follow the same convention: outline of a point-like box at +x.
  const GripperOutline o = gripper_outline(m, std::numbers::pi / 2);
  ASSERT_EQ(o.contact.size(), 1u);
  for (const Eigen::Vector2d& p : o.contact[0]) {
    EXPECT_NEAR(p.x(), 0.0, 1e-9);
    EXPECT_NEAR(p.y(), -2.0, 1e-9);
  }
}

TEST(GripperMaskPair, Rescales_by_nearest_neighbour_and_keeps_collision) {
  const fs::path dir = scratch_dir("rescale");
  cv::Mat contact = cv::Mat::zeros(21, 21, CV_8U), collision = cv::Mat::zeros(21, 21, CV_8U);
  contact(cv::Rect(6, 8, 9, 5)).setTo(255);     // 9 x 5 px
  collision(cv::Rect(16, 4, 4, 13)).setTo(255);  // only at +x
  write_png(dir / "contact.png", contact);
  write_png(dir / "collision.png", collision);
  const GripperDescription g = mask_pair_gripper({.contact_png = (dir / "contact.png").string(),
                                                  .collision_png = (dir / "collision.png").string(),
                                                  .mask_pitch_mm = 0.5},
                                                 5);
  ASSERT_EQ(g.target, TargetFunction::multi_finger);
  // Same pitch, theta 0: the PNG itself.
  const GripperModel same = build_gripper_model(g, 0.5, 1);
  EXPECT_EQ(count(same.contact[0]), 45);
  EXPECT_EQ(count(same.collision[0]), 4 * 13);
  EXPECT_TRUE(at(same.collision[0], 8, 0));
  EXPECT_FALSE(at(same.collision[0], -8, 0));
  // Twice the pitch: a quarter of the area, roughly.
  const GripperModel coarse = build_gripper_model(g, 1.0, 8);
  for (int i = 0; i < 8; ++i) expect_area(count(coarse.contact[i]), 4.5 * 2.5, 14, 1.0, "coarse contact");
  EXPECT_TRUE(coarse.has_collision());
  EXPECT_DOUBLE_EQ(coarse.description.period_rad, 2 * std::numbers::pi);
}

TEST(GripperMaskPair, Sixteen_bit_and_colour_pngs_count_any_non_zero_value) {
  const fs::path dir = scratch_dir("depths");
  cv::Mat deep = cv::Mat::zeros(3, 3, CV_16U);
  deep.at<std::uint16_t>(1, 1) = 1;  // would vanish if scaled to 8 bits
  deep.at<std::uint16_t>(0, 0) = 65535;
  write_png(dir / "deep.png", deep);
  cv::Mat colour = cv::Mat::zeros(3, 3, CV_8UC3);
  colour.at<cv::Vec3b>(1, 1) = {0, 0, 1};
  write_png(dir / "colour.png", colour);
  for (const char* file : {"deep.png", "colour.png"}) {
    const GripperDescription g = mask_pair_gripper({.contact_png = (dir / file).string(), .collision_png = "", .mask_pitch_mm = 1}, 0);
    const GripperModel m = build_gripper_model(g, 1.0, 1);
    EXPECT_TRUE(at(m.contact[0], 0, 0)) << file;
    EXPECT_EQ(m.contact_area[0], std::string(file) == "deep.png" ? 2 : 1) << file;
  }
}

TEST(GripperMaskPair, Bad_pngs_throw_naming_the_file) {
  const fs::path dir = scratch_dir("badpng");
  cv::Mat good = cv::Mat::zeros(7, 7, CV_8U);
  good.at<std::uint8_t>(3, 3) = 255;
  write_png(dir / "good.png", good);
  write_png(dir / "even.png", cv::Mat(6, 7, CV_8U, cv::Scalar(255)));
  write_png(dir / "zero.png", cv::Mat::zeros(7, 7, CV_8U));
  write_png(dir / "bigger.png", cv::Mat(9, 9, CV_8U, cv::Scalar(255)));
  {
    std::ofstream(dir / "garbage.png") << "this is not a png at all";
  }
  {
    // A real PNG cut in half.
    cv::Mat noise(64, 65, CV_8U);
    cv::randu(noise, 0, 255);
    std::vector<uchar> bytes;
    cv::imencode(".png", noise, bytes);
    std::ofstream out(dir / "truncated.png", std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size() / 2));
  }
  auto with = [&](const std::string& contact, const std::string& collision) {
    return mask_pair_gripper({.contact_png = (dir / contact).string(),
                              .collision_png = collision.empty() ? "" : (dir / collision).string(),
                              .mask_pitch_mm = 0.5},
                             5);
  };
  EXPECT_NO_THROW(build_gripper_model(with("good.png", "good.png"), 0.5, 4));
  for (auto [contact, collision, culprit] :
       std::vector<std::tuple<std::string, std::string, std::string>>{
           {"missing.png", "", "missing.png"},
           {"garbage.png", "", "garbage.png"},
           {"truncated.png", "", "truncated.png"},
           {"even.png", "", "even.png"},
           {"zero.png", "", "zero.png"},
           {"good.png", "zero.png", "zero.png"},
           {"good.png", "bigger.png", "bigger.png"},
           {"good.png", "missing.png", "missing.png"}}) {
    try {
      build_gripper_model(with(contact, collision), 0.5, 4);
      ADD_FAILURE() << contact << " + " << collision << " did not throw";
    } catch (const Error& e) {
      EXPECT_EQ(e.input(), (dir / culprit).string()) << e.what();
    }
  }
}

// ---------------------------------------------------------------------------------------------
// JSON.

json two_finger_json() {
  return {{"name", "t"},           {"type", "two_finger"},        {"depth_mm", 15},
          {"opening_mm", 24},      {"finger_width_mm", 10},       {"finger_thickness_mm", 5}};
}

TEST(GripperJson, Parses_a_two_finger_gripper_with_defaults) {
  const GripperDescription g = gripper_from_json(two_finger_json(), "t.json");
  EXPECT_EQ(g.type, "two_finger");
  EXPECT_EQ(g.target, TargetFunction::multi_finger);
  EXPECT_EQ(g.name, "t");
  EXPECT_DOUBLE_EQ(g.depth_mm, 15);
  const TwoFingerDimensions& d = two_finger_dimensions(g);
  EXPECT_DOUBLE_EQ(d.opening_mm, 24);
  EXPECT_DOUBLE_EQ(d.finger_width_mm, 10);
  EXPECT_DOUBLE_EQ(d.finger_thickness_mm, 5);
  EXPECT_THROW(vacuum_dimensions(g), Error);  // the accessor of another type
  EXPECT_EQ(g.contact_min_count, 1);
  EXPECT_DOUBLE_EQ(g.period_rad, 0.0);  // default, resolved by build_gripper_model
}

TEST(GripperJson, Comments_are_allowed) {
  json j = two_finger_json();
  j["comment"] = "a note";
  j["_origin"] = "catalogue page 12";
  EXPECT_NO_THROW(gripper_from_json(j, "c.json"));
}

TEST(GripperJson, Target_defaults_from_the_type) {
  EXPECT_EQ(gripper_from_json({{"type", "vacuum"}, {"pad_diameter_mm", 10}}, "v").target, TargetFunction::vacuum);
  EXPECT_EQ(gripper_from_json({{"type", "mask_pair"}, {"contact_png", "a.png"}, {"mask_pitch_mm", 0.5}}, "m").target,
            TargetFunction::vacuum);
  EXPECT_EQ(gripper_from_json({{"type", "mask_pair"},
                               {"contact_png", "a.png"},
                               {"collision_png", "b.png"},
                               {"mask_pitch_mm", 0.5},
                               {"depth_mm", 3}},
                              "m")
                .target,
            TargetFunction::multi_finger);
}

TEST(GripperJson, Round_trips_through_to_json) {
  std::vector<GripperDescription> grippers = {two_finger(), vacuum(), three_finger(false),
                                              three_finger(true)};
  GripperDescription mp =
      mask_pair_gripper({.contact_png = "/x/c.png", .collision_png = "/x/h.png", .mask_pitch_mm = 0.25}, 4, "mp");
  mp.period_rad = std::numbers::pi;
  grippers.push_back(mp);
  grippers.push_back(mask_pair_gripper({.contact_png = "/x/c.png", .collision_png = "", .mask_pitch_mm = 0.5}, 0, "pad"));
  grippers[1].contact_ratio = 0.8;
  grippers[0].contact_min_count = 3;
  grippers[0].collision_margin_mm = 0.4;
  grippers[2].collision_margin_mm = 0.0;
  for (const GripperDescription& g : grippers) {
    SCOPED_TRACE(g.type);
    const GripperDescription r = gripper_from_json(to_json(g), "roundtrip");
    EXPECT_EQ(to_json(r), to_json(g));
    EXPECT_EQ(r.type, g.type);
    EXPECT_EQ(r.target, g.target);
    EXPECT_EQ(r.name, g.name);
    EXPECT_DOUBLE_EQ(r.depth_mm, g.depth_mm);
    EXPECT_DOUBLE_EQ(r.contact_ratio, g.contact_ratio);
    EXPECT_EQ(r.contact_min_count, g.contact_min_count);
    EXPECT_DOUBLE_EQ(r.period_rad, g.period_rad);
    EXPECT_DOUBLE_EQ(r.collision_margin_mm, g.collision_margin_mm);
    if (g.type == "two_finger") {
      EXPECT_DOUBLE_EQ(two_finger_dimensions(r).opening_mm, two_finger_dimensions(g).opening_mm);
      EXPECT_DOUBLE_EQ(two_finger_dimensions(r).finger_thickness_mm, two_finger_dimensions(g).finger_thickness_mm);
    } else if (g.type == "vacuum") {
      EXPECT_DOUBLE_EQ(vacuum_dimensions(r).pad_diameter_mm, vacuum_dimensions(g).pad_diameter_mm);
    } else if (g.type == "mask_pair") {
      EXPECT_EQ(mask_pair_files(r).collision_png, mask_pair_files(g).collision_png);
      EXPECT_DOUBLE_EQ(mask_pair_files(r).mask_pitch_mm, mask_pair_files(g).mask_pitch_mm);
    } else {
      EXPECT_DOUBLE_EQ(three_finger_dimensions(r).contact_band_mm, three_finger_dimensions(g).contact_band_mm);
      EXPECT_DOUBLE_EQ(three_finger_dimensions(r).opening_mm, three_finger_dimensions(g).opening_mm);
    }
  }
}

TEST(GripperJson, Every_malformed_field_throws_naming_it) {
  struct Case {
    std::string what;
    json j;
    std::string field;  // must appear in the error
  };
  auto without = [](json j, const std::string& key) {
    j.erase(key);
    return j;
  };
  auto with = [](json j, const std::string& key, json value) {
    j[key] = std::move(value);
    return j;
  };
  const json tf = two_finger_json();
  const json vac = {{"type", "vacuum"}, {"pad_diameter_mm", 10}};
  const json tfo = {{"type", "three_finger_opening"}, {"depth_mm", 10},        {"opening_mm", 20},
                    {"finger_width_mm", 4},           {"finger_thickness_mm", 4}, {"contact_band_mm", 3}};
  const json mp = {{"type", "mask_pair"}, {"contact_png", "c.png"}, {"mask_pitch_mm", 0.5}};
  std::vector<Case> cases = {
      {"not an object", json::array({1, 2}), "object"},
      {"no type", without(tf, "type"), "type"},
      {"unknown type", with(tf, "type", "five_finger"), "type"},
      {"type not a string", with(tf, "type", 3), "type"},
      {"unknown target", with(tf, "target", "magnet"), "target"},
      {"two-finger scored as vacuum", with(tf, "target", "vacuum"), "target"},
      {"vacuum scored as multi-finger", with(vac, "target", "multi_finger"), "target"},
      {"missing depth", without(tf, "depth_mm"), "depth_mm"},
      {"missing opening", without(tf, "opening_mm"), "opening_mm"},
      {"missing width", without(tf, "finger_width_mm"), "finger_width_mm"},
      {"missing thickness", without(tf, "finger_thickness_mm"), "finger_thickness_mm"},
      {"negative opening", with(tf, "opening_mm", -24), "opening_mm"},
      {"zero width", with(tf, "finger_width_mm", 0), "finger_width_mm"},
      {"negative depth", with(tf, "depth_mm", -1), "depth_mm"},
      {"NaN thickness", with(tf, "finger_thickness_mm", std::nan("")), "finger_thickness_mm"},
      {"infinite opening", with(tf, "opening_mm", INFINITY), "opening_mm"},
      {"absurd opening", with(tf, "opening_mm", 1e9), "opening_mm"},
      {"string opening", with(tf, "opening_mm", "24"), "opening_mm"},
      {"bool width", with(tf, "finger_width_mm", true), "finger_width_mm"},
      {"null depth", with(tf, "depth_mm", nullptr), "depth_mm"},
      {"name not a string", with(tf, "name", 5), "name"},
      {"unknown field", with(tf, "finger_widht_mm", 10), "finger_widht_mm"},
      {"field of another type", with(tf, "pad_diameter_mm", 10), "pad_diameter_mm"},
      {"ratio on a multi-finger", with(tf, "contact_ratio", 0.5), "contact_ratio"},
      {"zero min count", with(tf, "contact_min_count", 0), "contact_min_count"},
      {"fractional min count", with(tf, "contact_min_count", 1.5), "contact_min_count"},
      {"negative period", with(tf, "period_rad", -1), "period_rad"},
      {"zero period", with(tf, "period_rad", 0), "period_rad"},
      {"period over a turn", with(tf, "period_rad", 7), "period_rad"},
      {"negative collision margin", with(tf, "collision_margin_mm", -0.5), "collision_margin_mm"},
      {"absurd collision margin", with(tf, "collision_margin_mm", 1e4), "collision_margin_mm"},
      {"string collision margin", with(tf, "collision_margin_mm", "0.5"), "collision_margin_mm"},
      {"missing pad", without(vac, "pad_diameter_mm"), "pad_diameter_mm"},
      {"negative pad", with(vac, "pad_diameter_mm", -10), "pad_diameter_mm"},
      {"ratio above one", with(vac, "contact_ratio", 1.5), "contact_ratio"},
      {"zero ratio", with(vac, "contact_ratio", 0), "contact_ratio"},
      {"min count on vacuum", with(vac, "contact_min_count", 2), "contact_min_count"},
      {"missing band", without(tfo, "contact_band_mm"), "contact_band_mm"},
      {"negative band", with(tfo, "contact_band_mm", -3), "contact_band_mm"},
      {"fingers wider than the opening", with(tfo, "finger_thickness_mm", 25), "opening_mm"},
      {"missing contact png", without(mp, "contact_png"), "contact_png"},
      {"empty contact png", with(mp, "contact_png", ""), "contact_png"},
      {"numeric contact png", with(mp, "contact_png", 3), "contact_png"},
      {"empty collision png", with(with(mp, "depth_mm", 3), "collision_png", ""), "collision_png"},
      {"missing mask pitch", without(mp, "mask_pitch_mm"), "mask_pitch_mm"},
      {"zero mask pitch", with(mp, "mask_pitch_mm", 0), "mask_pitch_mm"},
      {"multi-finger mask pair without depth", with(mp, "collision_png", "h.png"), "depth_mm"},
  };
  for (const Case& c : cases) {
    try {
      gripper_from_json(c.j, "grippers/bad.json");
      ADD_FAILURE() << c.what << ": no error for " << c.j.dump();
    } catch (const Error& e) {
      EXPECT_EQ(e.input().rfind("grippers/bad.json", 0), 0u) << c.what << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << c.what << ": " << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << c.what << ": not an fge::Error: " << e.what();
    }
  }
}

TEST(GripperJson, Load_gripper_reports_unreadable_and_invalid_files) {
  const fs::path dir = scratch_dir("load");
  EXPECT_THROW(load_gripper((dir / "nope.json").string()), Error);
  std::ofstream(dir / "broken.json") << "{ \"type\": \"two_finger\", ";
  try {
    load_gripper((dir / "broken.json").string());
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.input(), (dir / "broken.json").string());
  }
  std::ofstream(dir / "empty.json") << "";
  EXPECT_THROW(load_gripper((dir / "empty.json").string()), Error);
}

TEST(GripperJson, Load_gripper_resolves_png_paths_against_its_folder) {
  const fs::path dir = scratch_dir("relative");
  fs::create_directories(dir / "masks");
  cv::Mat c = cv::Mat::zeros(3, 3, CV_8U);
  c.at<std::uint8_t>(1, 1) = 255;
  write_png(dir / "masks" / "c.png", c);
  std::ofstream(dir / "g.json") << R"({"type": "mask_pair", "contact_png": "masks/c.png", "mask_pitch_mm": 1})";
  const GripperDescription g = load_gripper((dir / "g.json").string());
  EXPECT_EQ(fs::path(mask_pair_files(g).contact_png), dir / "masks" / "c.png");
  EXPECT_NO_THROW(build_gripper_model(g, 1.0, 1));
}

// ---------------------------------------------------------------------------------------------
// The shipped examples and outlines.

TEST(GripperExamples, All_shipped_grippers_load_and_build) {
  const fs::path folder = fs::path(FGE_SOURCE_DIR) / "grippers";
  int loaded = 0;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (entry.path().extension() != ".json") continue;
    SCOPED_TRACE(entry.path().string());
    const GripperDescription g = load_gripper(entry.path().string());
    const GripperModel m = build_gripper_model(g, 0.55, 8);
    EXPECT_EQ(m.orientations(), 8);
    EXPECT_GT(m.radius_px(), 0);
    EXPECT_LT(m.radius_px(), 100);
    for (int i = 0; i < 8; ++i) EXPECT_GT(m.contact_area[i], 0);
    EXPECT_EQ(m.has_collision(), g.target == TargetFunction::multi_finger) << g.name;
    const GripperOutline o = gripper_outline(m, m.thetas[3]);
    EXPECT_FALSE(o.contact.empty());
    EXPECT_EQ(o.collision.empty(), !m.has_collision());
    ++loaded;
  }
  EXPECT_GE(loaded, 5);
}

// The shipped grippers hold the sizes grippers/README.md documents (its table and its mask
// widths at 0.55 mm/px), so the documentation and the files cannot drift apart.
TEST(GripperExamples, Two_finger_and_vacuum_hold_the_documented_sizes) {
  const fs::path folder = fs::path(FGE_SOURCE_DIR) / "grippers";
  std::ifstream readme_file(folder / "README.md");
  std::stringstream readme_text;
  readme_text << readme_file.rdbuf();
  const std::string readme = readme_text.str();
  auto table_row = [&](const std::string& file) {
    const std::size_t at = readme.find("| `" + file + "` |");
    EXPECT_NE(at, std::string::npos) << file << " has no row in grippers/README.md";
    return at == std::string::npos ? std::string() : readme.substr(at, readme.find('\n', at) - at);
  };

  const GripperDescription t = load_gripper((folder / "two_finger.json").string());
  ASSERT_EQ(t.type, "two_finger");
  const TwoFingerDimensions& d = two_finger_dimensions(t);
  EXPECT_DOUBLE_EQ(d.opening_mm, 24.0);
  EXPECT_DOUBLE_EQ(d.finger_width_mm, 10.0);
  EXPECT_DOUBLE_EQ(d.finger_thickness_mm, 5.0);
  EXPECT_DOUBLE_EQ(t.depth_mm, 8.0);
  EXPECT_EQ(t.contact_min_count, 1);
  const std::string two_row = table_row("two_finger.json");
  for (const char* words : {"10 mm wide", "5 mm thick", "24 mm opening", "8 mm below"})
    EXPECT_NE(two_row.find(words), std::string::npos) << "README row: " << two_row << " lacks " << words;

  const GripperDescription v = load_gripper((folder / "vacuum.json").string());
  ASSERT_EQ(v.type, "vacuum");
  EXPECT_EQ(v.target, TargetFunction::vacuum);
  EXPECT_DOUBLE_EQ(vacuum_dimensions(v).pad_diameter_mm, 10.0);
  EXPECT_DOUBLE_EQ(v.depth_mm, 0.0);
  EXPECT_DOUBLE_EQ(v.contact_ratio, 1.0);
  EXPECT_NE(table_row("vacuum.json").find("10 mm suction pad"), std::string::npos);

  // "At 0.55 mm/px and N = 8 the masks are 19 (vacuum) to 63 (two-finger) px wide."
  EXPECT_NE(readme.find("19 (vacuum) to 63 (two-finger) px wide"), std::string::npos);
  EXPECT_EQ(2 * build_gripper_model(v, 0.55, 8).radius_px() + 1, 19);
  EXPECT_EQ(2 * build_gripper_model(t, 0.55, 8).radius_px() + 1, 63);
  // The contact width relative options are measured against: the opening, the pad.
  EXPECT_DOUBLE_EQ(build_gripper_model(t, 0.55, 8).contact_width_mm, 24.0);
  EXPECT_DOUBLE_EQ(build_gripper_model(v, 0.55, 8).contact_width_mm, 10.0);
}

// The record of each shipped gripper in grasps.json ("gripper"), as it was before gripper types
// moved behind the registry: same keys, same values.
TEST(GripperExamples, Shipped_grippers_keep_their_json_record) {
  const fs::path folder = fs::path(FGE_SOURCE_DIR) / "grippers";
  auto record = [&](const std::string& file) { return to_json(load_gripper((folder / file).string())); };
  EXPECT_EQ(record("two_finger.json"),
            json::parse(R"({"name": "air_parallel_two_finger", "type": "two_finger", "target": "multi_finger",
                "depth_mm": 8.0, "opening_mm": 24.0, "finger_width_mm": 10.0, "finger_thickness_mm": 5.0,
                "contact_min_count": 1, "collision_margin_mm": 0.0})"));
  EXPECT_EQ(record("vacuum.json"),
            json::parse(R"({"name": "vacuum_pad_10mm", "type": "vacuum", "target": "vacuum", "depth_mm": 0.0,
                "pad_diameter_mm": 10.0, "contact_ratio": 1.0})"));
  EXPECT_EQ(record("three_finger_closing.json"),
            json::parse(R"({"name": "three_finger_closing_20mm", "type": "three_finger_closing",
                "target": "multi_finger", "depth_mm": 12.0, "opening_mm": 20.0, "finger_width_mm": 4.0,
                "finger_thickness_mm": 3.0, "contact_min_count": 1, "collision_margin_mm": 0.0})"));
  EXPECT_EQ(record("three_finger_opening.json"),
            json::parse(R"({"name": "three_finger_opening_8mm", "type": "three_finger_opening",
                "target": "multi_finger", "depth_mm": 5.0, "opening_mm": 8.0, "finger_width_mm": 3.0,
                "finger_thickness_mm": 2.5, "contact_band_mm": 3.0, "contact_min_count": 1,
                "collision_margin_mm": 0.0})"));
  json mask_pair = record("mask_pair.json");
  EXPECT_EQ(fs::path(mask_pair.at("contact_png").get<std::string>()), folder / "mask_pair_contact.png");
  EXPECT_EQ(fs::path(mask_pair.at("collision_png").get<std::string>()), folder / "mask_pair_collision.png");
  mask_pair.erase("contact_png");
  mask_pair.erase("collision_png");
  EXPECT_EQ(mask_pair, json::parse(R"({"name": "offset_jaw_mask_pair", "type": "mask_pair", "target": "multi_finger",
                "depth_mm": 10.0, "mask_pitch_mm": 0.25, "contact_min_count": 1,
                "collision_margin_mm": 0.0})"));
}

TEST(GripperExamples, Shipped_mask_pair_turns_its_plus_x_jaw_up_at_half_pi) {
  const GripperDescription g = load_gripper((fs::path(FGE_SOURCE_DIR) / "grippers" / "mask_pair.json").string());
  const GripperModel m = build_gripper_model(g, mask_pair_files(g).mask_pitch_mm, 4);  // 0, pi/2, pi, 3 pi/2
  // The moving jaw spans PNG columns +10..+17 around the centre row.
  EXPECT_TRUE(at(m.collision[0], 13, 0));
  EXPECT_FALSE(at(m.collision[0], 0, -13));
  EXPECT_TRUE(at(m.collision[1], 0, -13));
  EXPECT_FALSE(at(m.collision[1], 13, 0));
  EXPECT_TRUE(at(m.collision[2], -13, 0));
  EXPECT_TRUE(at(m.collision[3], 0, 13));
  // No symmetry: the four orientations differ.
  EXPECT_NE(m.collision[0], m.collision[2]);
  EXPECT_NE(m.collision[1], m.collision[3]);
}

TEST(GripperOutline, Uses_the_mask_convention) {
  const double pitch = 0.5;
  const GripperModel m = build_gripper_model(two_finger(24, 10, 5), pitch, 2);
  for (double theta : {0.0, std::numbers::pi / 2}) {
    const GripperOutline o = gripper_outline(m, theta);
    ASSERT_EQ(o.contact.size(), 1u);
    ASSERT_EQ(o.collision.size(), 2u);
    ASSERT_EQ(o.contact[0].size(), 4u);
    const bool along_x = theta == 0.0;
    double max_along = 0, max_across = 0;
    for (const auto& poly : o.collision)
      for (const Eigen::Vector2d& p : poly) {
        max_along = std::max(max_along, std::abs(along_x ? p.x() : p.y()));
        max_across = std::max(max_across, std::abs(along_x ? p.y() : p.x()));
      }
    EXPECT_NEAR(max_along, 17.0 / pitch, 1e-9);
    EXPECT_NEAR(max_across, 5.0 / pitch, 1e-9);
  }
  const GripperModel v = build_gripper_model(vacuum(10), pitch, 1);
  const GripperOutline vo = gripper_outline(v, 0.3);
  ASSERT_EQ(vo.contact.size(), 1u);
  EXPECT_GE(vo.contact[0].size(), 32u);
  for (const Eigen::Vector2d& p : vo.contact[0]) EXPECT_NEAR(p.norm(), 5.0 / pitch, 1e-9);
  EXPECT_TRUE(vo.collision.empty());
  const GripperOutline ao = gripper_outline(build_gripper_model(three_finger(true), pitch, 1), 0);
  EXPECT_EQ(ao.contact.size(), 2u);  // outer and inner circle of the annulus
  EXPECT_EQ(ao.collision.size(), 3u);
}

TEST(GripperRegistry, Knows_the_shipped_types_by_name_and_refuses_others) {
  const std::vector<std::string> names = gripper_type_names();
  for (const char* name : {"two_finger", "vacuum", "three_finger_closing", "three_finger_opening", "mask_pair"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end()) << name;
    EXPECT_EQ(find_gripper_type(name).name(), name);
  }
  EXPECT_EQ(names.front(), "two_finger");
  try {
    find_gripper_type("five_finger");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.input(), "gripper type 'five_finger'");
    for (const std::string& n : names) EXPECT_NE(e.message().find(n), std::string::npos) << e.what();
  }
  try {
    gripper_from_json({{"type", "five_finger"}}, "g.json");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.input(), "g.json: type");
    for (const std::string& n : names) EXPECT_NE(e.message().find(n), std::string::npos) << e.what();
  }
  // A name can be registered once.
  class Again final : public GripperType {
   public:
    std::string_view name() const override { return "vacuum"; }
    TargetFunction default_target(const fge::json::ObjectReader&) const override { return TargetFunction::vacuum; }
    void read(fge::json::ObjectReader&, const std::string&, GripperDescription&) const override {}
    void write(const GripperDescription&, nlohmann::json&) const override {}
    void validate(const GripperDescription&, const std::string&) const override {}
    double default_period(const GripperDescription&) const override { return 1.0; }
    GripperRegions regions(const GripperDescription&) const override { return {}; }
  };
  EXPECT_THROW(register_gripper_type(std::make_unique<Again>()), Error);
  EXPECT_THROW(register_gripper_type(nullptr), Error);
  EXPECT_EQ(gripper_type_names(), names);
}

}  // namespace
}  // namespace fge::pipeline
