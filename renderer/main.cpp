// The `relief` command: `render` a scene to EXR (+ PNG preview), `info` on its objects and their
// tessellation, `tessellate` it to OBJ, `diff` two images.
// Errors from loading, rendering or writing become one message on stderr and a non-zero exit here,
// and nowhere else.
#include "atomic_write.h"
#include "animation.h"
#include "bench.h"
#include "camera.h"
#include "compare.h"
#include "film.h"
#include "image_diff.h"
#include "integrator.h"
#include "log.h"
#include "normal_bake.h"
#include "obj_writer.h"
#include "read_file.h"
#include "regress.h"
#include "scene_info.h"
#include "render_scene.h"
#include "scene_error.h"
#include "scene_loader.h"
#include "texture_loader.h"

#include <CLI/CLI.hpp>
#include <OpenImageIO/imageio.h>
#include <sys/resource.h>
#include <csignal>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#ifndef RELIEF_VERSION
#define RELIEF_VERSION "0.0.0"
#endif

namespace {

using namespace relief;

// CLI::Range lets NaN through (every comparison with NaN is false): number options check this too.
const CLI::Validator not_nan(
    [](std::string& text) { return std::isnan(std::strtod(text.c_str(), nullptr)) ? std::string("NaN is not a number here") : std::string(); },
    "", "NOT_NAN");
// Integer options: CLI::Range turned "1.5" and "1e3" into "not in range 1 to ...".
const CLI::Validator integer(
    [](std::string& text) {
      char* end = nullptr;
      std::strtoll(text.c_str(), &end, 10);  // past the type's range is CLI::Range's to say
      return !text.empty() && *end == '\0' ? std::string() : std::string("'" + text + "' is not an integer");
    },
    "", "INTEGER");
// A threshold: 0 or more (NaN too fails the comparison).
const CLI::Validator non_negative(
    [](std::string& text) { return std::strtod(text.c_str(), nullptr) >= 0 ? std::string() : std::string("must be 0 or more"); },
    "", "NON_NEGATIVE");

// For options whose absence means something ("--region ''" would render the whole image): an empty
// value is an error, not the option left out.
const CLI::Validator not_empty(
    [](std::string& text) { return text.empty() ? std::string("must not be empty") : std::string(); }, "", "NOT_EMPTY");

void print_error(const std::string& message) { std::fprintf(stderr, "relief: error: %s\n", printable_utf8(message).c_str()); }

// What render, info and tessellate share: the scene and the options that change its tessellation.
struct scene_options {
  std::string scene;
  int width = 0, height = 0;
  float dicing_rate = 0;  // 0: the scene's
  int max_level = -1;     // -1: each object's
  int threads = 0;        // 0: all cores; applies to tessellation and rendering
  std::string detail;     // empty: the scene's render.detail
  std::string subdivision;  // empty: the scene's render.subdivision
  std::string sampler;      // empty: the scene's render.sampler

  void add_to(CLI::App* app) {
    app->add_option("scene", scene, "Scene file (.json, .gltf, .glb, .obj)")->required();
    app->add_option("--width", width, "Image width (overrides film.width)")->check(integer)->check(CLI::Range(1, max_film_side));
    app->add_option("--height", height, "Image height (overrides film.height)")->check(integer)->check(CLI::Range(1, max_film_side));
    app->add_option("--dicing-rate", dicing_rate, "Target tessellated edge length in pixels (overrides render.dicing_rate)")
        ->check(CLI::Range(1e-3, 1e4))
        ->check(not_nan);
    app->add_option("--max-level", max_level, "Cap on every object's refinement level (overrides max_level)")
        ->check(integer)->check(CLI::Range(0, 12));
    app->add_option("--threads", threads, "Worker threads for tessellation and rendering (default: all cores)")
        ->check(integer)->check(CLI::Range(1, 4096));
    app->add_option("--detail", detail, "Realise every material's detail as " + enum_choices<detail_mode>() +
                                            " (overrides render.detail)")
        ->check(CLI::IsMember({"scene", "none", "bump", "normal", "displacement"}));
    app->add_option("--subdivision", subdivision, "Subdivision back end, " + enum_choices<subdivision_backend>() +
                                                      ": OpenSubdiv tessellation or Embree's subdivision geometry"
                                                      " (overrides render.subdivision)")
        ->check(CLI::IsMember({"osd", "embree"}));
    app->add_option("--sampler", sampler, "How each pixel's samples are spread, " + enum_choices<sample_pattern>() +
                                              ": scrambled Sobol points or white noise (overrides render.sampler)")
        ->check(CLI::IsMember({"sobol", "independent"}));
  }
  scene_data load(std::optional<int> frame = std::nullopt) const {
    scene_data s = load_scene(scene, frame);
    const film_size size = requested_film_size(s, width, height);  // one side asked for keeps a glTF camera's shape
    s.film.width = size.width;
    s.film.height = size.height;
    if (dicing_rate > 0) s.render.dicing_rate = dicing_rate;
    if (!detail.empty()) s.render.detail = *enum_from_name<detail_mode>(detail);
    if (!subdivision.empty()) s.render.subdivision = *enum_from_name<subdivision_backend>(subdivision);
    if (!sampler.empty()) s.render.sampler = *enum_from_name<sample_pattern>(sampler);
    return s;
  }
  // How `s` is prepared (tessellated): the scene's settings with these options' overrides.
  prepare_options options(const scene_data& s) const {
    prepare_options options = scene_prepare_options(s);
    options.dicing.max_level_override = max_level;
    return options;
  }
  std::unique_ptr<render_scene> prepare(const scene_data& s) const {
    return prepare_render_scene(s, s.film.width, s.film.height, options(s));
  }
};

struct render_command {
  scene_options scene;
  std::string output = "out.exr";
  std::string png;
  std::string region;  // "x0,y0,x1,y1"
  std::string tile;    // "K/N": the K-th of N bands of rows
  std::string frames;  // "A..B": one render per frame of the scene's animation
  int spp = 0;
  long long seed = -1;
  bool quiet = false;
  bool no_texture_filter = false;
  bool no_stochastic_textures = false;
  bool no_bump_shadowing = false;
  bool no_terminator_offset = false;
};

// Ctrl-C during a render: the tiles in flight finish, the partial image is written, exit 130.
std::atomic<bool> interrupted{false};
extern "C" void on_interrupt(int) { interrupted.store(true); }

double peak_memory_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;  // ru_maxrss is in KiB on Linux
}

