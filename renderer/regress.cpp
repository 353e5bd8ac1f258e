#include "regress.h"

#include "atomic_write.h"
#include "film.h"
#include "flip.h"
#include "image_diff.h"
#include "integrator.h"
#include "read_file.h"
#include "render_scene.h"
#include "scene_error.h"
#include "scene_loader.h"
#include "texture.h"

#include <OpenImageIO/imageio.h>
#include <nlohmann/json.hpp>
#include <regex.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <new>
#include <sstream>
#include <stdexcept>

namespace relief {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct comparison {
  std::string metric = "rmse";  // rmse | relmse | flip | idiff | ztest
  int downsample = 1;
  double fail = -1, failpercent = -1, hardfail = -1, alpha = 0.01;
  double mean_within = -1;  // >= 0: the image mean must also be within this fraction of the reference's
  std::vector<std::string> channels = {"R", "G", "B"};
};

struct regress_case {
  std::string name, scene, reference;  // scene and reference joined to the suite's folder
  std::string suite, where;            // the suite file and "cases[3]", for messages
  std::vector<std::string> tiers = {"quick", "full"};
  int spp = 16, full_spp = 0;
  uint32_t seed = 1;
  json render = json::object();  // width, height, detail, subdivision, dicing_rate, max_bounces
  json patch;                    // a JSON merge patch applied to the scene file
  comparison compare;
  bool expect_fail = false;
  int reference_spp = 1024;
  uint32_t reference_seed = 1000;
};

[[noreturn]] void suite_error(const std::string& suite, const std::string& where, const std::string& what) {
  throw std::runtime_error(suite + ": " + where + ": " + what);
}

void check_keys(const std::string& suite, const std::string& where, const json& j, std::initializer_list<const char*> allowed) {
  if (!j.is_object()) suite_error(suite, where, "expected an object");
  for (const auto& [key, value] : j.items()) {
    bool known = false;
    for (const char* a : allowed) known = known || key == a;
    if (!known) suite_error(suite, where + "." + key, "unknown key");
  }
}

// Typed values out of a suite, each failure naming the file and the key path, as the scene loader's
// do: nlohmann's own "type must be number, but is string" named neither.
struct suite_reader {
  std::string file;

