#include "bench.h"

#include "integrator.h"
#include "log.h"
#include "obj_loader.h"
#include "render_scene.h"
#include "scene_info.h"
#include "scene_loader.h"

#include <malloc.h>
#include <nlohmann/json.hpp>
#include <sys/resource.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <functional>
#include <filesystem>
#include <fstream>
#include <tuple>
#include <cstdio>
#include <sstream>

namespace relief {

static double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// printf into a string as long as it needs to be.
template <typename... Args>
static std::string format(const char* pattern, Args... args) {
  int length = std::snprintf(nullptr, 0, pattern, args...);
  std::string text(size_t(std::max(length, 0)), '\0');
  std::snprintf(text.data(), text.size() + 1, pattern, args...);
  return text;
}

// Peak resident memory since the last reset_peak_memory(): Linux's VmHWM, which /proc/self/clear_refs
// lowers to the current size, so each scene of a bench run reports its own peak rather than the
// largest so far. Without /proc, the process's lifetime peak.
static bool reset_peak_memory() {
  malloc_trim(0);  // what earlier scenes freed goes back to the system first, so it does not count here
  std::ofstream clear("/proc/self/clear_refs");
  return bool(clear << "5") && bool(clear.flush());
}

static double peak_mib() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;  // in kB
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;
}

