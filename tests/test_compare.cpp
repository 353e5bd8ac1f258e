// `relief compare` end to end on a small scene: every promised file is written, the sheet has a column
// per mode, and report.json's errors are within tolerance of a stored expectation
// (tests/expected/compare_wall.json); bump and normal mapping are closer to displacement than no detail.
#include "compare.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>

using namespace relief;
namespace fs = std::filesystem;

TEST(Compare, WritesTheSheetAndReportsWithinTheStoredExpectation) {
  compare_options options;
  options.scene = std::string(RELIEF_SOURCE_DIR) + "/scenes/showcase/wall.json";
  options.output_dir = (fs::temp_directory_path() / "relief_test_compare").string();
  fs::remove_all(options.output_dir);
  options.render_args = {"--width", "96", "--height", "64", "--spp", "4"};
  options.relief_binary = RELIEF_BINARY;
  options.noise_seed = 2;
  options.quiet = true;
  compare_report report = run_compare(options);

  for (const char* f : {"none.exr", "bump.exr", "normal.exr", "displacement.exr", "sheet.png", "report.json", "report.md"})
    EXPECT_TRUE(fs::exists(fs::path(options.output_dir) / f)) << f;
  auto sheet = OIIO::ImageInput::open((fs::path(options.output_dir) / "sheet.png").string());
  ASSERT_TRUE(sheet);
  EXPECT_GE(sheet->spec().width, 4 * 96);  // four columns side by side
  std::ifstream md(fs::path(options.output_dir) / "report.md");
  std::string text((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  for (const char* mode : {"| none |", "| bump |", "| normal |", "| displacement |"}) EXPECT_NE(text.find(mode), std::string::npos) << mode;

  std::ifstream report_file(fs::path(options.output_dir) / "report.json");
  nlohmann::json got = nlohmann::json::parse(report_file);
  std::ifstream expected_file(std::string(RELIEF_SOURCE_DIR) + "/tests/expected/compare_wall.json");
  nlohmann::json expected = nlohmann::json::parse(expected_file);
  EXPECT_EQ(got["reference"], "displacement");
  EXPECT_TRUE(got.contains("noise_floor"));
  size_t checked = 0;
  std::map<std::string, double> block_rmse;
  for (const auto& m : got["modes"]) {
    std::string mode = m["mode"];
    EXPECT_GT(m["render_seconds"].get<double>(), 0) << mode;
    EXPECT_GT(m["triangles"].get<double>(), 0) << mode;
    EXPECT_GT(m["peak_memory_mib"].get<double>(), 0) << mode;
    block_rmse[mode] = m["rmse_8x8_blocks"];
    if (!expected["modes"].contains(mode)) continue;
    for (const char* key : {"mean_flip", "rmse", "rmse_8x8_blocks", "mean_relative_error"}) {
      double want = expected["modes"][mode][key], value = m[key];
      EXPECT_NEAR(value, want, 0.1 * want) << mode << " " << key;
    }
    EXPECT_NEAR(m["coverage_changed"].get<double>(), expected["modes"][mode]["coverage_changed"].get<double>(), 0.002) << mode;
    ++checked;
  }
  EXPECT_EQ(checked, 3u);
  // The point of the scene: shading the stones gets closer to the true surface than ignoring them.
  EXPECT_LT(block_rmse["bump"], 0.8 * block_rmse["none"]);
  EXPECT_LT(block_rmse["normal"], 0.8 * block_rmse["none"]);
}