  [[noreturn]] void fail(const std::string& at, const std::string& what) const { suite_error(file, at, what); }
  static std::string shown(const json& v) { return v.is_structured() ? std::string("an ") + v.type_name() : v.dump(); }
  std::string text(const json& v, const std::string& at) const {
    if (!v.is_string()) fail(at, "expected a string, not " + shown(v));
    return v.get<std::string>();
  }
  std::vector<std::string> texts(const json& v, const std::string& at) const {
    if (!v.is_array()) fail(at, "expected an array of strings, not " + shown(v));
    std::vector<std::string> out;
    for (size_t i = 0; i < v.size(); ++i) out.push_back(text(v[i], at + "[" + std::to_string(i) + "]"));
    return out;
  }
  // The same ranges as the scene file and the command line: unchecked, a width of -4 failed deep in
  // the renderer and an spp of 99999999999 wrapped to a render of hours.
  // A whole-number float (64.0, as Python's json writes it) is an integer, as in a scene file.
  long long integer_in(const json& v, const std::string& at, long long lo, long long hi) const {
    const json_integer n = read_json_integer(v, lo, hi);
    if (n.fault != json_integer_fault::none)
      fail(at, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], not " + shown(v));
    return n.value;
  }
  double non_negative(const json& v, const std::string& at) const {
    if (!v.is_number() || !(v.get<double>() >= 0)) fail(at, "expected a number, 0 or more, not " + shown(v));
    return v.get<double>();
  }
};

std::vector<regress_case> read_suite(const std::string& suite) {
  // A folder holds its cases in suite.json.
  const std::string path = fs::is_directory(suite) ? (fs::path(suite) / "suite.json").string() : suite;
  const std::string text = read_file(path);
  json root;
  try {
    root = parse_relief_json(text, path);
  } catch (const json::exception& e) {  // parse_error, or out_of_range for a number past a double's range
    throw std::runtime_error(path + ": malformed JSON: " + json_message(e.what()));
  }
  const suite_reader r{path};
  check_keys(path, "suite", root, {"relief_suite", "cases", "about"});
  if (!root.contains("relief_suite") || root["relief_suite"] != 1)
    suite_error(path, "relief_suite", "expected the suite format version 1 (\"relief_suite\": 1)");
  if (!root.contains("cases") || !root["cases"].is_array()) suite_error(path, "suite", "missing 'cases' (an array)");
  if (root["cases"].empty()) suite_error(path, "cases", "the suite has no cases");
  fs::path base = fs::path(path).parent_path();
  std::vector<regress_case> cases;
  for (size_t i = 0; i < root["cases"].size(); ++i) {
    const json& j = root["cases"][i];
    std::string where = "cases[" + std::to_string(i) + "]";
    check_keys(path, where, j, {"name", "scene", "reference", "tiers", "spp", "full_spp", "seed", "render", "patch", "compare",
                                "expect", "measured", "reference_spp", "about"});
    for (const auto& [key, value] : j.items())  // before any is copied, merged into a scene or dumped
      if (json_nests_deeper(value))
        suite_error(path, where + "." + key, "nested deeper than " + std::to_string(max_json_nesting) + " levels");
    regress_case c;
    c.suite = path, c.where = where;
    for (const char* key : {"name", "scene", "reference"})
      if (!j.contains(key)) suite_error(path, where, std::string("missing '") + key + "'");
    c.name = r.text(j["name"], where + ".name");
    // Names are file names in the output and report folders: one path component, each its own.
    if (c.name.empty() || c.name.find_first_of("/\\") != std::string::npos || c.name == "." || c.name == "..")
      suite_error(path, "case '" + c.name + "'.name", "a case name must be a non-empty file name, without '/' (it names the case's files)");
    if (std::any_of(cases.begin(), cases.end(), [&](const regress_case& other) { return other.name == c.name; }))
      suite_error(path, "case '" + c.name + "'.name", "another case already has this name");
    where = "case '" + c.name + "'";  // a name says which case more plainly than an index
    c.scene = (base / r.text(j["scene"], where + ".scene")).lexically_normal().string();
    c.reference = (base / r.text(j["reference"], where + ".reference")).lexically_normal().string();
    if (j.contains("tiers")) c.tiers = r.texts(j["tiers"], where + ".tiers");
    for (const std::string& tier : c.tiers)
      if (tier != "quick" && tier != "full" && tier != "peer") suite_error(path, where + ".tiers", "unknown tier '" + tier + "' (quick|full|peer)");
    if (j.contains("spp")) c.spp = int(r.integer_in(j["spp"], where + ".spp", 1, 1 << 24));
    if (j.contains("full_spp")) c.full_spp = int(r.integer_in(j["full_spp"], where + ".full_spp", 1, 1 << 24));
    if (j.contains("reference_spp")) c.reference_spp = int(r.integer_in(j["reference_spp"], where + ".reference_spp", 1, 1 << 24));
    if (j.contains("seed")) c.seed = uint32_t(r.integer_in(j["seed"], where + ".seed", 0, 0x7fffffff));
    if (j.contains("render")) {
      const std::string at = where + ".render";
      check_keys(path, at, j["render"], {"width", "height", "detail", "subdivision", "dicing_rate", "max_bounces"});
      c.render = j["render"];
      // Kept as integers: 64.0 and 64 are one override (plan_updates compares them, messages show them).
      if (c.render.contains("width")) c.render["width"] = r.integer_in(c.render["width"], at + ".width", 1, max_film_side);
      if (c.render.contains("height")) c.render["height"] = r.integer_in(c.render["height"], at + ".height", 1, max_film_side);
      if (c.render.contains("max_bounces")) c.render["max_bounces"] = r.integer_in(c.render["max_bounces"], at + ".max_bounces", 0, 1024);
      if (c.render.contains("dicing_rate")) {
        const json& v = c.render["dicing_rate"];
        if (!v.is_number() || !(v.get<double>() >= 1e-3 && v.get<double>() <= 1e4))
          suite_error(path, at + ".dicing_rate", "expected a number in [0.001, 10000], not " + suite_reader::shown(v));
      }
      if (c.render.contains("detail") && !(c.render["detail"].is_string() && enum_from_name<detail_mode>(c.render["detail"].get<std::string>())))
        suite_error(path, at + ".detail", "expected " + enum_choices<detail_mode>() + ", not " + suite_reader::shown(c.render["detail"]));
      if (c.render.contains("subdivision") &&
          !(c.render["subdivision"].is_string() && enum_from_name<subdivision_backend>(c.render["subdivision"].get<std::string>())))
        suite_error(path, at + ".subdivision", "expected " + enum_choices<subdivision_backend>() + ", not " + suite_reader::shown(c.render["subdivision"]));
    }
    if (j.contains("patch")) {
      // A merge patch on a scene is an object: any other value would replace the whole scene.
      if (!j["patch"].is_object()) suite_error(path, where + ".patch", "expected an object (a JSON merge patch on the scene), not " + suite_reader::shown(j["patch"]));
      c.patch = j["patch"];
    }
    if (j.contains("expect")) {
      const std::string e = r.text(j["expect"], where + ".expect");
      if (e != "pass" && e != "fail") suite_error(path, where + ".expect", "expected \"pass\" or \"fail\"");
      c.expect_fail = e == "fail";
    }
    if (j.contains("compare")) {
      const json& m = j["compare"];
      const std::string at = where + ".compare";
      check_keys(path, at, m, {"metric", "downsample", "fail", "failpercent", "hardfail", "alpha", "channels", "mean_within"});
      if (m.contains("metric")) c.compare.metric = r.text(m["metric"], at + ".metric");
      if (m.contains("downsample")) c.compare.downsample = int(r.integer_in(m["downsample"], at + ".downsample", 1, 1024));
      if (m.contains("fail")) c.compare.fail = r.non_negative(m["fail"], at + ".fail");
      if (m.contains("failpercent")) c.compare.failpercent = r.non_negative(m["failpercent"], at + ".failpercent");
      if (m.contains("hardfail")) c.compare.hardfail = r.non_negative(m["hardfail"], at + ".hardfail");
      if (m.contains("mean_within")) c.compare.mean_within = r.non_negative(m["mean_within"], at + ".mean_within");
      if (m.contains("alpha")) {
        c.compare.alpha = r.non_negative(m["alpha"], at + ".alpha");
        // A z-test's false-alarm rate: at alpha 0 (or 1e-300) the critical |z| is so large nothing fails.
        if (!(c.compare.alpha >= 1e-12 && c.compare.alpha <= 0.5))
          suite_error(path, at + ".alpha", "expected a false-alarm rate in [1e-12, 0.5], not " + m["alpha"].dump());
      }
      if (m.contains("channels")) c.compare.channels = r.texts(m["channels"], at + ".channels");
    }
    const std::string& metric = c.compare.metric;
    if (metric != "rmse" && metric != "relmse" && metric != "flip" && metric != "idiff" && metric != "ztest")
      suite_error(path, where + ".compare.metric", "unknown metric '" + metric + "' (rmse|relmse|flip|idiff|ztest)");
    if (metric != "ztest" && c.compare.fail < 0) suite_error(path, where + ".compare", "needs a 'fail' threshold");
    if (metric == "idiff" && c.compare.failpercent < 0) suite_error(path, where + ".compare", "idiff needs 'failpercent'");
    cases.push_back(c);
  }
  return cases;
}

// An error in a case's patch is the suite's, exit 2 before any case renders (the scene file is not
// to blame, and the other cases' verdicts would say nothing about it).
struct suite_fault : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The case's scene with its patch merged in, read but not prepared (no MIP maps made). An error the
// scene as written does not have is the patch's: it names the suite and the case's patch.
scene_data read_patched_scene(const regress_case& c) {
  const std::string text = read_file(c.scene);
  json j;
  try {
    j = parse_relief_json(text, c.scene);
  } catch (const json::exception&) {
    parse_scene_json(text, c.scene);  // says where, as a scene error
    throw;
  }
  for (const auto& [key, value] : j.items())  // dumped below, by recursion
    if (json_nests_deeper(value)) throw scene_error(c.scene, key, "nested deeper than " + std::to_string(max_json_nesting) + " levels");
  j.merge_patch(c.patch);
  try {
    return parse_scene_json(j.dump(), c.scene);
  } catch (const scene_error& e) {
    parse_scene_json(text, c.scene);  // the scene's own error, when it has one, is reported as such
    throw suite_fault(c.suite + ": " + c.where + ".patch: the patched scene is invalid: " + e.what());
  }
}

scene_data load_case_scene(const regress_case& c) {
  scene_data s;
  if (c.patch.is_null()) {
    s = load_scene(c.scene);
  } else {
    s = read_patched_scene(c);
    prepare_textures(s);
  }
  const json& r = c.render;
  if (r.contains("width")) s.film.width = r["width"].get<int>();
  if (r.contains("height")) s.film.height = r["height"].get<int>();
  if (r.contains("detail")) s.render.detail = *enum_from_name<detail_mode>(r["detail"].get<std::string>());
  if (r.contains("subdivision")) s.render.subdivision = *enum_from_name<subdivision_backend>(r["subdivision"].get<std::string>());
  if (r.contains("dicing_rate")) s.render.dicing_rate = r["dicing_rate"].get<float>();
  if (r.contains("max_bounces")) s.render.max_bounces = r["max_bounces"].get<int>();
  return s;
}

struct prepared_case {
  scene_data scene;
  std::unique_ptr<render_scene> rs;
};

std::unique_ptr<prepared_case> prepare_case(const regress_case& c) {
  auto p = std::make_unique<prepared_case>();
  p->scene = load_case_scene(c);
  p->rs = prepare_render_scene(p->scene, p->scene.film.width, p->scene.film.height, scene_prepare_options(p->scene));
  return p;
}

film render_prepared(const prepared_case& p, int spp, uint32_t seed, int threads) {
  render_options ro;
  ro.spp = spp;
  ro.seed = seed;
  ro.sampler = p.scene.render.sampler;
  ro.max_bounces = p.scene.render.max_bounces;
  ro.threads = threads;
  ro.quiet = true;
  ro.texture_filtering = p.scene.render.texture_filter;
  ro.bump_shadowing = p.scene.render.bump_shadowing;
  ro.terminator_offset = p.scene.render.terminator_offset;
  render_stats stats;
  return render_image(*p.rs, ro, stats);
}

film render_case(const regress_case& c, int spp, uint32_t seed, int threads) {
  return render_prepared(*prepare_case(c), spp, seed, threads);
}

std::string today() {
  std::time_t now = std::time(nullptr);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d", std::gmtime(&now));
  return text;
}

film_metadata provenance(const regress_case& c, int spp, const std::string& seeds) {
  // Absolute first: a suite named without a folder (`regress upd.json`) has references whose parent is
  // "", and the path relative to "" is empty.
  const fs::path scene = fs::relative(fs::absolute(c.scene), fs::absolute(c.reference).parent_path());
  return {{"version", RELIEF_VERSION}, {"case", c.name}, {"scene", scene.string()},
          {"spp", std::to_string(spp)}, {"seeds", seeds}, {"date", today()}};
}

struct rgb_image {
  int width = 0, height = 0;
  std::vector<glm::vec3> rgb, variance;
  int spp_each = 0, seeds = 0;
};

rgb_image read_rgb(const std::string& path, bool with_variance) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) throw std::runtime_error(path + ": cannot read: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  rgb_image out;
  out.width = spec.width, out.height = spec.height;
  std::vector<float> all(size_t(spec.width) * spec.height * spec.nchannels);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, all.data())) throw std::runtime_error(path + ": " + in->geterror());
  auto index = [&](const char* name) {
    int i = spec.channelindex(name);
    if (i < 0) throw std::runtime_error(path + ": no channel " + name + (with_variance ? " (remake it with --update: z-test references hold var.R/G/B)" : ""));
    return i;
  };
  int r = index("R"), g = index("G"), b = index("B");
  out.rgb.resize(size_t(spec.width) * spec.height);
  for (size_t p = 0; p < out.rgb.size(); ++p) out.rgb[p] = {all[p * spec.nchannels + r], all[p * spec.nchannels + g], all[p * spec.nchannels + b]};
  if (with_variance) {
    int vr = index("var.R"), vg = index("var.G"), vb = index("var.B");
    out.variance.resize(out.rgb.size());
    for (size_t p = 0; p < out.rgb.size(); ++p)
      out.variance[p] = {all[p * spec.nchannels + vr], all[p * spec.nchannels + vg], all[p * spec.nchannels + vb]};
    out.spp_each = std::atoi(spec.get_string_attribute("relief:spp_each").c_str());
    out.seeds = std::atoi(spec.get_string_attribute("relief:seed_count").c_str());
    if (out.spp_each <= 0 || out.seeds <= 1) throw std::runtime_error(path + ": missing relief:spp_each / relief:seed_count");
  }
  return out;
}

