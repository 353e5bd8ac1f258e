#include "scene_loader.h"

#include "animation.h"

#include "gltf_loader.h"
#include "log.h"
#include "obj_loader.h"
#include "parametric.h"
#include "read_file.h"
#include "scene_error.h"
#include "texture_loader.h"

#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

namespace relief {

using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

// Limits past which a value is an error rather than a long wait (see README, "Limits").
constexpr int max_subdivision_level = 12;

std::string lowercase_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

// Reads typed values out of the JSON tree; every failure names the file and the JSON path.
struct json_reader {
  std::string file;
  fs::path directory;
  std::string context = {};  // where the values come from, when not the scene as written: an animation key

  std::string where(const std::string& path) const {
    return context.empty() ? path : context + (path.empty() ? "" : ": " + path);
  }
  [[noreturn]] void fail(const std::string& path, const std::string& problem) const {
    throw scene_error(file, where(path), problem);
  }
  // Said once for a path and problem, in whichever context (animation key or frame) came first.
  void warn(const std::string& path, const std::string& problem) const {
    log_warning(file + ": " + where(path) + ": " + problem, file + ": " + path + ": " + problem);
  }

  static std::string key_path(const std::string& parent, const std::string& key) {
    return parent.empty() ? key : parent + "." + key;
  }
  static std::string index_path(const std::string& parent, size_t i) {
    return parent + "[" + std::to_string(i) + "]";
  }

  void expect_object(const json& j, const std::string& path) const {
    if (!j.is_object()) fail(path, "expected an object");
  }

  // Unknown keys are errors, so that typos never pass silently.
  void check_keys(const json& j, const std::string& path, std::initializer_list<const char*> allowed) const {
    expect_object(j, path);
    for (const auto& item : j.items()) {
      bool known = false;
      for (const char* key : allowed) known = known || item.key() == key;
      if (!known) fail(key_path(path, item.key()), "unknown key");
    }
  }