// Integers separated by `separator` ("0,0,10,10", "1/4"), exactly `count` of them, each whole and within
// an int's range: sscanf's %d wrapped 4294967306 to 10, and a region past the image was rendered.
static bool parse_int_list(const std::string& text, char separator, size_t count, std::vector<int>& values) {
  values.clear();
  const char* p = text.data();
  const char* end = text.data() + text.size();
  while (values.size() < count) {
    int value = 0;
    auto [next, error] = std::from_chars(p, end, value);
    if (error != std::errc() || next == p) return false;  // not a number, or past an int's range
    values.push_back(value);
    p = next;
    if (values.size() < count) {
      if (p == end || *p != separator) return false;
      ++p;
    }
  }
  return p == end;  // anything after the numbers ("0,0,10,10,10", "1/2junk") is an error, not ignored
}

// A command line that is wrong in a way only the scene shows (a region past the image): exit 2, as
// for the errors CLI11 finds.
struct usage_error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// --region x0,y0,x1,y1 or --tile K/N (the K-th of N bands of whole rows): the pixels to render.
pixel_region parse_region(const render_command& cmd, int width, int height) {
  pixel_region r;
  std::vector<int> v;
  if (!cmd.region.empty() && !cmd.tile.empty()) throw usage_error("--region and --tile: give one");
  if (!cmd.region.empty()) {
    if (!parse_int_list(cmd.region, ',', 4, v) || v[0] < 0 || v[1] < 0 || v[2] > width || v[3] > height || v[2] <= v[0] ||
        v[3] <= v[1])
      throw usage_error("--region " + cmd.region + ": expected x0,y0,x1,y1 with 0 <= x0 < x1 <= " + std::to_string(width) +
                               " and 0 <= y0 < y1 <= " + std::to_string(height));
    r = {v[0], v[1], v[2], v[3]};
  }
  if (!cmd.tile.empty()) {
    if (!parse_int_list(cmd.tile, '/', 2, v) || v[1] < 1 || v[0] < 0 || v[0] >= v[1] || v[1] > height)
      throw usage_error("--tile " + cmd.tile + ": expected K/N with 0 <= K < N <= the image height");
    const int k = v[0], n = v[1];
    r = {0, int(int64_t(height) * k / n), width, int(int64_t(height) * (k + 1) / n)};
  }
  return r;
}

// What makes two renders the same render: the bytes of every file the scene reads and every setting
// that changes pixels (render_options, the film, the tessellation's settings and the CLI overrides
// of each). Tiles carry it, and `relief merge` refuses tiles whose hashes differ. --threads and
// --quiet change no pixel (tiles are bit-identical on any thread count) and are left out.
std::string render_hash(const std::string& path, const scene_data& scene, const render_options& o,
                        const prepare_options& prepared, std::optional<int> frame) {
  std::string text = scene.file_bytes_hash.empty() ? read_file(path) : scene.file_bytes_hash;
  std::ostringstream settings;
  settings.precision(9);  // a float's every bit: --dicing-rate 1.0000001 dices otherwise than 1
  settings << RELIEF_VERSION << ' ' << scene.film.width << 'x' << scene.film.height << ' ' << o.spp << ' ' << o.seed << ' '
           << o.max_bounces << ' ' << int(prepared.detail) << ' ' << int(prepared.backend) << ' '
           << prepared.dicing.dicing_rate << ' ' << prepared.dicing.offscreen_scale << ' '
           << prepared.dicing.max_level_override << ' ' << scene.render.max_triangles << ' ' << o.texture_filtering
           << o.bump_shadowing << o.terminator_offset << o.stochastic_textures << ' ' << int(o.sampler);
  if (frame) settings << " frame " << *frame;
  // And what the scene reads: tiles rendered while a texture, mesh or glTF buffer changed merged into
  // one image of two scenes. A file texture's cache key is already a hash of its bytes.
  for (const std::string& input : scene_input_files(scene)) {
    if (input == scene.path) continue;
    auto texture = std::find_if(scene.textures.begin(), scene.textures.end(), [&](const texture_data& t) { return t.file == input; });
    const std::string bytes = texture != scene.textures.end() && !texture->mipmap_key.empty() ? texture->mipmap_key : read_file(input);
    settings << ' ' << stable_hash(bytes.data(), bytes.size());  // not the path: tiles may name the scene differently
  }
  text += settings.str();
  return stable_hash(text.data(), text.size());
}

// An output naming one of the scene's own inputs replaced it: a render written over its texture, a
// baked normal map over the height map it was baked from.
static void check_not_an_input(const std::string& output, const scene_data& scene) {
  for (const std::string& input : scene_input_files(scene))
    check_not_the_same_file(output, input, "is one of the scene's inputs; write to a file of its own");
}

// What a render's command line can get wrong that only its loaded scene shows, checked before the
// scene is tessellated: an output that is one of its inputs, a --region or --tile outside its image.
static pixel_region check_render_of(const render_command& cmd, const scene_data& scene, const std::string& output,
                                    const std::string& png) {
  check_not_an_input(output, scene);
  if (!png.empty()) check_not_an_input(png, scene);
  return parse_region(cmd, scene.film.width, scene.film.height);
}

