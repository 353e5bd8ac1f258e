#include "compare.h"

#include "atomic_write.h"
#include "film.h"
#include "flip.h"
#include "log.h"
#include "scene.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>
#include <nlohmann/json.hpp>

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdarg>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <cstring>
#include <sstream>
#include <stdexcept>

extern char** environ;

namespace relief {

namespace fs = std::filesystem;

float relative_error(float a, float b) { return std::abs(a - b) / (std::abs(b) + 0.01f); }

namespace {


struct rendered {
  int width = 0, height = 0;
  std::vector<float> rgba;  // R, G, B and Z (depth: the background's is huge) per pixel
  OIIO::ImageSpec spec;
};

rendered read_render(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) throw std::runtime_error(path + ": cannot read the render: " + OIIO::geterror());
  rendered r;
  r.spec = in->spec();
  r.width = r.spec.width, r.height = r.spec.height;
  int channels[4] = {r.spec.channelindex("R"), r.spec.channelindex("G"), r.spec.channelindex("B"), r.spec.channelindex("Z")};
  for (int c : channels)
    if (c < 0) throw std::runtime_error(path + ": missing R, G, B or Z");
  std::vector<float> all(size_t(r.width) * r.height * r.spec.nchannels);
  if (!in->read_image(0, 0, 0, r.spec.nchannels, OIIO::TypeDesc::FLOAT, all.data()))
    throw std::runtime_error(path + ": " + in->geterror());
  r.rgba.resize(size_t(r.width) * r.height * 4);
  for (size_t i = 0; i < size_t(r.width) * r.height; ++i)
    for (int k = 0; k < 4; ++k) r.rgba[4 * i + k] = all[i * r.spec.nchannels + channels[k]];
  return r;
}

double metadata_number(const OIIO::ImageSpec& spec, const std::string& key) {
  std::string value = spec.get_string_attribute("relief:" + key);
  return value.empty() ? 0.0 : std::atof(value.c_str());
}

float luminance_at(const rendered& r, size_t i) {
  return 0.2126f * r.rgba[4 * i] + 0.7152f * r.rgba[4 * i + 1] + 0.0722f * r.rgba[4 * i + 2];
}

// Runs `relief render` for one mode and waits for it. Its messages name the file it writes, which is
// in the private staging folder: they are passed on with the name the user will see (`shown_exr`).
void render_mode(const compare_options& options, const std::string& mode, const std::string& exr, const std::string& shown_exr,
                 long long seed = -1) {
  std::string binary = options.relief_binary.empty() ? fs::read_symlink("/proc/self/exe").string() : options.relief_binary;
  std::vector<std::string> args = {binary, "render", options.scene, "--detail", mode, "-o", exr, "--quiet"};
  for (size_t i = 0; i < options.render_args.size(); ++i) {
    // The noise render's own seed replaces the one passed on: `render` refuses --seed given twice
    // (`compare --seed N` rendered every mode, then failed on the noise render).
    if (seed >= 0 && options.render_args[i] == "--seed" && i + 1 < options.render_args.size()) {
      ++i;
      continue;
    }
    args.push_back(options.render_args[i]);
  }
  if (seed >= 0) args.push_back("--seed"), args.push_back(std::to_string(seed));
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  int pipe_ends[2];
  if (pipe(pipe_ends) != 0) throw std::runtime_error("cannot run " + binary + ": " + std::strerror(errno));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipe_ends[1], STDERR_FILENO);
  posix_spawn_file_actions_addclose(&actions, pipe_ends[0]);
  posix_spawn_file_actions_addclose(&actions, pipe_ends[1]);
  pid_t pid;
  const int spawned = posix_spawn(&pid, binary.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(pipe_ends[1]);
  std::string messages;
  char buffer[4096];
  for (ssize_t n; spawned == 0 && ((n = read(pipe_ends[0], buffer, sizeof buffer)) > 0 || (n < 0 && errno == EINTR));)
    if (n > 0) messages.append(buffer, size_t(n));
  close(pipe_ends[0]);
  if (spawned != 0) throw std::runtime_error("cannot run " + binary + ": " + std::strerror(spawned));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  for (size_t at = messages.find(exr); at != std::string::npos; at = messages.find(exr, at + shown_exr.size()))
    messages.replace(at, exr.size(), shown_exr);
  std::fputs(messages.c_str(), stderr);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error("the " + mode + " render failed (see above)");
}

std::string format_count(double n) {
  char text[32];
  if (n >= 1e6) std::snprintf(text, sizeof text, "%.2f M", n * 1e-6);
  else if (n >= 1e3) std::snprintf(text, sizeof text, "%.0f k", n * 1e-3);
  else std::snprintf(text, sizeof text, "%.0f", n);
  return text;
}

// Text on the sheet; without a font (fonts-dejavu-core) the sheet has no labels, and says so once.
void draw_text(OIIO::ImageBuf& sheet, int x, int y, const std::string& text, int size, const std::string& font) {
  static bool warned = false;
  if (font.empty() || !OIIO::ImageBufAlgo::render_text(sheet, x, y, text, size, font, {0.92f, 0.92f, 0.92f})) {
    if (!warned) log_warning("compare: no font to label the sheet (install fonts-dejavu-core); the numbers are in report.md");
    warned = true;
  }
}

std::vector<glm::vec3> rgb_of(const rendered& r) {
  std::vector<glm::vec3> c(size_t(r.width) * r.height);
  for (size_t i = 0; i < c.size(); ++i) c[i] = glm::max(glm::vec3(r.rgba[4 * i], r.rgba[4 * i + 1], r.rgba[4 * i + 2]), glm::vec3(0));
  return c;
}

// One line in the largest size from `size` down, in its words or else the shorter forms after them,
// that fits `room` pixels from x: first every form at sizes down to 3/4 of `size`, then the shortest
// form down to 8 px (the shortest at 8 px when nothing fits).
sheet_label fit_label(const std::vector<std::string>& forms, int x, int baseline, int size, int room, int column,
                      const std::string& font) {
  sheet_label label{forms.back(), x, baseline, std::min(size, 8), x, x, column};
  auto fits = [&](const std::string& text, int at_size) {
    if (font.empty()) {  // nothing is drawn
      label = sheet_label{text, x, baseline, at_size, x, x, column};
      return true;
    }
    const OIIO::ROI box = OIIO::ImageBufAlgo::text_size(text, at_size, font);
    if (!box.defined()) return false;
    label = sheet_label{text, x, baseline, at_size, x + box.xbegin, x + box.xend, column};
    return box.xbegin >= 0 && box.xend <= room;
  };
  const int clear = std::max(8, size * 3 / 4);
  for (const std::string& text : forms)
    for (int at_size = size; at_size >= clear; --at_size)
      if (fits(text, at_size)) return label;
  for (int at_size = clear - 1; at_size >= 8; --at_size)
    if (fits(forms.back(), at_size)) return label;
  fits(forms.back(), std::min(size, 8));
  return label;
}

std::string printed(const char* format, ...) __attribute__((format(printf, 1, 2)));
std::string printed(const char* format, ...) {
  char text[200];
  va_list args;
  va_start(args, format);
  std::vsnprintf(text, sizeof text, format, args);
  va_end(args);
  return text;
}

}  // namespace

