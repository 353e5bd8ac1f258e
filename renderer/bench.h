// `relief bench`: for each scene, the cost of every stage (loading, tessellation, BVH build,
// rendering), ray and sample rates by kind, tessellated triangles per second, peak memory and
// bytes per triangle, thread scaling (1 thread vs all), and the yardstick: the render's own rays,
// recorded once, replayed through bare Embree rtcIntersect1/rtcOccluded1 with no shading.
#pragma once

#include <string>
#include <vector>

namespace relief {

struct bench_result {
  std::string scene;
  int width = 0, height = 0, spp = 0, threads = 0;
  int repeat = 1;  // timed stages: the fastest of at least this many runs
  int prepare_runs = 0, render_runs = 0;  // how many each stage had (short stages run more)
  double load_seconds = 0, tessellation_seconds = 0, build_seconds = 0;
  // The displacement shader's part of the tessellation: its recorded calls run alone (0 calls: none).
  double displacement_seconds = 0;
  size_t displacement_calls = 0;
  double render_seconds = 0, render_one_thread_seconds = 0;
  double tessellation_one_thread_seconds = 0;
  unsigned long long camera_rays = 0, bounce_rays = 0, shadow_rays = 0;
  double replay_seconds = 0;  // the same rays through bare Embree, same thread count
  double replay_one_thread_seconds = 0;  // and on one thread: the machine's own scaling for that work
  size_t triangles = 0;
  double peak_mib = 0;
  double mesh_bytes_per_triangle = 0;
};

// Each timed stage runs `repeat` times and then on, up to 10 x `repeat` runs, until its runs add up to
// `min_seconds`: a 0.05 s tessellation is then the fastest of 10 or more, not of 3.
bench_result run_bench(const std::string& scene, int threads, int spp, int repeat = 3, double min_seconds = 1);
std::string bench_table(const std::vector<bench_result>& results);
std::string bench_json(const std::vector<bench_result>& results);

// How cost grows, as markdown tables (docs/performance.md is made by `relief bench --scaling`): render
// time against pixels x spp, tessellation time, triangles and memory against the dicing rate, and
// against the cage's size at the same screen coverage (Spot's 180-face cage, its 2928-quad cage, and that
// cage refined once).
// The scenes are read from `root` (the repository's top folder; empty: the current folder).
std::string bench_scaling_markdown(int threads, int repeat, const std::string& root = "");
// The files those tables read: no output may replace one.
std::vector<std::string> bench_scaling_inputs(const std::string& root = "");

// One row of those tables: a preparation of the default scene with one thing changed, rendered or not;
// the timed stages are the fastest of `repeat` runs.
struct scaling_row {
  std::string changed;  // what the row varies: the dicing rate ("0.25 px") or the cage (its file name)
  size_t cage_faces = 0, triangles = 0, mesh_bytes = 0;
  double tessellation_seconds = 0, render_seconds = 0;
};
// Tessellation (with displacement, 480x360) at dicing rates from 4 px down to 0.25 px.
std::vector<scaling_row> dicing_rate_scaling(int threads, int repeat, const std::string& root = "");
// Tessellation of Spot's two cages and the finer one refined once (without displacement, 480x360,
// 1 px) at the same view.
std::vector<scaling_row> cage_scaling(int threads, int repeat, const std::string& root = "");

}  // namespace relief
