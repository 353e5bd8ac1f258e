// `relief regress`: image regression testing as a tool. A suite is a JSON file (or a folder holding
// suite.json) listing cases: a scene,
// render overrides (spp, size, detail mode, subdivision back end, seed) and an optional JSON merge
// patch on the scene, a reference image, and how to compare:
//   rmse | relmse | flip   the metric's global value (after block averaging) against `fail`;
//   idiff                  per pixel, as OpenImageIO's idiff: fail when more than `failpercent`% of the
//                          pixels differ by more than `fail`, or any by more than `hardfail`;
//   ztest                  the reference holds each pixel's mean and variance over independent seeds;
//                          every block mean of the test must pass a two-sided z-test at significance
//                          `alpha`, Bonferroni-corrected for the number of blocks and channels.
// Every case also reports its mean FLIP. A case with `"expect": "fail"` (a deliberate mutation of the
// scene) passes when the comparison fails. `--update` re-renders the references the selected cases
// compare against and records how (Relief version, spp, seeds, date) in their metadata: each file
// once, from the case that defines it (no patch, not a mutation, no render override the file's other
// unpatched cases lack); it refuses plain cases that would make one file differently, a file only
// patched cases use, and a reference another renderer made. `--report DIR` writes an HTML page.
#pragma once

#include <string>

namespace relief {

struct regress_options {
  std::string suite;
  bool update = false;
  std::string filter;          // a regular expression on case names (std::regex, search)
  std::string tier = "quick";  // quick | full | peer: which cases, and at which spp
  std::string report_dir;      // empty: no HTML report
  std::string output_dir;      // where test renders go (default: <report_dir>, else a temp folder)
  int threads = 0;
  int measure = 0;  // > 0: render each case with seeds 1..measure, print the spread of its metric and 1.5x the largest
  bool quiet = false;
};

// Runs the suite; returns the exit status (0 all passed, 1 some failed). Throws on a malformed suite.
int run_regress(const regress_options& options);

// The two-sided critical |z| of a normal test at significance `alpha` over `tests` comparisons
// (Bonferroni): P(|Z| > z) = alpha / tests.
double bonferroni_critical_z(double alpha, double tests);

}  // namespace relief