// The reference of a z-test case: the mean and the per-pixel variance of many renders AT THE CASE'S
// spp (reference_spp / spp seeds, at least 16): texture filtering narrows with spp (the ray cones),
// so a reference made at another spp would differ by more than noise.
void write_ztest_reference(const regress_case& c, int threads) {
  const int spp_each = c.spp, k = std::max(16, c.reference_spp / c.spp);
  auto prepared = prepare_case(c);
  std::vector<glm::dvec3> sum, squares;
  film first;
  for (int i = 0; i < k; ++i) {
    film f = render_prepared(*prepared, spp_each, c.reference_seed + uint32_t(i), threads);
    if (i == 0) sum.assign(f.color.size(), glm::dvec3(0)), squares = sum, first = f;
    for (size_t p = 0; p < f.color.size(); ++p) sum[p] += glm::dvec3(f.color[p]), squares[p] += glm::dvec3(f.color[p]) * glm::dvec3(f.color[p]);
  }
  OIIO::ImageSpec spec(first.width, first.height, 6, OIIO::TypeDesc::FLOAT);
  spec.channelnames = {"R", "G", "B", "var.R", "var.G", "var.B"};
  spec.attribute("compression", "zip");
  for (const auto& [key, value] : provenance(c, spp_each * k, std::to_string(c.reference_seed) + ".." + std::to_string(c.reference_seed + uint32_t(k) - 1)))
    spec.attribute("relief:" + key, value);
  spec.attribute("relief:spp_each", std::to_string(spp_each));
  spec.attribute("relief:seed_count", std::to_string(k));
  std::vector<float> pixels(sum.size() * 6);
  for (size_t p = 0; p < sum.size(); ++p) {
    glm::dvec3 mean = sum[p] / double(k), var = glm::max((squares[p] - double(k) * mean * mean) / double(k - 1), glm::dvec3(0));
    for (int ch = 0; ch < 3; ++ch) pixels[6 * p + ch] = float(mean[ch]), pixels[6 * p + 3 + ch] = float(var[ch]);
  }
  write_image_file(c.reference, spec, pixels.data(), OIIO::TypeDesc::FLOAT);
}