// One image: the scene as written, or its animation at `frame`, to `output` (and `png`).
int render_one(const render_command& cmd, std::optional<int> frame, const std::string& output, const std::string& png) {
  scene_data scene = cmd.scene.load(frame);
  const pixel_region region = check_render_of(cmd, scene, output, png);
  if (cmd.spp > 0) scene.render.spp = cmd.spp;
  if (cmd.seed >= 0) scene.render.seed = uint32_t(cmd.seed);

  auto prepare_start = std::chrono::steady_clock::now();
  auto rs = cmd.scene.prepare(scene);
  double prepare_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - prepare_start).count();
  render_options options;
  options.spp = scene.render.spp;
  options.max_bounces = scene.render.max_bounces;
  options.seed = scene.render.seed;
  options.sampler = scene.render.sampler;
  options.threads = cmd.scene.threads;
  options.quiet = cmd.quiet;
  options.texture_filtering = scene.render.texture_filter && !cmd.no_texture_filter;
  options.stochastic_textures = !cmd.no_stochastic_textures;
  options.bump_shadowing = scene.render.bump_shadowing && !cmd.no_bump_shadowing;
  options.terminator_offset = scene.render.terminator_offset && !cmd.no_terminator_offset;
  options.cancel = &interrupted;
  struct sigaction action {};
  action.sa_handler = on_interrupt;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  options.region = region;
  render_stats stats;
  film image = render_image(*rs, options, stats);
  const bool complete = stats.tiles_rendered == stats.tiles;

  film_metadata metadata = {{"version", RELIEF_VERSION},
                            {"scene", std::filesystem::absolute(cmd.scene.scene).string()},
                            {"spp", std::to_string(options.spp)},
                            {"seed", std::to_string(options.seed)},
                            {"max_bounces", std::to_string(options.max_bounces)},
                            {"render_time_seconds", std::to_string(stats.seconds)},
                            {"prepare_seconds", std::to_string(prepare_seconds)},
                            {"detail", enum_to_name(scene.render.detail)},
                            {"subdivision", enum_to_name(scene.render.subdivision)},
                            {"triangles", std::to_string(rs->triangle_count + rs->embree_grid_triangles)},
                            {"peak_memory_mib", std::to_string(peak_memory_mib())},
                            {"complete", complete ? "true" : "false"},
                            {"tiles_rendered", std::to_string(stats.tiles_rendered) + "/" + std::to_string(stats.tiles)},
                            {"samples", std::to_string(stats.pixels_rendered * uint64_t(options.spp))},
                            {"render_hash", render_hash(cmd.scene.scene, scene, options, cmd.scene.options(scene), frame)}};
  if (frame) metadata["frame"] = std::to_string(*frame);
  if (!options.region.whole())
    metadata["region"] = std::to_string(options.region.x0) + "," + std::to_string(options.region.y0) + "," +
                         std::to_string(options.region.x1) + "," + std::to_string(options.region.y1);
  write_exr(image, output, metadata, options.region);
  if (!png.empty()) {
    try {
      write_png_preview(image, png);
    } catch (const std::exception& e) {  // the render itself is whole and kept: say so, as well as what failed
      throw std::runtime_error(std::string(e.what()) + " (the render itself is written to " + output + ")");
    }
  }
  if (!complete) {
    std::fprintf(stderr, "relief: interrupted: wrote the partial image %s (%d of %d tiles, %llu samples; relief:complete = false)\n",
                 output.c_str(), stats.tiles_rendered, stats.tiles,
                 (unsigned long long)(stats.pixels_rendered * uint64_t(options.spp)));
    return 130;
  }
  if (stats.nonfinite_samples > 0)
    log_warning(std::to_string(stats.nonfinite_samples) + " NaN/Inf samples were dropped before reaching the film");

  if (!cmd.quiet) {
    int threads = cmd.scene.threads > 0 ? cmd.scene.threads : tbb::this_task_arena::max_concurrency();
    std::fprintf(stderr,
                 "relief: rendered %s: %dx%d, %d spp, %d max bounces, %d threads, %.2f s, %.2f Mrays/s "
                 "(%.1f M rays), %zu triangles%s (tessellated and built in %.2f s), peak memory %.0f MiB\n",
                 cmd.scene.scene.c_str(), image.width, image.height, options.spp, options.max_bounces, threads,
                 stats.seconds, stats.rays / std::max(stats.seconds, 1e-9) * 1e-6, stats.rays * 1e-6,
                 rs->triangle_count,
                 rs->embree_grid_triangles > 0
                     ? (" + ~" + std::to_string(rs->embree_grid_triangles) + " in Embree subdivision grids").c_str()
                     : "",
                 prepare_seconds, peak_memory_mib());
    std::fprintf(stderr, "relief: wrote %s%s%s\n", output.c_str(), png.empty() ? "" : " and ", png.c_str());
  }
  return 0;
}

// Both outputs are checked before the render: a preview that cannot be written failed after it.
static void check_render_outputs(const std::string& output, const std::string& png) {
  check_exr_output_path(output, "; --png writes a preview");
  if (png.empty()) return;
  // The render and its preview in one file: the preview, written second, replaced the render.
  check_not_the_same_file(png, output, "--png names the render's own output (-o); give the preview a .png file of its own");
  check_output_path(png, {".png"}, "--png writes an 8-bit sRGB PNG preview: give it a .png file");
}

int run_render(const render_command& cmd) {
  set_quiet(cmd.quiet);
  if (cmd.frames.empty()) {
    check_render_outputs(cmd.output, cmd.png);
    return render_one(cmd, std::nullopt, cmd.output, cmd.png);
  }
  frame_range range;
  try {
    range = parse_frame_range(cmd.frames);
  } catch (const std::runtime_error& e) {
    throw usage_error(e.what());  // a malformed --frames is a wrong command line: 2, as --frames "" was
  }
  // Every frame's outputs before the first render: `fa_#/x.exr` with only fa_1/ there rendered frame 1
  // and then stopped at frame 2's missing folder.
  for (int frame = range.first; frame <= range.last; ++frame)
    check_render_outputs(frame_output_path(cmd.output, frame), cmd.png.empty() ? "" : frame_output_path(cmd.png, frame));
  // And every key, as a render without --frames checks them: a bad key at frame 4 let --frames 3 pass
  // and stopped --frames 2..4 after two frames were written.
  (void)cmd.scene.load();
  // And every frame, loaded as it renders but not tessellated (0.7 ms a frame for turntable.json):
  // values go wrong between keys too (from meeting to at frame 2; a level keyed 1 at frame 1 and 2 at
  // frame 3 is 1.5 at frame 2), and a frame's output may be one of its own inputs. Each stopped the
  // run after the frames before it were written.
  for (int frame = range.first; frame <= range.last; ++frame)
    check_render_of(cmd, cmd.scene.load(frame), frame_output_path(cmd.output, frame),
                    cmd.png.empty() ? "" : frame_output_path(cmd.png, frame));
  for (int frame = range.first; frame <= range.last; ++frame) {
    std::string output = frame_output_path(cmd.output, frame);
    std::string png = cmd.png.empty() ? "" : frame_output_path(cmd.png, frame);
    check_render_outputs(output, png);  // again: a folder may have gone while the frames before rendered
    if (!cmd.quiet && range.last > range.first)
      std::fprintf(stderr, "relief: frame %d (%d of %d)\n", frame, frame - range.first + 1, range.last - range.first + 1);
    int status = render_one(cmd, frame, output, png);
    if (status != 0 || interrupted.load()) return status ? status : 130;
  }
  return 0;
}

struct info_command {
  scene_options scene;
  bool json = false;
};

int run_info(const info_command& cmd) {
  set_quiet(true);
  scene_data scene = cmd.scene.load();
  auto start = std::chrono::steady_clock::now();
  auto rs = cmd.scene.prepare(scene);
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::string text = cmd.json ? scene_info_json(scene, *rs, seconds, cmd.scene.max_level)
                                  : scene_info_text(scene, *rs, seconds, cmd.scene.max_level);
  std::printf("%s", text.c_str());
  return 0;
}

struct tessellate_command {
  scene_options scene;
  std::string output;
  bool quiet = false;
};

