// Image comparison for Relief: reads two images with OpenImageIO, compares the
// named channels (RMSE or relative MSE, globally or per pixel as idiff does)
// and gives a pass/warn/fail verdict, optionally writing |A-B| as a float EXR.
// FLIP (flip.h) is the perceptual metric: LDR-FLIP on 8/16-bit files, HDR-FLIP on float ones. It does
// not align images (it can average pixel blocks).
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace relief {

enum class diff_metric { rmse, relmse, flip };

struct diff_options {
  diff_metric metric = diff_metric::rmse;
  double fail = -1;          // < 0: no fail threshold
  double failpercent = -1;   // < 0: global mode; >= 0: per-pixel mode
  double warn = -1;          // < 0: no warn threshold
  double hardfail = -1;      // >= 0: any single pixel over this fails (idiff's -hardfail)
  std::vector<std::string> channels = {"R", "G", "B"};  // compared by NAME in both images
  std::string out;           // when non-empty: write |A-B| of the compared channels as float EXR here
  // > 1: average N x N pixel blocks of both images before comparing. Monte Carlo noise drops by N
  // while a bias (a wrong light, a wrong texture) stays, so a test can tell the two apart.
  int downsample = 1;
};

enum class diff_verdict { pass, warn, fail };

struct diff_result {
  int width = 0, height = 0, channels = 0;
  // The error figures are over the values finite in both images (NaN/Inf ones are counted below).
  double rmse = 0;          // sqrt(mean over pixels and compared channels of (a-b)^2)
  double relmse = 0;        // mean over pixels and channels of (a-b)^2 / (b^2 + 1e-2), b = reference
  double max_abs = 0;       // largest |a-b|
  double mean_a = 0, mean_b = 0;  // means of the finite values of the compared channels
  double flip = 0;          // mean FLIP (metric flip only)
  double metric_value = 0;  // the chosen metric's global value
  long pixels_over_fail = 0; double percent_over_fail = 0;  // per-pixel mode only
  long pixels_over_warn = 0; double percent_over_warn = 0;  // per-pixel mode only
  double max_pixel_error = 0;  // the largest per-pixel error (max over channels; FLIP with metric flip)
  long nonfinite_a = 0, nonfinite_b = 0;  // NaN/Inf values in compared channels; any forces fail
  diff_verdict verdict = diff_verdict::pass;
  // Each check that made the verdict FAIL or WARN, in words with its figures ("a pixel differs by 0.9,
  // over hardfail 0.5"): several can fail at once, and a hardfail does not mean the percentage was 0.
  std::vector<std::string> reasons;
};

struct image_error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Throws image_error when an image to read (diff's, merge's tiles) is a folder: OpenImageIO then
// guessed the format from the name and said "Not a PNG file".
void require_not_a_folder(const std::string& image_path);

// Compares path_a against the reference path_b. Throws image_error on an
// unreadable file, a missing channel, a resolution mismatch, an unwritable
// out file, or FLIP without exactly three channels. With metric flip, per-pixel mode tests each
// pixel's FLIP value and `out` receives the FLIP map.
diff_result diff_images(const std::string& path_a, const std::string& path_b,
                        const diff_options& options);

// Human-readable summary, a few lines ending in a newline.
std::string format_diff_report(const diff_result& r, const diff_options& o);

// "rmse", "relmse" or "flip" (case-insensitive); throws image_error otherwise.
diff_metric parse_diff_metric(const std::string& name);

const char* to_string(diff_metric m);
const char* to_string(diff_verdict v);

}  // namespace relief
