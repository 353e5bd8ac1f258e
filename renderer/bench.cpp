#include "bench.h"

#include "integrator.h"
#include "log.h"
#include "obj_loader.h"
#include "render_scene.h"
#include "scene_info.h"
#include "scene_loader.h"
#include "subdivision.h"

#include <malloc.h>
#include <nlohmann/json.hpp>
#include <sys/resource.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <tuple>
#include <cstdio>
#include <sstream>

namespace relief {

static int resolved_threads(int threads) { return threads > 0 ? threads : tbb::this_task_arena::max_concurrency(); }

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
  r.threads = resolved_threads(threads);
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
  // On one thread there is no scaling to measure, and the one-thread runs would repeat the timed ones.
  const bool scaling = r.threads > 1;
  std::unique_ptr<render_scene> rs;
  for (double spent = 0; more_runs(r.prepare_runs, spent); ++r.prepare_runs) {
    rs.reset();
    if (scaling) {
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
  if (!scaling) r.tessellation_one_thread_seconds = r.tessellation_seconds;
  for (const render_object& o : rs->objects) r.mesh_bytes_per_triangle += double(mesh_bytes(o.mesh));
  r.triangles = rs->triangle_count;
  r.mesh_bytes_per_triangle /= std::max<size_t>(1, r.triangles);

  render_options options;
  options.spp = scene.render.spp;
  options.max_bounces = scene.render.max_bounces;
  options.seed = scene.render.seed;
  options.sampler = scene.render.sampler;
  options.quiet = true;
  options.threads = r.threads;
  render_stats stats;
  // A first render, untimed, warms the caches and gives the peak memory figure: the render's own,
  // read before the bench records its rays (32 bytes a ray: the default scene's 14.9 M take 455 MiB,
  // more than the scene and its render together).
  render_image(*rs, options, stats);
  r.peak_mib = peak_mib();
  std::vector<recorded_ray> rays;
  options.record_rays = &rays;
  render_image(*rs, options, stats);  // records the rays (recording costs time: not the timed run)
  options.record_rays = nullptr;
  r.camera_rays = stats.camera_rays, r.bounce_rays = stats.bounce_rays, r.shadow_rays = stats.shadow_rays;
  auto replay = [&](tbb::task_arena& threads) {
    auto replay_start = std::chrono::steady_clock::now();
    std::atomic<uint64_t> sink{0};
    threads.execute([&] {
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
    return seconds_since(replay_start);
  };
  for (double spent = 0; more_runs(r.render_runs, spent); ++r.render_runs) {
    options.threads = r.threads;
    render_image(*rs, options, stats);
    keep_fastest(r.render_seconds, stats.seconds);
    spent += stats.seconds;
    if (scaling) {
      options.threads = 1;
      render_image(*rs, options, stats);
      keep_fastest(r.render_one_thread_seconds, stats.seconds);
      spent += stats.seconds;
    }

    // The yardstick: the same rays through bare Embree, in chunks over the same number of threads.
    keep_fastest(r.replay_seconds, replay(arena));
    // And on one thread: the replay's chunks share nothing, so its scaling is what the machine gives
    // these threads right now, the ceiling to read the render's scaling against.
    if (scaling) {
      tbb::task_arena one(1);
      keep_fastest(r.replay_one_thread_seconds, replay(one));
    }
  }
  if (!scaling) r.render_one_thread_seconds = r.render_seconds, r.replay_one_thread_seconds = r.replay_seconds;

  // Displacement runs inside the tessellation, a shader call per vertex: its share is timed by
  // recording every call of one more (untimed) preparation and running the shader alone on those
  // inputs, over the same threads, the fastest of as many runs as the preparations had. Like the rays,
  // this recording (~130 bytes a call) is made after the peak memory figure was read.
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
    std::string scaling =
        r.threads > 1
            ? format("  1 thread: render %.3f s, scaling x%.2f on %d threads (the bare replay, whose chunks share "
                     "nothing, x%.2f)%s\n",
                     r.render_one_thread_seconds, r.render_one_thread_seconds / r.render_seconds, r.threads,
                     r.replay_one_thread_seconds / r.replay_seconds, tessellation_scaling.c_str())
            : "  1 thread: no scaling to measure\n";
    auto plural = [](int n, const char* one, const char* many) { return format("%d %s", n, n == 1 ? one : many); };
    out << format("%s: %dx%d, %d spp, %s, times the fastest of %s and %s\n"
                  "  load %.3f s, %s, BVH build %.3f s, %zu triangles\n"
                  "  render %.3f s: %.2f M samples/s, %.2f M rays/s: camera %.2f M/s, bounce %.2f M/s, shadow %.2f M/s "
                  "(%.2f M, %.2f M and %.2f M rays)\n"
                  "  bare Embree replay of the same rays %.3f s: Relief runs at %.0f%% of it\n"
                  "%s"
                  "  peak memory %.0f MiB (this scene's), meshes %.0f bytes per triangle\n",
                  r.scene.c_str(), r.width, r.height, r.spp, plural(r.threads, "thread", "threads").c_str(),
                  plural(r.prepare_runs, "preparation", "preparations").c_str(),
                  plural(r.render_runs, "render", "renders").c_str(), r.load_seconds, tessellation.c_str(),
                  r.build_seconds, r.triangles, r.render_seconds, samples / r.render_seconds * 1e-6,
                  rays / r.render_seconds * 1e-6, r.camera_rays / r.render_seconds * 1e-6,
                  r.bounce_rays / r.render_seconds * 1e-6, r.shadow_rays / r.render_seconds * 1e-6, r.camera_rays * 1e-6,
                  r.bounce_rays * 1e-6, r.shadow_rays * 1e-6,
                  r.replay_seconds, 100 * r.replay_seconds / r.render_seconds, scaling.c_str(), r.peak_mib,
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
                   {"replay_one_thread_seconds", r.replay_one_thread_seconds},
                   {"ratio_to_bare_embree", r.replay_seconds / r.render_seconds},
                   {"peak_mib", r.peak_mib},
                   {"mesh_bytes_per_triangle", r.mesh_bytes_per_triangle}});
  return all.dump(2) + "\n";
}

namespace {

// `scene` prepared at `width` x `height` with `dicing_rate` and `detail`, and rendered at `spp` when
// asked: the fastest of `repeat` runs, stage by stage (the counts are the same every run).
scaling_row time_scene(const scene_data& scene, int width, int height, int spp, float dicing_rate, detail_mode detail,
                       int threads, int repeat, bool render) {
  scaling_row best;
  prepare_options options;
  options.dicing = scene_dicing_settings(scene);
  options.dicing.dicing_rate = dicing_rate;
  options.detail = detail;
  tbb::task_arena arena(threads);
  for (int run = 0; run < repeat; ++run) {
    std::unique_ptr<render_scene> rs;
    arena.execute([&] { rs = prepare_render_scene(scene, width, height, options); });
    double tessellation = 0;
    best.mesh_bytes = 0;
    for (const render_object& o : rs->objects) tessellation += o.tessellation.seconds, best.mesh_bytes += mesh_bytes(o.mesh);
    best.triangles = rs->triangle_count;
    best.tessellation_seconds = run == 0 ? tessellation : std::min(best.tessellation_seconds, tessellation);
    if (!render) continue;
    render_options ro;
    ro.spp = spp;
    ro.max_bounces = scene.render.max_bounces;
    ro.sampler = scene.render.sampler;
    ro.threads = threads;
    ro.quiet = true;
    render_stats stats;
    render_image(*rs, ro, stats);
    best.render_seconds = run == 0 ? stats.seconds : std::min(best.render_seconds, stats.seconds);
  }
  return best;
}

scene_data load_cow(const std::string& root) { return load_scene((std::filesystem::path(root) / "scenes/default.json").string()); }

}  // namespace

std::vector<scaling_row> dicing_rate_scaling(int threads, int repeat, const std::string& root) {
  const scene_data cow = load_cow(root);
  std::vector<scaling_row> rows;
  for (float rate : {4.0f, 2.0f, 1.0f, 0.5f, 0.25f}) {
    rows.push_back(time_scene(cow, 480, 360, 1, rate, detail_mode::scene, resolved_threads(threads), repeat, false));
    rows.back().changed = format("%.2f px", rate);
  }
  return rows;
}

// The cages the cage table puts in the cow scene's place.
static std::string cage_file(const std::string& root, const char* name) {
  return (std::filesystem::path(root) / "scenes/assets/subdiv/keenan_spot" / name).string();
}
static const char* const scaling_cages[] = {"spot_control_mesh.obj", "spot_quadrangulated.obj"};

std::vector<std::string> bench_scaling_inputs(const std::string& root) {
  std::vector<std::string> files = scene_input_files(load_cow(root));
  for (const char* cage : scaling_cages) files.push_back(cage_file(root, cage));
  return files;
}

std::vector<scaling_row> cage_scaling(int threads, int repeat, const std::string& root) {
  const scene_data cow = load_cow(root);
  std::vector<scaling_row> rows;
  // The last is the 2928-quad cage refined once by OpenSubdiv: four times the quads, the same surface.
  struct cage_choice {
    const char* file;
    bool refined;
  };
  for (const cage_choice& cage : {cage_choice{scaling_cages[0], false}, {scaling_cages[1], false}, {scaling_cages[1], true}}) {
    scene_data s = cow;
    size_t faces = 0;
    for (object_data& o : s.objects)
      if (o.name == "spot") {
        polygon_mesh& mesh = s.meshes[size_t(o.mesh)];
        mesh = load_obj(cage_file(root, cage.file));
        o.subdivision.creases.clear(), o.subdivision.corners.clear(), o.subdivision.holes.clear();  // the other cage's
        if (cage.refined) mesh = refine_cage(mesh, o.subdivision, 1, o.name);
        faces = mesh.face_sizes.size();
      }
    rows.push_back(time_scene(s, 480, 360, 1, 1.0f, detail_mode::none, resolved_threads(threads), repeat, false));
    rows.back().changed = std::string(cage.file) + (cage.refined ? " refined once" : "");
    rows.back().cage_faces = faces;
  }
  return rows;
}

std::string bench_scaling_markdown(int threads, int repeat, const std::string& root) {
  threads = resolved_threads(threads);
  std::ostringstream md;
  const scene_data cow = load_cow(root);
  md << "# How Relief's cost grows\n\nMade by `relief bench --scaling docs/performance.md` (" << threads
     << " threads, the fastest of " << repeat << " runs each: compare within a table, not across machines). Scene: `scenes/default.json` (the displaced stone cow).\n\n";

  md << "## Render time against pixels x spp (should be linear)\n\n"
        "The same tessellation for every image: the dicing rate, in pixels, is scaled with the image's width.\n\n"
        "| image | spp | samples | triangles | render | per million samples |\n|---|---|---|---|---|---|\n";
  for (const auto& size : {std::tuple<int, int, int>{240, 180, 8}, {480, 360, 8}, {480, 360, 32}, {960, 720, 8}}) {
    const int w = std::get<0>(size), h = std::get<1>(size), spp = std::get<2>(size);
    const float rate = cow.render.dicing_rate * float(w) / float(cow.film.width);
    scaling_row t = time_scene(cow, w, h, spp, rate, detail_mode::scene, threads, repeat, true);
    double samples = double(w) * h * spp;
    md << format("| %dx%d | %d | %.2f M | %zu | %.2f s | %.3f s |\n", w, h, spp, samples * 1e-6, t.triangles, t.render_seconds,
                 t.render_seconds / (samples * 1e-6));
  }

  auto memory = [](const scaling_row& t) {
    return format("%.1f MiB | %.0f", t.mesh_bytes / 1048576.0, double(t.mesh_bytes) / std::max<size_t>(t.triangles, 1));
  };
  md << "\n## Tessellation against the dicing rate (480x360, displaced)\n\n"
        "| dicing rate | triangles | tessellation | M triangles/s | mesh memory | bytes per triangle |\n|---|---|---|---|---|---|\n";
  for (const scaling_row& t : dicing_rate_scaling(threads, repeat, root))
    md << format("| %s | %zu | %.3f s | %.2f | %s |\n", t.changed.c_str(), t.triangles, t.tessellation_seconds,
                 t.triangles / std::max(t.tessellation_seconds, 1e-9) * 1e-6, memory(t).c_str());

  md << "\n## Tessellation against the cage at the same screen coverage (480x360, 1 px, no displacement)\n\n"
        "Adaptive dicing should depend on what the object covers on screen, not on its cage.\n\n"
        "| cage | cage faces | triangles | tessellation | mesh memory | bytes per triangle |\n|---|---|---|---|---|---|\n";
  for (const scaling_row& t : cage_scaling(threads, repeat, root))
    md << format("| `%s` | %zu | %zu | %.3f s | %s |\n", t.changed.c_str(), t.cage_faces, t.triangles, t.tessellation_seconds,
                 memory(t).c_str());
  return md.str();
}

}  // namespace relief
