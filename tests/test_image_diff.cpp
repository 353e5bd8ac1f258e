#include "image_diff.h"
#include "flip.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <random>

namespace fs = std::filesystem;
using relief::diff_images;
using relief::diff_metric;
using relief::diff_options;
using relief::diff_verdict;
using relief::image_error;

namespace {

class ImageDiffTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device rd;
    dir_ = fs::temp_directory_path() / ("relief_image_diff_" + std::to_string(rd()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  // Writes a float EXR whose value at (x, y, c) is value(x, y, c).
  std::string write_exr(const std::string& name, int w, int h, std::vector<std::string> channels,
                        const std::function<float(int, int, int)>& value) {
    OIIO::ImageSpec spec(w, h, int(channels.size()), OIIO::TypeDesc::FLOAT);
    spec.channelnames = channels;
    OIIO::ImageBuf buf(spec);
    std::vector<float> pixel(channels.size());
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        for (int c = 0; c < int(channels.size()); ++c) pixel[size_t(c)] = value(x, y, c);
        buf.setpixel(x, y, pixel.data(), int(pixel.size()));
      }
    std::string path = (dir_ / name).string();
    EXPECT_TRUE(buf.write(path, OIIO::TypeDesc::FLOAT)) << buf.geterror();
    return path;
  }

  std::string rgb(const std::string& name, const std::function<float(int, int, int)>& value,
                  int w = 8, int h = 8) {
    return write_exr(name, w, h, {"R", "G", "B"}, value);
  }

  fs::path dir_;
};

float ramp(int x, int y, int c) { return 0.05f * float(x) + 0.02f * float(y) + 0.1f * float(c); }

// Expects f() to throw image_error whose message contains needle.
void expect_error_mentions(const std::function<void()>& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no image_error thrown";
  } catch (const image_error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST_F(ImageDiffTest, IdenticalImagesPass) {
  std::string a = rgb("a.exr", ramp);
  std::string b = rgb("b.exr", ramp);
  diff_options o;
  o.fail = 0;
  relief::diff_result r = diff_images(a, b, o);
  EXPECT_EQ(r.width, 8);
  EXPECT_EQ(r.height, 8);
  EXPECT_EQ(r.channels, 3);
  EXPECT_EQ(r.rmse, 0.0);
  EXPECT_EQ(r.relmse, 0.0);
  EXPECT_EQ(r.max_abs, 0.0);
  EXPECT_EQ(r.verdict, diff_verdict::pass);
  EXPECT_NEAR(r.mean_a, r.mean_b, 1e-9);
}

TEST_F(ImageDiffTest, ConstantOffset) {
  std::string a = rgb("a.exr", [](int x, int y, int c) { return ramp(x, y, c) + 0.1f; });
  std::string b = rgb("b.exr", ramp);
  diff_options o;
  relief::diff_result r = diff_images(a, b, o);
  EXPECT_NEAR(r.rmse, 0.1, 1e-6);
  EXPECT_NEAR(r.max_abs, 0.1, 1e-6);
  EXPECT_NEAR(r.metric_value, r.rmse, 0);
  EXPECT_NEAR(r.mean_a - r.mean_b, 0.1, 1e-6);

  double expected = 0;
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x)
      for (int c = 0; c < 3; ++c) {
        double bv = ramp(x, y, c);
        expected += 0.01 / (bv * bv + 1e-2);
      }
  expected /= 8 * 8 * 3;
  EXPECT_NEAR(r.relmse, expected, 1e-5);

  o.fail = 0.05;
  EXPECT_EQ(diff_images(a, b, o).verdict, diff_verdict::fail);
  o.fail = 0.2;
  EXPECT_EQ(diff_images(a, b, o).verdict, diff_verdict::pass);
  o.warn = 0.05;
  EXPECT_EQ(diff_images(a, b, o).verdict, diff_verdict::warn);

  o = diff_options();
  o.metric = diff_metric::relmse;
  o.fail = expected * 0.9;
  r = diff_images(a, b, o);
  EXPECT_NEAR(r.metric_value, expected, 1e-5);
  EXPECT_EQ(r.verdict, diff_verdict::fail);
  o.fail = expected * 1.1;
  EXPECT_EQ(diff_images(a, b, o).verdict, diff_verdict::pass);
}

TEST_F(ImageDiffTest, PerPixelMode) {
  std::string a = rgb("a.exr", [](int x, int y, int c) { return ramp(x, y, c) + (x == 3 && y == 5 && c == 1 ? 1.0f : 0.0f); });
  std::string b = rgb("b.exr", ramp);
  diff_options o;
  o.fail = 0.5;
  o.failpercent = 1;
  relief::diff_result r = diff_images(a, b, o);
  EXPECT_EQ(r.pixels_over_fail, 1);
  EXPECT_NEAR(r.percent_over_fail, 100.0 / 64, 1e-9);
  EXPECT_EQ(r.verdict, diff_verdict::fail);

  o.failpercent = 2;
  EXPECT_EQ(diff_images(a, b, o).verdict, diff_verdict::pass);

  // Same percent limit applies to warn.
  o.fail = 2.0;
  o.warn = 0.5;
  o.failpercent = 1;
  r = diff_images(a, b, o);
  EXPECT_EQ(r.pixels_over_fail, 0);
  EXPECT_EQ(r.pixels_over_warn, 1);
  EXPECT_EQ(r.verdict, diff_verdict::warn);

  std::string report = relief::format_diff_report(r, o);
  EXPECT_NE(report.find("WARN"), std::string::npos) << report;
}

TEST_F(ImageDiffTest, ChannelSelectionByName) {
  // A Relief-style EXR with extra layers; the reference has only RGB.
  std::vector<std::string> names = {"R", "G", "B", "A", "albedo.R", "albedo.G", "albedo.B"};
  std::string a = write_exr("a.exr", 8, 8, names, [](int x, int y, int c) { return c < 3 ? ramp(x, y, c) : 7.0f; });
  std::string b = rgb("b.exr", ramp);
  diff_options o;
  o.fail = 0;
  relief::diff_result r = diff_images(a, b, o);
  EXPECT_EQ(r.channels, 3);
  EXPECT_EQ(r.rmse, 0.0);
  EXPECT_EQ(r.verdict, diff_verdict::pass);

  // Channels pair up by name, not by position in the file.
  std::string d = write_exr("d.exr", 8, 8, {"B", "G", "R"}, [](int x, int y, int ch) { return ramp(x, y, 2 - ch); });
  EXPECT_EQ(diff_images(d, b, o).rmse, 0.0);

  // Non-RGB layers can be compared too: a's albedo is 7 everywhere.
  std::string e = write_exr("e.exr", 8, 8, {"albedo.B", "albedo.G", "albedo.R"}, [](int, int, int) { return 6.5f; });
  o.channels = {"albedo.R", "albedo.G", "albedo.B"};
  r = diff_images(e, a, o);
  EXPECT_NEAR(r.rmse, 0.5, 1e-6);
  EXPECT_EQ(r.verdict, diff_verdict::fail);
}

TEST_F(ImageDiffTest, MissingChannelThrows) {
  std::string a = rgb("a.exr", ramp);
  std::string b = rgb("ref_rgb.exr", ramp);
  diff_options o;
  o.channels = {"R", "G", "B", "A"};
  expect_error_mentions([&] { diff_images(a, b, o); }, "a.exr");
  expect_error_mentions([&] { diff_images(a, b, o); }, "'A'");
}

TEST_F(ImageDiffTest, SizeMismatchThrows) {
  std::string a = rgb("small.exr", ramp, 8, 8);
  std::string b = rgb("large.exr", ramp, 16, 8);
  expect_error_mentions([&] { diff_images(a, b, diff_options()); }, "small.exr");
  expect_error_mentions([&] { diff_images(a, b, diff_options()); }, "large.exr");
}

// An 8-bit sRGB PNG against a linear EXR compared values of two kinds (a render's PNG preview was
// 0.28 off its EXR in the mean): refused, naming both.
TEST_F(ImageDiffTest, FloatAgainstEightBitThrows) {
  std::string exr = rgb("linear.exr", ramp);
  OIIO::ImageBuf png(OIIO::ImageSpec(8, 8, 3, OIIO::TypeDesc::UINT8));
  const std::string png_path = (dir_ / "preview.png").string();
  ASSERT_TRUE(png.write(png_path)) << png.geterror();
  expect_error_mentions([&] { diff_images(png_path, exr, diff_options()); },
                        "preview.png' is an integer (sRGB) image, '" + exr + "' a float (linear) one: compare images of one kind");
  EXPECT_EQ(diff_images(png_path, png_path, diff_options()).verdict, diff_verdict::pass) << "two PNGs still compare";
}

// FLIP on two 8-bit files is LDR-FLIP, on their sRGB values. (Every file was read into float buffers
// first, and its format was taken from those: LDR-FLIP never ran.)
TEST_F(ImageDiffTest, FlipOnEightBitFilesIsLdrFlip) {
  const int w = 32, h = 32;
  std::vector<glm::vec3> a(w * h), b(w * h);
  OIIO::ImageBuf a_png(OIIO::ImageSpec(w, h, 3, OIIO::TypeDesc::UINT8)), b_png(OIIO::ImageSpec(w, h, 3, OIIO::TypeDesc::UINT8));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float value = float((x * 7 + y * 3) % 256) / 255, brighter = std::min(1.0f, value + (x > 16 ? 40.0f / 255 : 0));
      a[size_t(y * w + x)] = glm::vec3(value), b[size_t(y * w + x)] = glm::vec3(brighter);
      const float pa[3] = {value, value, value}, pb[3] = {brighter, brighter, brighter};
      a_png.setpixel(x, y, pa), b_png.setpixel(x, y, pb);
    }
  const std::string pa = (dir_ / "a.png").string(), pb = (dir_ / "b.png").string();
  ASSERT_TRUE(a_png.write(pa) && b_png.write(pb));
  auto mean = [](const std::vector<float>& map) {
    double sum = 0;
    for (float v : map) sum += v;
    return sum / double(map.size());
  };
  diff_options o;
  o.metric = relief::parse_diff_metric("flip");
  const double measured = diff_images(pb, pa, o).flip;  // B is the reference
  EXPECT_NEAR(measured, mean(relief::ldr_flip(a, b, w, h)), 1e-5);
  EXPECT_GT(std::abs(measured - mean(relief::hdr_flip(a, b, w, h))), 1e-3) << "the two FLIPs must differ here for the test to mean anything";
}

