// Depth input: every format the pipeline reads, and every way a file can be bad.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>
#include <unistd.h>

#include <opencv2/imgcodecs.hpp>

#include "fge/core/error.h"
#include "fge/pipeline/depth_io.h"
#include "support/error_of.h"

namespace fge::pipeline {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("fge_depth_io_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

CameraIntrinsics camera(int w, int h, double scale = 0.1) {
  return {.fx = 600, .fy = 600, .cx = w / 2.0, .cy = h / 2.0, .width = w, .height = h, .depth_scale = scale};
}

// A version 1.0 .npy file: the magic, the header dict (padded as numpy pads it) and the payload.
std::string npy_v1(std::string header, const std::string& payload) {
  while ((10 + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string file = std::string("\x93NUMPY\x01\x00", 8);
  file += static_cast<char>(header.size() & 0xff);
  file += static_cast<char>(header.size() >> 8);
  return file + header + payload;
}

void write_npy(const fs::path& path, const std::string& descr, int rows, int cols, const void* data, std::size_t bytes,
               std::size_t truncate_to = SIZE_MAX) {
  std::string file = npy_v1("{'descr': '" + descr + "', 'fortran_order': False, 'shape': (" + std::to_string(rows) +
                                ", " + std::to_string(cols) + "), }",
                            std::string(static_cast<const char*>(data), bytes));
  if (truncate_to < file.size()) file.resize(truncate_to);
  std::ofstream(path, std::ios::binary) << file;
}

TEST(DepthIo, Reads_16_bit_png_with_the_camera_or_flag_scale) {
  Image<float> depth(8, 6, 345.6f);
  depth(2, 3) = 0.0f;
  const auto path = scratch("d16.png").string();
  save_depth_png16(depth, 0.1, path);
  const Image<float> back = load_depth(path, camera(8, 6, 0.1), {});
  EXPECT_FLOAT_EQ(back(0, 0), 345.6f);
  EXPECT_EQ(back(2, 3), 0.0f);
  DepthInputConfig c;
  c.depth_scale = 0.2;  // the flag wins over the camera file
  EXPECT_NEAR(load_depth(path, camera(8, 6, 0.1), c)(0, 0), 691.2, 1e-3);
}

TEST(DepthIo, Reads_8_bit_png_over_the_working_range) {
  cv::Mat m(4, 5, CV_8UC1, cv::Scalar(255));
  m.at<std::uint8_t>(1, 1) = 1;
  m.at<std::uint8_t>(2, 2) = 0;
  const auto path = scratch("d8.png").string();
  cv::imwrite(path, m);
  const Image<float> d = load_depth(path, camera(5, 4), {});
  EXPECT_FLOAT_EQ(d(0, 0), 300.0f);
  EXPECT_FLOAT_EQ(d(1, 1), 400.0f);
  EXPECT_EQ(d(2, 2), 0.0f);
}

TEST(DepthIo, Reads_npy_float_in_metres_or_millimetres_and_uint16) {
  const float f[6] = {0.35f, 0.36f, NAN, 0.0f, -1.0f, 0.4f};
  const auto p32 = scratch("d.npy");
  write_npy(p32, "<f4", 2, 3, f, sizeof f);
  const Image<float> d = load_depth(p32.string(), camera(3, 2), {});
  EXPECT_NEAR(d(0, 0), 350.0, 1e-3);
  EXPECT_EQ(d(2, 0), 0.0f);  // NaN -> invalid
  EXPECT_EQ(d(0, 1), 0.0f);
  EXPECT_EQ(d(1, 1), 0.0f);  // negative -> invalid
  const double g[2] = {350.5, 351.0};
  const auto p64 = scratch("d64.npy");
  write_npy(p64, "<f8", 1, 2, g, sizeof g);
  DepthInputConfig mm;
  mm.float_unit = "mm";
  EXPECT_FLOAT_EQ(load_depth(p64.string(), camera(2, 1), mm)(0, 0), 350.5f);
  const std::uint16_t u[2] = {3500, 0};
  const auto p16 = scratch("d16.npy");
  write_npy(p16, "<u2", 1, 2, u, sizeof u);
  EXPECT_FLOAT_EQ(load_depth(p16.string(), camera(2, 1, 0.1), {})(0, 0), 350.0f);
}

TEST(DepthIo, A_depth_beyond_float_range_is_no_measurement) {
  // Metres near FLT_MAX are finite doubles in mm but no float: they load as 0, never as infinity
  // (a depth_npy fuzz input; the loader used to return +inf for them). The same for float64.
  const float f[3] = {std::numeric_limits<float>::max(), 0.35f, 1e36f};
  const auto p32 = scratch("huge.npy");
  write_npy(p32, "<f4", 1, 3, f, sizeof f);
  const Image<float> d = load_depth(p32.string(), camera(3, 1), {});
  EXPECT_EQ(d(0, 0), 0.0f);
  EXPECT_NEAR(d(1, 0), 350.0, 1e-3);
  EXPECT_EQ(d(2, 0), 0.0f);
  const double g[2] = {1e300, 0.36};
  const auto p64 = scratch("huge64.npy");
  write_npy(p64, "<f8", 1, 2, g, sizeof g);
  const Image<float> e = load_depth(p64.string(), camera(2, 1), {});
  EXPECT_EQ(e(0, 0), 0.0f);
  EXPECT_NEAR(e(1, 0), 360.0, 1e-3);
  // The same through OpenCV's readers (a depth_tiff fuzz input found it there too).
  cv::Mat m(1, 2, CV_32FC1);
  m.at<float>(0, 0) = std::numeric_limits<float>::max();
  m.at<float>(0, 1) = 0.37f;
  const auto tif = scratch("huge.tiff").string();
  ASSERT_TRUE(cv::imwrite(tif, m));
  const Image<float> t = load_depth(tif, camera(2, 1), {});
  EXPECT_EQ(t(0, 0), 0.0f);
  EXPECT_NEAR(t(1, 0), 370.0, 1e-3);
}

// A TIFF of a few bytes can declare any size; OpenCV allocates for it before reading a pixel
// (fuzz_depth_tiff: a 338-byte file made it ask for 6.6 GB). The header is read first.
TEST(DepthIo, A_header_declaring_a_huge_or_foreign_image_is_refused_before_decoding) {
  using test_support::error_of;
  auto write_bytes = [](const std::string& name, const std::string& bytes) {
    const std::string path = scratch(name).string();
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
  };
  auto le = [](std::uint32_t v, int n) {
    std::string out;
    for (int i = 0; i < n; ++i) out += static_cast<char>((v >> (8 * i)) & 0xff);
    return out;
  };
  // Little-endian TIFF, one directory at offset 8: ImageWidth and ImageLength (LONG) 100000.
  const std::string huge = std::string("II*\0", 4) + le(8, 4) + le(2, 2) + le(256, 2) + le(4, 2) + le(1, 4) +
                           le(100000, 4) + le(257, 2) + le(4, 2) + le(1, 4) + le(100000, 4) + le(0, 4);
  const std::string huge_path = write_bytes("huge_header.tiff", huge);
  const std::string no_camera = error_of([&] { load_depth(huge_path, camera(0, 0), {}); });
  EXPECT_NE(no_camera.find(huge_path), std::string::npos) << no_camera;
  EXPECT_NE(no_camera.find("declares 100000x100000 pixels"), std::string::npos) << no_camera;
  const std::string with_camera = error_of([&] { load_depth(huge_path, camera(640, 480), {}); });
  EXPECT_NE(with_camera.find("is 100000x100000 but the camera file says 640x480"), std::string::npos) << with_camera;
  // The fuzzer's own input, kept in the seed corpus.
  const std::string fuzzed = std::string(FGE_SOURCE_DIR) + "/fuzz/corpus/depth_tiff/regress-oom-declares-huge-image.tiff";
  EXPECT_NE(error_of([&] { load_depth(fuzzed, camera(0, 0), {}); }).find(fuzzed), std::string::npos);
  // A directory offset past the end of the file.
  const std::string cut = write_bytes("cut.tiff", std::string("II*\0", 4) + le(4000, 4));
  EXPECT_NE(error_of([&] { load_depth(cut, camera(0, 0), {}); }).find("truncated header"), std::string::npos);
  // What the extension promises: a PNG named .tiff, a TIFF named .exr.
  cv::Mat m(2, 3, CV_16UC1, cv::Scalar(3500));
  std::vector<unsigned char> png;
  ASSERT_TRUE(cv::imencode(".png", m, png));
  const std::string png_as_tiff = write_bytes("png.tiff", std::string(png.begin(), png.end()));
  EXPECT_NE(error_of([&] { load_depth(png_as_tiff, camera(3, 2), {}); }).find("not a TIFF file"), std::string::npos);
  const std::string tiff_as_exr = write_bytes("tiff.exr", huge);
  EXPECT_NE(error_of([&] { load_depth(tiff_as_exr, camera(0, 0), {}); }).find("not an OpenEXR file"), std::string::npos);
}

TEST(DepthIo, Reads_float_exr) {
  setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);  // for writing the test file; load_depth sets it too
  cv::Mat m(3, 4, CV_32FC1, cv::Scalar(0.35));
  const auto path = scratch("d.exr").string();
  ASSERT_TRUE(cv::imwrite(path, m));
  EXPECT_NEAR(load_depth(path, camera(4, 3), {})(2, 1), 350.0, 1e-3);
}

TEST(DepthIo, Reads_float_tiff) {
  cv::Mat m(3, 4, CV_32FC1, cv::Scalar(0.3));
  const auto path = scratch("d.tiff").string();
  ASSERT_TRUE(cv::imwrite(path, m));
  EXPECT_NEAR(load_depth(path, camera(4, 3), {})(1, 1), 300.0, 1e-3);
}

void expect_error_naming(const std::function<void()>& f, const std::string& input, const std::string& fragment) {
  try {
    f();
    FAIL() << "no error for " << input;
  } catch (const Error& e) {
    EXPECT_EQ(e.input(), input);
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(DepthIo, Bad_files_give_one_clear_error_naming_the_file) {
  const CameraIntrinsics cam = camera(8, 6);
  expect_error_naming([&] { load_depth("/nonexistent/depth.png", cam, {}); }, "/nonexistent/depth.png", "does not exist");
  const auto garbage = scratch("garbage.png").string();
  std::ofstream(garbage) << "this is not a png";
  expect_error_naming([&] { load_depth(garbage, cam, {}); }, garbage, "cannot decode");
  // A real PNG cut in half.
  Image<float> depth(64, 48, 345.0f);
  for (int k = 0; k < 64 * 48; ++k) depth.pixels()[k] = 300.0f + (k * 7919 % 1000) / 10.0f;
  const auto whole = scratch("whole.png").string();
  save_depth_png16(depth, 0.1, whole);
  const auto cut = scratch("cut.png").string();
  {
    std::ifstream in(whole, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  expect_error_naming([&] { load_depth(cut, camera(64, 48), {}); }, cut, "cannot decode");
  // Wrong size against the camera file.
  expect_error_naming([&] { load_depth(whole, cam, {}); }, whole, "camera file says 8x6");
  // All invalid.
  const auto zeros = scratch("zeros.png").string();
  save_depth_png16(Image<float>(8, 6, 0.0f), 0.1, zeros);
  expect_error_naming([&] { load_depth(zeros, cam, {}); }, zeros, "no valid pixel");
  // Implausible unit: a float file in mm read as metres.
  const float mm[2] = {350.0f, 351.0f};
  const auto npy = scratch("mm.npy");
  write_npy(npy, "<f4", 1, 2, mm, sizeof mm);
  expect_error_naming([&] { load_depth(npy.string(), camera(2, 1), {}); }, npy.string(), "implausible");
  // A .npy has no header check before decoding: its size is checked after, with the same message.
  expect_error_naming([&] { load_depth(npy.string(), cam, {}); }, npy.string(), "is 2x1 but the camera file says 8x6");
  // Truncated .npy data, unsupported dtype, 3-D array.
  const auto trunc = scratch("trunc.npy");
  write_npy(trunc, "<f4", 2, 3, mm, sizeof mm);
  expect_error_naming([&] { load_depth(trunc.string(), camera(3, 2), {}); }, trunc.string(), "truncated");
  const auto i8 = scratch("i8.npy");
  write_npy(i8, "|i1", 1, 2, mm, 2);
  expect_error_naming([&] { load_depth(i8.string(), camera(2, 1), {}); }, i8.string(), "dtype");
  expect_error_naming([&] { load_depth(scratch("x.bmp").string(), cam, {}); }, scratch("x.bmp").string(), "unknown depth format");
  DepthInputConfig bad_unit;
  bad_unit.float_unit = "inch";
  expect_error_naming([&] { load_depth(npy.string(), camera(2, 1), bad_unit); }, npy.string(), "\"m\" or \"mm\"");
  // A colour PNG is not a depth map.
  const auto colour = scratch("colour.png").string();
  cv::imwrite(colour, cv::Mat(6, 8, CV_8UC3, cv::Scalar(1, 2, 3)));
  expect_error_naming([&] { load_depth(colour, cam, {}); }, colour, "one channel");
}

// Found by fuzz_depth_npy: a header whose fortran_order is neither True nor False was read as
// C order; it is a corrupt file.
TEST(DepthIo, Npy_fortran_order_other_than_true_or_false_is_an_error_naming_the_file) {
  for (const std::string order : {"<u2se", "", "1"}) {
    const float mm[2] = {0.35f, 0.36f};
    const auto path = scratch("bad_order.npy");
    std::ofstream(path, std::ios::binary) << npy_v1("{'descr': '<f4', 'fortran_order': " + order + ", 'shape': (1, 2), }",
                                                    std::string(reinterpret_cast<const char*>(mm), sizeof mm));
    expect_error_naming([&] { load_depth(path.string(), camera(2, 1), {}); }, path.string(), "fortran_order");
  }
}

// Found by fuzz_depth_npy: a shape too long for long long made std::stoll throw
// std::out_of_range (the CLI's "internal error", exit 3) instead of an fge::Error.
TEST(DepthIo, Npy_shape_beyond_any_integer_is_an_error_naming_the_file) {
  for (const std::string shape : {"99999999999999999999, 2", "2, 123456789012345678901234567890"}) {
    const auto path = scratch("huge_shape.npy");
    std::ofstream(path, std::ios::binary) << npy_v1("{'descr': '<f4', 'fortran_order': False, 'shape': (" + shape + "), }",
                                                    std::string(16, '\0'));
    expect_error_naming([&] { load_depth(path.string(), camera(2, 2), {}); }, path.string(), "unusable shape");
  }
}

// Found by hand for fuzz_depth_npy (ASan: stack-overflow in std::regex): a valid header with a
// long run of spaces made the regex-based reader recurse once per space and crash.
TEST(DepthIo, Npy_header_with_long_runs_of_spaces_loads) {
  const std::string spaces(60000, ' ');
  std::string header = "{'descr':" + spaces + "'<f4', 'fortran_order' : False, 'shape': ( 1 ,2, ), }" + spaces;
  while ((12 + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string file = std::string("\x93NUMPY\x02\x00", 8);
  for (int k = 0; k < 4; ++k) file += static_cast<char>((header.size() >> (8 * k)) & 0xff);
  const float mm[2] = {0.35f, 0.36f};
  file += header + std::string(reinterpret_cast<const char*>(mm), sizeof mm);
  const auto path = scratch("spaces.npy");
  std::ofstream(path, std::ios::binary) << file;
  const Image<float> d = load_depth(path.string(), camera(2, 1), {});
  EXPECT_FLOAT_EQ(d(0, 0), 350.0f);
  EXPECT_FLOAT_EQ(d(1, 0), 360.0f);
  // Three dimensions are still refused.
  const auto three = scratch("three.npy");
  write_npy(three, "<f4", 1, 2, mm, sizeof mm);
  std::string bytes;
  {
    std::ifstream in(three, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  bytes.replace(bytes.find("(1, 2)"), 6, "(1,2,1)");
  std::ofstream(three, std::ios::binary | std::ios::trunc) << bytes;
  expect_error_naming([&] { load_depth(three.string(), camera(2, 1), {}); }, three.string(), "2-D");
}

TEST(DepthIo, Reads_the_real_arc_tote_frame) {
  const std::string dir = std::string(FGE_SHARED_DATA_DIR) + "/real/arc_suction_tote";
  if (!fs::exists(dir + "/test-image.depth.png")) GTEST_SKIP() << "shared data not present";
  CameraIntrinsics cam = load_camera(dir + "/test-camera-intrinsics.txt");
  cam.depth_scale = 0.1;  // the release's unit: 0.1 mm
  const Image<float> d = load_depth(dir + "/test-image.depth.png", cam, {});
  EXPECT_EQ(d.width(), 640);
  EXPECT_EQ(d.height(), 480);
  int valid = 0;
  for (float v : d.pixels()) valid += v > 0;
  EXPECT_GT(valid, 640 * 480 / 2);
}

}  // namespace
}  // namespace fge::pipeline