int run_tessellate(const tessellate_command& cmd) {
  set_quiet(cmd.quiet);
  check_output_path(cmd.output, {".obj"}, "the tessellated meshes are written as OBJ text: give an .obj file");
  scene_data scene = cmd.scene.load();
  check_not_an_input(cmd.output, scene);
  auto rs = cmd.scene.prepare(scene);
  // Embree's subdivision geometry is diced inside Embree while tracing: there is no mesh to write (the
  // groups were empty, and the summary counted none of it). OpenSubdiv's tessellation of the same
  // cage, at the same rates, is the closest to what Embree traces that can be written: those objects
  // are prepared again with it, and the warning says so.
  std::string embree_objects;
  for (const render_object& o : rs->objects)
    if (o.embree_subdivision) embree_objects += (embree_objects.empty() ? "'" : ", '") + o.name + "'";
  if (!embree_objects.empty()) {
    log_warning("object(s) " + embree_objects + ": Embree's subdivision geometry (--subdivision embree) is diced while "
                "tracing and has no mesh to write: the OBJ holds their OpenSubdiv tessellation at the same dicing rate");
    scene.render.subdivision = subdivision_backend::osd;
    rs = cmd.scene.prepare(scene);
  }
  const obj_write_stats written = write_render_meshes_obj(*rs, cmd.output);
  std::string skipped;
  for (const std::string& name : written.skipped) skipped += (skipped.empty() ? "'" : ", '") + name + "'";
  if (!skipped.empty())
    log_warning("object(s) " + skipped + ": B-spline curves, traced as Embree's round curves, are not triangles: not written");
  if (written.zero_normals > 0)
    log_warning(std::to_string(written.zero_normals) + " vertex normal(s) of zero length (vn 0 0 0 in the input?) have no "
                "direction to write: the faces using them get their own face normal at those corners");
  if (!cmd.quiet)
    std::fprintf(stderr, "relief: wrote %s: %zu objects, %zu triangles%s\n", cmd.output.c_str(), written.objects,
                 written.triangles, written.skipped.empty() ? "" : (" (" + std::to_string(written.skipped.size()) + " curve objects not written)").c_str());
  return 0;
}

struct compare_command {
  std::string scene, output = "compare";
  std::string modes = "none,bump,normal,displacement";
  int spp = 0, width = 0, height = 0, threads = 0, max_level = -1;
  long long seed = -1;
  float dicing_rate = 0;
  std::string subdivision;
  bool quiet = false;
};

int run_compare_command(const compare_command& cmd) {
  compare_options options;
  options.scene = cmd.scene;
  options.output_dir = cmd.output;
  options.quiet = cmd.quiet;
  options.modes.clear();
  std::stringstream list(cmd.modes);
  for (std::string name; std::getline(list, name, ',');) {
    auto mode = enum_from_name<detail_mode>(name);
    if (!mode || *mode == detail_mode::scene)
      throw std::runtime_error("--modes: unknown mode '" + name + "' (expected none|bump|normal|displacement)");
    options.modes.push_back(*mode);
  }
  auto pass = [&](const char* flag, const std::string& value) {
    options.render_args.push_back(flag);
    options.render_args.push_back(value);
  };
  if (cmd.spp > 0) pass("--spp", std::to_string(cmd.spp));
  if (cmd.width > 0) pass("--width", std::to_string(cmd.width));
  if (cmd.height > 0) pass("--height", std::to_string(cmd.height));
  if (cmd.threads > 0) pass("--threads", std::to_string(cmd.threads));
  if (cmd.max_level >= 0) pass("--max-level", std::to_string(cmd.max_level));
  if (cmd.seed >= 0) pass("--seed", std::to_string(cmd.seed));
  if (cmd.dicing_rate > 0) pass("--dicing-rate", std::to_string(cmd.dicing_rate));
  if (!cmd.subdivision.empty()) pass("--subdivision", cmd.subdivision);
  // Each mode renders in a process of its own, and a pipe gives its bytes to the first reader only.
  if (std::filesystem::is_fifo(cmd.scene))
    throw scene_error(cmd.scene, "", "compare renders each mode in a process of its own, which cannot read a pipe again: "
                                     "give the scene as a file");
  scene_data scene = load_scene(cmd.scene);  // a broken scene fails here, once, not in every render
  // Seed 2147483647 + 1 is past render --seed's range, which the noise render found only after every
  // mode had rendered: it wraps to 0 (still another seed).
  options.noise_seed = ((cmd.seed >= 0 ? cmd.seed : scene.render.seed) + 1) % 0x80000000LL;
  check_compare_outputs(options, scene_input_files(scene));
  // (One mode, or one given twice, which run_compare refuses, compares nothing.)
  const std::set<detail_mode> distinct(options.modes.begin(), options.modes.end());
  if (distinct.size() > 1 && distinct.size() == options.modes.size() && !modes_differ(scene, options.modes))
    log_warning(cmd.scene + ": no material has a height, normal or vector displacement map that these modes "
                "draw differently: every mode renders the same image");
  compare_report report = run_compare(options);
  if (!cmd.quiet)
    std::fprintf(stderr, "relief: wrote %s/{%s}.exr, sheet.png, report.json, report.md\n", cmd.output.c_str(), cmd.modes.c_str());
  (void)report;
  return 0;
}

struct bake_command {
  std::string scene, output, object, convention = "opengl";
  int resolution = 1024;
  bool quiet = false;
};