TEST_F(ImageDiffTest, MissingFileThrows) {
  std::string a = rgb("a.exr", ramp);
  std::string missing = (dir_ / "does_not_exist.exr").string();
  expect_error_mentions([&] { diff_images(a, missing, diff_options()); }, "does_not_exist.exr");
  expect_error_mentions([&] { diff_images(missing, a, diff_options()); }, "does_not_exist.exr");
}

TEST_F(ImageDiffTest, NanFails) {
  std::string a = rgb("a.exr", [](int x, int y, int c) {
    return x == 2 && y == 2 && c == 0 ? std::numeric_limits<float>::quiet_NaN() : ramp(x, y, c);
  });
  std::string b = rgb("b.exr", ramp);
  diff_options o;  // no thresholds at all: NaN alone must fail
  relief::diff_result r = diff_images(a, b, o);
  EXPECT_EQ(r.nonfinite_a, 1);
  EXPECT_EQ(r.nonfinite_b, 0);
  EXPECT_EQ(r.verdict, diff_verdict::fail);
  EXPECT_NE(relief::format_diff_report(r, o).find("NaN"), std::string::npos);

  o.failpercent = 50;
  o.fail = 10;
  EXPECT_EQ(diff_images(b, a, o).verdict, diff_verdict::fail);
}

