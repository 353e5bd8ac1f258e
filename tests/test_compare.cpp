// `relief compare` end to end on a small scene: every promised file is written, the sheet has a column
// per mode, and report.json's errors are within tolerance of a stored expectation
// (tests/expected/compare_wall.json); bump and normal mapping are closer to displacement than no detail.
#include "compare.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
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

// A failed mode leaves the output folder as it was (the modes before it were left beside an older
// run's report), and a mode given twice is refused (both wrote one file).
TEST(Compare, AFailedRunLeavesTheFolderAsItWas) {
  const fs::path dir = fs::temp_directory_path() / "relief_test_compare_failed";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path scene = dir / "bad_displacement.json";
  // Displacing a vertex past a float's range fails in the displacement render only.
  std::ofstream(scene) << R"({ "relief": 1, "film": { "width": 16, "height": 16 },
    "materials": { "m": { "height": { "texture": "t", "scale": 1e30 }, "detail": "displacement" } },
    "textures": { "t": { "file": ")" << RELIEF_SOURCE_DIR << R"(/scenes/assets/textures/relief_cobblestone/cobblestone_height.png" } },
    "objects": [ { "material": "m", "mesh": { "positions": [[0,0,0],[1,0,0],[1,1,0],[0,1,0]], "faces": [[0,1,2,3]],
                   "uvs": [[0,0],[1,0],[1,1],[0,1]] }, "subdivision": { "scheme": "catmull-clark" } } ] })";
  std::ofstream(dir / "report.json") << "an older run's";
  compare_options options;
  options.scene = scene.string();
  options.output_dir = dir.string();
  options.render_args = {"--spp", "1"};
  options.relief_binary = RELIEF_BINARY;
  options.noise_seed = -1;
  options.quiet = true;
  EXPECT_THROW(run_compare(options), std::runtime_error);
  std::vector<std::string> left;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) left.push_back(e.path().filename().string());
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{"bad_displacement.json", "report.json"}));

  options.modes = {detail_mode::none, detail_mode::none, detail_mode::bump};
  try {
    run_compare(options);
    ADD_FAILURE() << "a mode given twice was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("the mode none is given twice"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

// `compare` warns when every mode would render alike: no object has detail that the modes realise.
// At 160 pixels wide the sheet's labels, 13 px text of full words, ran into the next panel's and could
// not be read: every label now lies within its own panel (so neighbours never overlap), and at 320
// pixels the full words stay.
TEST(Compare, SheetLabelsFitTheirPanels) {
  const std::string font = sheet_font();
  // The set-up command installs it (scripts/install_deps.sh): without it the sheet has no labels.
  ASSERT_FALSE(font.empty()) << "no font: install fonts-dejavu-core";
  compare_report report;
  report.reference = "displacement";
  report.has_noise_floor = true;
  report.noise_flip = 0.0123, report.noise_rmse = 0.0456, report.noise_block_rmse = 0.0078;
  for (const char* mode : {"none", "bump", "normal", "displacement"}) {
    compare_mode_result m;
    m.mode = mode, m.reference = m.mode == "displacement";
    m.render_seconds = 12.34, m.prepare_seconds = 10.56, m.triangles = 1.23e6, m.peak_memory_mib = 1234;
    m.mean_flip = 0.1234, m.rmse = 0.0567, m.block_rmse = 0.0345, m.coverage_changed = 0.1234;
    report.modes.push_back(m);
  }
  for (int width : {160, 320}) {
    const sheet_layout layout = layout_sheet(width, width * 3 / 4, 4);
    const std::vector<sheet_label> labels = sheet_labels(report, layout, font);
    ASSERT_GE(labels.size(), 4u * 3 + 1);
    for (const sheet_label& label : labels) {
      const int left = label.column < 0 ? layout.pad : layout.panel_x(label.column);
      const int right = label.column < 0 ? layout.width - layout.pad : left + layout.panel_width;
      EXPECT_GE(label.left, left) << width << " px: '" << label.text << "' at " << label.size << " px";
      EXPECT_LE(label.right, right) << width << " px: '" << label.text << "' at " << label.size << " px, in column " << label.column
                                    << ", runs to " << label.right << " past the panel's edge at " << right;
      EXPECT_GE(label.size, 8) << label.text;
    }
    if (width != 320) continue;
    for (const sheet_label& label : labels) {
      if (label.text.rfind("render", 0) == 0) {
        EXPECT_NE(label.text.find("tessellation"), std::string::npos) << label.text;
      }
    }
  }
}

TEST(Compare, ModesDifferOnlyWithDetailMaps) {
  scene_data scene;
  scene.objects.resize(1);  // no material: no detail
  const std::vector<detail_mode> all = {detail_mode::none, detail_mode::bump, detail_mode::normal, detail_mode::displacement};
  EXPECT_FALSE(modes_differ(scene, all));
  scene.materials.resize(1);
  scene.objects[0].material = 0;
  EXPECT_FALSE(modes_differ(scene, all)) << "a material without maps";
  scene.materials[0].normal_map.texture = 0;
  EXPECT_TRUE(modes_differ(scene, all)) << "the normal mode draws the normal map, none does not";
  EXPECT_FALSE(modes_differ(scene, {detail_mode::none, detail_mode::bump})) << "bump needs a height map";
  scene.materials[0].height.texture = 0;
  EXPECT_TRUE(modes_differ(scene, {detail_mode::none, detail_mode::bump}));
  scene.objects[0].shape = shape_type::bspline_curves;
  EXPECT_FALSE(modes_differ(scene, all)) << "curves take no surface detail";
}