struct ztest_result {
  double worst = 0, critical = 0;
  size_t over = 0, tests = 0;
};

// Block means of the test against the reference's, each divided by its standard deviation: the
// test's (the per-seed variance scaled to the test's spp) and the reference mean's (divided by the
// number of seeds). Pixels are independent, so a block mean's variance is the sum of its pixels' / B^4.
ztest_result ztest(const film& test, int test_spp, const rgb_image& ref, int block, double alpha) {
  ztest_result z;
  const int bw = ref.width / block, bh = ref.height / block;
  z.tests = size_t(bw) * bh * 3;
  z.critical = bonferroni_critical_z(alpha, double(z.tests));
  const double n = double(block) * block;
  for (int by = 0; by < bh; ++by)
    for (int bx = 0; bx < bw; ++bx) {
      glm::dvec3 t(0), m(0), v(0);
      for (int y = by * block; y < (by + 1) * block; ++y)
        for (int x = bx * block; x < (bx + 1) * block; ++x) {
          size_t p = size_t(y) * ref.width + x;
          t += glm::dvec3(test.color[p]), m += glm::dvec3(ref.rgb[p]), v += glm::dvec3(ref.variance[p]);
        }
      t /= n, m /= n, v /= n * n;
      for (int ch = 0; ch < 3; ++ch) {
        double variance = v[ch] * (double(ref.spp_each) / test_spp + 1.0 / ref.seeds);
        double scale = 1e-6 * std::max(1.0, std::abs(m[ch]));  // float rounding where the image is noise-free
        double score = std::abs(t[ch] - m[ch]) / std::sqrt(variance + scale * scale);
        z.worst = std::max(z.worst, score);
        z.over += score > z.critical;
      }
    }
  return z;
}

struct case_result {
  std::string name, metric, details;
  double value = 0, threshold = 0, flip = 0, seconds = 0;
  bool compared_ok = false, passed = false, expect_fail = false;
  // The checks besides the metric's threshold that failed (the image mean, a pixel over hardfail,
  // NaN or Inf), said on the case's line: its value can be under the threshold and the case still fail.
  std::string failed_checks;
  bool metric_ok = true;  // the value within the threshold
  std::string test_exr, reference;
};

void write_png_rgb(const std::vector<glm::vec3>& rgb, int w, int h, const std::string& path) {
  film f(w, h);
  f.color = rgb;
  write_png_preview(f, path);
}

void write_flip_png(const std::vector<float>& flip, int w, int h, const std::string& path) {
  // write_png_preview encodes sRGB: hand it the linear values of the false colours.
  std::vector<glm::vec3> rgb(flip.size());
  for (size_t i = 0; i < flip.size(); ++i) {
    glm::vec3 srgb = flip_false_colour(flip[i]);
    rgb[i] = {srgb_to_linear(srgb.x), srgb_to_linear(srgb.y), srgb_to_linear(srgb.z)};
  }
  write_png_rgb(rgb, w, h, path);
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (char c : s) out += c == '<' ? "&lt;" : c == '>' ? "&gt;" : c == '&' ? "&amp;" : std::string(1, c);
  return out;
}

void write_report(const std::string& dir, const std::string& suite, const std::string& tier, std::vector<case_result> results) {
  std::stable_sort(results.begin(), results.end(), [](const case_result& a, const case_result& b) { return !a.passed && b.passed; });
  size_t failed = std::count_if(results.begin(), results.end(), [](const case_result& r) { return !r.passed; });
  std::ostringstream h;
  h << "<!doctype html><html><head><meta charset=\"utf-8\"><title>relief regress: " << html_escape(fs::path(suite).filename().string())
    << "</title><style>body{font-family:sans-serif;background:#1b1b1f;color:#ddd;margin:24px}"
       "table{border-collapse:collapse}td,th{padding:4px 10px;border-bottom:1px solid #333;text-align:left}"
       ".fail{color:#ff6b6b;font-weight:bold}.pass{color:#7bd88f}.case{margin:28px 0}"
       ".swap{position:relative;display:inline-block}.swap img.new{position:absolute;left:0;top:0;opacity:0}"
       ".swap:hover img.new{opacity:1}img{image-rendering:pixelated;max-width:420px}figure{display:inline-block;margin:0 12px 0 0}"
       "figcaption{font-size:12px;color:#aaa}</style></head><body>\n";
  h << "<h1>relief regress</h1><p>" << html_escape(suite) << ", tier " << tier << ": " << results.size() - failed << " passed, "
    << failed << " failed. Failures first. Hover over the reference to see the new render in its place.</p>\n";
  h << "<table><tr><th>case</th><th>verdict</th><th>metric</th><th>value</th><th>threshold</th><th>mean FLIP</th><th>time</th></tr>\n";
  for (const case_result& r : results)
    h << "<tr><td><a href=\"#" << html_escape(r.name) << "\" style=\"color:#9cf\">" << html_escape(r.name) << "</a></td><td class=\""
      << (r.passed ? "pass\">PASS" : "fail\">FAIL") << (r.expect_fail ? " (mutation)" : "") << "</td><td>" << r.metric << "</td><td>"
      << r.value << "</td><td>" << r.threshold << "</td><td>" << r.flip << "</td><td>" << r.seconds << " s</td></tr>\n";
  h << "</table>\n";
  for (const case_result& r : results) {
    h << "<div class=\"case\" id=\"" << html_escape(r.name) << "\"><h2>" << html_escape(r.name) << " <span class=\""
      << (r.passed ? "pass\">PASS" : "fail\">FAIL") << "</span></h2><p>" << html_escape(r.details) << "</p>";
    h << "<figure><div class=\"swap\"><img src=\"" << html_escape(r.name) << ".ref.png\"><img class=\"new\" src=\""
      << html_escape(r.name) << ".new.png\"></div><figcaption>reference (hover: new)</figcaption></figure>";
    h << "<figure><img src=\"" << html_escape(r.name) << ".new.png\"><figcaption>new</figcaption></figure>";
    h << "<figure><img src=\"" << html_escape(r.name) << ".flip.png\"><figcaption>HDR-FLIP, mean " << r.flip << "</figcaption></figure></div>\n";
  }
  h << "</body></html>\n";
  std::string text = h.str();
  write_text_file((fs::path(dir) / "index.html").string(), text);
}