// A comparison that fails first on a hard fail or a NaN still counts the pixels over the threshold
// and says why it failed: it reported "0 pixel(s) (0%) over fail" of an image that was all over.
TEST_F(ImageDiffTest, HardfailAndNanStillCountPixelsOver) {
  std::string a = rgb("a.exr", [](int x, int y, int c) { return ramp(x, y, c) + (x == 1 && y == 1 ? 1.0f : 0.3f); });
  std::string b = rgb("b.exr", ramp);
  diff_options o;
  o.fail = 0.1;
  o.failpercent = 50;
  o.hardfail = 0.5;
  relief::diff_result r = diff_images(a, b, o);
  EXPECT_EQ(r.verdict, diff_verdict::fail);
  EXPECT_EQ(r.pixels_over_fail, 64);
  EXPECT_NEAR(r.percent_over_fail, 100.0, 1e-9);
  std::string report = relief::format_diff_report(r, o);
  EXPECT_NE(report.find("64 pixel(s) (100%) over fail 0.1"), std::string::npos) << report;
  EXPECT_NE(report.find("verdict: FAIL (a pixel differs by 1"), std::string::npos) << report;
  EXPECT_NE(report.find("over hardfail 0.5; 100% of pixels over fail 0.1, allowed 50%)"), std::string::npos) << report;

  // Under the percentage, the hard fail alone is the reason.
  o.failpercent = 100;
  r = diff_images(a, b, o);
  EXPECT_EQ(r.verdict, diff_verdict::fail);
  ASSERT_EQ(r.reasons.size(), 1u);
  EXPECT_NE(r.reasons[0].find("over hardfail 0.5"), std::string::npos) << r.reasons[0];

  std::string nan = rgb("nan.exr", [](int x, int y, int c) {
    return x == 6 && y == 2 && c == 0 ? std::numeric_limits<float>::quiet_NaN() : ramp(x, y, c) + (x < 4 ? 0.3f : 0.0f);
  });
  o = diff_options();
  o.fail = 0.1;
  o.failpercent = 10;
  r = diff_images(nan, b, o);
  EXPECT_EQ(r.verdict, diff_verdict::fail);
  EXPECT_EQ(r.pixels_over_fail, 32);  // the left half; the NaN is no difference over a threshold, but a failure of its own
  EXPECT_NEAR(r.percent_over_fail, 50.0, 1e-9);
  report = relief::format_diff_report(r, o);
  EXPECT_NE(report.find("verdict: FAIL (1 NaN/Inf value(s) in a; 50% of pixels over fail 0.1, allowed 10%)"), std::string::npos) << report;
}

