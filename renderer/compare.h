// `relief compare`: one scene rendered once per detail mode (none, bump, normal, displacement), with the
// same seed and settings, and what each mode costs and gets wrong against the displacement render
// (the true geometry): render time, tessellation time, triangles, peak memory, mean HDR-FLIP, RMSE,
// mean relative error, and the share of pixels whose coverage changed (the silhouette). Each mode renders in its own
// `relief render` process, so its peak memory is its own. Writes DIR/<mode>.exr, DIR/sheet.png (the
// modes side by side, labelled, with false-colour error images and their scale), DIR/report.json and
// DIR/report.md. The sheet's error images are the FLIP maps.
#pragma once

#include "material.h"
#include "scene.h"

#include <string>
#include <vector>

namespace relief {

struct compare_options {
  std::string scene;
  std::string output_dir;
  std::vector<detail_mode> modes = {detail_mode::none, detail_mode::bump, detail_mode::normal, detail_mode::displacement};
  std::vector<std::string> render_args;  // passed on to every `relief render` (--spp, --width, ...)
  std::string relief_binary;             // the executable that renders; empty: this one
  long long noise_seed = -1;  // >= 0: render the reference again with this seed, for the noise floor
  bool quiet = false;
};

struct compare_mode_result {
  std::string mode;
  std::string exr;
  bool reference = false;  // the mode the others are measured against
  double prepare_seconds = 0, render_seconds = 0, peak_memory_mib = 0;
  double triangles = 0;
  double rmse = 0, mean_relative_error = 0, coverage_changed = 0;  // against the reference
  double block_rmse = 0;  // RMSE of 8x8-pixel block means: noise averages out, systematic differences stay
  double mean_flip = 0;   // HDR-FLIP (flip.h) against the reference, averaged
};

struct compare_report {
  std::string scene, reference;
  int width = 0, height = 0;
  std::vector<compare_mode_result> modes;
  // The reference against itself rendered with another seed: errors below this are Monte Carlo noise.
  bool has_noise_floor = false;
  double noise_rmse = 0, noise_relative_error = 0, noise_block_rmse = 0, noise_flip = 0;
};

// Where the sheet puts one column per mode: each render and its error image as a panel of
// panel_width x panel_height (the render scaled down to at most 400 pixels wide), under a label strip.
struct sheet_layout {
  static constexpr int pad = 8, label = 64, caption = 44, bar = 40;  // pixels: gaps, label strip, captions, scale
  int scale_down = 1, panel_width = 0, panel_height = 0, columns = 0, width = 0, height = 0;
  int panel_x(int column) const { return pad + column * (panel_width + pad); }
};
sheet_layout layout_sheet(int image_width, int image_height, int columns);

// One line of the sheet's text: its words, where its baseline starts, its size in pixels, and the
// pixels it covers across, [left, right); `column` is the panel it labels (-1: the colour scale's).
struct sheet_label {
  std::string text;
  int x = 0, baseline = 0, size = 0;
  int left = 0, right = 0;
  int column = -1;
};
// The sheet's labels, each in the largest size and fullest words that fit its panel (at 160 pixels
// wide the full lines at 13 px ran into the next panel's). `font`: sheet_font(), "" when none is
// installed (then nothing is measured or drawn).
std::vector<sheet_label> sheet_labels(const compare_report& report, const sheet_layout& layout, const std::string& font);
std::string sheet_font();

// Throws std::runtime_error when a render fails or an output cannot be written. Messages name the
// files as they will be in output_dir (they are made in a staging folder there and moved in at the
// end); a folder that run_compare made is removed again when it fails.
compare_report run_compare(const compare_options& options);

// The files run_compare writes into output_dir, and their check before any work: output_dir must be
// a folder (or not exist yet), and none of its files may be one of `inputs` (the scene's files: a
// scene named report.json in that folder was replaced by the report) or a folder, FIFO or device.
std::vector<std::string> compare_output_files(const compare_options& options);
void check_compare_outputs(const compare_options& options, const std::vector<std::string>& inputs);

// Whether some object of the scene is drawn differently by two of the modes: false when no material
// has a height, normal or vector displacement map that the modes realise, and every render would be alike.
bool modes_differ(const scene_data& scene, const std::vector<detail_mode>& modes);

// The per-pixel error the sheet shows and the report averages: |Y(a) - Y(b)| / (Y(b) + 0.01), on the
// luminance Y of the beauty.
float relative_error(float a_luminance, float b_luminance);

}  // namespace relief