// A file compare_case wrote for case `name`: its "relief:case" names it, and it has a test render's
// "relief:seed" (a reference has "relief:seeds").
bool is_test_render_of(const std::string& path, const std::string& name) {
  auto input = OIIO::ImageInput::open(path);
  if (!input) {
    OIIO::geterror();
    return false;
  }
  const OIIO::ImageSpec& spec = input->spec();
  return spec.get_string_attribute("relief:case") == name && !spec.get_string_attribute("relief:seed").empty() &&
         spec.get_string_attribute("relief:seeds").empty();
}

case_result compare_case(const regress_case& c, const film& f, int spp, const std::string& out_dir) {
    case_result r;
    r.name = c.name;
    r.expect_fail = c.expect_fail;
    r.metric = c.compare.metric;
    r.reference = c.reference;
    r.test_exr = (fs::path(out_dir) / (c.name + ".exr")).string();
    write_exr(f, r.test_exr, {{"version", RELIEF_VERSION}, {"case", c.name}, {"spp", std::to_string(spp)}, {"seed", std::to_string(c.seed)}});
    std::ostringstream details;
    details.precision(4);
    if (c.compare.metric == "ztest") {
      rgb_image ref = read_rgb(c.reference, true);
      if (ref.width != f.width || ref.height != f.height) throw std::runtime_error(c.reference + ": resolution differs from the render");
      if (ref.spp_each != spp) throw std::runtime_error(c.reference + ": made at " + std::to_string(ref.spp_each) + " spp per seed, the case renders " + std::to_string(spp) + " (remake it with --update)");
      ztest_result z = ztest(f, spp, ref, c.compare.downsample, c.compare.alpha);
      r.value = z.worst, r.threshold = z.critical, r.compared_ok = z.over == 0;
      details << "z-test of " << z.tests << " block means (" << c.compare.downsample << "x" << c.compare.downsample
              << " blocks, 3 channels) at alpha " << c.compare.alpha << ", Bonferroni: critical |z| " << z.critical << ", worst " << z.worst
              << ", " << z.over << " over; reference: " << ref.seeds << " seeds x " << ref.spp_each << " spp";
    } else {
      diff_options d;
      d.channels = c.compare.channels;
      d.downsample = c.compare.downsample;
      d.fail = c.compare.fail;
      d.hardfail = c.compare.hardfail;
      if (c.compare.metric == "idiff") {
        d.metric = diff_metric::rmse;
        d.failpercent = c.compare.failpercent;
      } else {
        d.metric = parse_diff_metric(c.compare.metric);
      }
      diff_result dr = diff_images(r.test_exr, c.reference, d);
      r.value = c.compare.metric == "idiff" ? dr.percent_over_fail : dr.metric_value;
      r.threshold = c.compare.metric == "idiff" ? c.compare.failpercent : c.compare.fail;
      r.compared_ok = dr.verdict != diff_verdict::fail;
      r.metric_ok = !(r.value > r.threshold);
      details << c.compare.metric << " on ";
      for (const std::string& ch : c.compare.channels) details << ch << " ";
      details << "after " << c.compare.downsample << "x" << c.compare.downsample << " blocks: rmse " << dr.rmse << ", relmse " << dr.relmse;
      std::vector<std::string> failed;  // the secondary checks that failed, for the case's line
      auto said = [](auto&&... parts) {
        std::ostringstream o;
        o.precision(4);
        (o << ... << parts);
        return o.str();
      };
      if (c.compare.mean_within >= 0) {
        double off = std::abs(dr.mean_a - dr.mean_b) / std::max(std::abs(dr.mean_b), 1e-12);
        details << "; image mean " << dr.mean_a << " vs " << dr.mean_b << " (" << 100 * off << "%, allowed " << 100 * c.compare.mean_within << "%)";
        if (off > c.compare.mean_within) {
          r.compared_ok = false;
          failed.push_back(said("image mean ", dr.mean_a, " vs ", dr.mean_b, " (", 100 * off, "% off, allowed ", 100 * c.compare.mean_within, "%)"));
        }
      }
      if (c.compare.hardfail >= 0 && dr.max_pixel_error > c.compare.hardfail)
        failed.push_back(said("a pixel differs by ", dr.max_pixel_error, ", over hardfail ", c.compare.hardfail));
      if (dr.nonfinite_a > 0) failed.push_back(said(dr.nonfinite_a, " NaN or Inf values in the render"));
      if (dr.nonfinite_b > 0) failed.push_back(said(dr.nonfinite_b, " NaN or Inf values in the reference"));
      for (const std::string& f : failed) r.failed_checks += (r.failed_checks.empty() ? "" : "; ") + f;
      if (c.compare.metric == "idiff")
        details << "; " << dr.percent_over_fail << "% of pixels over " << c.compare.fail << " (allowed " << c.compare.failpercent
                << "%), largest " << dr.max_pixel_error << (c.compare.hardfail >= 0 ? " (hard fail " + std::to_string(c.compare.hardfail) + ")" : "");
      if (!r.failed_checks.empty()) details << "; failed on " << r.failed_checks;
    }
    r.details = details.str();
    return r;
}

}  // namespace