// A NaN and an Inf at one place give the same figures, all over the finite values: the NaN read as
// no difference in the largest pixel error and the counts, the Inf as an infinite one, and
// "max |a-b|" was infinite for both.
TEST_F(ImageDiffTest, NanAndInfLeaveTheSameFiniteFigures) {
  std::string b = rgb("b.exr", ramp);
  auto with = [&](const std::string& name, float bad) {
    return rgb(name, [bad](int x, int y, int c) { return x == 6 && y == 2 && c == 0 ? bad : ramp(x, y, c) + (x < 4 ? 0.3f : 0.0f); });
  };
  std::string nan = with("nan.exr", std::numeric_limits<float>::quiet_NaN());
  std::string inf = with("inf.exr", std::numeric_limits<float>::infinity());
  diff_options o;
  o.fail = 0.1;
  o.failpercent = 10;
  o.hardfail = 1;
  relief::diff_result rn = diff_images(nan, b, o), ri = diff_images(inf, b, o);
  for (const relief::diff_result* r : {&rn, &ri}) {
    EXPECT_EQ(r->verdict, diff_verdict::fail);
    EXPECT_EQ(r->nonfinite_a, 1);
    EXPECT_EQ(r->pixels_over_fail, 32);
    EXPECT_NEAR(r->max_abs, 0.3, 1e-6);
    EXPECT_NEAR(r->max_pixel_error, 0.3, 1e-6);
    // 96 of the 191 finite values differ by 0.3.
    EXPECT_NEAR(r->rmse, std::sqrt(96 * 0.09 / 191), 1e-6);
    EXPECT_TRUE(std::isfinite(r->relmse));
    ASSERT_EQ(r->reasons.size(), 2u);  // the NaN/Inf and the pixels over; no hard fail
  }
  EXPECT_EQ(rn.relmse, ri.relmse);
  std::string report = relief::format_diff_report(ri, o);
  EXPECT_NE(report.find("max |a-b| 0.3"), std::string::npos) << report;
}

TEST_F(ImageDiffTest, FlipThroughDiff) {
  // Identical images: 0 everywhere. A changed region: mean FLIP grows with the change, and the FLIP
  // map written by --out is the error, largest where the images differ.
  std::string a = rgb("a.exr", ramp, 32, 32);
  diff_options o;
  o.metric = relief::parse_diff_metric("flip");
  EXPECT_EQ(diff_images(a, a, o).flip, 0);
  auto bright_square = [](float gain) {
    return [gain](int x, int y, int c) { return ramp(x, y, c) * (x >= 8 && x < 24 && y >= 8 && y < 24 ? gain : 1.0f); };
  };
  std::string b = rgb("b.exr", bright_square(1.2f), 32, 32), c = rgb("c.exr", bright_square(2.0f), 32, 32);
  double small = diff_images(b, a, o).flip, large = diff_images(c, a, o).flip;
  std::printf("mean HDR-FLIP: 20%% brighter square %.4f, twice as bright %.4f\n", small, large);
  EXPECT_GT(small, 0.005);
  EXPECT_GT(large, 1.5 * small);
  EXPECT_LE(large, 1.0);
  o.out = (dir_ / "flip.exr").string();
  diff_images(c, a, o);
  auto in = OIIO::ImageInput::open(o.out);
  ASSERT_TRUE(in);
  EXPECT_EQ(in->spec().nchannels, 1);
  std::vector<float> map(32 * 32);
  ASSERT_TRUE(in->read_image(0, 0, 0, 1, OIIO::TypeDesc::FLOAT, map.data()));
  EXPECT_GT(map[16 * 32 + 16], 5 * map[2 * 32 + 2]);  // inside the square vs far from it
  o.channels = {"R", "G"};
  expect_error_mentions([&] { diff_images(a, a, o); }, "three channels");
}