int run_bake(const bake_command& cmd) {
  set_quiet(cmd.quiet);
  check_output_path(cmd.output, {".exr", ".png"}, "a normal map is written as a float .exr or a 16-bit .png");
  scene_data scene = load_scene(cmd.scene);
  check_not_an_input(cmd.output, scene);
  prepare_options options;
  options.detail = detail_mode::none;  // only the texture bindings are needed from the render scene
  auto rs = prepare_render_scene(scene, scene.film.width, scene.film.height, options);
  int index = -1;
  for (size_t i = 0; i < scene.objects.size() && index < 0; ++i) {
    const object_data& o = scene.objects[i];
    bool named = cmd.object.empty() ? o.material >= 0 && displaces(scene.materials[size_t(o.material)]) : o.name == cmd.object;
    if (named) index = int(i);
  }
  if (index < 0)
    throw std::runtime_error(cmd.scene + ": " + (cmd.object.empty() ? std::string("no object has a displacing material")
                                                                    : "no object named '" + cmd.object + "'"));
  const object_data& object = scene.objects[size_t(index)];
  if (object.material < 0) throw std::runtime_error(cmd.scene + ": object '" + object.name + "' has no material to bake");
  if (object.shape != shape_type::mesh)
    throw std::runtime_error(cmd.scene + ": object '" + object.name + "' is a " + enum_to_name(object.shape) +
                             "; bake-normal bakes subdivision cages");
  normal_bake_settings settings;
  settings.resolution = cmd.resolution;
  settings.convention = *enum_from_name<normal_map_convention>(cmd.convention);
  settings.world_from_object = glm::mat3(object.world_from_object);  // as `normal` mode decodes it on this object
  auto start = std::chrono::steady_clock::now();
  auto image = bake_normal_map(scene.meshes[size_t(object.mesh)], rs->objects[size_t(index)].subdivision,
                               rs->materials[size_t(object.material)], rs->textures, settings, object.name);
  write_normal_map(*image, cmd.output);
  if (!cmd.quiet)
    std::fprintf(stderr, "relief: baked object '%s' to %s: %dx%d, %s, %.2f s\n", object.name.c_str(), cmd.output.c_str(),
                 image->width, image->height, cmd.convention.c_str(),
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return 0;
}

struct merge_command {
  std::vector<std::string> tiles;
  std::string output;
};

// Assembles tiles (`render --region/--tile`) into the whole image: each tile's data window says where
// it goes; every pixel must be covered exactly once, and all tiles must come from the same render.
int run_merge(const merge_command& cmd) {
  check_exr_output_path(cmd.output);
  for (const std::string& tile : cmd.tiles)
    check_not_the_same_file(cmd.output, tile, "-o names one of the tiles; merge into a file of its own");
  int full_w = 0, full_h = 0, channels = 0;
  std::string hash;
  std::vector<std::string> names;
  std::vector<float> pixels;
  std::vector<int> covered;
  OIIO::ImageSpec first;
  unsigned long long samples = 0, tiles_done = 0, tiles_of = 0;
  double render_seconds = 0, prepare_seconds = 0, peak_mib = 0;
  for (const std::string& path : cmd.tiles) {
    require_not_a_folder(path);
    auto in = OIIO::ImageInput::open(path);
    if (!in) throw image_error(path + ": cannot read: " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    std::string h = spec.get_string_attribute("relief:render_hash");
    if (h.empty()) throw image_error(path + ": not a Relief render (no relief:render_hash)");
    if (hash.empty()) {
      hash = h, full_w = spec.full_width, full_h = spec.full_height, channels = spec.nchannels, first = spec;
      names = spec.channelnames;
      pixels.assign(size_t(full_w) * full_h * channels, 0.0f);
      covered.assign(size_t(full_w) * full_h, 0);
    } else if (h != hash || spec.full_width != full_w || spec.full_height != full_h || spec.channelnames != names) {
      throw image_error(path + ": from another render than " + cmd.tiles[0] + " (scene, settings, size or channels differ)");
    }
    if (spec.get_string_attribute("relief:complete") == "false") throw image_error(path + ": an interrupted render (relief:complete = false)");
    // The counters are each tile's own: the merged image's are their sums (the peak, their largest).
    auto number = [&](const char* key) { return std::atof(spec.get_string_attribute(key).c_str()); };
    samples += std::strtoull(spec.get_string_attribute("relief:samples").c_str(), nullptr, 10);
    unsigned long long done = 0, of = 0;
    if (std::sscanf(spec.get_string_attribute("relief:tiles_rendered").c_str(), "%llu/%llu", &done, &of) == 2)
      tiles_done += done, tiles_of += of;
    render_seconds += number("relief:render_time_seconds");
    prepare_seconds += number("relief:prepare_seconds");
    peak_mib = std::max(peak_mib, number("relief:peak_memory_mib"));
    std::vector<float> tile(size_t(spec.width) * spec.height * channels);
    if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, tile.data())) throw image_error(path + ": " + in->geterror());
    for (int y = 0; y < spec.height; ++y)
      for (int x = 0; x < spec.width; ++x) {
        int fx = spec.x + x, fy = spec.y + y;
        if (fx < 0 || fy < 0 || fx >= full_w || fy >= full_h) throw image_error(path + ": its data window lies outside the image");
        size_t i = size_t(fy) * full_w + fx;
        if (covered[i]++) throw image_error(path + ": overlaps another tile at pixel " + std::to_string(fx) + "," + std::to_string(fy));
        std::copy_n(&tile[(size_t(y) * spec.width + x) * channels], channels, &pixels[i * channels]);
      }
  }
  size_t gaps = size_t(std::count(covered.begin(), covered.end(), 0));
  if (gaps) throw image_error(std::to_string(gaps) + " pixels are in no tile: the tiles do not cover the image");
  OIIO::ImageSpec spec(full_w, full_h, channels, OIIO::TypeDesc::FLOAT);
  spec.channelnames = names;
  spec.alpha_channel = first.alpha_channel, spec.z_channel = first.z_channel;
  spec.extra_attribs = first.extra_attribs;
  spec.erase_attribute("relief:region");
  spec.attribute("relief:merged_from", std::to_string(cmd.tiles.size()) + " tiles");
  // Times are summed over the tiles' processes (what the render cost in all, not its wall-clock time).
  spec.attribute("relief:samples", std::to_string(samples));
  spec.attribute("relief:tiles_rendered", std::to_string(tiles_done) + "/" + std::to_string(tiles_of));
  spec.attribute("relief:render_time_seconds", std::to_string(render_seconds));
  spec.attribute("relief:prepare_seconds", std::to_string(prepare_seconds));
  spec.attribute("relief:peak_memory_mib", std::to_string(peak_mib));
  write_image_file(cmd.output, spec, pixels.data(), OIIO::TypeDesc::FLOAT);
  std::fprintf(stderr, "relief: merged %zu tiles into %s (%dx%d)\n", cmd.tiles.size(), cmd.output.c_str(), full_w, full_h);
  return 0;
}

struct bench_command {
  // The showcase scenes (the default scene is the stone cow) and a plain-triangle scene.
  std::vector<std::string> scenes = {"scenes/default.json", "scenes/showcase/wall.json", "scenes/showcase/closeup.json",
                                     "scenes/tests/materials.json"};
  std::string json, scaling;
  int threads = 0, spp = 0, repeat = 3;
  double min_seconds = 1;
};