bench_result run_bench(const std::string& path, int threads, int spp, int repeat, double min_seconds) {
  bench_result r;
  r.scene = path;
  r.threads = threads > 0 ? threads : tbb::this_task_arena::max_concurrency();
  r.repeat = std::max(1, repeat);
  tbb::task_arena arena(r.threads);
  if (!reset_peak_memory()) log_warning("bench: cannot reset the peak memory figure, so it is the process's peak so far");
  auto start = std::chrono::steady_clock::now();
  scene_data scene = load_scene(path);
  r.load_seconds = seconds_since(start);
  if (spp > 0) scene.render.spp = spp;
  r.width = scene.film.width, r.height = scene.film.height, r.spp = scene.render.spp;
  // Every timed stage runs `repeat` times and keeps its fastest: a shared machine's interruptions
  // only ever add time. Short stages run on until they have had `min_seconds`, so that one busy
  // spell cannot decide their figure.
  auto keep_fastest = [](double& best, double seconds) { best = best > 0 ? std::min(best, seconds) : seconds; };
  auto more_runs = [&](int runs, double spent) {
    return runs < r.repeat || (spent < min_seconds && runs < 10 * r.repeat);
  };

  // One thread and all threads take turns, so a busy spell of the machine slows both alike.
  std::unique_ptr<render_scene> rs;
  for (double spent = 0; more_runs(r.prepare_runs, spent); ++r.prepare_runs) {
    rs.reset();
    {
      // Tessellation on one thread, for its scaling (released before the timed preparation).
      tbb::task_arena one(1);
      std::unique_ptr<render_scene> single;
      one.execute([&] { single = prepare_render_scene(scene, scene.film.width, scene.film.height); });
      double seconds = 0;
      for (const render_object& o : single->objects) seconds += o.tessellation.seconds;
      keep_fastest(r.tessellation_one_thread_seconds, seconds);
      spent += seconds;
    }
    start = std::chrono::steady_clock::now();
    arena.execute([&] { rs = prepare_render_scene(scene, scene.film.width, scene.film.height); });
    double prepare = seconds_since(start), tessellation = 0;
    for (const render_object& o : rs->objects) tessellation += o.tessellation.seconds;
    keep_fastest(r.tessellation_seconds, tessellation);
    keep_fastest(r.build_seconds, std::max(0.0, prepare - tessellation));
    spent += tessellation;
  }
  for (const render_object& o : rs->objects) r.mesh_bytes_per_triangle += double(mesh_bytes(o.mesh));
  r.triangles = rs->triangle_count;
  r.mesh_bytes_per_triangle /= std::max<size_t>(1, r.triangles);

  render_options options;
  options.spp = scene.render.spp;
  options.max_bounces = scene.render.max_bounces;
  options.seed = scene.render.seed;
  options.quiet = true;
  std::vector<recorded_ray> rays;
  options.record_rays = &rays;
  options.threads = r.threads;
  render_stats stats;
  render_image(*rs, options, stats);  // records the rays (recording costs time: not the timed run)
  options.record_rays = nullptr;
  r.camera_rays = stats.camera_rays, r.bounce_rays = stats.bounce_rays, r.shadow_rays = stats.shadow_rays;
  for (double spent = 0; more_runs(r.render_runs, spent); ++r.render_runs) {
    options.threads = r.threads;
    render_image(*rs, options, stats);
    keep_fastest(r.render_seconds, stats.seconds);
    spent += stats.seconds;
    options.threads = 1;
    render_image(*rs, options, stats);
    keep_fastest(r.render_one_thread_seconds, stats.seconds);
    spent += stats.seconds;

    // The yardstick: the same rays through bare Embree, in chunks over the same number of threads.
    start = std::chrono::steady_clock::now();
    std::atomic<uint64_t> sink{0};
    arena.execute([&] {
      tbb::parallel_for(size_t(0), (rays.size() + 4095) / 4096, [&](size_t chunk) {
        uint64_t local = 0;
        for (size_t i = chunk * 4096; i < std::min(rays.size(), (chunk + 1) * 4096); ++i) {
          const recorded_ray& ray = rays[i];
          if (ray.occlusion) local += rs->embree->occluded(ray.origin, ray.direction, 0, ray.tmax);
          else local += uint64_t(rs->embree->intersect(ray.origin, ray.direction, 0, ray.tmax).object + 1);
        }
        sink += local;  // keeps the compiler from dropping the work
      });
    });
    keep_fastest(r.replay_seconds, seconds_since(start));
  }
  r.peak_mib = peak_mib();

  // Displacement runs inside the tessellation, a shader call per vertex: its share is timed by
  // recording every call of one more (untimed) preparation and running the shader alone on those
  // inputs, over the same threads, the fastest of as many runs as the preparations had. Last, so the
  // recording (~130 bytes a call) stays out of the peak memory figure.
  {
    displacement_log log;
    prepare_options recording = scene_prepare_options(scene);
    recording.record_displacement = &log;
    arena.execute([&] { prepare_render_scene(scene, scene.film.width, scene.film.height, recording); });
    r.displacement_calls = log.calls.size();
    for (int run = 0; run < r.prepare_runs && !log.calls.empty(); ++run) {
      start = std::chrono::steady_clock::now();
      std::atomic<uint64_t> sink{0};
      arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, log.calls.size(), 1024), [&](const tbb::blocked_range<size_t>& chunk) {
          float local = 0;
          for (size_t i = chunk.begin(); i != chunk.end(); ++i) {
            const auto& [material, in] = log.calls[i];
            local += displace(rs->materials[size_t(material)], rs->textures, in).amount;
          }
          sink += uint64_t(local != 0);  // keeps the compiler from dropping the work
        });
      });
      keep_fastest(r.displacement_seconds, seconds_since(start));
    }
  }

  return r;
}