std::string sheet_font() {
  for (const char* candidate : {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
                                "/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf"})
    if (fs::exists(candidate)) return candidate;
  return {};
}

sheet_layout layout_sheet(int image_width, int image_height, int columns) {
  sheet_layout l;
  l.scale_down = std::max(1, (image_width + 399) / 400);  // columns at most 400 pixels wide
  l.panel_width = image_width / l.scale_down, l.panel_height = image_height / l.scale_down;
  l.columns = columns;
  l.width = columns * l.panel_width + (columns + 1) * l.pad;
  l.height = l.pad + l.label + l.panel_height + l.pad + l.panel_height + l.caption + l.bar;
  return l;
}

std::vector<sheet_label> sheet_labels(const compare_report& report, const sheet_layout& layout, const std::string& font) {
  std::vector<sheet_label> labels;
  const int pad = layout.pad, cw = layout.panel_width, ch = layout.panel_height;
  for (int c = 0; c < layout.columns && size_t(c) < report.modes.size(); ++c) {
    const compare_mode_result& m = report.modes[size_t(c)];
    const int x0 = layout.panel_x(c), y_error = pad + layout.label + ch + pad;
    auto add = [&](const std::vector<std::string>& forms, int x, int baseline, int size) {
      labels.push_back(fit_label(forms, x, baseline, size, layout.panel_x(c) + cw - x, c, font));
    };
    add({m.mode, m.mode.size() > 6 ? m.mode.substr(0, 4) + "." : m.mode}, x0, pad + 18, 18);
    add({printed("render %.2f s, tessellation %.2f s", m.render_seconds, m.prepare_seconds),
         printed("render %.2f s, tess. %.2f s", m.render_seconds, m.prepare_seconds)},
        x0, pad + 38, 13);
    add({printed("%s triangles, %.0f MiB peak", format_count(m.triangles).c_str(), m.peak_memory_mib),
         printed("%s tris, %.0f MiB", format_count(m.triangles).c_str(), m.peak_memory_mib)},
        x0, pad + 56, 13);
    if (m.reference) {
      add({m.mode == "displacement" ? "the reference (true geometry)" : "the reference", "the reference", "reference"}, x0 + 8,
          y_error + ch / 2, 13);
      if (report.has_noise_floor) {
        add({printed("noise (seed + 1): FLIP %.4f, RMSE %.4f", report.noise_flip, report.noise_rmse),
             printed("noise: FLIP %.4f, RMSE %.4f", report.noise_flip, report.noise_rmse)},
            x0, y_error + ch + 18, 13);
        add({printed("8x8 RMSE %.4f", report.noise_block_rmse)}, x0, y_error + ch + 36, 13);
      }
    } else {
      add({printed("mean FLIP %.4f, RMSE %.4f", m.mean_flip, m.rmse), printed("FLIP %.4f, RMSE %.4f", m.mean_flip, m.rmse)}, x0,
          y_error + ch + 18, 13);
      add({printed("8x8 RMSE %.4f, coverage %.2f%%", m.block_rmse, 100 * m.coverage_changed),
           printed("8x8 RMSE %.4f, cov. %.2f%%", m.block_rmse, 100 * m.coverage_changed)},
          x0, y_error + ch + 36, 13);
    }
  }
  const int bar_y = layout.height - layout.bar + 4;
  labels.push_back(fit_label({printed("HDR-FLIP against %s (67 pixels per degree): 0 to 1", report.reference.c_str()),
                              printed("HDR-FLIP vs %s: 0 to 1", report.reference.c_str())},
                             pad, bar_y + 28, 13, layout.width - 2 * pad, -1, font));
  return labels;
}