  double number(const json& j, const std::string& path) const {
    if (!j.is_number()) fail(path, "expected a number");
    double v = j.get<double>();
    if (!std::isfinite(v)) fail(path, "expected a finite number");
    if (!fits_float(v)) fail(path, "value " + j.dump() + " does not fit a 32-bit float");
    return v;
  }
  float number_in(const json& j, const std::string& path, double lo, double hi) const {
    double v = number(j, path);
    if (v < lo || v > hi) fail(path, "value " + j.dump() + " is outside [" + json(lo).dump() + ", " + json(hi).dump() + "]");
    return float(v);
  }
  // An integer in [lo, hi], which may be past an int's range (render.max_triangles: 3e9 wrapped to a
  // negative int, read back as 1.8e19).
  long long whole_in(const json& j, const std::string& path, long long lo, long long hi) const {
    // 64.0 is 64 (read_json_integer). Between animation keys a value of a key written 3.0 is a double too.
    const json_integer n = read_json_integer(j, lo, hi);
    if (n.fault == json_integer_fault::not_a_number || (n.fault == json_integer_fault::not_whole && context.empty()))
      fail(path, "expected an integer");
    if (n.fault == json_integer_fault::not_whole)
      fail(path, "value " + j.dump() + " is not a whole number: an integer keyed between frames must be one at every frame");
    if (n.fault == json_integer_fault::outside)
      fail(path, "value " + j.dump() + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return n.value;
  }
  int integer_in(const json& j, const std::string& path, long long lo, long long hi) const {
    return int(whole_in(j, path, std::max<long long>(lo, std::numeric_limits<int>::min()),
                        std::min<long long>(hi, std::numeric_limits<int>::max())));
  }
  bool boolean(const json& j, const std::string& path) const {
    if (!j.is_boolean()) fail(path, "expected true or false");
    return j.get<bool>();
  }
  std::string string(const json& j, const std::string& path) const {
    if (!j.is_string()) fail(path, "expected a string");
    // "\u0000" is valid JSON, but a file name ends there and a name written to an OBJ is cut short.
    if (j.get_ref<const std::string&>().find('\0') != std::string::npos) fail(path, "the string holds a NUL character (\\u0000)");
    return j.get<std::string>();
  }
  template <int N> glm::vec<N, float> vector(const json& j, const std::string& path) const {
    if (!j.is_array() || j.size() != N) fail(path, "expected an array of " + std::to_string(N) + " numbers");
    glm::vec<N, float> v;
    for (int i = 0; i < N; ++i) v[i] = float(number(j[i], index_path(path, i)));
    return v;
  }
  // Colours, light intensities and radiances: 0 or more (negative ones made negative pixels).
  float nonnegative(const json& j, const std::string& path) const {
    double v = number(j, path);
    if (v < 0) fail(path, "value " + j.dump() + " is negative: colours and light amounts are 0 or more");
    return float(v);
  }
  vec3 nonnegative_vector3(const json& j, const std::string& path) const {
    vec3 v = vector<3>(j, path);
    for (int i = 0; i < 3; ++i) v[i] = nonnegative(j[i], index_path(path, i));
    return v;
  }
  template <typename E> E enumeration(const json& j, const std::string& path) const {
    auto name = string(j, path);
    auto value = enum_from_name<E>(name);
    if (!value) fail(path, "unknown value '" + name + "' (expected " + enum_choices<E>() + ")");
    return *value;
  }
  const json& array(const json& j, const std::string& path) const {
    if (!j.is_array()) fail(path, "expected an array");
    return j;
  }
  std::string resolve(const std::string& relative) const {
    fs::path p(relative);
    return (p.is_absolute() ? p : directory / p).lexically_normal().string();
  }
};

// ---- sections ----

void require_mesh_file(const json_reader& r, const std::string& file, const std::string& path) {
  if (!fs::exists(file)) r.fail(path, "mesh file not found: " + file);
}

camera_data read_camera(const json_reader& r, const json& j) {
  r.check_keys(j, "camera",
               {"from", "to", "up", "projection", "yfov", "ortho_height", "aperture", "focus_distance", "near_clip",
                "far_clip"});
  camera_data c;
  if (j.contains("from")) c.from = r.vector<3>(j["from"], "camera.from");
  if (j.contains("to")) c.to = r.vector<3>(j["to"], "camera.to");
  if (j.contains("up")) c.up = r.vector<3>(j["up"], "camera.up");
  if (j.contains("projection")) c.projection = r.enumeration<camera_projection>(j["projection"], "camera.projection");
  if (j.contains("yfov")) c.yfov = r.number_in(j["yfov"], "camera.yfov", 1e-3, 179);
  if (j.contains("ortho_height")) {
    if (!(r.number(j["ortho_height"], "camera.ortho_height") > 0))
      r.fail("camera.ortho_height", "value " + j["ortho_height"].dump() + " is not above 0 (the film's height in world units)");
    c.ortho_height = r.number_in(j["ortho_height"], "camera.ortho_height", 1e-9, 1e9);  // a pixel's width stays a float
  }
  if (j.contains("aperture")) c.aperture = r.number_in(j["aperture"], "camera.aperture", 0, 1e6);
  if (j.contains("focus_distance"))
    c.focus_distance = r.number_in(j["focus_distance"], "camera.focus_distance", 0, 1e9);
  if (j.contains("near_clip")) c.near_clip = r.number_in(j["near_clip"], "camera.near_clip", 0, max_near_clip);
  if (j.contains("far_clip")) {
    // Absent is no far clip; given, a plane beyond the near one (0 is not "none" here: it would see nothing).
    c.far_clip = float(r.number(j["far_clip"], "camera.far_clip"));
    if (!(c.far_clip > c.near_clip))
      r.fail("camera.far_clip", "value " + j["far_clip"].dump() + " is not above near_clip (" +
                                    (j.contains("near_clip") ? j["near_clip"].dump() : "0") + "): camera rays would see nothing");
  }
  // Keys the projection does not use are said, not refused: a camera switched to orthographic (as in
  // Blender, whose lens settings stay) still renders, as a pinhole.
  if (c.projection == camera_projection::orthographic) {
    if (j.contains("yfov")) r.warn("camera.yfov", "not used by an orthographic camera (ortho_height sets its extent)");
    if (c.aperture > 0)
      r.warn("camera.aperture", "not used: an orthographic camera is a pinhole here (no depth of field)");
    if (j.contains("focus_distance")) r.warn("camera.focus_distance", "not used: an orthographic camera has no lens");
  } else if (j.contains("ortho_height")) {
    r.warn("camera.ortho_height", "used only with \"projection\": \"orthographic\"");
  }
  if (glm::length(c.to - c.from) <= 0) r.fail("camera", "'from' and 'to' are the same point");
  if (!std::isfinite(glm::length(c.to - c.from)))
    r.fail("camera", "'from' and 'to' are too far apart: their distance overflows a float");
  if (!(glm::length(c.up) > 0)) r.fail("camera.up", "'up' is the zero vector: it gives no direction");
  if (glm::length(glm::cross(c.to - c.from, c.up)) <= 1e-12f * glm::length(c.to - c.from))
    r.fail("camera.up", "'up' is parallel to the viewing direction");
  return c;
}

film_settings read_film(const json_reader& r, const json& j) {
  r.check_keys(j, "film", {"width", "height", "filter"});
  film_settings f;
  if (j.contains("width")) f.width = r.integer_in(j["width"], "film.width", 1, max_film_side);
  if (j.contains("height")) f.height = r.integer_in(j["height"], "film.height", 1, max_film_side);
  if (j.contains("filter")) f.filter = r.enumeration<pixel_filter>(j["filter"], "film.filter");
  return f;
}

render_settings read_render(const json_reader& r, const json& j) {
  r.check_keys(j, "render", {"spp", "max_bounces", "seed", "subdivision", "dicing_rate", "detail", "texture_filter",
                             "bump_shadowing", "terminator_offset", "max_triangles", "sampler"});
  render_settings s;
  if (j.contains("spp")) s.spp = r.integer_in(j["spp"], "render.spp", 1, 1 << 24);
  if (j.contains("max_bounces")) s.max_bounces = r.integer_in(j["max_bounces"], "render.max_bounces", 0, 1024);
  if (j.contains("seed")) s.seed = uint32_t(r.integer_in(j["seed"], "render.seed", 0, 0x7fffffff));
  if (j.contains("sampler")) s.sampler = r.enumeration<sample_pattern>(j["sampler"], "render.sampler");
  if (j.contains("subdivision"))
    s.subdivision = r.enumeration<subdivision_backend>(j["subdivision"], "render.subdivision");
  if (j.contains("dicing_rate")) s.dicing_rate = r.number_in(j["dicing_rate"], "render.dicing_rate", 1e-3, 1e4);
  if (j.contains("detail")) s.detail = r.enumeration<detail_mode>(j["detail"], "render.detail");
  if (j.contains("max_triangles"))
    s.max_triangles = uint64_t(r.whole_in(j["max_triangles"], "render.max_triangles", 1000, 4'000'000'000LL));
  if (j.contains("texture_filter")) s.texture_filter = r.boolean(j["texture_filter"], "render.texture_filter");
  if (j.contains("bump_shadowing")) s.bump_shadowing = r.boolean(j["bump_shadowing"], "render.bump_shadowing");
  if (j.contains("terminator_offset")) s.terminator_offset = r.boolean(j["terminator_offset"], "render.terminator_offset");
  return s;
}

// What the materials and the sky read a texture as: colour (base colour, emission, the sky) or data
// (metallic, roughness, transmission, opacity, height, normal and vector-displacement maps).
struct texture_use {
  bool colour = false, data = false;
};

// The uses of each texture name, from the scene's materials, its animation keys' and its sky, read
// before the textures are: a texture's default colour space follows its use. Values of the wrong
// type are skipped here; the readers report them.
std::map<std::string, texture_use> scan_texture_uses(const json& root) {
  std::map<std::string, texture_use> uses;
  auto note = [&](const json& j, const char* key, bool colour) {
    if (!j.is_object() || !j.contains(key) || !j[key].is_string()) return;
    texture_use& use = uses[j[key].get<std::string>()];
    (colour ? use.colour : use.data) = true;
  };
  auto scan_materials = [&](const json& j, const char* key) {
    if (!j.is_object() || !j.contains(key) || !j[key].is_object()) return;
    for (const auto& item : j[key].items()) {
      const json& m = item.value();
      for (const char* colour : {"base_color", "emission"}) note(m, colour, true);
      for (const char* data : {"metallic", "roughness", "transmission", "opacity", "ior", "alpha_cutoff"}) note(m, data, false);
      for (const char* map : {"height", "normal_map", "vector_displacement"})
        if (m.is_object() && m.contains(map))
          for (const char* data : {"texture", "strength", "scale", "midlevel"}) note(m[map], data, false);
    }
  };
  scan_materials(root, "materials");
  if (root.contains("animation") && root["animation"].is_object() && root["animation"].contains("keys") &&
      root["animation"]["keys"].is_array())
    for (const json& key : root["animation"]["keys"]) scan_materials(key, "materials");
  if (root.contains("environment")) note(root["environment"], "texture", true);
  return uses;
}

// Linear for float files (they hold linear values) and for textures read only as data, as pbrt
// and glTF read normal and roughness maps; sRGB for 8- and 16-bit colour, as Blender reads it.
texture_colorspace default_colorspace(const std::string& file, texture_use use) {
  std::string ext = lowercase_extension(file);
  if (ext == ".exr" || ext == ".hdr" || ext == ".pfm") return texture_colorspace::linear;
  if (use.data && !use.colour) return texture_colorspace::linear;
  return holds_float_pixels(file) ? texture_colorspace::linear : texture_colorspace::srgb;
}

texture_data read_texture(const json_reader& r, const std::string& name, const json& j, texture_use use) {
  std::string path = "textures." + name;
  r.check_keys(j, path, {"file", "colorspace", "wrap", "interpolation", "offset", "scale", "rotation"});
  if (!j.contains("file")) r.fail(path, "missing key 'file'");
  texture_data t;
  t.name = name;
  const std::string file = r.string(j["file"], path + ".file");
  if (file.empty()) r.fail(path + ".file", "the file name is empty");
  t.file = r.resolve(file);
  if (j.contains("colorspace")) {
    t.colorspace = r.enumeration<texture_colorspace>(j["colorspace"], path + ".colorspace");
  } else {
    t.colorspace = default_colorspace(t.file, use);
    if (use.colour && use.data && t.colorspace == texture_colorspace::srgb)
      r.warn(path, "read as colour and as data (a map or an amount) without a 'colorspace': decoded as sRGB, "
                   "which bends a map's values; give \"colorspace\"");
  }
  if (j.contains("wrap")) t.wrap_u = t.wrap_v = r.enumeration<texture_wrap>(j["wrap"], path + ".wrap");
  if (j.contains("interpolation"))
    t.interpolation = r.enumeration<texture_interpolation>(j["interpolation"], path + ".interpolation");
  // As KHR_texture_transform (the contract's words): numbers copied from a glTF material map the
  // same, in glTF's v-down UVs about their top-left corner. Taken as Relief's v-up UVs they read the
  // lower-right quadrant where glTF reads the lower-left one.
  glm::vec2 offset(0), scale(1);
  double rotation = 0;
  if (j.contains("offset")) offset = r.vector<2>(j["offset"], path + ".offset");
  if (j.contains("scale")) scale = r.vector<2>(j["scale"], path + ".scale");
  if (j.contains("rotation")) rotation = std::fmod(r.number(j["rotation"], path + ".rotation"), 360.0);  // degrees
  t.transform = khr_texture_transform(offset, glm::radians(rotation), scale);
  // Past 2^24 repeats a float texture coordinate no longer tells neighbouring texels apart: the map
  // turns to noise (a scale of 1e30 came out as NaN samples, said only as such).
  for (float value : {scale.x, scale.y, offset.x, offset.y})
    if (std::abs(value) > 16777216.0f) {
      r.warn(path, "a UV scale or offset past 2^24 (16777216): float texture coordinates lose every texel there, so the "
                   "map reads as noise");
      break;
    }
  // A file an earlier run already MIP-mapped is not decoded again: only its bytes are hashed.
  t.mipmap_key = file_texture_key(t.file, t.colorspace, r.file, path + ".file");
  cached_texture cached = find_cached_mipmap(t.mipmap_key);
  if (!cached.file.empty()) t.mipmap_file = cached.file, t.width = cached.width, t.height = cached.height;
  else t.image = load_texture_image(t.file, t.colorspace, r.file, path + ".file");
  t.negative_texels = t.image ? t.image->negative_texels : cached.negative_texels;
  if (uint64_t nonfinite = t.image ? t.image->nonfinite_texels : cached.nonfinite_texels)
    r.warn(path + ".file", std::to_string(nonfinite) + " texel(s) of " + t.file +
                " are NaN or infinite; they read as 0");
  return t;
}

struct material_context {
  const json_reader& r;
  const std::map<std::string, int>& texture_ids;
  const std::vector<texture_data>* textures = nullptr;  // unset: the textures are not read (animation checks)
  detail_mode render_detail = detail_mode::scene;       // render.detail, which overrides every material's unless `scene`

  int texture_named(const json& j, const std::string& path) const {
    std::string name = r.string(j, path);
    auto it = texture_ids.find(name);
    if (it == texture_ids.end()) r.fail(path, "unknown texture '" + name + "'");
    return it->second;
  }
  // A texture for a colour or a [0, 1] amount, which shading reads as 0 or more: height, normal and
  // vector displacement maps may hold negative values, these may not.
  int nonnegative_texture(const json& j, const std::string& path) const {
    const int id = texture_named(j, path);
    if (textures && (*textures)[size_t(id)].negative_texels > 0) {
      const texture_data& t = (*textures)[size_t(id)];
      r.warn(path, std::to_string(t.negative_texels) + " texel(s) of " + t.file + " are negative; they read as 0");
    }
    return id;
  }
  // A colour: [r, g, b], a single number (grey), or a texture name.
  color_param color(const json& j, const std::string& path) const {
    if (j.is_string()) return {{1, 1, 1}, nonnegative_texture(j, path)};
    if (j.is_number()) return {vec3(r.nonnegative(j, path)), -1};
    if (!j.is_array()) r.fail(path, "expected a colour [r, g, b], a number (grey) or a texture name");
    return {r.nonnegative_vector3(j, path), -1};
  }
  // A base colour reflects at most all the light: above 1 it was clamped to 1 without a word.
  color_param albedo(const json& j, const std::string& path) const {
    color_param c = color(j, path);
    if (j.is_number() && c.factor.x > 1) r.fail(path, "value " + j.dump() + " is outside [0, 1]: a base colour reflects at most all the light");
    if (j.is_array())
      for (size_t k = 0; k < 3; ++k)
        if (c.factor[int(k)] > 1)
          r.fail(json_reader::index_path(path, k), "value " + j[k].dump() + " is outside [0, 1]: a base colour reflects at most all the light");
    return c;
  }
  float_param scalar(const json& j, const std::string& path, double lo, double hi) const {
    if (j.is_string()) return {1, nonnegative_texture(j, path), 0};
    if (!j.is_number()) r.fail(path, "expected a number or a texture name");
    return {r.number_in(j, path, lo, hi), -1, 0};
  }
  // Any number, or a texture's values (a displacement's scale and midlevel may be negative).
  float_param signed_scalar(const json& j, const std::string& path) const {
    if (j.is_string()) return {1, texture_named(j, path), 0};
    if (!j.is_number()) r.fail(path, "expected a number or a texture name");
    return {float(r.number(j, path)), -1, 0};
  }
};

material_data read_material(const material_context& m, const std::string& name, const json& j) {
  const json_reader& r = m.r;
  std::string path = "materials." + name;
  r.check_keys(j, path, {"type", "base_color", "metallic", "roughness", "emission", "height", "detail",
                         "normal_map", "vector_displacement", "transmission", "ior", "opacity", "alpha_mode",
                         "alpha_cutoff", "microfacet_normals"});
  material_data mat;
  mat.name = name;
  if (j.contains("type")) mat.type = r.enumeration<material_type>(j["type"], path + ".type");
  if (j.contains("base_color")) mat.base_color = m.albedo(j["base_color"], path + ".base_color");
  if (j.contains("metallic")) mat.metallic = m.scalar(j["metallic"], path + ".metallic", 0, 1);
  if (j.contains("roughness")) mat.roughness = m.scalar(j["roughness"], path + ".roughness", 0, 1);
  if (j.contains("emission")) {
    mat.emission = m.color(j["emission"], path + ".emission");
    // Sums of samples past a float's range are dropped as NaN/Inf: such an emitter renders black.
    if (std::max({mat.emission.factor.x, mat.emission.factor.y, mat.emission.factor.z}) > 1e30f)
      r.warn(path + ".emission", "emission past 1e30: the render's sums of samples overflow a float there and are dropped "
                                 "as NaN/Inf, so this light renders black");
  }
  if (j.contains("transmission")) mat.transmission = m.scalar(j["transmission"], path + ".transmission", 0, 1);
  if (j.contains("ior")) mat.ior = m.scalar(j["ior"], path + ".ior", 1, 5);
  if (j.contains("opacity")) {
    mat.opacity = m.scalar(j["opacity"], path + ".opacity", 0, 1);
    mat.alpha = alpha_mode::blend;
  }
  if (j.contains("alpha_mode")) mat.alpha = r.enumeration<alpha_mode>(j["alpha_mode"], path + ".alpha_mode");
  if (j.contains("microfacet_normals")) mat.microfacet_normals = r.boolean(j["microfacet_normals"], path + ".microfacet_normals");
  if (j.contains("alpha_cutoff")) mat.alpha_cutoff = m.scalar(j["alpha_cutoff"], path + ".alpha_cutoff", 0, 1);
  if (j.contains("height")) {
    const json& h = j["height"];
    std::string hp = path + ".height";
    r.check_keys(h, hp, {"texture", "scale", "midlevel", "normals"});
    if (!h.contains("texture")) r.fail(hp, "missing key 'texture'");
    mat.height.texture = m.texture_named(h["texture"], hp + ".texture");
    if (h.contains("scale")) mat.height.scale = m.signed_scalar(h["scale"], hp + ".scale");
    if (h.contains("midlevel")) mat.height.midlevel = m.signed_scalar(h["midlevel"], hp + ".midlevel");
    if (h.contains("normals")) {
      std::string normals = r.string(h["normals"], hp + ".normals");
      if (normals != "analytic" && normals != "smooth") r.fail(hp + ".normals", "unknown value '" + normals + "' (expected analytic|smooth)");
      mat.smooth_displaced_normals = normals == "smooth";
    }
  }
  if (j.contains("detail")) {
    detail_mode d = r.enumeration<detail_mode>(j["detail"], path + ".detail");
    if (d == detail_mode::scene) r.fail(path + ".detail", "'scene' is only meaningful in render.detail");
    mat.detail = d;
  }
  if (j.contains("normal_map")) {
    const json& n = j["normal_map"];
    std::string np = path + ".normal_map";
    r.check_keys(n, np, {"texture", "strength", "convention"});
    if (!n.contains("texture")) r.fail(np, "missing key 'texture'");
    mat.normal_map.texture = m.texture_named(n["texture"], np + ".texture");
    if (n.contains("strength")) mat.normal_map.strength = m.scalar(n["strength"], np + ".strength", 0, 100);
    if (n.contains("convention"))
      mat.normal_map.convention = r.enumeration<normal_map_convention>(n["convention"], np + ".convention");
  }
  if (j.contains("vector_displacement")) {
    const json& v = j["vector_displacement"];
    std::string vp = path + ".vector_displacement";
    r.check_keys(v, vp, {"texture", "space", "scale"});
    if (!v.contains("texture")) r.fail(vp, "missing key 'texture'");
    mat.vector_displacement.texture = m.texture_named(v["texture"], vp + ".texture");
    if (v.contains("space")) mat.vector_displacement.space = r.enumeration<vector_space>(v["space"], vp + ".space");
    if (v.contains("scale")) mat.vector_displacement.scale = m.signed_scalar(v["scale"], vp + ".scale");
  }
  // Values the material was given and never uses, which rendered as if absent without a word.
  if (mat.type == material_type::diffuse) {
    std::string unused;
    for (const char* key : {"metallic", "roughness", "transmission", "ior"})
      if (j.contains(key)) unused += (unused.empty() ? "" : ", ") + std::string(key);
    if (!unused.empty()) r.warn(path, "a diffuse material is Lambertian and does not use " + unused + " (type \"pbr\" does)");
  }
  if (j.contains("opacity") && mat.alpha == alpha_mode::opaque)
    r.warn(path + ".opacity", "ignored: \"alpha_mode\" is \"opaque\" (opacity alone implies \"blend\")");
  if (j.contains("alpha_cutoff") && mat.alpha != alpha_mode::mask)
    r.warn(path + ".alpha_cutoff", "used only with \"alpha_mode\": \"mask\"");
  // A height and a normal map: the detail realizes one of them (resolve_detail: a height makes bump the
  // default), and the normal map was dropped without a word. Said once per material, with the way to
  // the other. (A command line's --detail, which is not known here, may override both.)
  if (mat.height.texture >= 0 && mat.normal_map.texture >= 0) {
    const bool overridden = m.render_detail != detail_mode::scene;
    const detail_mode used = overridden ? m.render_detail : mat.detail.value_or(detail_mode::bump);
    if (used != detail_mode::normal) {
      const std::string realized = used == detail_mode::none ? "which applies neither" : "which realizes the height";
      r.warn(path, overridden
                       ? std::string("has both a height and a normal_map: render.detail '") + enum_to_name(used) +
                             "' overrides every material's detail, " + realized +
                             ", so the normal map is not applied; render.detail \"normal\" (or \"scene\" with this material's "
                             "\"detail\": \"normal\") applies the normal map instead (the height is then unused)"
                       : std::string("has both a height and a normal_map: its detail is '") + enum_to_name(used) + "'" +
                             (mat.detail ? "" : " (the default with a height)") + ", " + realized +
                             ", so the normal map is not applied; give \"detail\": \"normal\" to apply the normal map instead "
                             "(the height is then unused)");
    }
  }
  if (mat.detail && *mat.detail != detail_mode::none && resolve_detail(mat, detail_mode::scene) == detail_mode::none)
    r.warn(path + ".detail", std::string("'") + enum_to_name(*mat.detail) + "' has nothing to apply: the material has no " +
                                 (*mat.detail == detail_mode::bump ? "height map"
                                  : *mat.detail == detail_mode::normal ? "height or normal map"
                                                                       : "height or vector displacement map"));
  return mat;
}

// A scale of zero flattens the object: every triangle has no area, and nothing can hit it.
void warn_if_collapsed(const json_reader& r, const mat4& m, const std::string& path) {
  float determinant = glm::determinant(glm::mat3(m));
  if (!(std::abs(determinant) > 0))
    r.warn(path, "the transform collapses the object (a scale of zero): nothing of it can be seen");
}

mat4 read_transform(const json_reader& r, const json& j, const std::string& path) {
  r.check_keys(j, path, {"translate", "rotate", "scale", "matrix"});
  if (j.contains("matrix")) {
    if (j.contains("translate") || j.contains("rotate") || j.contains("scale"))
      r.fail(path, "'matrix' cannot be combined with translate/rotate/scale");
    const json& m = j["matrix"];
    if (!m.is_array() || m.size() != 16) r.fail(path + ".matrix", "expected an array of 16 numbers");
    mat4 out;
    for (int i = 0; i < 16; ++i) out[i / 4][i % 4] = float(r.number(m[i], json_reader::index_path(path + ".matrix", i)));
    // Points are moved as (x, y, z, 1) and never divided by w: a projective row was dropped unseen.
    if (out[0][3] != 0 || out[1][3] != 0 || out[2][3] != 0 || out[3][3] != 1)
      r.fail(path + ".matrix", "the last row (elements 3, 7, 11, 15) must be 0, 0, 0, 1: transforms are affine");
    warn_if_collapsed(r, out, path);
    return out;
  }
  vec3 t(0), rot(0), s(1);
  if (j.contains("translate")) t = r.vector<3>(j["translate"], path + ".translate");
  if (j.contains("rotate")) rot = r.vector<3>(j["rotate"], path + ".rotate");
  if (j.contains("scale")) s = r.vector<3>(j["scale"], path + ".scale");
  // Scale, then rotate about X, then Y, then Z, then translate.
  mat4 m = glm::translate(mat4(1), t);
  m = glm::rotate(m, glm::radians(rot.z), vec3(0, 0, 1));
  m = glm::rotate(m, glm::radians(rot.y), vec3(0, 1, 0));
  m = glm::rotate(m, glm::radians(rot.x), vec3(1, 0, 0));
  m = glm::scale(m, s);
  warn_if_collapsed(r, m, path);
  return m;
}

polygon_mesh read_inline_mesh(const json_reader& r, const json& j, const std::string& path) {
  r.check_keys(j, path, {"positions", "faces", "uvs", "uv_faces"});
  if (!j.contains("positions") || !j.contains("faces")) r.fail(path, "an inline mesh needs 'positions' and 'faces'");
  polygon_mesh mesh;
  mesh.source = r.file;
  const json& positions = r.array(j["positions"], path + ".positions");
  if (positions.empty()) r.fail(path + ".positions", "the mesh has no positions");  // faces said "value 0 is outside [0, -1]"
  for (size_t i = 0; i < positions.size(); ++i)
    mesh.positions.push_back(r.vector<3>(positions[i], json_reader::index_path(path + ".positions", i)));
  auto read_faces = [&](const json& faces, const std::string& fpath, size_t count, std::vector<int>& out,
                        std::vector<int>* sizes) {
    r.array(faces, fpath);
    for (size_t f = 0; f < faces.size(); ++f) {
      std::string face_path = json_reader::index_path(fpath, f);
      const json& face = r.array(faces[f], face_path);
      if (face.size() < 3) r.fail(face_path, "a face needs at least 3 vertices");
      for (size_t k = 0; k < face.size(); ++k)
        out.push_back(r.integer_in(face[k], json_reader::index_path(face_path, k), 0, (long long)count - 1));
      if (sizes) sizes->push_back(int(face.size()));
    }
  };
  read_faces(j["faces"], path + ".faces", mesh.positions.size(), mesh.face_vertices, &mesh.face_sizes);
  if (mesh.face_sizes.empty()) r.fail(path + ".faces", "the mesh has no faces");
  if (j.contains("uvs")) {
    const json& uvs = r.array(j["uvs"], path + ".uvs");
    for (size_t i = 0; i < uvs.size(); ++i) mesh.uvs.push_back(r.vector<2>(uvs[i], json_reader::index_path(path + ".uvs", i)));
    if (j.contains("uv_faces")) {
      std::vector<int> sizes;
      read_faces(j["uv_faces"], path + ".uv_faces", mesh.uvs.size(), mesh.face_uvs, &sizes);
      if (sizes != mesh.face_sizes) r.fail(path + ".uv_faces", "uv_faces must have the same shape as faces");
    } else {
      if (mesh.uvs.size() != mesh.positions.size())
        r.fail(path + ".uvs", "without uv_faces there must be one uv per position");
      mesh.face_uvs = mesh.face_vertices;
    }
  } else if (j.contains("uv_faces")) {
    r.fail(path + ".uv_faces", "uv_faces given without uvs");
  }
  repair_polygon_faces(mesh, path + ".faces");
  if (mesh.face_sizes.empty()) r.fail(path + ".faces", "no face is left with 3 different vertices");
  return mesh;
}

// How finely an object is refined: the keys a subdivision block and a shape's tessellation block share.
// The level cap's warning is said here, before a command line's --max-level (which replaces every
// object's max_level when the scene is prepared) is known: its words hold under one too.
void read_refinement(const json_reader& r, const json& j, const std::string& path, subdivision_settings& s) {
  if (j.contains("adaptive")) s.adaptive = r.boolean(j["adaptive"], path + ".adaptive");
  if (j.contains("level")) s.level = r.integer_in(j["level"], path + ".level", 0, max_subdivision_level);
  if (j.contains("max_level")) s.max_level = r.integer_in(j["max_level"], path + ".max_level", 0, max_subdivision_level);
  if (!s.adaptive && s.level > s.max_level)
    r.warn(path + (j.contains("level") ? ".level" : ".max_level"),
           (j.contains("level") ? "" : "the default level ") + std::to_string(s.level) + " is above max_level " +
               std::to_string(s.max_level) + ", which caps it: the surface is refined " + std::to_string(s.max_level) +
               " levels unless --max-level replaces the cap (raise max_level too)");
}

void read_subdivision(const json_reader& r, const json& j, const std::string& path, const polygon_mesh& mesh,
                      subdivision_settings& s) {
  r.check_keys(j, path, {"scheme", "method", "adaptive", "level", "max_level", "boundary", "crease_method",
                         "triangle_subdivision", "uv_interpolation", "creases", "corners", "holes"});
  s.scheme = subdivision_scheme::catmull_clark;
  if (j.contains("scheme")) s.scheme = r.enumeration<subdivision_scheme>(j["scheme"], path + ".scheme");
  if (j.contains("method")) s.method = r.enumeration<subdivision_method>(j["method"], path + ".method");
  if (s.method == subdivision_method::lecture && s.scheme != subdivision_scheme::catmull_clark)
    r.fail(path + ".method", "the lecture's method is Catmull-Clark only");
  read_refinement(r, j, path, s);
  if (j.contains("boundary")) s.boundary = r.enumeration<boundary_interpolation>(j["boundary"], path + ".boundary");
  if (j.contains("crease_method")) s.creasing = r.enumeration<crease_method>(j["crease_method"], path + ".crease_method");
  if (j.contains("triangle_subdivision"))
    s.triangles = r.enumeration<triangle_subdivision>(j["triangle_subdivision"], path + ".triangle_subdivision");
  if (j.contains("uv_interpolation"))
    s.uv_interp = r.enumeration<uv_interpolation>(j["uv_interpolation"], path + ".uv_interpolation");
  long long last_vertex = (long long)mesh.positions.size() - 1;
  // The scene's creases add to the mesh file's (one on a tagged edge overrides its sharpness); its
  // corners and holes replace the file's, an empty list included (SCENE_FORMAT.md: the scene's keys
  // override the tags; only creases are documented to add). Within the scene, one given twice warns.
  if (j.contains("corners")) s.corners.clear();
  if (j.contains("holes")) s.holes.clear();
  const size_t file_creases = s.creases.size(), file_corners = s.corners.size();
  if (j.contains("creases")) {
    const json& creases = r.array(j["creases"], path + ".creases");
    for (size_t i = 0; i < creases.size(); ++i) {
      std::string cp = json_reader::index_path(path + ".creases", i);
      const json& c = creases[i];
      if (!c.is_array() || c.size() != 3) r.fail(cp, "expected [vertex, vertex, sharpness]");
      s.creases.push_back({r.integer_in(c[0], cp + "[0]", 0, last_vertex), r.integer_in(c[1], cp + "[1]", 0, last_vertex),
                           r.number_in(c[2], cp + "[2]", 0, 1e6)});
    }
    // A crease must lie on an edge of the cage (OpenSubdiv would warn and drop it).
    const size_t first = s.creases.size() - creases.size();
    if (long off = crease_off_the_cage(mesh, s.creases, first); off >= 0) {
      const crease_data& c = s.creases[size_t(off)];
      r.fail(json_reader::index_path(path + ".creases", size_t(off) - first),
             "vertices " + std::to_string(c.v0) + " and " + std::to_string(c.v1) + " are not joined by an edge of the cage");
    }
  }
  if (j.contains("corners")) {
    const json& corners = r.array(j["corners"], path + ".corners");
    for (size_t i = 0; i < corners.size(); ++i) {
      std::string cp = json_reader::index_path(path + ".corners", i);
      const json& c = corners[i];
      if (!c.is_array() || c.size() != 2) r.fail(cp, "expected [vertex, sharpness]");
      s.corners.push_back({r.integer_in(c[0], cp + "[0]", 0, last_vertex), r.number_in(c[1], cp + "[1]", 0, 1e6)});
    }
  }
  if (std::string repeats = repeated_sharpnesses(s.creases, s.corners, file_creases, file_corners); !repeats.empty())
    r.warn(path, "creases or corners given twice with two sharpnesses (the last is used): " + repeats);
  if ((j.contains("creases") || j.contains("corners")) &&
      (s.scheme == subdivision_scheme::none || s.scheme == subdivision_scheme::bilinear))
    r.warn(path + (j.contains("creases") ? ".creases" : ".corners"),
           std::string("the ") + enum_to_name(s.scheme) + " scheme keeps the cage's flat faces: creases and corners change nothing");
  if (j.contains("holes")) {  // face indices as the mesh file numbers them, before its repair
    const json& holes = r.array(j["holes"], path + ".holes");
    const long long file_faces = (long long)(mesh.face_sizes.size() + mesh.removed_faces.size());
    for (size_t i = 0; i < holes.size(); ++i) {
      int hole = r.integer_in(holes[i], json_reader::index_path(path + ".holes", i), 0, file_faces - 1);
      int repaired = repaired_face_index(mesh, hole);
      if (repaired < 0) continue;
      if (std::count(s.holes.begin(), s.holes.end(), repaired)) {  // counted twice in info's holes
        r.warn(json_reader::index_path(path + ".holes", i), "face " + std::to_string(hole) + " is already a hole");
        continue;
      }
      s.holes.push_back(repaired);
    }
    if (std::set<int>(s.holes.begin(), s.holes.end()).size() == mesh.face_sizes.size())
      r.warn(path + ".holes", "every face of the cage is a hole: nothing of the object is left to see");
  }
}


light_data read_light(const json_reader& r, const json& j, const std::string& path) {
  r.expect_object(j, path);
  if (!j.contains("type")) r.fail(path, "missing key 'type'");
  light_data l;
  l.type = r.enumeration<light_type>(j["type"], path + ".type");
  auto required = [&](const char* key) -> const json& {
    if (!j.contains(key)) r.fail(path, std::string("missing key '") + key + "'");
    return j[key];
  };
  switch (l.type) {
    case light_type::point:
      r.check_keys(j, path, {"type", "position", "intensity"});
      l.position = r.vector<3>(required("position"), path + ".position");
      l.intensity = r.nonnegative_vector3(required("intensity"), path + ".intensity");
      break;
    case light_type::spot:
      r.check_keys(j, path, {"type", "position", "direction", "intensity", "outer_angle", "inner_angle"});
      l.position = r.vector<3>(required("position"), path + ".position");
      l.direction = r.vector<3>(required("direction"), path + ".direction");
      if (glm::length(l.direction) <= 0) r.fail(path + ".direction", "direction has zero length");
      l.direction = glm::normalize(l.direction);
      l.intensity = r.nonnegative_vector3(required("intensity"), path + ".intensity");
      if (j.contains("outer_angle")) l.outer_angle = r.number_in(j["outer_angle"], path + ".outer_angle", 0.01, 90);
      // The bound as written: the float it is stored in refused an inner angle of 12.2 under an outer 12.2.
      if (j.contains("inner_angle"))
        l.inner_angle = r.number_in(j["inner_angle"], path + ".inner_angle", 0,
                                    j.contains("outer_angle") ? j["outer_angle"].get<double>() : double(l.outer_angle));
      break;
    case light_type::sphere:
      r.check_keys(j, path, {"type", "center", "radius", "radiance"});
      l.center = r.vector<3>(required("center"), path + ".center");
      l.radius = r.number_in(required("radius"), path + ".radius", 1e-6, 1e9);
      l.radiance = r.nonnegative_vector3(required("radiance"), path + ".radiance");
      break;
    case light_type::directional:
      r.check_keys(j, path, {"type", "direction", "irradiance", "angle"});
      l.direction = r.vector<3>(required("direction"), path + ".direction");
      if (glm::length(l.direction) <= 0) r.fail(path + ".direction", "direction has zero length");
      l.direction = glm::normalize(l.direction);
      l.irradiance = r.nonnegative_vector3(required("irradiance"), path + ".irradiance");
      if (j.contains("angle")) l.angle = r.number_in(j["angle"], path + ".angle", 0, 90);
      break;
    case light_type::rect:
      r.check_keys(j, path, {"type", "center", "u", "v", "radiance"});
      l.center = r.vector<3>(required("center"), path + ".center");
      l.u = r.vector<3>(required("u"), path + ".u");
      l.v = r.vector<3>(required("v"), path + ".v");
      l.radiance = r.nonnegative_vector3(required("radiance"), path + ".radiance");
      // The renderer takes the area and normal from cross(u, v) in floats. Perpendicular edges of 1e-12
      // have a cross product of 1e-24 whose squared length underflows a float: too small, not parallel.
      if (glm::length(glm::cross(l.u, l.v)) <= 0) {
        if (l.u == vec3(0) || l.v == vec3(0)) r.fail(path, std::string("rect light has zero area (") + (l.u == vec3(0) ? "u" : "v") + " is zero)");
        const double area = 4 * glm::length(glm::cross(glm::dvec3(l.u), glm::dvec3(l.v)));
        if (area <= 0) r.fail(path, "rect light has zero area (u and v parallel)");
        std::ostringstream said;
        said << "rect light area " << area << " is too small for the renderer's 32-bit floats (its normal, cross(u, v), "
             << "underflows to zero): make u and v longer";
        r.fail(path, said.str());
      }
      // As spheres' radii: past 1e9 its sampled points lose their precision, and at 1e10 it lit nothing.
      if (glm::length(l.u) > 1e9f || glm::length(l.v) > 1e9f) r.fail(path, "rect light edges u and v must be at most 1e9 long");
      if (std::abs(glm::dot(l.u, l.v)) > 1e-4f * glm::length(l.u) * glm::length(l.v))
        r.fail(path, "rect light edges u and v must be perpendicular");
      break;
  }
  return l;
}

// The tessellation block of a shape or patch object: how the dicer refines it.
void read_tessellation(const json_reader& r, const json& j, const std::string& path, subdivision_settings& s) {
  r.check_keys(j, path, {"adaptive", "level", "max_level"});
  read_refinement(r, j, path, s);
}

// sphere / torus / cylinder / bezier_patches / bspline_curves: the object's shape instead of a mesh.
void read_shape(const json_reader& r, const json& o, const std::string& op, object_data& object, scene_data& scene) {
  const char* kinds[] = {"sphere", "torus", "cylinder", "bezier_patches", "bspline_curves"};
  const shape_type types[] = {shape_type::sphere, shape_type::torus, shape_type::cylinder, shape_type::bezier_patches,
                              shape_type::bspline_curves};
  for (int k = 0; k < 5; ++k) {
    if (!o.contains(kinds[k])) continue;
    const std::string path = op + "." + kinds[k];
    const json& j = o[kinds[k]];
    object.shape = types[k];
    parametric_shape& p = object.parametric;
    switch (object.shape) {
      case shape_type::sphere:
        r.check_keys(j, path, {"radius"});
        if (j.contains("radius")) p.radius = r.number_in(j["radius"], path + ".radius", 1e-6, 1e9);
        break;
      case shape_type::torus:
        r.check_keys(j, path, {"radius", "minor_radius"});
        if (j.contains("radius")) p.radius = r.number_in(j["radius"], path + ".radius", 1e-6, 1e9);
        if (j.contains("minor_radius")) p.minor_radius = r.number_in(j["minor_radius"], path + ".minor_radius", 1e-6, 1e9);
        // A tube wider than its ring passes through itself (a spindle torus): rendered as given.
        if (p.minor_radius > p.radius)
          r.warn(path, "minor_radius exceeds radius: the tube passes through itself (a spindle torus)");
        break;
      case shape_type::cylinder:
        r.check_keys(j, path, {"radius", "height"});
        if (j.contains("radius")) p.radius = r.number_in(j["radius"], path + ".radius", 1e-6, 1e9);
        if (j.contains("height")) p.height = r.number_in(j["height"], path + ".height", 1e-6, 1e9);
        break;
      case shape_type::bezier_patches: {
        bezier_patch_set set;
        if (j.is_string()) {
          std::string file = r.resolve(j.get<std::string>());
          if (!fs::exists(file)) r.fail(path, "Bezier patch file not found: " + file);
          set = load_bpt(file);
        } else {
          r.check_keys(j, path, {"patches"});
          if (!j.contains("patches")) r.fail(path, "expected a .bpt file name or { \"patches\": [...] }");
          const json& patches = r.array(j["patches"], path + ".patches");
          if (patches.empty()) r.fail(path + ".patches", "expected at least one patch");
          set.source = r.file;
          for (size_t i = 0; i < patches.size(); ++i) {
            std::string pp = json_reader::index_path(path + ".patches", i);
            if (!patches[i].is_array() || patches[i].size() != 16) r.fail(pp, "expected 16 control points (4 rows of 4)");
            bezier_patch patch;
            for (size_t c = 0; c < 16; ++c) patch.points[c] = r.vector<3>(patches[i][c], json_reader::index_path(pp, c));
            set.patches.push_back(patch);
          }
        }
        object.patches = int(scene.patch_sets.size());
        scene.patch_sets.push_back(std::move(set));
        break;
      }
      case shape_type::bspline_curves: {
        r.check_keys(j, path, {"curves"});
        if (!j.contains("curves")) r.fail(path, "missing key 'curves'");
        const json& curves = r.array(j["curves"], path + ".curves");
        if (curves.empty()) r.fail(path + ".curves", "expected at least one curve");
        for (size_t i = 0; i < curves.size(); ++i) {
          std::string cp = json_reader::index_path(path + ".curves", i);
          r.check_keys(curves[i], cp, {"points", "radius"});
          if (!curves[i].contains("points")) r.fail(cp, "missing key 'points'");
          const json& points = r.array(curves[i]["points"], cp + ".points");
          if (points.size() < 4) r.fail(cp + ".points", "a cubic B-spline needs at least 4 control points");
          bspline_curve curve;
          for (size_t k = 0; k < points.size(); ++k) curve.points.push_back(r.vector<3>(points[k], json_reader::index_path(cp + ".points", k)));
          const json radius = curves[i].contains("radius") ? curves[i]["radius"] : json(0.05);
          if (radius.is_array()) {
            if (radius.size() != points.size()) r.fail(cp + ".radius", "expected one radius per control point");
            for (size_t k = 0; k < radius.size(); ++k) curve.radii.push_back(r.number_in(radius[k], json_reader::index_path(cp + ".radius", k), 0, 1e9));
          } else {
            curve.radii.assign(points.size(), r.number_in(radius, cp + ".radius", 0, 1e9));
          }
          if (std::all_of(curve.radii.begin(), curve.radii.end(), [](float radius) { return radius == 0; }))
            r.warn(cp + ".radius", "0 at every control point: the curve has no thickness and cannot be seen");
          object.curves.push_back(std::move(curve));
        }
        break;
      }
      default: break;
    }
  }
  if (o.contains("tessellation")) {
    if (object.shape == shape_type::bspline_curves) r.fail(op + ".tessellation", "curves are not tessellated (Embree traces them)");
    read_tessellation(r, o["tessellation"], op + ".tessellation", object.subdivision);
  }
}

const std::initializer_list<const char*> object_keys = {"name", "mesh", "material", "transform", "subdivision", "sphere", "torus",
                                                       "cylinder", "bezier_patches", "bspline_curves", "tessellation"};

// A height, normal or vector displacement map on a mesh without UVs has nothing to map it with: every
// point read the one texel at UV (0, 0), so displacement moved the whole object by one amount and bump
// and normal maps changed nothing, without a word. (A glTF material of the file's own warns in the glTF
// loader; the scene's own material given to a glTF mesh is checked here.)
void warn_if_detail_maps_lack_uvs(const json_reader& r, const std::string& op, const object_data& object,
                                  const scene_data& scene) {
  if (object.shape != shape_type::mesh || object.material < 0 || size_t(object.material) >= scene.materials.size()) return;
  const polygon_mesh& mesh = scene.meshes[size_t(object.mesh)];
  if (!mesh.face_uvs.empty()) return;
  const material_data& material = scene.materials[size_t(object.material)];
  std::string maps;
  for (const auto& [texture, name] : {std::pair{material.height.texture, "a height map"},
                                      std::pair{material.normal_map.texture, "a normal map"},
                                      std::pair{material.vector_displacement.texture, "a vector displacement map"}})
    if (texture >= 0) maps += (maps.empty() ? "" : " and ") + std::string(name);
  if (maps.empty()) return;
  r.warn(op + ".mesh", "object '" + object.name + "': its material '" + material.name + "' has " + maps + ", but the mesh " +
                           (mesh.source == r.file ? std::string("given inline") : mesh.source) +
                           " has no UVs: the map reads UV (0, 0), one texel, everywhere (a displacement moves the whole object by "
                           "one amount; bump and normal maps change nothing); give the mesh UVs (OBJ vt, or \"uvs\")");
}

// One entry of "objects", appended to scene.objects (a glTF file's meshes, an object each). The
// objects reader and the animation check (a key's objects as they are at its frame) both read here.
void read_object(const json_reader& r, const json& o, const std::string& op, size_t index,
                 const std::map<std::string, int>& material_ids, std::map<std::string, int>& obj_meshes, scene_data& scene) {
  r.check_keys(o, op, object_keys);
  object_data object;
  object.name = o.contains("name") ? r.string(o["name"], op + ".name") : "object" + std::to_string(index);
  if (o.contains("material")) {
    std::string name = r.string(o["material"], op + ".material");
    auto it = material_ids.find(name);
    if (it == material_ids.end()) r.fail(op + ".material", "unknown material '" + name + "'");
    object.material = it->second;
  }
  if (o.contains("transform")) object.world_from_object = read_transform(r, o["transform"], op + ".transform");
  int shapes = 0;
  for (const char* key : {"mesh", "sphere", "torus", "cylinder", "bezier_patches", "bspline_curves"}) shapes += o.contains(key);
  if (shapes > 1) r.fail(op, "give one of mesh, sphere, torus, cylinder, bezier_patches, bspline_curves");
  if (shapes == 1 && !o.contains("mesh")) {
    if (o.contains("subdivision")) r.fail(op + ".subdivision", "only meshes are subdivided (shapes take 'tessellation')");
    read_shape(r, o, op, object, scene);
    scene.objects.push_back(std::move(object));
    return;
  }
  if (o.contains("tessellation")) r.fail(op + ".tessellation", "meshes take 'subdivision'");
  if (!o.contains("mesh")) r.fail(op, "missing key 'mesh' (or a shape: sphere, torus, cylinder, bezier_patches, bspline_curves)");
  const json& mesh_json = o["mesh"];
  const json empty_block = json::object();
  const json& subdivision = o.contains("subdivision") ? o["subdivision"] : empty_block;

  if (mesh_json.is_string()) {
    std::string file = r.resolve(r.string(mesh_json, op + ".mesh"));
    std::string ext = lowercase_extension(file);
    if (ext == ".gltf" || ext == ".glb") {
      gltf_import_options options;
      options.parent = object.world_from_object;
      options.material_override = object.material;
      options.import_camera = false;
      options.import_lights = false;
      options.name_prefix = object.name + "/";
      polygon_mesh no_cage;  // glTF meshes carry no tags; validate indices against each primitive later
      if (o.contains("subdivision")) {
        // These name a cage's vertices and faces, which a glTF file's several primitives do not share.
        for (const char* key : {"creases", "corners", "holes", "method"})
          if (subdivision.is_object() && subdivision.contains(key))
            r.fail(op + ".subdivision." + key,
                   std::string(key) == "method" ? "method takes OBJ and inline cages; glTF meshes are subdivided with OpenSubdiv"
                                                : std::string(key) + " take OBJ and inline cages, not glTF meshes (their "
                                                  "primitives share no vertex numbering); tag the cage in an OBJ");
        r.check_keys(subdivision, op + ".subdivision", {"scheme", "adaptive", "level", "max_level", "boundary",
                                                        "crease_method", "triangle_subdivision", "uv_interpolation"});
        no_cage.positions.resize(1);
        no_cage.face_sizes.resize(1);
        read_subdivision(r, subdivision, op + ".subdivision", no_cage, options.subdivision);
      }
      require_mesh_file(r, file, op + ".mesh");
      const size_t first_imported = scene.objects.size();
      import_gltf(file, scene, options);
      if (object.material >= 0)  // the file's own materials are the glTF loader's to check
        for (size_t i = first_imported; i < scene.objects.size(); ++i) warn_if_detail_maps_lack_uvs(r, op, scene.objects[i], scene);
      return;
    }
    if (ext != ".obj") r.fail(op + ".mesh", "unsupported mesh file '" + file + "' (expected .obj, .gltf or .glb)");
    auto found = obj_meshes.find(file);
    if (found == obj_meshes.end()) {
      require_mesh_file(r, file, op + ".mesh");
      found = obj_meshes.emplace(file, int(scene.meshes.size())).first;
      scene.meshes.push_back(load_obj(file));
    }
    object.mesh = found->second;
  } else if (mesh_json.is_object()) {
    object.mesh = int(scene.meshes.size());
    scene.meshes.push_back(read_inline_mesh(r, mesh_json, op + ".mesh"));
  } else {
    r.fail(op + ".mesh", "expected a file name or an inline mesh object");
  }
  const polygon_mesh& mesh = scene.meshes[object.mesh];
  object.subdivision = settings_from_tags(mesh.tags);
  if (o.contains("subdivision")) read_subdivision(r, subdivision, op + ".subdivision", mesh, object.subdivision);
  warn_if_detail_maps_lack_uvs(r, op, object, scene);
  scene.objects.push_back(std::move(object));
}

// Without --frames the animation is not applied, but its values are checked as --frames would meet
// them: each key's camera, materials and objects, as they are at the key's frame, go through the
// readers for those blocks (for objects changed in more than transform and material, the whole of
// read_object, meshes loaded; else their keys, transform and material name). Between two keys a
// number lies between two checked ones, and every range is an interval. Messages name the key.
void check_animated_values(const json_reader& r, const json& root) {
  std::map<std::string, int> texture_ids;
  if (root.contains("textures") && root["textures"].is_object())
    for (const auto& item : root["textures"].items()) texture_ids.emplace(item.key(), int(texture_ids.size()));
  const json& keys = root["animation"]["keys"];
  for (size_t i = 0; i < keys.size(); ++i) {
    const json& key = keys[i];
    if (!key.is_object() || !key.contains("frame") || !key["frame"].is_number_integer()) continue;  // reported below
    const int frame = key["frame"].get<int>();
    const json at = scene_json_at_frame(root, frame, r.file);  // also checks the keys' structure
    // Errors and warnings name the key: its values, not the scene as written, are wrong.
    const json_reader keyed{r.file, r.directory, "animation.keys[" + std::to_string(i) + "] (frame " + std::to_string(frame) + ")"};
    if (key.contains("camera")) read_camera(keyed, at["camera"]);
    if (key.contains("materials")) {
      // render.detail as the scene gives it, so that a key's material warns as the scene's does.
      detail_mode render_detail = detail_mode::scene;
      if (root.contains("render") && root["render"].is_object() && root["render"].contains("detail") && root["render"]["detail"].is_string())
        render_detail = enum_from_name<detail_mode>(root["render"]["detail"].get<std::string>()).value_or(detail_mode::scene);
      material_context context{keyed, texture_ids, nullptr, render_detail};
      for (const auto& item : key["materials"].items()) read_material(context, item.key(), at["materials"][item.key()]);
    }
    if (key.contains("objects")) {
      std::map<std::string, int> material_ids;  // only their names matter here
      if (at.contains("materials") && at["materials"].is_object())
        for (const auto& item : at["materials"].items()) material_ids.emplace(item.key(), int(material_ids.size()));
      for (size_t k = 0; k < at["objects"].size(); ++k) {
        const json& o = at["objects"][k];
        if (!o.is_object() || !o.contains("name") || !o["name"].is_string() || !key["objects"].contains(o["name"].get<std::string>()))
          continue;
        std::string op = json_reader::index_path("objects", k);
        const json& changed = key["objects"][o["name"].get<std::string>()];
        keyed.check_keys(o, op, object_keys);
        bool moved_or_recoloured = changed.is_object();  // the usual key: cheap to check
        for (const auto& item : changed.items()) moved_or_recoloured = moved_or_recoloured && (item.key() == "transform" || item.key() == "material");
        if (moved_or_recoloured) {
          if (o.contains("transform")) read_transform(keyed, o["transform"], op + ".transform");
          if (o.contains("material")) {
            std::string name = keyed.string(o["material"], op + ".material");
            if (!material_ids.count(name)) keyed.fail(op + ".material", "unknown material '" + name + "'");
          }
        } else {  // its mesh, shape or subdivision: the whole object, as the reader would take it then
          scene_data scratch;
          std::map<std::string, int> meshes;
          read_object(keyed, o, op, k, material_ids, meshes, scratch);
        }
      }
    }
  }
}

}  // namespace

// The mesh file's own tags are the starting point; the scene's keys override them (its creases add to
// the file's; its corners and holes replace the file's lists).
subdivision_settings settings_from_tags(const subdivision_tags& tags) {
  subdivision_settings s;
  s.creases = tags.creases;
  s.corners = tags.corners;
  s.holes = tags.holes;
  if (tags.boundary) s.boundary = *tags.boundary;
  if (tags.uv_interp) s.uv_interp = *tags.uv_interp;
  if (tags.creasing) s.creasing = *tags.creasing;
  if (tags.triangles) s.triangles = *tags.triangles;
  return s;
}

// ---- the scene file ----

// The parse follows the JSON path so that a second equal key can be named.
// "line L, column C" of a byte offset, for messages a person can find.
static std::string line_and_column(const std::string& text, size_t byte) {
  byte = std::min(byte, text.size());
  int line = 1, column = 1;
  for (size_t i = 0; i + 1 < byte; ++i) {
    if (text[i] == '\n') ++line, column = 1;
    else ++column;
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

json parse_relief_json(const std::string& text, const std::string& path) {
  // nlohmann::json ends the document at a NUL byte: what followed, garbage or more JSON, went unread.
  if (size_t nul = text.find('\0'); nul != std::string::npos)
    throw scene_error(path, line_and_column(text, nul + 1), "malformed JSON (a NUL byte: the file is not text)");
  struct level {
    bool array = false;
    size_t index = 0;
    std::string key;
    std::set<std::string> keys;
  };
  std::vector<level> levels;
  auto json_path = [&](const std::string& last) {
    std::string out;
    for (const level& l : levels) {
      if (&l == &levels.back()) break;
      out += l.array ? "[" + std::to_string(l.index) + "]" : (out.empty() ? "" : ".") + l.key;
    }
    return out + (out.empty() ? "" : ".") + last;
  };
  auto element_done = [&] {
    if (!levels.empty() && levels.back().array) ++levels.back().index;
  };
  json::parser_callback_t callback = [&](int, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start: levels.emplace_back(); break;
      case json::parse_event_t::array_start:
        levels.emplace_back();
        levels.back().array = true;
        break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        levels.pop_back();
        element_done();
        break;
      case json::parse_event_t::key: {
        std::string key = parsed.get<std::string>();
        if (!levels.back().keys.insert(key).second)
          throw scene_error(path, json_path(key), "this key appears twice in one object (JSON would keep only the last)");
        levels.back().key = key;
        break;
      }
      case json::parse_event_t::value: element_done(); break;
    }
    return true;
  };
  return json::parse(text, callback, true, /*ignore_comments=*/true);
}

scene_data parse_scene_json(const std::string& text, const std::string& path, std::optional<int> frame) {
  json root;
  try {
    root = parse_relief_json(text, path);
  } catch (const json::parse_error& e) {
    throw scene_error(path, line_and_column(text, e.byte), "malformed JSON (" + json_message(e.what()) + ")");
  } catch (const json::exception& e) {
    // A number past a double's range (1e400) is not a syntax error to nlohmann::json, which throws
    // out_of_range without a position: the file is still named.
    throw scene_error(path, "", "malformed JSON (" + json_message(e.what()) + ")");
  }

  json_reader r{path, fs::path(path).parent_path()};
  r.check_keys(root, "", {"relief", "camera", "film", "render", "textures", "materials", "objects", "lights",
                          "environment", "animation"});
  if (root.contains("animation")) {
    animation_frames(root, path);  // validates the block even when no frame is asked for
    if (frame) {
      root = scene_json_at_frame(root, *frame, path);
      r.context = "frame " + std::to_string(*frame);  // the values are the frame's, between or at keys
    } else {
      check_animated_values(r, root);
    }
  } else if (frame) {
    throw scene_error(path, "", "--frames asks for frame " + std::to_string(*frame) + ", but the scene has no animation block");
  }
  if (!root.contains("relief")) r.fail("relief", "missing format version (\"relief\": 1)");
  if (r.integer_in(root["relief"], "relief", 1, 1) != 1) r.fail("relief", "unsupported version");

  scene_data scene;
  scene.path = path;
  if (root.contains("camera")) scene.camera = read_camera(r, root["camera"]);
  if (root.contains("film")) scene.film = read_film(r, root["film"]);
  if (root.contains("render")) scene.render = read_render(r, root["render"]);

  std::map<std::string, int> texture_ids;
  if (root.contains("textures")) {
    r.expect_object(root["textures"], "textures");
    const std::map<std::string, texture_use> uses = scan_texture_uses(root);
    for (const auto& item : root["textures"].items()) {
      texture_ids[item.key()] = int(scene.textures.size());
      auto use = uses.find(item.key());
      scene.textures.push_back(read_texture(r, item.key(), item.value(), use != uses.end() ? use->second : texture_use{}));
    }
  }
  std::map<std::string, int> material_ids;
  if (root.contains("materials")) {
    r.expect_object(root["materials"], "materials");
    material_context context{r, texture_ids, &scene.textures, scene.render.detail};
    for (const auto& item : root["materials"].items()) {
      material_ids[item.key()] = int(scene.materials.size());
      scene.materials.push_back(read_material(context, item.key(), item.value()));
    }
  }

  std::map<std::string, int> obj_meshes;  // one cage per OBJ file, shared by the objects naming it
  std::map<std::string, size_t> object_names;
  if (root.contains("objects")) {
    const json& objects = r.array(root["objects"], "objects");
    for (size_t i = 0; i < objects.size(); ++i) {
      std::string op = json_reader::index_path("objects", i);
      const json& o = objects[i];
      read_object(r, o, op, i, material_ids, obj_meshes, scene);
      // Animation keys change objects by name: with two of one name, a key moved both. (An unnamed
      // object's "object<i>" is no name a key can give.)
      if (o.contains("name") && !object_names.emplace(o["name"].get<std::string>(), i).second)
        r.fail(op + ".name", "'" + o["name"].get<std::string>() + "' is also the name of objects[" +
                                 std::to_string(object_names[o["name"].get<std::string>()]) +
                                 "]: object names must be unique (animation keys refer to objects by name)");
    }
  }

  if (root.contains("lights")) {
    const json& lights = r.array(root["lights"], "lights");
    for (size_t i = 0; i < lights.size(); ++i)
      scene.lights.push_back(read_light(r, lights[i], json_reader::index_path("lights", i)));
  }
  if (root.contains("environment")) {
    const json& e = root["environment"];
    r.check_keys(e, "environment", {"color", "texture", "intensity", "rotation"});
    if (e.contains("color") && e.contains("texture")) r.fail("environment", "give either 'color' or 'texture'");
    if (e.contains("color")) scene.environment.color = r.nonnegative_vector3(e["color"], "environment.color");
    if (e.contains("texture")) {
      std::string name = r.string(e["texture"], "environment.texture");
      auto it = texture_ids.find(name);
      if (it == texture_ids.end()) r.fail("environment.texture", "unknown texture '" + name + "'");
      scene.environment.texture = it->second;
      scene.environment.color = vec3(1);
      texture_data& sky = scene.textures[size_t(it->second)];  // importance sampling reads its texels
      // The sky maps directions, not UVs: a transform given to the texture changed nothing.
      const json& written = root["textures"][name];
      for (const char* key : {"offset", "scale", "rotation", "wrap"})
        if (written.contains(key))
          r.warn("environment.texture", "texture '" + name + "' is given '" + key +
                                            "', which the sky does not use (it maps directions; turn it with environment.rotation)");
      if (written.contains("interpolation") && sky.interpolation != texture_interpolation::linear)
        r.warn("environment.texture", "texture '" + name + "' is given 'interpolation' '" + enum_to_name(sky.interpolation) +
                                          "', which the sky does not use (it is read bilinearly)");
      if (!sky.image) sky.image = load_texture_image(sky.file, sky.colorspace, r.file, "textures." + name + ".file");
      if (sky.image->negative_texels > 0)
        r.warn("environment.texture", std::to_string(sky.image->negative_texels) + " texel(s) of " + sky.file +
                    " are negative: the sky emits no negative light, so they read as 0");
      if (sky.image->width != 2 * sky.image->height)
        r.warn("environment.texture", sky.file + " is " + std::to_string(sky.image->width) + "x" + std::to_string(sky.image->height) +
                                          ", not 2:1: an equirectangular map of it is stretched");
    }
    if (!e.contains("color") && !e.contains("texture"))
      r.warn("environment", "gives neither 'color' nor 'texture': the environment is black");
    if (e.contains("intensity")) scene.environment.intensity = r.number_in(e["intensity"], "environment.intensity", 0, 1e9);
    // Reduced to one turn in double precision: as a float, 1e10 degrees kept no digit of its angle.
    if (e.contains("rotation")) scene.environment.rotation = float(std::fmod(r.number(e["rotation"], "environment.rotation"), 360.0));
  }
  if (scene.objects.empty()) log_warning(path + ": the scene has no objects");
  return scene;
}

// ---- bounds and default camera ----

// Grows [lo, hi] by the object's world-space cage (or shape).
static void add_object_bounds(const scene_data& scene, const object_data& object, vec3& lo, vec3& hi) {
  if (object.shape != shape_type::mesh) {
    shape_bounds(scene, object, lo, hi);
    return;
  }
  // The vertices its faces use: an OBJ's unused vertices far away framed an empty image.
  const polygon_mesh& mesh = scene.meshes[object.mesh];
  for (int v : mesh.face_vertices) {
    vec3 w = vec3(object.world_from_object * vec4(mesh.positions[size_t(v)], 1));
    lo = glm::min(lo, w);
    hi = glm::max(hi, w);
  }
}

void scene_bounds(const scene_data& scene, vec3& lo, vec3& hi) {
  lo = vec3(std::numeric_limits<float>::max());
  hi = -lo;
  for (const auto& object : scene.objects) add_object_bounds(scene, object, lo, hi);
  if (lo.x > hi.x) lo = vec3(-1), hi = vec3(1);
}

camera_data default_camera_for(const scene_data& scene) {
  vec3 lo, hi;
  scene_bounds(scene, lo, hi);
  camera_data camera;
  vec3 center = 0.5f * (lo + hi);
  float radius = std::max(0.5f * glm::length(hi - lo), 1e-3f);
  // A three-quarter view from the front, slightly above, with the bounding sphere filling the frame.
  vec3 direction = glm::normalize(vec3(0.6f, 0.45f, 1.0f));
  float distance = radius / std::sin(glm::radians(camera.yfov) * 0.5f) * 1.1f;
  // Geometry far out puts the framing camera farther still: said here, or the camera takes the blame.
  if (!(glm::length(center) + distance <= 1e18f)) {
    float farthest = 0;  // the object that reaches farthest is the one to name
    const object_data* far_object = nullptr;
    for (const object_data& object : scene.objects) {
      vec3 object_lo(std::numeric_limits<float>::max()), object_hi(-std::numeric_limits<float>::max());
      add_object_bounds(scene, object, object_lo, object_hi);
      for (int k = 0; k < 3; ++k)
        for (float reach : {std::abs(object_lo[k]), std::abs(object_hi[k])})
          if (object_lo.x <= object_hi.x && !(reach <= farthest)) farthest = reach, far_object = &object;
    }
    char reach[32];
    std::snprintf(reach, sizeof reach, "%.3g", double(farthest));
    throw scene_error(scene.path, far_object ? "object '" + far_object->name + "'" : "",
                      std::string("the scene has no camera, and one framing its geometry (which reaches ") + reach +
                          " from the origin) would stand beyond the 1e18 that Embree traces: check the geometry's "
                          "coordinates, or give the scene a camera");
  }
  camera.to = center;
  camera.from = center + direction * distance;
  camera.up = {0, 1, 0};
  return camera;
}

std::vector<std::string> scene_input_files(const scene_data& scene) {
  std::vector<std::string> files = {scene.path};
  for (const polygon_mesh& mesh : scene.meshes) files.push_back(mesh.source);
  for (const bezier_patch_set& set : scene.patch_sets) files.push_back(set.source);
  for (const texture_data& t : scene.textures)
    if (t.file.find('#') == std::string::npos || fs::exists(t.file)) files.push_back(t.file);  // not "<file>#image<i>"
  files.insert(files.end(), scene.other_inputs.begin(), scene.other_inputs.end());
  // Each file once, in the order first met: a glTF's meshes (and inline meshes, the scene) share
  // one, which render_hash would otherwise read and hash once per mesh.
  std::vector<std::string> unique;
  std::set<std::string> seen;
  for (const std::string& f : files)
    if (!f.empty() && fs::is_regular_file(f) && seen.insert(f).second) unique.push_back(f);
  return unique;
}

void prepare_textures(scene_data& scene) {
  for (size_t i = 0; i < scene.textures.size(); ++i) {
    texture_data& t = scene.textures[i];
    if (!t.image) continue;
    t.width = t.image->width;
    t.height = t.image->height;
    const auto& texels = t.image->texels;
    std::string key = !t.mipmap_key.empty() ? t.mipmap_key  // a file's: its bytes
                      : stable_hash(texels.data(), texels.size() * sizeof(texels[0]), 0xcbf29ce484222325ULL ^ uint64_t(t.width));
    if (t.mipmap_file.empty()) t.mipmap_file = make_mipmap(*t.image, key, t.file);
    if (int(i) != scene.environment.texture) t.image.reset();
  }
}

scene_data load_scene(const std::string& path, std::optional<int> frame) {
  std::string ext = lowercase_extension(path);
  if (!fs::exists(path)) throw scene_error(path, "", "file not found");
  if (fs::is_directory(path)) throw scene_error(path, "", "is a directory, not a scene file");
  scene_data scene;
  if (ext == ".gltf" || ext == ".glb" || ext == ".obj") {
    if (frame) throw scene_error(path, "", "--frames needs a Relief scene file with an animation block");
    // A model rendered directly: its own camera and lights if it has them, else defaults.
    scene.path = path;
    if (ext == ".obj") {
      scene.meshes.push_back(load_obj(path));
      object_data object;
      object.name = fs::path(path).stem().string();
      object.mesh = 0;
      object.subdivision = settings_from_tags(scene.meshes[0].tags);
      // Rendered directly, an OBJ is its flat cage (as Blender imports one): its subdivision tags,
      // OpenSubdiv's shapes' creases among them, would be dropped without a word.
      const subdivision_settings& tagged = object.subdivision;
      if (!tagged.creases.empty() || !tagged.corners.empty() || !tagged.holes.empty())
        log_warning(path + ": its " + std::to_string(tagged.creases.size()) + " crease, " + std::to_string(tagged.corners.size()) +
                    " corner and " + std::to_string(tagged.holes.size()) +
                    " hole tags apply only when it is subdivided; rendered directly it is not (a scene file with a "
                    "\"subdivision\" block subdivides it)");
      scene.objects.push_back(object);
    } else {
      import_gltf(path, scene, gltf_import_options{});
    }
    if (!scene.camera) scene.camera = default_camera_for(scene);
    // No model file carries an environment: a uniform sky, white when it is the only light.
    scene.environment.color = scene.lights.empty() ? vec3(1) : vec3(0.1f);
    prepare_textures(scene);
    return scene;
  }
  const std::string text = read_file(path, /*pipes_too=*/true);  // read once: render_hash keeps its hash
  scene = parse_scene_json(text, path, frame);
  scene.file_bytes_hash = stable_hash(text.data(), text.size());
  if (!scene.camera) scene.camera = default_camera_for(scene);
  prepare_textures(scene);
  return scene;
}

}  // namespace relief