std::string bench_table(const std::vector<bench_result>& results) {
  std::ostringstream out;
  for (const bench_result& r : results) {
    double rays = double(r.camera_rays + r.bounce_rays + r.shadow_rays);
    double samples = double(r.width) * r.height * r.spp;
    // A scene of plain meshes has nothing to tessellate, and no rate or scaling to show for it.
    const bool tessellated = r.tessellation_seconds > 0;
    std::string tessellation = tessellated ? format("tessellation %.3f s (%.2f M triangles/s)", r.tessellation_seconds,
                                                    r.triangles / r.tessellation_seconds * 1e-6)
                                           : "nothing to tessellate";
    if (r.displacement_calls > 0)
      tessellation += format(", displacement %.3f s of it (%zu shader calls, timed alone)", r.displacement_seconds,
                             r.displacement_calls);
    std::string tessellation_scaling =
        tessellated ? format("; tessellation %.3f s, scaling x%.2f", r.tessellation_one_thread_seconds,
                             r.tessellation_one_thread_seconds / r.tessellation_seconds)
                    : "";
    out << format("%s: %dx%d, %d spp, %d threads, times the fastest of %d preparations and %d renders\n"
                  "  load %.3f s, %s, BVH build %.3f s, %zu triangles\n"
                  "  render %.3f s: %.2f M samples/s, %.2f M rays/s (camera %.2f M, bounce %.2f M, shadow %.2f M)\n"
                  "  bare Embree replay of the same rays %.3f s: Relief runs at %.0f%% of it\n"
                  "  1 thread: render %.3f s, scaling x%.2f on %d threads%s\n"
                  "  peak memory %.0f MiB (this scene's), meshes %.0f bytes per triangle\n",
                  r.scene.c_str(), r.width, r.height, r.spp, r.threads, r.prepare_runs, r.render_runs, r.load_seconds,
                  tessellation.c_str(), r.build_seconds, r.triangles, r.render_seconds, samples / r.render_seconds * 1e-6,
                  rays / r.render_seconds * 1e-6, r.camera_rays * 1e-6, r.bounce_rays * 1e-6, r.shadow_rays * 1e-6,
                  r.replay_seconds, 100 * r.replay_seconds / r.render_seconds, r.render_one_thread_seconds,
                  r.render_one_thread_seconds / r.render_seconds, r.threads, tessellation_scaling.c_str(), r.peak_mib,
                  r.mesh_bytes_per_triangle);
  }
  return out.str();
}

std::string bench_json(const std::vector<bench_result>& results) {
  nlohmann::json all = nlohmann::json::array();
  for (const bench_result& r : results)
    all.push_back({{"scene", r.scene},
                   {"width", r.width},
                   {"height", r.height},
                   {"spp", r.spp},
                   {"threads", r.threads},
                   {"repeat", r.repeat},
                   {"prepare_runs", r.prepare_runs},
                   {"render_runs", r.render_runs},
                   {"load_seconds", r.load_seconds},
                   {"tessellation_seconds", r.tessellation_seconds},
                   {"displacement_seconds", r.displacement_seconds},
                   {"displacement_calls", r.displacement_calls},
                   {"build_seconds", r.build_seconds},
                   {"triangles", r.triangles},
                   {"render_seconds", r.render_seconds},
                   {"render_one_thread_seconds", r.render_one_thread_seconds},
                   {"tessellation_one_thread_seconds", r.tessellation_one_thread_seconds},
                   {"camera_rays", r.camera_rays},
                   {"bounce_rays", r.bounce_rays},
                   {"shadow_rays", r.shadow_rays},
                   {"replay_seconds", r.replay_seconds},
                   {"ratio_to_bare_embree", r.replay_seconds / r.render_seconds},
                   {"peak_mib", r.peak_mib},
                   {"mesh_bytes_per_triangle", r.mesh_bytes_per_triangle}});
  return all.dump(2) + "\n";
}

namespace {

struct timed_render {
  double prepare = 0, tessellation = 0, render = 0;
  size_t triangles = 0, mesh_bytes = 0;
};

timed_render time_scene(const scene_data& scene, int width, int height, int spp, float dicing_rate, detail_mode detail, int threads,
                        bool render) {
  timed_render t;
  prepare_options options;
  options.dicing = scene_dicing_settings(scene);
  options.dicing.dicing_rate = dicing_rate;
  options.detail = detail;
  tbb::task_arena arena(threads);
  std::unique_ptr<render_scene> rs;
  auto start = std::chrono::steady_clock::now();
  arena.execute([&] { rs = prepare_render_scene(scene, width, height, options); });
  t.prepare = seconds_since(start);
  for (const render_object& o : rs->objects) t.tessellation += o.tessellation.seconds, t.mesh_bytes += mesh_bytes(o.mesh);
  t.triangles = rs->triangle_count;
  if (render) {
    render_options ro;
    ro.spp = spp;
    ro.max_bounces = scene.render.max_bounces;
    ro.threads = threads;
    ro.quiet = true;
    render_stats stats;
    render_image(*rs, ro, stats);
    t.render = stats.seconds;
  }
  return t;
}

// The fastest of `repeat` runs, stage by stage (the counts are the same every run).
timed_render fastest_of(int repeat, const std::function<timed_render()>& run) {
  timed_render best = run();
  for (int i = 1; i < repeat; ++i) {
    timed_render t = run();
    best.prepare = std::min(best.prepare, t.prepare);
    best.tessellation = std::min(best.tessellation, t.tessellation);
    best.render = std::min(best.render, t.render);
  }
  return best;
}

}  // namespace