namespace {

void write_sheet(const std::string& path, const std::vector<rendered>& images, const std::vector<std::vector<float>>& flip_maps,
                 const compare_report& report, size_t reference) {
  const int w = images[0].width;
  const sheet_layout layout = layout_sheet(w, images[0].height, int(images.size()));
  const int scale_down = layout.scale_down, cw = layout.panel_width, ch = layout.panel_height, pad = layout.pad;
  const int sheet_w = layout.width, sheet_h = layout.height;
  OIIO::ImageBuf sheet(OIIO::ImageSpec(sheet_w, sheet_h, 3, OIIO::TypeDesc::FLOAT));
  OIIO::ImageBufAlgo::fill(sheet, {0.09f, 0.09f, 0.1f});
  const std::string font = sheet_font();

  for (int c = 0; c < layout.columns; ++c) {
    const rendered& img = images[size_t(c)];
    int x0 = layout.panel_x(c), y_render = pad + layout.label, y_error = y_render + ch + pad;
    for (int y = 0; y < ch; ++y)
      for (int x = 0; x < cw; ++x) {
        // Box-filter the scale_down x scale_down block.
        glm::vec3 colour(0);
        float error = 0;
        for (int sy = 0; sy < scale_down; ++sy)
          for (int sx = 0; sx < scale_down; ++sx) {
            size_t i = size_t(y * scale_down + sy) * w + size_t(x * scale_down + sx);
            colour += glm::vec3(img.rgba[4 * i], img.rgba[4 * i + 1], img.rgba[4 * i + 2]);
            error += flip_maps[size_t(c)][i];
          }
        float n = float(scale_down * scale_down);
        colour /= n, error /= n;
        float srgb[3] = {linear_to_srgb(colour.x), linear_to_srgb(colour.y), linear_to_srgb(colour.z)};
        sheet.setpixel(x0 + x, y_render + y, srgb);
        glm::vec3 fc = size_t(c) == reference ? glm::vec3(0.09f, 0.09f, 0.1f) : flip_false_colour(error);
        float f[3] = {fc.x, fc.y, fc.z};
        sheet.setpixel(x0 + x, y_error + y, f);
      }
  }
  // The colour scale.
  int bar_y = sheet_h - layout.bar + 4, bar_x = pad, bar_w = std::min(sheet_w - 2 * pad, 360);
  for (int x = 0; x < bar_w; ++x) {
    glm::vec3 fc = flip_false_colour(x / float(bar_w - 1));
    float f[3] = {fc.x, fc.y, fc.z};
    for (int y = 0; y < 12; ++y) sheet.setpixel(bar_x + x, bar_y + y, f);
  }
  for (const sheet_label& label : sheet_labels(report, layout, font)) draw_text(sheet, label.x, label.baseline, label.text, label.size, font);

  OIIO::ImageBuf out(OIIO::ImageSpec(sheet_w, sheet_h, 3, OIIO::TypeDesc::UINT8));
  OIIO::ImageBufAlgo::copy(out, sheet, OIIO::TypeDesc::UINT8);
  write_image_file(path, out.spec(), out.localpixels(), OIIO::TypeDesc::UINT8);
}

std::string report_json(const compare_report& report) {
  nlohmann::json modes = nlohmann::json::array();
  for (const compare_mode_result& m : report.modes)
    modes.push_back({{"mode", m.mode},
                     {"exr", m.exr},
                     {"reference", m.reference},
                     {"tessellation_seconds", m.prepare_seconds},
                     {"render_seconds", m.render_seconds},
                     {"triangles", m.triangles},
                     {"peak_memory_mib", m.peak_memory_mib},
                     {"mean_flip", m.mean_flip},
                     {"rmse", m.rmse},
                     {"rmse_8x8_blocks", m.block_rmse},
                     {"mean_relative_error", m.mean_relative_error},
                     {"coverage_changed", m.coverage_changed}});
  nlohmann::json j = {{"scene", report.scene},
                      {"width", report.width},
                      {"height", report.height},
                      {"reference", report.reference},
                      {"error_metric", "|Y - Y_ref| / (Y_ref + 0.01) of the beauty's luminance, averaged over pixels"},
                      {"coverage_changed", "share of pixels that some sample's camera ray hits in one render and none in the reference, or the other way"},
                      {"modes", modes}};
  if (report.has_noise_floor)
    j["noise_floor"] = {{"rmse", report.noise_rmse}, {"mean_relative_error", report.noise_relative_error},
                        {"mean_flip", report.noise_flip},
                        {"rmse_8x8_blocks", report.noise_block_rmse},
                        {"what", "the reference rendered again with another seed, against itself"}};
  return j.dump(2) + "\n";
}

std::string report_markdown(const compare_report& report) {
  std::ostringstream md;
  md << "# Detail modes compared: " << fs::path(report.scene).filename().string() << "\n\n"
     << report.width << "x" << report.height << ", every mode with the same seed and settings; errors against `"
     << report.reference << "`" << (report.reference == "displacement" ? " (the true geometry)" : "") << ".\n\n"
     << "| mode | tessellation (s) | render (s) | triangles | peak memory (MiB) | mean FLIP | RMSE | RMSE of 8x8 blocks | mean relative error | coverage changed |\n"
     << "|---|---|---|---|---|---|---|---|---|---|\n";
  char line[640];
  for (const compare_mode_result& m : report.modes) {
    std::snprintf(line, sizeof line, "| %s | %.2f | %.2f | %s | %.0f | %s | %s | %s | %s | %s |\n", m.mode.c_str(), m.prepare_seconds,
                  m.render_seconds, format_count(m.triangles).c_str(), m.peak_memory_mib,
                  m.reference ? "-" : std::to_string(m.mean_flip).substr(0, 6).c_str(),
                  m.reference ? "-" : std::to_string(m.rmse).substr(0, 7).c_str(),
                  m.reference ? "-" : std::to_string(m.block_rmse).substr(0, 7).c_str(),
                  m.reference ? "-" : std::to_string(m.mean_relative_error).substr(0, 7).c_str(),
                  m.reference ? "-" : (std::to_string(100 * m.coverage_changed).substr(0, 5) + "%").c_str());
    md << line;
  }
  if (report.has_noise_floor) {
    std::snprintf(line, sizeof line, "\nNoise floor: `%s` rendered again with another seed differs from itself by mean FLIP %.4f, "
                  "RMSE %.5f (%.5f over 8x8 blocks), mean relative error %.5f. The modes share one seed, so much of their "
                  "noise cancels; a block RMSE well above the floor's is the mode's own error.\n",
                  report.reference.c_str(), report.noise_flip, report.noise_rmse, report.noise_block_rmse, report.noise_relative_error);
    md << line;
  }
  md << "\nFLIP: HDR-FLIP (Andersson et al. 2021) of each mode against the reference, 67 pixels per degree, averaged."
     << " Relative error: |Y - Y_ref| / (Y_ref + 0.01) of the luminance, averaged over the image. Coverage changed: "
        "pixels where some camera ray hits geometry in one render and none does in the other (the silhouette).\n";
  return md.str();
}

struct image_errors {
  double rmse = 0, relative = 0, coverage_changed = 0, block_rmse = 0;
};

constexpr int error_block = 8;

image_errors errors_against(const rendered& img, const rendered& ref) {
  if (img.width != ref.width || img.height != ref.height) throw std::runtime_error("compare: renders of different sizes");
  double squared = 0, relative = 0;
  size_t changed = 0, pixels = size_t(img.width) * img.height;
  for (size_t p = 0; p < pixels; ++p) {
    for (int k = 0; k < 3; ++k) {
      double d = img.rgba[4 * p + k] - ref.rgba[4 * p + k];
      squared += d * d;
    }
    relative += relative_error(luminance_at(img, p), luminance_at(ref, p));
    changed += (img.rgba[4 * p + 3] < 0.5f * background_depth) != (ref.rgba[4 * p + 3] < 0.5f * background_depth);
  }
  double block_squared = 0;
  size_t blocks = 0;
  for (int by = 0; by + error_block <= img.height; by += error_block)
    for (int bx = 0; bx + error_block <= img.width; bx += error_block, ++blocks)
      for (int k = 0; k < 3; ++k) {
        double d = 0;
        for (int y = by; y < by + error_block; ++y)
          for (int x = bx; x < bx + error_block; ++x) {
            size_t p = size_t(y) * img.width + x;
            d += img.rgba[4 * p + k] - ref.rgba[4 * p + k];
          }
        d /= error_block * error_block;
        block_squared += d * d;
      }
  double block_rmse = blocks ? std::sqrt(block_squared / (3.0 * blocks)) : 0;
  return {std::sqrt(squared / (3.0 * pixels)), relative / pixels, double(changed) / pixels, block_rmse};
}

}  // namespace