double bonferroni_critical_z(double alpha, double tests) {
  double p = alpha / std::max(tests, 1.0);
  double lo = 0, hi = 40;
  for (int i = 0; i < 200; ++i) {
    double mid = 0.5 * (lo + hi);
    (std::erfc(mid / std::sqrt(2.0)) > p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// --filter, a POSIX extended regular expression matched by glibc: std::regex backtracks, so
// '(.*)*@' ran for minutes on the project's suite and 'a*c' on a 40000-letter name overflowed the stack.
class name_filter {
 public:
  explicit name_filter(const std::string& pattern) : any_(pattern.empty()) {
    if (any_) return;
    if (int error = regcomp(&regex_, pattern.c_str(), REG_EXTENDED | REG_NOSUB)) {
      char why[256];
      regerror(error, &regex_, why, sizeof why);
      throw std::runtime_error("--filter " + pattern + ": " + why);
    }
  }
  ~name_filter() {
    if (!any_) regfree(&regex_);
  }
  name_filter(const name_filter&) = delete;
  name_filter& operator=(const name_filter&) = delete;
  bool matches(const std::string& name) const { return any_ || regexec(&regex_, name.c_str(), 0, nullptr, 0) == 0; }

 private:
  bool any_;
  regex_t regex_{};
};

// --output and --report name folders: one that is a file stopped the run with filesystem_error's text.
void make_folder(const std::string& folder, const std::string& what) {
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (fs::is_directory(folder)) return;
  throw std::runtime_error(folder + ": " + what + " must be a folder, and " +
                           (fs::exists(folder) ? std::string("this is a file") : "it cannot be made (" + ec.message() + ")"));
}

// --update's plan. Several cases may compare against one reference file: its other channels, another
// metric, a render override (subdiv_creases_embree against the OpenSubdiv render), a patch, a
// mutation. Rendering it once per case let the last one win (a patched render became the plain
// case's reference, and the mutation was no longer caught). Each file is rendered once, from the case
// that defines it: one without a patch, not a mutation, with no render override that the file's other
// cases without a patch lack. Cases that define one file must make it the same way.
struct reference_update {
  std::string reference;
  const regress_case* source = nullptr;    // the case it is rendered from
  std::vector<const regress_case*> users;  // every case of the suite that compares against it
};

// A mutation, or a case with a patch, compares against a file some other case defines.
bool can_define(const regress_case& c) { return !c.expect_fail && (c.patch.is_null() || c.patch.empty()); }

std::string quoted_names(const std::vector<const regress_case*>& cases) {
  std::string out;
  for (const regress_case* c : cases) out += (out.empty() ? "'" : ", '") + c->name + "'";
  return out;
}

// What makes a reference besides the render overrides: "" when two cases make it alike.
std::string how_they_differ(const regress_case& a, const regress_case& b) {
  std::vector<std::string> differ;
  if (a.scene != b.scene) differ.push_back("scene " + a.scene + " vs " + b.scene);
  const bool za = a.compare.metric == "ztest", zb = b.compare.metric == "ztest";
  if (za != zb)
    differ.push_back(std::string(za ? "a z-test reference (mean and variance over seeds)" : "one render") + " vs " +
                     (zb ? "a z-test reference (mean and variance over seeds)" : "one render"));
  else if (za && a.spp != b.spp)  // a z-test reference is made at its case's spp
    differ.push_back("z-test spp " + std::to_string(a.spp) + " vs " + std::to_string(b.spp));
  if (a.reference_spp != b.reference_spp) differ.push_back("reference_spp " + std::to_string(a.reference_spp) + " vs " + std::to_string(b.reference_spp));
  if (a.reference_seed != b.reference_seed)
    differ.push_back("reference seed " + std::to_string(a.reference_seed) + " vs " + std::to_string(b.reference_seed));
  std::string out;
  for (const std::string& d : differ) out += (out.empty() ? "" : ", ") + d;
  return out;
}

// The references the selected cases compare against, in the suite's order, each with the case it is
// made from. Throws (exit 2, before anything renders) where no case, or no one way, defines a file.
std::vector<reference_update> plan_updates(const std::vector<regress_case>& cases, const std::vector<const regress_case*>& selected,
                                           const std::string& suite) {
  std::vector<reference_update> plan;
  for (const regress_case* c : selected) {
    if (std::any_of(plan.begin(), plan.end(), [&](const reference_update& u) { return u.reference == c->reference; })) continue;
    reference_update u;
    u.reference = c->reference;
    for (const regress_case& other : cases)  // the whole suite: a filter selects cases, not how a file is made
      if (other.reference == u.reference) u.users.push_back(&other);
    const std::string what = suite + ": --update: " + u.reference + ": ";
    std::vector<const regress_case*> plain;
    for (const regress_case* user : u.users)
      if (can_define(*user)) plain.push_back(user);
    if (plain.empty())
      throw std::runtime_error(what + "no case defines this reference: only cases with a patch or mutations compare against it (" +
                               quoted_names(u.users) + "); add a case without a patch that renders it");
    // The render overrides every unpatched case shares are the file's own; a case with more compares
    // against it (subdiv_creases_embree) and does not define it.
    json shared = plain.front()->render;
    for (const regress_case* p : plain)
      for (auto it = shared.begin(); it != shared.end();)
        it = p->render.contains(it.key()) && p->render.at(it.key()) == it.value() ? std::next(it) : shared.erase(it);
    std::vector<const regress_case*> defining;
    for (const regress_case* p : plain)
      if (p->render == shared) defining.push_back(p);
    if (defining.empty()) {
      std::string overrides;
      for (const regress_case* p : plain) overrides += (overrides.empty() ? "'" : ", '") + p->name + "' " + p->render.dump();
      throw std::runtime_error(what + "no case defines this reference: its cases without a patch render it differently (" + overrides +
                               "), each with an override the others lack; give them references of their own");
    }
    for (const regress_case* d : defining) {
      const std::string differ = how_they_differ(*defining.front(), *d);
      if (!differ.empty())
        throw std::runtime_error(what + "cases '" + defining.front()->name + "' and '" + d->name +
                                 "' both define this reference but would make it differently (" + differ +
                                 "); make them agree, or give one a reference of its own");
    }
    u.source = defining.front();
    plan.push_back(u);
  }
  return plan;
}

// References another renderer made (reference_images/peer/: Blender Cycles, Mitsuba 3) are what their
// cases test against; a Relief render in their place would make those cases compare Relief with
// itself. A file without Relief's provenance, or one a peer-tier case uses, is never replaced.
void check_relief_made(const reference_update& u, const std::string& suite) {
  const std::string what = suite + ": --update: " + u.reference + ": ";
  if (fs::exists(u.reference)) {
    auto input = OIIO::ImageInput::open(u.reference);
    if (!input) {
      const std::string why = OIIO::geterror();
      throw std::runtime_error(what + "cannot be read to tell which renderer made it (" + why + "); remove it to have --update make it anew");
    }
    if (input->spec().get_string_attribute("relief:version").empty())
      throw std::runtime_error(what + "not made by Relief (its metadata has no relief:version): another renderer's reference, "
                                      "which --update does not replace");
  }
  for (const regress_case* c : u.users)  // a peer reference that is missing is not Relief's to make either
    if (std::find(c->tiers.begin(), c->tiers.end(), "peer") != c->tiers.end())
      throw std::runtime_error(what + "the reference of case '" + c->name +
                               "', of tier peer (a comparison against another renderer): --update does not make or replace it");
}

// Renders one reference from the case that defines it and records how (provenance).
void update_reference(const reference_update& u, int threads, bool quiet) {
  const regress_case& c = *u.source;
  auto start = std::chrono::steady_clock::now();
  try {
    if (c.compare.metric == "ztest") {
      write_ztest_reference(c, threads);
    } else {
      film f = render_case(c, c.reference_spp, c.reference_seed, threads);
      write_exr(f, c.reference, provenance(c, c.reference_spp, std::to_string(c.reference_seed)));
    }
  } catch (const std::bad_alloc&) {
    throw;  // main's message says what to lower
  } catch (const suite_fault&) {
    throw;
  } catch (const std::exception& e) {
    throw std::runtime_error("case '" + c.name + "': " + e.what());  // no verdict to give: the error stops the run
  }
  if (quiet) return;
  std::vector<const regress_case*> others;
  for (const regress_case* user : u.users)
    if (user != u.source) others.push_back(user);
  const std::string shared = others.empty() ? "" : "; also the reference of " + quoted_names(others);
  std::printf("updated %-36s %s (%.1f s%s)\n", c.name.c_str(), c.reference.c_str(),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), shared.c_str());
  std::fflush(stdout);
}

int run_regress(const regress_options& options) {
  std::vector<regress_case> cases = read_suite(options.suite);
  const name_filter filter(options.filter);
  const bool temporary_output = options.output_dir.empty() && options.report_dir.empty();
  std::string out_dir = !options.output_dir.empty() ? options.output_dir
                        : !options.report_dir.empty() ? options.report_dir
                                                      : (fs::temp_directory_path() / ("relief-regress-" + std::to_string(getpid()))).string();
  make_folder(out_dir, !options.output_dir.empty() ? "--output" : !options.report_dir.empty() ? "--report" : "the test renders' folder");
  // Test renders nobody asked to keep go when the run ends, however it ends.
  struct remove_on_exit {
    std::string path;
    ~remove_on_exit() {
      std::error_code ignored;
      if (!path.empty()) fs::remove_all(path, ignored);
    }
  } cleanup{temporary_output ? out_dir : std::string()};
  if (!options.report_dir.empty()) make_folder(options.report_dir, "--report");
  std::vector<case_result> results;
  auto run_case = [&](const regress_case& c) {
    auto start = std::chrono::steady_clock::now();
    // z-test references are made at the case's spp (see write_ztest_reference): every tier uses it.
    int spp = options.tier == "full" && c.compare.metric != "ztest" ? (c.full_spp > 0 ? c.full_spp : 4 * c.spp) : c.spp;
    if (options.measure > 0) {
      std::vector<double> values;
      for (int seed = 1; seed <= options.measure; ++seed) {
        regress_case reseeded = c;
        reseeded.seed = uint32_t(seed);
        film f = render_case(reseeded, spp, reseeded.seed, options.threads);
        case_result r = compare_case(reseeded, f, spp, out_dir);
        values.push_back(r.value);
      }
      auto [lo, hi] = std::minmax_element(values.begin(), values.end());
      std::printf("%-40s %-6s seeds 1..%d at %d spp: %.5g .. %.5g -> 1.5 x largest = %.5g\n", c.name.c_str(), c.compare.metric.c_str(),
                  options.measure, spp, *lo, *hi, 1.5 * *hi);
      std::fflush(stdout);
      return;
    }
    film f = render_case(c, spp, c.seed, options.threads);
    case_result r = compare_case(c, f, spp, out_dir);
    // Every case's mean FLIP, and the pictures for the report.
    rgb_image ref_rgb = read_rgb(c.reference, false);
    std::vector<float> flip = ref_rgb.width == f.width && ref_rgb.height == f.height ? hdr_flip(ref_rgb.rgb, f.color, f.width, f.height)
                                                                                      : std::vector<float>();
    double flip_sum = 0;
    for (float v : flip) flip_sum += v;
    r.flip = flip.empty() ? 0 : flip_sum / double(flip.size());
    r.passed = c.expect_fail ? !r.compared_ok : r.compared_ok;
    if (c.expect_fail) r.details += r.compared_ok ? "; this mutation was NOT caught" : "; the mutation is caught, as it must be";
    if (!options.report_dir.empty()) {
      write_png_preview(f, (fs::path(options.report_dir) / (c.name + ".new.png")).string());
      write_png_rgb(ref_rgb.rgb, ref_rgb.width, ref_rgb.height, (fs::path(options.report_dir) / (c.name + ".ref.png")).string());
      if (!flip.empty()) write_flip_png(flip, f.width, f.height, (fs::path(options.report_dir) / (c.name + ".flip.png")).string());
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    // A check besides the threshold that failed is said on the line: "0.028868  1  FAIL" did not say why.
    const std::string why = r.failed_checks.empty() ? "" : (r.metric_ok ? "  failed on " : "  also failed on ") + r.failed_checks;
    if (!options.quiet || !r.passed)  // --quiet: "no output but errors", and a failing case is one
      std::printf("%-40s %-6s %11.5g %11.5g  %s%s  FLIP %.4f  %.1f s%s\n", c.name.c_str(), r.metric.c_str(), r.value, r.threshold,
                  r.passed ? "PASS" : "FAIL", c.expect_fail ? " (mutation, must fail)" : "", r.flip, r.seconds, why.c_str());
    std::fflush(stdout);
    results.push_back(r);
  };
  auto chosen = [&](const regress_case& c) {
    return filter.matches(c.name) && std::find(c.tiers.begin(), c.tiers.end(), options.tier) != c.tiers.end();
  };
  std::vector<const regress_case*> selected;
  for (const regress_case& c : cases)
    if (chosen(c)) selected.push_back(&c);
  if (selected.empty())
    throw std::runtime_error(options.suite + ": no case " + (options.filter.empty() ? "" : "matches '" + options.filter + "' ") + "in tier " + options.tier);
  // --update writes references, each once, from the case that defines it (plan_updates); a file
  // another renderer made is not Relief's to replace; their folders are checked before any renders.
  std::vector<reference_update> updates;
  if (options.update) {
    const std::string& suite_file = cases.front().suite;  // the file, where options.suite names its folder
    updates = plan_updates(cases, selected, suite_file);
    for (const reference_update& u : updates) check_relief_made(u, suite_file);
    for (const reference_update& u : updates) check_output_path(u.reference);
  }
  // A test render or report picture written over a reference, a scene or the suite replaced it, and
  // the case then passed against itself (`--output .` beside ref.exr). --measure writes them too.
  if (!options.update && !options.report_dir.empty())
    check_not_the_same_file((fs::path(options.report_dir) / "index.html").string(), options.suite,
                            "would replace the suite file; give --report a folder of its own");
  if (!options.update)
    for (const regress_case* selected_case : selected) {
      const regress_case& c = *selected_case;
      const std::string test_exr = (fs::path(out_dir) / (c.name + ".exr")).string();
      std::vector<std::string> outputs = {test_exr};
      if (!options.report_dir.empty())
        for (const char* picture : {".new.png", ".ref.png", ".flip.png"})
          outputs.push_back((fs::path(options.report_dir) / (c.name + picture)).string());
      for (const std::string& output : outputs) {
        check_not_the_same_file(output, options.suite, "would replace the suite file; give --output or --report a folder of its own");
        for (const regress_case& other : cases)
          for (const std::string& input : {other.reference, other.scene})
            check_not_the_same_file(output, input,
                                    std::string("would replace the ") + (input == other.scene ? "scene" : "reference") +
                                        " of case '" + other.name + "'; give --output or --report a folder of its own");
      }
      // Any other file of that name (a scene's texture beside it) is no earlier test render to replace.
      if (fs::exists(test_exr) && !is_test_render_of(test_exr, c.name))
        throw std::runtime_error(test_exr + ": exists and is not a test render of case '" + c.name +
                                 "' (a scene's own file?); give --output or --report a folder of its own");
    }
  // A patch that breaks its scene is the suite's error, found before any case renders.
  for (const regress_case* c : selected) {
    if (c->patch.is_null()) continue;
    try {
      read_patched_scene(*c);
    } catch (const scene_error&) {
      // the scene's own error (a suite_fault is not one): the case fails alone when it runs
    }
  }
  if (options.update) {
    for (const reference_update& u : updates) update_reference(u, options.threads, options.quiet);
    return 0;
  }
  for (const regress_case* selected_case : selected) {
    const regress_case& c = *selected_case;
    // A case that cannot run (its scene or reference is missing or broken) fails alone, named; the
    // suite goes on. With --measure there is no verdict to give: the error stops the run.
    try {
      run_case(c);
    } catch (const std::bad_alloc&) {
      throw;  // main's message says what to lower
    } catch (const suite_fault&) {
      throw;
    } catch (const std::exception& e) {
      if (options.measure > 0) throw std::runtime_error("case '" + c.name + "': " + e.what());
      case_result r;
      r.name = c.name, r.metric = c.compare.metric, r.expect_fail = c.expect_fail;
      r.details = std::string("the case could not run: ") + e.what();
      std::printf("%-40s %-6s ERROR  %s\n", c.name.c_str(), r.metric.c_str(), e.what());  // even with --quiet
      std::fflush(stdout);
      results.push_back(r);
    }
  }
  if (options.measure > 0) return 0;
  size_t failed = std::count_if(results.begin(), results.end(), [](const case_result& r) { return !r.passed; });
  if (!options.quiet) std::printf("%zu cases: %zu passed, %zu failed\n", results.size(), results.size() - failed, failed);
  if (!options.report_dir.empty()) {
    write_report(options.report_dir, options.suite, options.tier, results);
    if (!options.quiet) std::printf("report: %s\n", (fs::path(options.report_dir) / "index.html").string().c_str());
  }
  return failed ? 1 : 0;
}

}  // namespace relief