std::string bench_scaling_markdown(int threads, int repeat) {
  threads = threads > 0 ? threads : tbb::this_task_arena::max_concurrency();
  std::ostringstream md;
  scene_data cow = load_scene("scenes/default.json");
  md << "# How Relief's cost grows\n\nMade by `relief bench --scaling docs/performance.md` (" << threads
     << " threads, the fastest of " << repeat << " runs each: compare within a table, not across machines). Scene: `scenes/default.json` (the displaced stone cow).\n\n";

  md << "## Render time against pixels x spp (should be linear)\n\n| image | spp | samples | render | per million samples |\n|---|---|---|---|---|\n";
  for (const auto& size : {std::tuple<int, int, int>{240, 180, 8}, {480, 360, 8}, {480, 360, 32}, {960, 720, 8}}) {
    const int w = std::get<0>(size), h = std::get<1>(size), spp = std::get<2>(size);  // C++17 lambdas cannot capture bindings
    timed_render t = fastest_of(repeat, [&] { return time_scene(cow, w, h, spp, cow.render.dicing_rate, detail_mode::scene, threads, true); });
    double samples = double(w) * h * spp;
    md << format("| %dx%d | %d | %.2f M | %.2f s | %.3f s |\n", w, h, spp, samples * 1e-6, t.render, t.render / (samples * 1e-6));
  }

  md << "\n## Tessellation against the dicing rate (480x360, displaced)\n\n"
        "| dicing rate | triangles | tessellation | M triangles/s | mesh memory | bytes per triangle |\n|---|---|---|---|---|---|\n";
  for (float rate : {4.0f, 2.0f, 1.0f, 0.5f, 0.25f}) {
    timed_render t = fastest_of(repeat, [&] { return time_scene(cow, 480, 360, 1, rate, detail_mode::scene, threads, false); });
    md << format("| %.2f px | %zu | %.3f s | %.2f | %.1f MiB | %.0f |\n", rate, t.triangles, t.tessellation,
                  t.triangles / std::max(t.tessellation, 1e-9) * 1e-6, t.mesh_bytes / 1048576.0, double(t.mesh_bytes) / std::max<size_t>(t.triangles, 1));
  }

  md << "\n## Tessellation against the cage at the same screen coverage (480x360, 1 px, no displacement)\n\n"
        "Adaptive dicing should depend on what the object covers on screen, not on its cage.\n\n"
        "| cage | cage faces | triangles | tessellation |\n|---|---|---|---|\n";
  for (const char* mesh : {"scenes/assets/subdiv/keenan_spot/spot_control_mesh.obj", "scenes/assets/subdiv/keenan_spot/spot_quadrangulated.obj"}) {
    scene_data s = cow;
    for (size_t i = 0; i < s.objects.size(); ++i)
      if (s.objects[i].name == "spot") {
        polygon_mesh cage = load_obj(mesh);
        s.meshes[size_t(s.objects[i].mesh)] = cage;
        s.objects[i].subdivision.creases.clear(), s.objects[i].subdivision.corners.clear(), s.objects[i].subdivision.holes.clear();
      }
    size_t faces = 0;
    for (const object_data& o : s.objects)
      if (o.name == "spot") faces = s.meshes[size_t(o.mesh)].face_sizes.size();
    timed_render t = fastest_of(repeat, [&] { return time_scene(s, 480, 360, 1, 1.0f, detail_mode::none, threads, false); });
    md << format("| `%s` | %zu | %zu | %.3f s |\n", std::filesystem::path(mesh).filename().c_str(), faces, t.triangles, t.tessellation);
  }
  return md.str();
}

}  // namespace relief