bool modes_differ(const scene_data& scene, const std::vector<detail_mode>& modes) {
  const material_data plain;  // an object without a material has no detail
  for (const object_data& object : scene.objects) {
    if (object.shape == shape_type::bspline_curves) continue;  // curves take no surface detail
    const material_data& m = object.material >= 0 ? scene.materials[size_t(object.material)] : plain;
    for (detail_mode mode : modes)
      if (resolve_detail(m, mode) != resolve_detail(m, modes.front())) return true;
  }
  return false;
}

std::vector<std::string> compare_output_files(const compare_options& options) {
  std::vector<std::string> files;
  const fs::path dir(options.output_dir);
  size_t reference = options.modes.size() - 1;
  for (size_t i = 0; i < options.modes.size(); ++i) {
    files.push_back((dir / (std::string(enum_to_name(options.modes[i])) + ".exr")).string());
    if (options.modes[i] == detail_mode::displacement) reference = i;
  }
  if (options.noise_seed >= 0 && !options.modes.empty())
    files.push_back((dir / (std::string(enum_to_name(options.modes[reference])) + "_other_seed.exr")).string());
  for (const char* name : {"sheet.png", "report.json", "report.md"}) files.push_back((dir / name).string());
  return files;
}

void check_compare_outputs(const compare_options& options, const std::vector<std::string>& inputs) {
  const fs::path dir(options.output_dir);
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw std::runtime_error(options.output_dir + ": is a file, not a folder: compare writes a folder of images and reports (-o DIR)");
  for (const std::string& output : compare_output_files(options)) {
    // The folder's own files are replaced at the end: a scene or texture named report.json or bump.exr
    // there was replaced by the report or the render.
    for (const std::string& input : inputs)
      check_not_the_same_file(output, input, "is one of the scene's inputs, and compare writes a file of this name: "
                                             "give -o a folder of its own");
    if (fs::is_directory(output, ec)) throw std::runtime_error(output + ": is a directory, and compare writes a file of this name");
    require_replaceable(output);
  }
}