int run_bench_command(const bench_command& cmd) {
  set_quiet(true);
  // Outputs and scenes are checked before minutes of measuring, not after.
  const bool default_scenes = cmd.scenes == bench_command{}.scenes;
  if (default_scenes)
    for (const std::string& scene : cmd.scenes)
      if (!std::filesystem::exists(scene))
        throw std::runtime_error(scene + ": file not found (the default scenes are the repository's: run relief bench "
                                 "from the repository's root, or name the scenes)");
  if (!cmd.scaling.empty()) {
    check_output_path(cmd.scaling);
    for (const std::string& input : bench_scaling_inputs())
      check_not_the_same_file(cmd.scaling, input, "is one of the files the scaling tables read; write to a file of its own");
  }
  for (const std::string& output : {cmd.scaling, cmd.json}) {
    if (output.empty()) continue;
    check_output_path(output);
    for (const std::string& scene : cmd.scenes) {
      check_not_the_same_file(output, scene, "is one of the scenes to measure; write to a file of its own");
      check_not_an_input(output, load_scene(scene));  // its meshes and textures (a broken scene fails here too)
    }
  }
  if (!cmd.scaling.empty()) {
    std::string text = bench_scaling_markdown(cmd.threads, cmd.repeat);
    write_text_file(cmd.scaling, text);
    std::printf("%s", text.c_str());
    return 0;
  }
  std::vector<bench_result> results;
  for (const std::string& scene : cmd.scenes) {
    std::fprintf(stderr, "relief: benchmarking %s\n", scene.c_str());
    results.push_back(run_bench(scene, cmd.threads, cmd.spp, cmd.repeat, cmd.min_seconds));
  }
  std::printf("%s", bench_table(results).c_str());
  if (!cmd.json.empty()) write_text_file(cmd.json, bench_json(results));
  return 0;
}

struct diff_command {
  std::string a, b;
  std::string metric = "rmse";
  double fail = -1, failpercent = -1, warn = -1, hardfail = -1;
  std::string channels = "R,G,B";
  std::string out;
  int downsample = 1;
};

int run_diff(const diff_command& cmd) {
  diff_options options;
  options.metric = parse_diff_metric(cmd.metric);
  options.fail = cmd.fail;
  options.failpercent = cmd.failpercent;
  options.warn = cmd.warn;
  options.hardfail = cmd.hardfail;
  options.out = cmd.out;
  options.downsample = cmd.downsample;
  options.channels.clear();
  size_t start = 0;
  while (start <= cmd.channels.size()) {
    size_t comma = cmd.channels.find(',', start);
    if (comma == std::string::npos) comma = cmd.channels.size();
    if (comma > start) options.channels.push_back(cmd.channels.substr(start, comma - start));
    start = comma + 1;
  }
  for (size_t i = 0; i < options.channels.size(); ++i)
    if (std::count(options.channels.begin(), options.channels.begin() + long(i), options.channels[i]))
      throw image_error("--channels: " + options.channels[i] + " is given twice");
  // A per-pixel share without the per-pixel threshold it counts against tested nothing: always PASS.
  if (cmd.failpercent >= 0 && cmd.fail < 0)
    throw image_error("--failpercent P counts the pixels whose error exceeds --fail T: give --fail too");
  // A value over --warn and over --fail fails: a warn threshold above the fail threshold never warned.
  if (cmd.warn >= 0 && cmd.fail >= 0 && cmd.warn > cmd.fail) {
    std::ostringstream said;
    said << "--warn " << cmd.warn << " is above --fail " << cmd.fail
         << ": what exceeds the warn threshold fails first, so it could never warn; give --warn below --fail";
    throw image_error(said.str());
  }
  if (!cmd.out.empty()) {
    try {  // before reading: --out on A or B replaced an input with the difference, and a .png got EXR bytes
      check_output_path(cmd.out, {".exr"}, "--out writes the float image |A-B|: give it an .exr file");
      check_not_the_same_file(cmd.out, cmd.a, "--out names image A; write the difference to a file of its own");
      check_not_the_same_file(cmd.out, cmd.b, "--out names image B; write the difference to a file of its own");
    } catch (const std::runtime_error& e) {
      throw image_error(e.what());  // diff's errors exit 2
    }
  }
  diff_result result = diff_images(cmd.a, cmd.b, options);
  std::printf("%s", format_diff_report(result, options).c_str());
  return result.verdict == diff_verdict::fail ? 1 : 0;
}