TEST(Flip, KnownAnswersOfTheColourPipeline) {
  // Uniform images have no features and are unchanged by the contrast sensitivity filters, so LDR-FLIP
  // is the colour term alone, worked out by hand from the paper's formulas: black against white is a
  // HyAB distance of 100 in Hunt-adjusted L*a*b*; 100^0.7 = 25.12 lies above pc * cmax = 0.4 * 41.27,
  // so FLIP = 0.95 + (25.12 - 16.51) / (41.27 - 16.51) * 0.05 = 0.9674.
  const int w = 24, h = 24;
  std::vector<glm::vec3> black(w * h, glm::vec3(0)), white(w * h, glm::vec3(1)), grey(w * h, glm::vec3(0.5f));
  std::vector<float> f = relief::ldr_flip(black, white, w, h);
  EXPECT_NEAR(f[12 * w + 12], 0.9674, 2e-3);
  EXPECT_NEAR(f[0], 0.9674, 2e-3);  // borders replicate: corners are no different
  EXPECT_EQ(relief::ldr_flip(grey, grey, w, h)[5], 0);
  // Black against mid grey (sRGB 0.5: L* = 53.39): 53.39^0.7 = 16.22 < 16.51, so FLIP = 0.95 / 16.51 * 16.22.
  EXPECT_NEAR(relief::ldr_flip(black, grey, w, h)[40], 0.95 / (0.4 * 41.27) * std::pow(53.39, 0.7), 3e-3);
  // An edge moved by one pixel: the feature term lifts the error at the edge, not away from it.
  std::vector<glm::vec3> edge_a(w * h), edge_b(w * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) edge_a[y * w + x] = glm::vec3(x < 12 ? 0.2f : 0.8f), edge_b[y * w + x] = glm::vec3(x < 13 ? 0.2f : 0.8f);
  std::vector<float> e = relief::ldr_flip(edge_a, edge_b, w, h);
  EXPECT_GT(e[12 * w + 12], 0.3);
  EXPECT_LT(e[12 * w + 2], 0.01);
}

TEST_F(ImageDiffTest, ParseMetric) {
  EXPECT_EQ(relief::parse_diff_metric("rmse"), diff_metric::rmse);
  EXPECT_EQ(relief::parse_diff_metric("relmse"), diff_metric::relmse);
  EXPECT_EQ(relief::parse_diff_metric("RelMSE"), diff_metric::relmse);
  EXPECT_THROW(relief::parse_diff_metric("psnr"), image_error);
}

TEST_F(ImageDiffTest, OutImageHoldsAbsDiff) {
  std::string a = rgb("a.exr", [](int x, int y, int c) { return ramp(x, y, c) - (c == 2 ? 0.25f : 0.0f); });
  std::string b = rgb("b.exr", ramp);
  diff_options o;
  o.out = (dir_ / "diff.exr").string();
  diff_images(a, b, o);
  ASSERT_TRUE(fs::exists(o.out));

  OIIO::ImageBuf d(o.out);
  ASSERT_TRUE(d.read(0, 0, true, OIIO::TypeDesc::FLOAT)) << d.geterror();
  EXPECT_EQ(d.spec().format, OIIO::TypeDesc::FLOAT);
  ASSERT_EQ(d.nchannels(), 3);
  EXPECT_EQ(d.spec().channelnames[2], "B");
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) {
      float px[3];
      d.getpixel(x, y, px, 3);
      EXPECT_NEAR(px[0], 0.0f, 1e-7);
      EXPECT_NEAR(px[1], 0.0f, 1e-7);
      EXPECT_NEAR(px[2], 0.25f, 1e-6);
    }
  // Only the final file remains: the temporary was renamed away.
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir_)) files += entry.path().filename().string()[0] == '.';
  EXPECT_EQ(files, 0);
}

TEST_F(ImageDiffTest, UnwritableOutThrows) {
  std::string a = rgb("a.exr", ramp);
  diff_options o;
  o.out = (dir_ / "no_such_dir" / "diff.exr").string();
  expect_error_mentions([&] { diff_images(a, a, o); }, "diff.exr");
  EXPECT_FALSE(fs::exists(o.out));
}

}  // namespace