compare_report run_compare(const compare_options& options) {
  if (options.modes.empty()) throw std::runtime_error("compare: no modes given");
  for (size_t i = 0; i < options.modes.size(); ++i)  // each mode's files are named after it
    if (std::count(options.modes.begin(), options.modes.begin() + long(i), options.modes[i]))
      throw std::runtime_error(std::string("compare: the mode ") + enum_to_name(options.modes[i]) + " is given twice");
  if (options.noise_seed > 0x7fffffffLL)  // render --seed's range; said now, not after every mode has rendered
    throw std::runtime_error("compare: the noise floor's seed " + std::to_string(options.noise_seed) + " is past 2147483647");
  check_compare_outputs(options, {options.scene});
  // A folder made here and left empty by a failure is removed again (up to the first that was there).
  std::vector<fs::path> made;
  for (fs::path p = fs::absolute(options.output_dir).lexically_normal(); !p.empty() && !fs::exists(p); p = p.parent_path()) {
    made.push_back(p);
    if (p == p.parent_path()) break;
  }
  struct remove_made_on_failure {
    std::vector<fs::path>* made;
    ~remove_made_on_failure() {
      std::error_code ignored;
      for (const fs::path& p : *made) fs::remove(p, ignored);  // only while empty
    }
  } unmake{&made};
  std::error_code ec;
  fs::create_directories(options.output_dir, ec);
  if (!fs::is_directory(options.output_dir))
    throw std::runtime_error(options.output_dir + ": cannot create the output folder" + (ec ? ": " + ec.message() : std::string()));
  // Everything is made in a private folder first and moved into place at the end: a failed mode
  // left the modes before it beside an older run's report.
  const fs::path staging = fs::path(options.output_dir) / (".compare.tmp" + std::to_string(getpid()));
  struct remove_on_exit {
    fs::path path;
    ~remove_on_exit() {
      std::error_code ignored;
      fs::remove_all(path, ignored);
    }
  } cleanup{staging};
  fs::create_directories(staging);
  // Messages name the files as the user will find them, not their staging copies.
  const std::string staged = (staging / "").string(), shown = (fs::path(options.output_dir) / "").string();
  auto as_shown = [&](std::string text) {
    for (size_t at = text.find(staged); at != std::string::npos; at = text.find(staged, at + shown.size()))
      text.replace(at, staged.size(), shown);
    return text;
  };
  try {
    compare_report report;
    report.scene = options.scene;
    size_t reference = options.modes.size() - 1;
    for (size_t i = 0; i < options.modes.size(); ++i)
      if (options.modes[i] == detail_mode::displacement) reference = i;
    report.reference = enum_to_name(options.modes[reference]);

    std::vector<rendered> images;
    for (size_t i = 0; i < options.modes.size(); ++i) {
      std::string mode = enum_to_name(options.modes[i]);
      std::string exr = (staging / (mode + ".exr")).string();
      auto start = std::chrono::steady_clock::now();
      render_mode(options, mode, exr, as_shown(exr));
      double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      images.push_back(read_render(exr));
      const OIIO::ImageSpec& spec = images.back().spec;
      compare_mode_result m;
      m.mode = mode;
      m.exr = (fs::path(options.output_dir) / (mode + ".exr")).string();
      m.reference = i == reference;
      m.render_seconds = metadata_number(spec, "render_time_seconds");
      m.prepare_seconds = metadata_number(spec, "prepare_seconds");
      m.triangles = metadata_number(spec, "triangles");
      m.peak_memory_mib = metadata_number(spec, "peak_memory_mib");
      report.modes.push_back(m);
      if (!options.quiet)
        std::fprintf(stderr, "compare: [%zu/%zu] %-12s %.1f s (render %.2f s, %s triangles, %.0f MiB)\n", i + 1,
                     options.modes.size(), mode.c_str(), seconds, m.render_seconds, format_count(m.triangles).c_str(),
                     m.peak_memory_mib);
    }
    const rendered& ref = images[reference];
    report.width = ref.width, report.height = ref.height;
    std::vector<std::vector<float>> flip_maps;
    std::vector<glm::vec3> ref_rgb = rgb_of(ref);
    for (size_t i = 0; i < images.size(); ++i) {
      flip_maps.push_back(i == reference ? std::vector<float>(ref_rgb.size(), 0.0f)
                                         : hdr_flip(ref_rgb, rgb_of(images[i]), ref.width, ref.height));
      double sum = 0;
      for (float f : flip_maps.back()) sum += f;
      report.modes[i].mean_flip = flip_maps.back().empty() ? 0 : sum / double(flip_maps.back().size());
      image_errors e = errors_against(images[i], ref);
      report.modes[i].rmse = e.rmse;
      report.modes[i].mean_relative_error = e.relative;
      report.modes[i].coverage_changed = e.coverage_changed;
      report.modes[i].block_rmse = e.block_rmse;
    }
    if (options.noise_seed >= 0) {
      std::string exr = (staging / (report.reference + "_other_seed.exr")).string();
      render_mode(options, report.reference, exr, as_shown(exr), options.noise_seed);
      rendered again = read_render(exr);
      image_errors e = errors_against(again, ref);
      std::vector<float> flip = hdr_flip(ref_rgb, rgb_of(again), ref.width, ref.height);
      double sum = 0;
      for (float f : flip) sum += f;
      report.noise_flip = flip.empty() ? 0 : sum / double(flip.size());
      report.has_noise_floor = true;
      report.noise_rmse = e.rmse;
      report.noise_relative_error = e.relative;
      report.noise_block_rmse = e.block_rmse;
      if (!options.quiet)
        std::fprintf(stderr, "compare: noise floor (%s, seed %lld): mean FLIP %.4f, RMSE %.4f\n",
                     report.reference.c_str(), options.noise_seed, report.noise_flip, e.rmse);
    }
    write_sheet((staging / "sheet.png").string(), images, flip_maps, report, reference);
    write_text_file((staging / "report.json").string(), report_json(report));
    write_text_file((staging / "report.md").string(), report_markdown(report));
    for (const fs::directory_entry& file : fs::directory_iterator(staging)) {
      const fs::path target = fs::path(options.output_dir) / file.path().filename();
      std::error_code renamed;
      fs::rename(file.path(), target, renamed);
      if (renamed) throw std::runtime_error(target.string() + ": cannot move into place: " + renamed.message());
    }
    made.clear();  // the folder stays
    return report;
  } catch (const std::filesystem::filesystem_error& e) {
    throw std::runtime_error(as_shown(e.path1().string()) + ": " + e.code().message());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(as_shown(e.what()));
  }
}

}  // namespace relief