// A command line CLI11 refused, said as Relief says it; exit 2 (0 for --help and --version). CLI11
// reads a misspelt command as a missing one ("A subcommand is required"), and an option before the
// command as unexpected: those say which.
int explain_parse_error(CLI::App& app, int argc, char** argv, const CLI::ParseError& e) {
  if (e.get_exit_code() == 0) return app.exit(e);
  auto refuse = [](const std::string& message) {
    std::fprintf(stderr, "relief: %s\nRun with --help for more information.\n", message.c_str());
    return 2;
  };
  std::string names;
  for (const CLI::App* command : app.get_subcommands({})) names += (names.empty() ? "" : ", ") + command->get_name();
  auto is_command = [&](const char* word) {
    for (const CLI::App* command : app.get_subcommands({}))
      if (command->get_name() == word) return true;
    return false;
  };
  if (argc > 1 && argv[1][0] != '-' && !is_command(argv[1]))
    return refuse("unknown command '" + printable_utf8(argv[1]) + "' (the commands: " + names + ")");
  // relief's own options are --help and --version, which parse: another one belongs to a command.
  const std::string option = argc > 1 ? std::string(argv[1]).substr(0, std::string(argv[1]).find('=')) : "";
  const bool is_option = option.size() > 1 && option[0] == '-';
  std::string commands_with_it;
  for (CLI::App* command : app.get_subcommands({}))
    if (is_option && command->get_option_no_throw(option)) commands_with_it += (commands_with_it.empty() ? "" : ", ") + command->get_name();
  if (!commands_with_it.empty()) {
    std::string command;
    for (int i = 2; i < argc && command.empty(); ++i)
      if (is_command(argv[i])) command = argv[i];
    if (command.empty()) command = commands_with_it.substr(0, commands_with_it.find(','));
    return refuse("'" + printable_utf8(option) + "' is an option of " + commands_with_it + " and goes after the command: relief " +
                  command + " " + printable_utf8(argv[1]) + " ...");
  }
  if (is_option && app.get_subcommands().empty())
    return refuse("unknown option '" + printable_utf8(option) + "': a command comes first (the commands: " + names + ")");
  return refuse("error: " + printable_utf8(e.what()));  // as every other error reads
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Relief: a CPU path tracer for subdivision surfaces and their detail maps"};
  app.set_version_flag("--version", std::string("relief ") + RELIEF_VERSION);
  app.require_subcommand(1);

  render_command render;
  CLI::App* render_app = app.add_subcommand("render", "Render a scene (.json, .gltf, .glb, .obj) to an EXR");
  render.scene.add_to(render_app);
  render_app->add_option("-o,--output", render.output, "Output EXR (beauty R,G,B,A and the AOVs: albedo, N, Z, dicing, Ng, displacement)")->capture_default_str();
  render_app->add_option("--png", render.png, "Also write an 8-bit sRGB PNG preview here")->check(not_empty);
  render_app->add_option("--spp", render.spp, "Samples per pixel (overrides render.spp)")->check(integer)->check(CLI::Range(1, 1 << 24));
  render_app->add_option("--seed", render.seed, "Random seed (overrides render.seed)")->check(integer)->check(CLI::Range(0LL, 0x7fffffffLL));
  render_app->add_flag("--quiet", render.quiet, "No progress or summary on stderr (warnings still print)");
  render_app->add_option("--region", render.region, "Render only the pixels x0,y0,x1,y1 (half-open); the EXR's data window says where")->check(not_empty);
  render_app->add_option("--tile", render.tile, "Render only the K-th of N bands of rows (K/N, K from 0), for `relief merge`")->check(not_empty);
  render_app->add_option("--frames", render.frames,
                         "Render frames A..B (or one frame) of the scene's animation block; '#'s in -o/--png become "
                         "the zero-padded frame number (out_####.exr)")
      ->check(not_empty);
  render_app->add_flag("--no-texture-filter", render.no_texture_filter,
                       "Bilinear texture lookups at full resolution, no MIP-mapping (for comparisons)");
  render_app->add_flag("--no-stochastic-textures", render.no_stochastic_textures,
                       "Blend the two MIP levels in every texture lookup, instead of reading one of them per sample "
                       "at random (the same image on average; the default scene renders 8-11% slower)");
  render_app->add_flag("--no-bump-shadowing", render.no_bump_shadowing,
                       "Turn off the Conty Estevez shadowing term on bump and normal mapped surfaces");
  render_app->add_flag("--no-terminator-offset", render.no_terminator_offset,
                       "Turn off Hanika's shadow-ray offset on smooth-shaded triangles");

  info_command info;
  CLI::App* info_app = app.add_subcommand("info", "Per object: the cage and its tessellation for this camera");
  info.scene.add_to(info_app);
  info_app->add_flag("--json", info.json, "One JSON document instead of text");

  tessellate_command tessellate;
  CLI::App* tessellate_app =
      app.add_subcommand("tessellate", "Write the meshes as they are traced (world space, normals, UVs) to OBJ");
  tessellate.scene.add_to(tessellate_app);
  tessellate_app->add_option("-o,--output", tessellate.output, "Output OBJ")->required();
  tessellate_app->add_flag("--quiet", tessellate.quiet, "No summary on stderr");

  bench_command bench;
  CLI::App* bench_app = app.add_subcommand(
      "bench", "Measure each stage, ray rates by kind, thread scaling, and the ratio to bare Embree on the same rays");
  CLI::Option* bench_scenes_option =
      bench_app->add_option("scenes", bench.scenes, "Scenes (default: the showcase scenes and a plain-triangle scene)");
  CLI::Option* bench_json_option = bench_app->add_option("--json", bench.json, "Also write the figures as JSON here")->check(not_empty);
  bench_app->add_option("--threads", bench.threads, "Threads (default: all cores)")->check(integer)->check(CLI::Range(1, 4096));
  CLI::Option* bench_spp_option =
      bench_app->add_option("--spp", bench.spp, "Samples per pixel (default: each scene's)")->check(integer)->check(CLI::Range(1, 1 << 20));
  bench_app->add_option("--repeat", bench.repeat, "Run each timed stage at least this many times and keep the fastest")
      ->capture_default_str()
      ->check(integer)->check(CLI::Range(1, 100));
  CLI::Option* bench_min_seconds_option =
      bench_app->add_option("--min-seconds", bench.min_seconds,
                            "A stage shorter than this in all runs on, up to 10x --repeat runs (0: exactly --repeat)")
          ->capture_default_str()
          ->check(CLI::Range(0.0, 3600.0))
          ->check(not_nan);
  // The scaling tables have their own scene, images and sample counts: only --threads and --repeat apply.
  bench_app
      ->add_option("--scaling", bench.scaling,
                   "Instead: measure how cost grows (pixels x spp, dicing rate, cage size) and write the tables here "
                   "(markdown); takes --threads and --repeat only")
      ->check(not_empty)
      ->excludes(bench_scenes_option)
      ->excludes(bench_json_option)
      ->excludes(bench_spp_option)
      ->excludes(bench_min_seconds_option);

  compare_command compare;
  CLI::App* compare_app = app.add_subcommand(
      "compare", "Render the scene once per detail mode and compare them with the displacement render: "
                 "DIR/<mode>.exr, sheet.png, report.json, report.md");
  compare_app->add_option("scene", compare.scene, "Scene file")->required();
  compare_app->add_option("-o,--output", compare.output, "Output folder")->capture_default_str()->check(not_empty);
  compare_app->add_option("--modes", compare.modes, "Comma-separated detail modes")->capture_default_str();
  compare_app->add_option("--spp", compare.spp, "Samples per pixel (overrides render.spp)")->check(integer)->check(CLI::Range(1, 1 << 24));
  compare_app->add_option("--width", compare.width, "Image width")->check(integer)->check(CLI::Range(1, max_film_side));
  compare_app->add_option("--height", compare.height, "Image height")->check(integer)->check(CLI::Range(1, max_film_side));
  compare_app->add_option("--threads", compare.threads, "Worker threads per render")->check(integer)->check(CLI::Range(1, 4096));
  compare_app->add_option("--seed", compare.seed, "Random seed")->check(integer)->check(CLI::Range(0LL, 0x7fffffffLL));
  compare_app->add_option("--dicing-rate", compare.dicing_rate, "Target tessellated edge length in pixels")
      ->check(CLI::Range(1e-3, 1e4))
      ->check(not_nan);
  compare_app->add_option("--max-level", compare.max_level, "Cap on every object's refinement level")->check(integer)->check(CLI::Range(0, 12));
  compare_app->add_option("--subdivision", compare.subdivision, "Subdivision back end, osd|embree")
      ->check(CLI::IsMember({"osd", "embree"}));
  compare_app->add_flag("--quiet", compare.quiet, "No progress lines");

  bake_command bake;
  CLI::App* bake_app = app.add_subcommand(
      "bake-normal", "Bake a tangent-space normal map of an object's displaced surface onto its undisplaced one, "
                     "in the frames `normal` mode decodes with");
  bake_app->add_option("scene", bake.scene, "Scene file")->required();
  bake_app->add_option("-o,--output", bake.output, "Output normal map: .exr (float) or .png (16-bit)")->required();
  bake_app->add_option("--object", bake.object, "Object name (default: the first with a displacing material)")->check(not_empty);
  bake_app->add_option("--resolution", bake.resolution, "Width and height in texels")->capture_default_str()->check(integer)->check(CLI::Range(16, 16384));
  bake_app->add_option("--convention", bake.convention, "Green channel: opengl (+Y) or directx (-Y)")
      ->capture_default_str()
      ->check(CLI::IsMember({"opengl", "directx"}));
  bake_app->add_flag("--quiet", bake.quiet, "No summary on stderr");

  merge_command merge;
  CLI::App* merge_app = app.add_subcommand("merge", "Assemble tiles rendered with --region or --tile into the whole image");
  merge_app->add_option("tiles", merge.tiles, "Tile EXRs")->required();
  merge_app->add_option("-o,--output", merge.output, "The whole image (EXR)")->required();

  regress_options regress;
  CLI::App* regress_app = app.add_subcommand(
      "regress", "Run an image regression suite: render each case, compare with its reference, print a line per case; "
                 "exit 1 on any failure, 2 when the suite cannot run");
  regress_app->add_option("suite", regress.suite, "Suite file ({\"relief_suite\": 1, \"cases\": [...]}), or a folder holding suite.json")->required();
  regress_app->add_flag("--update", regress.update, "Re-render the references the selected cases compare against, each once, from the case that defines it (and record how); never another renderer's");
  regress_app->add_option("--filter", regress.filter, "Only cases whose name matches this regular expression")->check(not_empty);
  regress_app->add_option("--tier", regress.tier, "quick | full | peer")->capture_default_str()->check(CLI::IsMember({"quick", "full", "peer"}));
  regress_app->add_option("--report", regress.report_dir, "Write an HTML report (images, FLIP maps, numbers) to this folder")->check(not_empty);
  regress_app->add_option("--output", regress.output_dir, "Folder for the test renders (default: the report folder, else a temp folder)")->check(not_empty);
  regress_app->add_option("--threads", regress.threads, "Worker threads")->check(integer)->check(CLI::Range(1, 4096));
  regress_app->add_option("--measure", regress.measure, "Render each case with seeds 1..N and print its metric's spread (to set thresholds)")
      ->check(integer)->check(CLI::Range(2, 64));
  regress_app->add_flag("--quiet", regress.quiet, "No output but errors: failing and broken cases only");

  diff_command diff;
  CLI::App* diff_app = app.add_subcommand(
      "diff",
      "Compare two images (B is the reference). Exit 0 pass (or warn), 1 fail, 2 error.\n"
      "Without --failpercent the metric's global value is tested against --fail/--warn; with it, a pixel's\n"
      "error (max over channels) is tested, and the test fails when more than P% of pixels exceed T.\n"
      "Metrics: rmse = sqrt(mean (a-b)^2); relmse = mean (a-b)^2 / (b^2 + 0.01); flip = mean FLIP (HDR-FLIP on\n"
      "float images, LDR-FLIP on 8/16-bit ones; 67 pixels per degree), per pixel in per-pixel mode.");
  diff_app->add_option("a", diff.a, "Test image")->required();
  diff_app->add_option("b", diff.b, "Reference image")->required();
  diff_app->add_option("--metric", diff.metric, "rmse | relmse | flip")->capture_default_str();
  diff_app->add_option("--fail", diff.fail, "Fail threshold T")->check(non_negative);
  diff_app->add_option("--failpercent", diff.failpercent, "Per-pixel mode: fail when more than P% of pixels exceed T")
      ->check(CLI::Range(0.0, 100.0))
      ->check(not_nan);
  diff_app->add_option("--warn", diff.warn, "Warn threshold")->check(non_negative);
  diff_app->add_option("--hardfail", diff.hardfail, "Fail when any single pixel's error exceeds this (idiff's -hardfail)")
      ->check(non_negative);
  diff_app->add_option("--channels", diff.channels, "Channels compared, by name")->capture_default_str();
  diff_app->add_option("--out", diff.out, "Write the error map to this EXR: |A-B| of the compared channels (rmse, relmse), or the one-channel FLIP map (flip)")->check(not_empty);
  diff_app->add_option("--downsample", diff.downsample,
                       "Average NxN pixel blocks of both images first: noise drops N-fold, bias stays")
      ->check(integer)->check(CLI::Range(1, 1024));

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return explain_parse_error(app, argc, argv, e);
  }

  // One limit for all parallel work (tessellation included), so --threads 1 means one thread.
  int threads = *render_app ? render.scene.threads : *info_app ? info.scene.threads : *regress_app ? regress.threads : tessellate.scene.threads;
  std::unique_ptr<tbb::global_control> thread_limit;
  if (threads > 0)
    thread_limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(threads));

  auto run = [&]() -> int {
    if (*render_app) return run_render(render);
    if (*diff_app) return run_diff(diff);
    if (*info_app) return run_info(info);
    if (*tessellate_app) return run_tessellate(tessellate);
    if (*bench_app) return run_bench_command(bench);
    if (*compare_app) return run_compare_command(compare);
    if (*bake_app) return run_bake(bake);
    // Commands whose every error exits 2: a suite that cannot run (malformed, or an output over a
    // reference) is not a failing case; whatever stops a merge (its tiles, or reading or writing one)
    // exits 2, as diff's errors do.
    auto errors_exit_2 = [](auto command) {
      try {
        return command();
      } catch (const std::exception& e) {
        print_error(e.what());
        return 2;
      }
    };
    if (*regress_app) return errors_exit_2([&] { return run_regress(regress); });
    if (*merge_app) return errors_exit_2([&] { return run_merge(merge); });
    return 0;
  };
  try {
    const int status = run();
    // What was printed reaches standard output's file at exit, where a full disk or a closed
    // descriptor went unseen (`info > /dev/full` exited 0).
    if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
      print_error(std::string("cannot write to standard output: ") + std::strerror(errno));
      return status != 0 ? status : *diff_app ? 2 : 1;
    }
    return status;
  } catch (const scene_error& e) {
    print_error(e.what());
    return 1;
  } catch (const usage_error& e) {
    print_error(e.what());
    return 2;
  } catch (const image_error& e) {
    print_error(e.what());
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {
    // "filesystem error: status: File name too long [...]" -> the path and the reason.
    print_error(e.path1().string() + ": " + e.code().message());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "relief: error: out of memory: the scene, its textures, its tessellation or the film needs more than this "
                         "machine can give (lower the resolution or max_level, or raise dicing_rate)\n");
    return 1;
  } catch (const std::exception& e) {
    print_error(e.what());
    return 1;
  }
  return 0;
}
