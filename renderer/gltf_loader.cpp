#include "gltf_loader.h"

#include "camera.h"
#include "log.h"
#include "obj_loader.h"
#include "read_file.h"
#include "scene_error.h"
#include "texture_loader.h"

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include <glm/gtc/constants.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <cctype>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>

namespace relief {

namespace {

namespace fs = std::filesystem;

using undecoded_images = std::set<int>;  // images (by index) that tinygltf could not decode

// Everything one import needs; the `warned_*` flags keep repeated problems to one warning per file.
struct import_context {
  std::string path;       // the file as given, for messages and texture_data.file
  std::string file_name;  // "model.glb", for generated names
  std::string stem;       // "model", to make clashing material names unique
  fs::path base_dir;      // where relative image URIs start
  const tinygltf::Model& model;
  scene_data& scene;
  const gltf_import_options& options;

  import_context(const std::string& path_, const tinygltf::Model& model_, scene_data& scene_,
                 const gltf_import_options& options_)
      : path(path_),
        file_name(fs::path(path_).filename().string()),
        stem(fs::path(path_).stem().string()),
        base_dir(fs::path(path_).parent_path()),
        model(model_),
        scene(scene_),
        options(options_) {}

  int first_material = 0;     // scene index of the file's material 0
  int default_material = -1;  // glTF's default material, created on first use
  std::vector<int> parent;    // each node's parent, -1 for none (node_parents)
  std::map<int, mat4> node_worlds;                  // root_from_node, without options.parent (node_world)
  std::map<int, std::vector<mat4>> joint_matrices;  // skin -> joint world * inverse bind matrix
  using primitive_key = std::tuple<int, int, std::vector<float>, int>;  // mesh, primitive, morph weights, skin
  std::map<primitive_key, int> primitive_meshes;                    // -> scene mesh, -1: skipped
  using texture_key = std::tuple<int, texture_colorspace, texture_wrap, texture_wrap, texture_interpolation, float, float,
                                 float, float, float>;
  std::map<texture_key, int> textures;  // -> scene texture
  std::vector<int> material_uv_sets;    // per glTF material: the n of the TEXCOORD_n its textures read
  std::map<std::pair<int, texture_colorspace>, std::shared_ptr<const texture_image>> decoded;
  undecoded_images undecoded;  // images tinygltf could not decode (load_model)

  std::set<int> warned_modes;  // points and lines, which are skipped
  bool warned_no_uvs = false;
  bool warned_skin_weights = false;
  bool warned_morph_attribute = false;
  bool warned_weight_animation = false;
  bool warned_quantization = false;
  const bool declares_quantization =
      std::count(model.extensionsUsed.begin(), model.extensionsUsed.end(), "KHR_mesh_quantization") > 0;
};

[[noreturn]] void fail(const import_context& ctx, const std::string& where,
                       const std::string& problem) {
  throw scene_error(ctx.path, where, problem);
}

// A number of the file as the float Relief keeps it.
float to_float(const import_context& ctx, double value, const std::string& where) {
  if (!fits_float(value)) fail(ctx, where, "value " + number_text(value) + " does not fit a 32-bit float");
  return float(value);
}

void warn(const import_context& ctx, const std::string& message) {
  log_warning(ctx.path + ": " + message);
}

void warn_once(const import_context& ctx, bool& warned, const std::string& message) {
  if (warned) return;
  warned = true;
  warn(ctx, message);
}

std::string indexed(const std::string& base, size_t i) {
  return base + "[" + std::to_string(i) + "]";
}

std::string lowercase(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// ---- loading the file ----

// tinygltf's messages quote what they could not read, a whole data URI too (1.3 MB for a 1 MB buffer).
std::string shortened(const std::string& message) {
  constexpr size_t limit = 300;
  if (message.size() <= limit) return message;
  return message.substr(0, limit) + "... (" + std::to_string(message.size()) + " characters in all)";
}

// tinygltf reports several problems in one string, one per line; `skip` drops those Relief says itself.
void log_tinygltf_messages(const std::string& path, const std::string& text,
                           bool (*skip)(const std::string&) = nullptr) {
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line))
    if (!line.empty() && !(skip && skip(line))) log_warning(path + ": " + shortened(line));
}

std::string first_line_trimmed(const std::string& text) {
  std::string out = text;
  out = json_message(out);  // tinygltf passes nlohmann::json's messages on
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r' || out.back() == ' '))
    out.pop_back();
  return shortened(out);
}

// tinygltf's own file reading opens a folder as a file and takes its size for the length: a buffer
// URI naming a folder asked for 2^63 bytes (found by the glTF fuzzer). Relief reads regular files only.
bool regular_file_exists(const std::string& path, void*) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

bool read_regular_file(std::vector<unsigned char>* out, std::string* error, const std::string& path, void*) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    if (error) *error += "not a file: " + path + "\n";
    return false;
  }
  uintmax_t size = fs::file_size(path, ec);
  std::ifstream in(path, std::ios::binary);
  if (ec || !in) {
    if (error) *error += "cannot read " + path + "\n";
    return false;
  }
  out->resize(size_t(size));
  in.read(reinterpret_cast<char*>(out->data()), std::streamsize(size));
  if (in.gcount() != std::streamsize(size)) {
    if (error) *error += "cannot read all of " + path + "\n";
    return false;
  }
  return true;
}

std::string unexpanded_path(const std::string& path, void*) { return path; }  // URIs are paths, not shell words

// How deep the JSON's objects and arrays nest (strings skipped). tinygltf turns `extras` and
// extensions into its Value tree by recursion, which a file nested 50,000 deep overflowed the stack.
size_t json_nesting_depth(const char* text, size_t size) {
  size_t depth = 0, deepest = 0;
  bool in_string = false;
  for (size_t i = 0; i < size; ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '{' || c == '[') {
      deepest = std::max(deepest, ++depth);
    } else if ((c == '}' || c == ']') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

// The extensions Relief reads; a file that requires another is refused.
const std::set<std::string> supported_extensions = {
    "KHR_texture_transform", "KHR_materials_emissive_strength", "KHR_lights_punctual",
    "KHR_materials_transmission", "KHR_materials_ior",
    "KHR_mesh_quantization"};  // quantized attributes: read_floats takes every component type

// tinygltf reads an optional id, offset or stride that is negative or not written as an integer as
// if it were absent: `"byteOffset": -4` read from byte 0, and a node's `"mesh": -2` or `"mesh": 0.5`
// dropped the mesh without a word, and `"wrapS": "33071"` read as REPEAT. glTF's schema makes every
// one of them a non-negative integer.
const std::set<std::string> unsigned_members = {
    "buffer", "bufferView", "byteOffset", "byteLength", "byteStride", "count", "componentType", "target",
    "indices", "material", "mode", "index", "texCoord", "mesh", "camera", "skin", "skeleton", "node",
    "inverseBindMatrices", "sampler", "source", "input", "output", "magFilter", "minFilter", "wrapS",
    "wrapT", "scene", "light"};
const std::set<std::string> unsigned_lists = {"children", "joints", "nodes"};  // arrays of ids

void check_unsigned(const std::string& path, const nlohmann::json& value, const std::string& where) {
  if (!value.is_number_unsigned())
    throw scene_error(path, where,
                      "value " + shortened(value.dump()) +
                          " is not a non-negative integer, as glTF requires here");
}

// A texCoord written as a whole float (1.0) is the integer, as JSON Schema's "integer" and the scene
// file (read_json_integer) take it; tinygltf read it as absent, set 0. Such values are written back
// as integers for tinygltf (past 2^30 no primitive has the set: check_unsigned's values are capped
// there too, in import_texture).
const std::set<std::string> whole_float_members = {"texCoord"};

// Returns whether a member was written back (whole_float_members), so that tinygltf must read `value`.
bool check_unsigned_members(const std::string& path, nlohmann::json& value, const std::string& where) {
  bool rewritten = false;
  if (value.is_array()) {
    for (size_t i = 0; i < value.size(); ++i) rewritten |= check_unsigned_members(path, value[i], indexed(where, i));
    return rewritten;
  }
  if (!value.is_object()) return false;
  for (auto&& [key, member] : value.items()) {
    const std::string at = where.empty() ? key : where + "." + key;
    if (key == "extras") continue;  // the application's own data
    if (key == "extensions" && member.is_object()) {
      for (auto&& [name, extension] : member.items())  // others are ignored, so not checked
        if (supported_extensions.count(name)) rewritten |= check_unsigned_members(path, extension, at + "." + name);
    } else if (whole_float_members.count(key) && member.is_number_float() &&
               read_json_integer(member, 0, std::numeric_limits<long long>::max()).fault == json_integer_fault::none) {
      member = (unsigned long long)std::min(member.get<double>(), double(1 << 30));
      rewritten = true;
    } else if (unsigned_members.count(key) && !member.is_structured()) {  // an animation channel's target is an object
      check_unsigned(path, member, at);
    } else if (unsigned_lists.count(key) && member.is_array()) {
      for (size_t i = 0; i < member.size(); ++i)
        if (member[i].is_number()) check_unsigned(path, member[i], indexed(at, i));
        else rewritten |= check_unsigned_members(path, member[i], indexed(at, i));
    } else if (key == "attributes" && member.is_object()) {
      for (const auto& [semantic, accessor] : member.items()) check_unsigned(path, accessor, at + "." + semantic);
    } else if (key == "targets" && member.is_array()) {  // morph targets: attribute name -> accessor
      for (size_t i = 0; i < member.size(); ++i)
        if (member[i].is_object())
          for (const auto& [semantic, accessor] : member[i].items())
            check_unsigned(path, accessor, indexed(at, i) + "." + semantic);
    } else {
      rewritten |= check_unsigned_members(path, member, at);
    }
  }
  return rewritten;
}

// The spec allows a node a matrix or translation/rotation/scale, not both; tinygltf then reads the
// matrix alone, and the rest was dropped without a word.
void check_node_transforms(const std::string& path, const nlohmann::json& gltf) {
  auto nodes = gltf.find("nodes");
  if (nodes == gltf.end() || !nodes->is_array()) return;
  for (size_t i = 0; i < nodes->size(); ++i) {
    const nlohmann::json& node = (*nodes)[i];
    if (node.is_object() && node.contains("matrix") &&
        (node.contains("translation") || node.contains("rotation") || node.contains("scale")))
      throw scene_error(path, indexed("nodes", i), "a node has either a matrix or translation/rotation/scale, not both");
  }
}

// tinygltf takes a camera's numbers as given, and reads an aspectRatio of 0 as absent. The spec:
// perspective 0 < yfov < pi, znear > 0, and aspectRatio > 0 where it is given; orthographic xmag and
// ymag not 0, znear >= 0; zfar > znear for both.
void check_cameras(const std::string& path, const nlohmann::json& gltf) {
  auto cameras = gltf.find("cameras");
  if (cameras == gltf.end() || !cameras->is_array()) return;
  for (size_t i = 0; i < cameras->size(); ++i) {
    const nlohmann::json& camera = (*cameras)[i];
    if (!camera.is_object() || !camera.contains("type")) continue;
    const bool perspective = camera["type"] == "perspective";
    if (!perspective && camera["type"] != "orthographic") continue;
    const char* type = perspective ? "perspective" : "orthographic";
    if (!camera.contains(type) || !camera[type].is_object()) continue;  // the other type's block is not read
    const nlohmann::json& block = camera[type];
    const std::string where = indexed("cameras", i) + "." + type;
    // tinygltf's messages for missing keys name its own types (OrthographicCamera): said here as the spec says it.
    const std::vector<const char*> required =
        perspective ? std::vector<const char*>{"yfov", "znear"} : std::vector<const char*>{"xmag", "ymag", "znear", "zfar"};
    const std::string requires_it = std::string("', which ") + (perspective ? "a perspective" : "an orthographic") + " camera requires";
    for (const char* key : required)
      if (!block.contains(key)) throw scene_error(path, where, std::string("missing '") + key + requires_it);
    auto check = [&](const char* key, auto&& valid, const std::string& rule) {
      if (!block.contains(key)) return;
      const nlohmann::json& value = block[key];
      if (!value.is_number() || !valid(value.get<double>()))
        throw scene_error(path, where + "." + key, "value " + shortened(value.dump()) + " is not " + rule + ", as glTF requires");
    };
    const double infinity = std::numeric_limits<double>::infinity();
    auto between = [](double above, double below) { return [=](double v) { return v > above && v < below; }; };
    if (perspective) {
      check("yfov", between(0, glm::pi<double>()), "between 0 and pi (radians)");
      check("znear", between(0, infinity), "above 0");
      check("aspectRatio", between(0, infinity), "above 0");
    } else {
      for (const char* key : {"xmag", "ymag"})
        check(key, [](double v) { return v != 0 && std::isfinite(v); }, "a finite number other than 0");
      check("znear", [](double v) { return v >= 0 && std::isfinite(v); }, "0 or above");
    }
    const double znear = block.value("znear", 0.0);
    check("zfar", between(znear, infinity), "above znear (" + number_text(znear) + ")");
  }
}

// glTF's three wrap modes, checked in every sampler: one that no texture uses is as wrong.
void check_samplers(const std::string& path, const nlohmann::json& gltf) {
  auto samplers = gltf.find("samplers");
  if (samplers == gltf.end() || !samplers->is_array()) return;
  for (size_t i = 0; i < samplers->size(); ++i)
    for (const char* key : {"wrapS", "wrapT"}) {
      const nlohmann::json& sampler = (*samplers)[i];
      if (!sampler.is_object() || !sampler.contains(key)) continue;
      const nlohmann::json& mode = sampler[key];  // a non-negative integer: check_unsigned_members
      if (mode != TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE && mode != TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT &&
          mode != TINYGLTF_TEXTURE_WRAP_REPEAT)
        throw scene_error(path, indexed("samplers", i) + "." + key,
                          "value " + shortened(mode.dump()) +
                              " is not a glTF wrap mode: 33071 (CLAMP_TO_EDGE), 33648 (MIRRORED_REPEAT) or 10497 (REPEAT)");
    }
}

// URIs in glTF are percent-encoded ("my%20image.png").
std::string decode_uri(const std::string& uri) {
  std::string out;
  for (size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(static_cast<unsigned char>(uri[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(uri[i + 2]))) {
      out += char(std::stoi(uri.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

// glTF URIs are relative paths or data: URIs. tinygltf joined an absolute path or a file:// URI to
// the file's folder: an image that exists "could not be decoded" or was "not found", a buffer too.
void check_relative_uris(const std::string& path, const nlohmann::json& gltf) {
  for (const char* list : {"buffers", "images"}) {
    auto items = gltf.find(list);
    if (items == gltf.end() || !items->is_array()) continue;
    for (size_t i = 0; i < items->size(); ++i) {
      const nlohmann::json& item = (*items)[i];
      if (!item.is_object() || !item.contains("uri") || !item["uri"].is_string()) continue;
      const std::string uri = decode_uri(item["uri"].get_ref<const std::string&>());  // as tinygltf reads it: %2F is /
      const bool drive = uri.size() >= 3 && std::isalpha(static_cast<unsigned char>(uri[0])) && uri[1] == ':' &&
                         (uri[2] == '/' || uri[2] == '\\');  // a Windows path, C:/ or C:\ (backslash)
      const bool absolute = !uri.empty() && (uri[0] == '/' || uri[0] == '\\' || drive);
      if (!absolute && lowercase(uri.substr(0, 5)) != "file:") continue;
      const std::string what = std::string(list) == "images" ? "image" : "buffer";
      throw scene_error(path, indexed(list, i) + ".uri",
                        what + " URI \"" + shortened(uri) +
                            "\" is an absolute path; glTF URIs are relative to the .gltf or .glb file's folder");
    }
  }
}

// A .glb's layout (spec 4.4): a 12-byte header ("glTF", version 2, the total length), a JSON chunk,
// then optionally a BIN chunk; each chunk is its length, its type and its data, 4-byte aligned.
// Later chunks are extensions' and ignored, as the spec asks.
struct glb_layout {
  size_t json_length = 0;            // the JSON chunk's data starts at byte 20
  std::optional<size_t> bin_length;  // the BIN chunk's data length, when there is one
};

uint32_t little_endian_u32(const std::string& bytes, size_t at) {
  const auto byte = [&](size_t k) { return uint32_t(static_cast<unsigned char>(bytes[at + k])); };
  return byte(0) | byte(1) << 8 | byte(2) << 16 | byte(3) << 24;
}

std::string little_endian_bytes(size_t v) { return {char(v), char(v >> 8), char(v >> 16), char(v >> 24)}; }

// A chunk type as messages quote it: "JSON", or its bytes in hex when they are not printable.
std::string chunk_type_text(const std::string& bytes, size_t at) {
  const std::string type = bytes.substr(at, 4);
  if (std::all_of(type.begin(), type.end(), [](char c) { return c >= 32 && c < 127; })) return "\"" + type + "\"";
  char hex[32];
  std::snprintf(hex, sizeof hex, "(bytes) %02X %02X %02X %02X", unsigned(static_cast<unsigned char>(type[0])),
                unsigned(static_cast<unsigned char>(type[1])), unsigned(static_cast<unsigned char>(type[2])),
                unsigned(static_cast<unsigned char>(type[3])));
  return hex;
}

// Says plainly what is wrong instead of tinygltf's "Invalid glTF binary." or "Invalid type for
// chunk1 data.", and refuses what tinygltf let through (a container version 1).
glb_layout check_glb(const std::string& path, const std::string& bytes) {
  const auto refuse = [&](const std::string& problem) { throw scene_error(path, "", problem); };
  const size_t size = bytes.size();
  if (size < 4 || bytes.compare(0, 4, "glTF") != 0)
    refuse("not a binary glTF (.glb) file: it does not start with the bytes \"glTF\"");
  if (size < 12) refuse("truncated .glb file: shorter than its 12-byte header");
  const uint32_t version = little_endian_u32(bytes, 4);
  if (version != 2)
    refuse("the .glb header gives container version " + std::to_string(version) + "; Relief reads version 2 (glTF 2.0)");
  const uint32_t length = little_endian_u32(bytes, 8);
  if (length > size)
    refuse("truncated .glb file: its header says " + std::to_string(length) + " bytes, the file has " + std::to_string(size));
  if (length < size)
    refuse("the .glb header says " + std::to_string(length) + " bytes, but the file has " + std::to_string(size) +
           "; they must be equal");
  if (size < 20) refuse("truncated .glb file: it ends before the JSON chunk's 8-byte header");
  glb_layout layout;
  layout.json_length = little_endian_u32(bytes, 12);
  if (bytes.compare(16, 4, "JSON") != 0)
    refuse("the first chunk has type " + chunk_type_text(bytes, 16) + ", not \"JSON\": a .glb starts with its JSON chunk");
  if (layout.json_length == 0) refuse("the JSON chunk is empty");
  if (layout.json_length > size - 20)
    refuse("the JSON chunk's length (" + std::to_string(layout.json_length) + " bytes) runs past the end of the file (" +
           std::to_string(size) + " bytes)");
  if (layout.json_length % 4 != 0)
    refuse("the JSON chunk's length (" + std::to_string(layout.json_length) +
           " bytes) is not a multiple of 4; glTF pads every chunk to a 4-byte boundary");
  const size_t bin = 20 + layout.json_length;  // the second chunk's header
  if (bin == size) return layout;
  if (size - bin < 8)
    refuse(std::to_string(size - bin) + " bytes after the JSON chunk are too few for a chunk's 8-byte header");
  if (bytes.compare(bin + 4, 4, std::string("BIN\0", 4)) != 0)
    refuse("the chunk after the JSON chunk (at byte " + std::to_string(bin) + ") has type " + chunk_type_text(bytes, bin + 4) +
           ", not \"BIN\": only a BIN chunk may follow the JSON chunk");
  layout.bin_length = little_endian_u32(bytes, bin);
  if (*layout.bin_length > size - bin - 8)
    refuse("the BIN chunk's length (" + std::to_string(*layout.bin_length) + " bytes) runs past the end of the file (" +
           std::to_string(size) + " bytes)");
  if (*layout.bin_length % 4 != 0)
    refuse("the BIN chunk's length (" + std::to_string(*layout.bin_length) +
           " bytes) is not a multiple of 4; glTF pads every chunk to a 4-byte boundary");
  return layout;
}

// A buffer whose data URI or file holds more than its byteLength, which the spec allows (buffer.byteLength:
// the resource MUST be at least that long) and tinygltf refuses: it is read whole, then cut to byteLength.
struct longer_buffer {
  size_t index;
  uint64_t byte_length;  // as the file declares it
  uint64_t holds;        // what the resource holds
};

// Each buffer's resource holds at least byteLength bytes: a data URI, a file beside the glTF, or a .glb's
// BIN chunk. tinygltf's messages for a short one ("Failed to decode 'uri'", "File size mismatch")
// did not name the buffer, nor did its "File not found : a.bin" for a missing one or a folder.
// Returns the buffers whose resource is longer.
std::vector<longer_buffer> check_buffer_resources(const std::string& path, const nlohmann::json& gltf,
                                                  const std::optional<glb_layout>& glb) {
  std::vector<longer_buffer> longer;
  auto buffers = gltf.find("buffers");
  if (buffers == gltf.end() || !buffers->is_array()) return longer;
  for (size_t i = 0; i < buffers->size(); ++i) {
    const nlohmann::json& buffer = (*buffers)[i];
    const std::string where = indexed("buffers", i);
    if (!buffer.is_object() || !buffer.contains("byteLength") || !buffer["byteLength"].is_number_unsigned())
      continue;  // tinygltf says what is missing
    const uint64_t declared = buffer["byteLength"].get<uint64_t>();
    const auto too_short = [&](const std::string& resource, uint64_t holds) {  // "its data URI", "buffer file a.bin"
      throw scene_error(path, where,
                        resource + " holds " + std::to_string(holds) + " bytes, but " +
                            (resource.rfind("its ", 0) == 0 ? "its" : "the buffer's") + " byteLength says " +
                            std::to_string(declared));
    };
    uint64_t holds = 0;
    if (!buffer.contains("uri")) {
      if (!glb || i != 0)
        throw scene_error(path, where, "the buffer has no uri; only the first buffer of a .glb may leave it out (for the BIN chunk)");
      if (!glb->bin_length) throw scene_error(path, where, "the buffer has no uri, and the .glb has no BIN chunk to hold it");
      if (*glb->bin_length < declared) too_short("the .glb's BIN chunk", *glb->bin_length);
      continue;  // tinygltf reads the first byteLength bytes of a longer BIN chunk itself
    }
    if (!buffer["uri"].is_string()) continue;
    const std::string& uri = buffer["uri"].get_ref<const std::string&>();
    if (uri.compare(0, 5, "data:") == 0) {
      const std::string marker = ";base64,";
      size_t start = uri.find(marker);
      if (start == std::string::npos) continue;  // tinygltf says it cannot decode it
      start += marker.size();
      size_t end = uri.size();
      size_t padding = 0;
      while (end > start && uri[end - 1] == '=' && padding < 2) --end, ++padding;
      const size_t characters = end - start;
      if ((characters + padding) % 4 != 0) continue;  // not valid base64: tinygltf says so
      holds = characters * 3 / 4;
      if (holds < declared) too_short("its data URI", holds);
    } else {
      const fs::path file = (fs::path(path).parent_path() / decode_uri(uri)).lexically_normal();
      std::error_code ec;
      if (fs::is_directory(file, ec)) throw scene_error(path, where + ".uri", "the buffer file " + file.string() + " is a folder");
      if (!fs::exists(file, ec)) throw scene_error(path, where + ".uri", "buffer file not found: " + file.string());
      if (!fs::is_regular_file(file, ec)) continue;  // tinygltf says what it cannot read
      holds = fs::file_size(file, ec);
      if (ec) continue;
      if (holds < declared) too_short("buffer file " + file.string(), holds);
    }
    if (holds > declared) longer.push_back({i, declared, holds});
  }
  return longer;
}

// tinygltf's image loader, which fails the whole load for an image it cannot decode, made to note the
// image instead: only an image that a material uses is an error (decode_image), one that nothing uses
// a warning (warn_unusable_images), as for a missing image file.
bool decode_or_note_image(tinygltf::Image* image, const int index, std::string*, std::string* warning, int width,
                          int height, const unsigned char* bytes, int size, void* undecoded) {
  std::string error;
  if (!tinygltf::LoadImageData(image, index, &error, warning, width, height, bytes, size, nullptr))
    static_cast<undecoded_images*>(undecoded)->insert(index);
  return true;
}

// tinygltf's warnings for an image file it could not read ("File not found : a.png", "Failed to load
// external 'uri' for image[0]"): Relief names the image and its file itself. Buffers' files are
// required, so tinygltf reports them as errors, never in these warnings.
bool image_file_warning(const std::string& line) {
  for (const char* start : {"File not found : ", "File read error : ", "File is empty : ", "Failed to load external 'uri' for image["})
    if (line.rfind(start, 0) == 0) return true;
  return false;
}

// A skin without inverseBindMatrices is legal (identity matrices, the spec says), though tinygltf
// reports it among the problems it loaded past.
bool optional_member_message(const std::string& line) {
  return line.rfind("'inverseBindMatrices' property is missing in Skin", 0) == 0;
}

tinygltf::Model load_model(const std::string& path, undecoded_images& undecoded) {
  if (!fs::exists(path)) throw scene_error(path, "", "file not found");
  if (fs::is_directory(path)) throw scene_error(path, "", "is a folder, not a file");
  if (!fs::is_regular_file(path)) throw scene_error(path, "", "is not a regular file (a FIFO, device or socket)");  // read more than once
  std::string extension = lowercase(fs::path(path).extension().string());
  if (extension != ".gltf" && extension != ".glb")
    throw scene_error(path, "", "not a glTF file: expected the extension .gltf or .glb");

  // The whole file, which tinygltf reads from memory: a .glb's chunks are checked first, and a
  // buffer longer than its byteLength needs the JSON that tinygltf sees changed.
  std::string bytes = read_file(path);
  std::optional<glb_layout> glb;
  if (extension == ".glb") glb = check_glb(path, bytes);
  if (glb && glb->bin_length == size_t(0)) {
    // An empty BIN chunk, which the spec asks to leave out, and tinygltf refuses: it is left out.
    bytes.resize(20 + glb->json_length);
    bytes.replace(8, 4, little_endian_bytes(bytes.size()));
  }
  const char* json = glb ? bytes.data() + 20 : bytes.data();
  const size_t json_size = glb ? glb->json_length : bytes.size();

  if (json_nesting_depth(json, json_size) > max_json_nesting)
    throw scene_error(path, "", "cannot read glTF: its JSON nests deeper than " + std::to_string(max_json_nesting) + " levels");
  // Checks of what tinygltf would misread; a file that is not JSON is left to its message.
  nlohmann::json gltf = nlohmann::json::parse(json, json + json_size, nullptr, false);
  std::vector<longer_buffer> longer;
  bool rewritten = false;  // members tinygltf would misread, written as it reads them
  if (!gltf.is_discarded()) {
    rewritten = check_unsigned_members(path, gltf, "");
    check_node_transforms(path, gltf);
    check_cameras(path, gltf);
    check_samplers(path, gltf);
    check_relative_uris(path, gltf);
    longer = check_buffer_resources(path, gltf, glb);
  }
  // tinygltf wants byteLength to be what the resource holds: it is told so, and the data cut after.
  if (!longer.empty() || rewritten) {
    for (const longer_buffer& buffer : longer) gltf["buffers"][buffer.index]["byteLength"] = buffer.holds;
    std::string changed = gltf.dump();
    if (glb) {
      changed.resize((changed.size() + 3) / 4 * 4, ' ');  // JSON chunks are padded with spaces
      const std::string rest = bytes.substr(20 + glb->json_length);
      bytes = bytes.substr(0, 8) + little_endian_bytes(20 + changed.size() + rest.size()) +
              little_endian_bytes(changed.size()) + "JSON" + changed + rest;
    } else {
      bytes = std::move(changed);
    }
  }

  tinygltf::TinyGLTF loader;
  loader.SetFsCallbacks({regular_file_exists, unexpanded_path, read_regular_file, tinygltf::WriteWholeFile, nullptr});
  loader.SetImageLoader(decode_or_note_image, &undecoded);
  tinygltf::Model model;
  std::string error, warning;
  const std::string base_dir = fs::path(path).parent_path().string();
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  bool ok = false;
  try {
    ok = glb ? loader.LoadBinaryFromMemory(&model, &error, &warning, data, unsigned(bytes.size()), base_dir)
             : loader.LoadASCIIFromString(&model, &error, &warning, bytes.data(), unsigned(bytes.size()), base_dir);
  } catch (const std::exception& e) {
    throw scene_error(path, "", "cannot read glTF: " + first_line_trimmed(e.what()));
  }
  log_tinygltf_messages(path, warning, image_file_warning);
  if (!ok)
    throw scene_error(path, "",
                      "cannot read glTF: " +
                          (error.empty() ? std::string("unknown error") : first_line_trimmed(error)));
  log_tinygltf_messages(path, error, optional_member_message);  // problems tinygltf chose to load past
  for (const longer_buffer& buffer : longer)
    if (buffer.index < model.buffers.size()) model.buffers[buffer.index].data.resize(size_t(buffer.byte_length));
  return model;
}

void check_required_extensions(const import_context& ctx) {
  const auto& required = ctx.model.extensionsRequired;
  for (size_t i = 0; i < required.size(); ++i)
    if (!supported_extensions.count(required[i]))
      fail(ctx, indexed("extensionsRequired", i),
           "the file requires the glTF extension " + required[i] + ", which Relief does not support");
}

// An extension the file uses but does not require is one it renders without, as the spec allows, but
// not as written: KHR_materials_unlit rendered lit, without a word. Said once, naming them all.
void warn_unsupported_extensions(const import_context& ctx) {
  std::vector<std::string> unsupported;
  for (const std::string& name : ctx.model.extensionsUsed)
    if (!supported_extensions.count(name) && std::find(unsupported.begin(), unsupported.end(), name) == unsupported.end())
      unsupported.push_back(name);
  if (unsupported.empty()) return;
  std::string names;
  for (const std::string& name : unsupported) names += (names.empty() ? "" : ", ") + name;
  warn(ctx, "extensionsUsed lists " + std::string(unsupported.size() > 1 ? "glTF extensions" : "a glTF extension") + " that Relief does not " +
                "support: " + names + "; ignored, so the file renders as it would without " +
                (unsupported.size() > 1 ? "them" : "it"));
}

// glTF 2.x only: a later major version may change what any member means (the spec's asset.version
// rule), and asset.minVersion names the oldest reader that can load the file.
void check_version(const import_context& ctx) {
  auto parse = [&](const std::string& text, const std::string& where) {
    int major = 0, minor = 0;
    char end = 0;
    if (std::sscanf(text.c_str(), "%d.%d%c", &major, &minor, &end) != 2 || major < 0 || minor < 0)
      fail(ctx, where, "\"" + text + "\" is not a version of the form major.minor");
    return std::pair<int, int>(major, minor);
  };
  const tinygltf::Asset& asset = ctx.model.asset;
  if (asset.version.empty()) {
    warn(ctx, "asset.version is missing; read as glTF 2.0");
  } else if (parse(asset.version, "asset.version").first != 2) {
    fail(ctx, "asset.version", "glTF " + asset.version + " is not supported: Relief reads glTF 2.x");
  }
  if (!asset.minVersion.empty() && parse(asset.minVersion, "asset.minVersion") > std::pair<int, int>(2, 0))
    fail(ctx, "asset.minVersion",
         "the file needs a reader of glTF " + asset.minVersion + " or later: Relief reads glTF 2.0");
}

// ---- accessors ----

// An accessor's elements, checked against its buffer view and buffer: in the buffer, or in `owned`
// where they are made (zeros for an accessor without a buffer view, or sparse values written over).
struct accessor_view {
  const unsigned char* bytes = nullptr;  // first element
  size_t stride = 0;
  size_t count = 0;
  int component_type = 0;
  size_t component_size = 0;
  int components = 0;
  bool normalized = false;
  std::shared_ptr<const std::vector<unsigned char>> owned;  // what `bytes` points into, when not a buffer
  const unsigned char* element(size_t i) const { return bytes + i * stride; }
};

const char* accessor_type_name(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return "SCALAR";
    case TINYGLTF_TYPE_VEC2: return "VEC2";
    case TINYGLTF_TYPE_VEC3: return "VEC3";
    case TINYGLTF_TYPE_VEC4: return "VEC4";
    case TINYGLTF_TYPE_MAT2: return "MAT2";
    case TINYGLTF_TYPE_MAT3: return "MAT3";
    case TINYGLTF_TYPE_MAT4: return "MAT4";
  }
  return "unknown";
}

size_t component_size(int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
  }
  return 0;  // not a glTF 2.0 component type (INT and DOUBLE are not allowed)
}

// Buffer view `index`, which `user` ("accessor 3") refers to, checked to lie inside its buffer.
std::pair<const unsigned char*, const tinygltf::BufferView*> buffer_view_data(const import_context& ctx, int index,
                                                                             const std::string& user,
                                                                             const std::string& where) {
  const tinygltf::Model& model = ctx.model;
  if (index < 0 || size_t(index) >= model.bufferViews.size())
    fail(ctx, where, user + " refers to buffer view " + std::to_string(index) + ", which does not exist");
  const tinygltf::BufferView& view = model.bufferViews[size_t(index)];
  std::string view_name = "buffer view " + std::to_string(index);
  if (view.buffer < 0 || size_t(view.buffer) >= model.buffers.size())
    fail(ctx, where, view_name + " refers to buffer " + std::to_string(view.buffer) +
                         ", which does not exist");
  const std::vector<unsigned char>& data = model.buffers[size_t(view.buffer)].data;
  if (view.byteOffset > data.size() || view.byteLength > data.size() - view.byteOffset)
    fail(ctx, where,
         view_name + " (bytes " + std::to_string(view.byteOffset) + " to " +
             std::to_string(view.byteOffset + view.byteLength) + ") lies outside buffer " +
             std::to_string(view.buffer) + " (" + std::to_string(data.size()) + " bytes)");
  return {data.data() + view.byteOffset, &view};
}

// `count` tightly packed elements of `element_size` bytes at `offset` into buffer view `index`, as
// a sparse accessor's indices and values are.
const unsigned char* packed_elements(const import_context& ctx, int index, size_t offset, size_t count,
                                     size_t element_size, const std::string& user, const std::string& where) {
  auto [bytes, view] = buffer_view_data(ctx, index, user, where);
  if (offset > view->byteLength || count > (view->byteLength - offset) / element_size)
    fail(ctx, where,
         user + " (byteOffset " + std::to_string(offset) + ", " + std::to_string(count) + " elements of " +
             std::to_string(element_size) + " bytes) reads past the end of buffer view " + std::to_string(index) +
             " (" + std::to_string(view->byteLength) + " bytes)");
  return bytes + offset;
}

uint32_t read_unsigned(const unsigned char* p, int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return p[0];
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    default: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
}

// glTF's sparse storage (spec 3.6.2.3): `sparse.count` elements, at strictly increasing indices,
// replace those of the accessor's data (`elements`, tightly packed).
void write_sparse_values(const import_context& ctx, const tinygltf::Accessor& accessor, const std::string& name,
                         size_t element_size, std::vector<unsigned char>& elements, const std::string& where) {
  const auto& sparse = accessor.sparse;
  if (sparse.count < 1 || size_t(sparse.count) > accessor.count)
    fail(ctx, where,
         name + " has sparse.count " + std::to_string(sparse.count) + "; glTF requires 1 to the accessor's count (" +
             std::to_string(accessor.count) + ")");
  const int index_type = sparse.indices.componentType;
  if (index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
      index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
    fail(ctx, where,
         name + " has sparse.indices.componentType " + std::to_string(index_type) +
             "; glTF requires 5121, 5123 or 5125 (unsigned byte, short or int)");
  const size_t count = size_t(sparse.count), index_size = component_size(index_type);
  const unsigned char* indices = packed_elements(ctx, sparse.indices.bufferView, size_t(sparse.indices.byteOffset), count,
                                                 index_size, name + "'s sparse.indices", where);
  const unsigned char* values = packed_elements(ctx, sparse.values.bufferView, size_t(sparse.values.byteOffset), count,
                                                element_size, name + "'s sparse.values", where);
  for (size_t k = 0; k < count; ++k) {
    const uint32_t index = read_unsigned(indices + k * index_size, index_type);
    if (index >= accessor.count)
      fail(ctx, where,
           name + "'s sparse index " + std::to_string(k) + " is " + std::to_string(index) + ", but the accessor has only " +
               std::to_string(accessor.count) + " elements");
    if (k > 0 && index <= read_unsigned(indices + (k - 1) * index_size, index_type))
      fail(ctx, where,
           name + "'s sparse index " + std::to_string(k) + " (" + std::to_string(index) +
               ") is not above the one before it; glTF requires sparse indices to strictly increase");
    std::memcpy(elements.data() + index * element_size, values + k * element_size, element_size);
  }
}

// `where` is the JSON path of the reference (e.g. "meshes[0].primitives[1].attributes.POSITION").
// The one place accessors are read: every other reader goes through the view this returns.
accessor_view view_accessor(const import_context& ctx, int index, int expected_type,
                            const std::string& where) {
  const tinygltf::Model& model = ctx.model;
  std::string name = "accessor " + std::to_string(index);
  if (index < 0 || size_t(index) >= model.accessors.size()) fail(ctx, where, name + " does not exist");
  const tinygltf::Accessor& accessor = model.accessors[size_t(index)];
  if (accessor.type != expected_type)
    fail(ctx, where,
         name + " has type " + accessor_type_name(accessor.type) + ", expected " +
             accessor_type_name(expected_type));
  size_t size = component_size(accessor.componentType);
  if (size == 0)
    fail(ctx, where, name + " has an invalid componentType " + std::to_string(accessor.componentType));
  int components = tinygltf::GetNumComponentsInType(uint32_t(accessor.type));
  size_t element_size = size * size_t(components);

  accessor_view out;
  out.count = accessor.count;
  out.stride = element_size;
  out.component_type = accessor.componentType;
  out.component_size = size;
  out.components = components;
  out.normalized = accessor.normalized;

  if (accessor.bufferView >= 0) {
    auto [view_bytes, view] = buffer_view_data(ctx, accessor.bufferView, name, where);
    std::string view_name = "buffer view " + std::to_string(accessor.bufferView);
    size_t stride = view->byteStride != 0 ? view->byteStride : element_size;
    if (stride < element_size)
      fail(ctx, where,
           view_name + " has byteStride " + std::to_string(stride) + ", less than the " +
               std::to_string(element_size) + " bytes of one element of " + name);
    if (out.count > 0) {
      // Written as divisions so that no product can overflow for absurd counts.
      size_t length = view->byteLength, offset = accessor.byteOffset;
      if (offset > length || element_size > length - offset ||
          out.count - 1 > (length - offset - element_size) / stride)
        fail(ctx, where,
             name + " (byteOffset " + std::to_string(offset) + ", count " +
                 std::to_string(out.count) + ", stride " + std::to_string(stride) +
                 ") reads past the end of " + view_name + " (" + std::to_string(length) + " bytes)");
      out.bytes = view_bytes + offset;
    }
    out.stride = stride;
    if (!accessor.sparse.isSparse) return out;
  } else if (accessor.count > (size_t(1) << 24)) {
    // Nothing in the file bounds the count of an accessor without data: a 100-byte file asked for
    // 2^32 elements, 48 GB of zeros. 2^24 is more vertices than a glTF mesh has in practice.
    fail(ctx, where,
         name + " has no bufferView and a count of " + std::to_string(accessor.count) +
             "; Relief makes at most 2^24 (16777216) elements of zeros");
  }

  // Without a buffer view the elements start as zeros (spec: accessor.bufferView); sparse values
  // are then written over them, or over a copy of the buffer view's elements.
  auto elements = std::make_shared<std::vector<unsigned char>>(out.count * element_size, 0);
  if (out.bytes)
    for (size_t i = 0; i < out.count; ++i) std::memcpy(elements->data() + i * element_size, out.element(i), element_size);
  if (accessor.sparse.isSparse) write_sparse_values(ctx, accessor, name, element_size, *elements, where);
  out.bytes = elements->data();
  out.stride = element_size;
  out.owned = std::move(elements);
  return out;
}

// One component as a float; normalized integers map to [0, 1] or [-1, 1] as the glTF spec says.
// glTF data is little-endian, as every machine Relief runs on.
float read_component(const unsigned char* p, int component_type, bool normalized) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? p[0] / 255.0f : float(p[0]);
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      int8_t v;
      std::memcpy(&v, p, 1);
      return normalized ? std::max(v / 127.0f, -1.0f) : float(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? v / 65535.0f : float(v);
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(v / 32767.0f, -1.0f) : float(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return float(v);
    }
  }
  return 0;
}

std::vector<float> read_floats(const accessor_view& view) {
  std::vector<float> out(view.count * size_t(view.components));
  for (size_t i = 0; i < view.count; ++i) {
    const unsigned char* element = view.element(i);
    for (int k = 0; k < view.components; ++k)
      out[i * view.components + k] = read_component(element + k * view.component_size,
                                                    view.component_type, view.normalized);
  }
  return out;
}

std::vector<uint32_t> read_indices(const import_context& ctx, const accessor_view& view,
                                   const std::string& where) {
  if (view.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
      view.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
      view.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
    fail(ctx, where, "indices must be unsigned bytes, shorts or ints");
  std::vector<uint32_t> out(view.count);
  for (size_t i = 0; i < view.count; ++i) out[i] = read_unsigned(view.element(i), view.component_type);
  return out;
}

// ---- meshes ----

// glTF's triangle topologies as a flat triangle list, vertex order as in the glTF spec (3.7.2.1).
std::vector<int> triangle_list(int mode, const std::vector<uint32_t>& v) {
  std::vector<int> out;
  size_t n = v.size();
  if (mode == TINYGLTF_MODE_TRIANGLES) {
    out.assign(v.begin(), v.begin() + (n / 3) * 3);
  } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
    // Every other triangle of a strip is flipped to keep the winding consistent.
    for (size_t i = 0; i + 2 < n; ++i) {
      bool odd = i % 2 == 1;
      out.insert(out.end(), {int(v[i]), int(v[odd ? i + 2 : i + 1]), int(v[odd ? i + 1 : i + 2])});
    }
  } else if (mode == TINYGLTF_MODE_TRIANGLE_FAN) {
    for (size_t i = 0; i + 2 < n; ++i) out.insert(out.end(), {int(v[i + 1]), int(v[i + 2]), int(v[0])});
  }
  return out;
}

const char* mode_name(int mode) {
  switch (mode) {
    case TINYGLTF_MODE_POINTS: return "POINTS";
    case TINYGLTF_MODE_LINE: return "LINES";
    case TINYGLTF_MODE_LINE_LOOP: return "LINE_LOOP";
    case TINYGLTF_MODE_LINE_STRIP: return "LINE_STRIP";
  }
  return "unknown";
}

// glTF splits a vertex wherever its UV or normal changes (a textured box has 24 vertices, not 8): as a
// subdivision cage it falls apart into separate patches with slits along every seam. A cage therefore
// merges the vertices at equal positions, as an OBJ shares one `v` among faces with their own `vt`:
// UVs, normals and tangents keep the file's vertex numbers as their face-varying indices, so the seams
// stay UV seams. Colours stay indexed like positions, the first merged vertex's (a subdivided surface
// carries no vertex colours).
void weld_positions(polygon_mesh& mesh) {
  std::map<std::tuple<float, float, float>, int> welded;  // exact equality (NaN was refused; -0 meets +0)
  std::vector<int> welded_from(mesh.positions.size());
  std::vector<vec3> positions;
  std::vector<vec4> colors;
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    const vec3 p = mesh.positions[i];
    auto [it, inserted] = welded.try_emplace({p.x, p.y, p.z}, int(positions.size()));
    if (inserted) {
      positions.push_back(p);
      if (!mesh.colors.empty()) colors.push_back(mesh.colors[i]);
    }
    welded_from[i] = it->second;
  }
  for (int& v : mesh.face_vertices) v = welded_from[size_t(v)];
  mesh.positions = std::move(positions);
  if (!mesh.colors.empty()) mesh.colors = std::move(colors);
}

// The skinning matrix of each of a skinned primitive's vertices (spec 3.7.3): the sum over its
// JOINTS_n / WEIGHTS_n sets of weight * joints[joint], with `joints` the skin's joint world matrices
// times their inverse bind matrices. Weights that do not sum to 1 are normalized, as three.js does.
std::vector<mat4> vertex_skin_matrices(import_context& ctx, const tinygltf::Primitive& primitive, const std::vector<mat4>& joints,
                                       const std::string& skin_where, const std::string& attributes, size_t vertex_count) {
  std::vector<mat4> out(vertex_count, mat4(0));
  std::vector<float> total(vertex_count, 0);
  size_t sets = 0;
  for (;; ++sets) {
    const std::string joints_name = "JOINTS_" + std::to_string(sets), weights_name = "WEIGHTS_" + std::to_string(sets);
    const auto joints_found = primitive.attributes.find(joints_name), weights_found = primitive.attributes.find(weights_name);
    if (joints_found == primitive.attributes.end() && weights_found == primitive.attributes.end()) break;
    if (joints_found == primitive.attributes.end() || weights_found == primitive.attributes.end())
      fail(ctx, attributes,
           "the primitive has " + (joints_found == primitive.attributes.end() ? weights_name + " but no " + joints_name
                                                                               : joints_name + " but no " + weights_name) +
               "; skin attributes come in pairs");
    const std::string joints_at = attributes + "." + joints_name, weights_at = attributes + "." + weights_name;
    const accessor_view joint_view = view_accessor(ctx, joints_found->second, TINYGLTF_TYPE_VEC4, joints_at);
    if ((joint_view.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
         joint_view.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) ||
        joint_view.normalized)
      fail(ctx, joints_at,
           "joint indices must be unsigned bytes or shorts (componentType 5121 or 5123, not normalized), not componentType " +
               std::to_string(joint_view.component_type) + (joint_view.normalized ? " normalized" : ""));
    const accessor_view weight_view = view_accessor(ctx, weights_found->second, TINYGLTF_TYPE_VEC4, weights_at);
    if (weight_view.component_type != TINYGLTF_COMPONENT_TYPE_FLOAT &&
        !(weight_view.normalized && (weight_view.component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                                     weight_view.component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT)))
      fail(ctx, weights_at,
           "weights must be floats or normalized unsigned bytes or shorts (componentType 5126, 5121 or 5123), not componentType " +
               std::to_string(weight_view.component_type) + (weight_view.normalized ? " normalized" : ""));
    for (const accessor_view* view : {&joint_view, &weight_view})
      if (view->count != vertex_count)
        fail(ctx, view == &joint_view ? joints_at : weights_at,
             std::to_string(view->count) + " elements, but POSITION has " + std::to_string(vertex_count));
    const std::vector<float> weights = read_floats(weight_view);
    for (size_t i = 0; i < vertex_count; ++i)
      for (size_t k = 0; k < 4; ++k) {
        const uint32_t joint = read_unsigned(joint_view.element(i) + k * joint_view.component_size, joint_view.component_type);
        if (joint >= joints.size())
          fail(ctx, joints_at,
               "element " + std::to_string(i) + " names joint " + std::to_string(joint) + ", but " + skin_where + " has " +
                   std::to_string(joints.size()) + " joint" + (joints.size() == 1 ? "" : "s"));
        const float weight = weights[4 * i + k];
        if (!(weight >= 0) || !std::isfinite(weight))
          fail(ctx, weights_at,
               "element " + std::to_string(i) + " has weight " + number_text(weight) + "; skin weights are finite and at least 0");
        if (weight == 0) continue;
        out[i] += weight * joints[joint];
        total[i] += weight;
      }
  }
  if (sets == 0)
    fail(ctx, attributes, "the node has a skin (" + skin_where + "), but the primitive has no JOINTS_0 and WEIGHTS_0");
  for (size_t i = 0; i < vertex_count; ++i) {
    if (!(total[i] > 0))
      fail(ctx, attributes + ".WEIGHTS_0", "vertex " + std::to_string(i) + " has no weight above 0; a skinned vertex needs one");
    // The spec asks for a sum of 1; quantized weights round (four bytes are off by up to 2/255).
    if (std::abs(total[i] - 1) > 0.01f)
      warn_once(ctx, ctx.warned_skin_weights,
                "skin weights should sum to 1; they are normalized (first: " + attributes + ".WEIGHTS_0, vertex " +
                    std::to_string(i) + ", sum " + number_text(total[i]) + ")");
    out[i] /= total[i];
    for (int column = 0; column < 4; ++column)
      for (int row = 0; row < 4; ++row)
        if (!std::isfinite(out[i][column][row]))
          fail(ctx, attributes + ".WEIGHTS_0", "vertex " + std::to_string(i) + "'s skinning matrix is past a float's range");
  }
  return out;
}

// n transformed as a normal by m's linear part (its inverse transpose, as the cofactor matrix times
// the sign of the determinant, so that a collapsing m gives no infinities), normalized; `n` itself
// (normalized) where m collapses it.
vec3 skinned_normal(const mat4& m, vec3 n) {
  const glm::mat3 a(m);
  const glm::mat3 cofactor(glm::cross(a[1], a[2]), glm::cross(a[2], a[0]), glm::cross(a[0], a[1]));
  const vec3 out = (glm::determinant(a) < 0 ? -1.0f : 1.0f) * (cofactor * n);
  const float length = glm::length(out);
  if (length > 0 && std::isfinite(length)) return out / length;
  const float own = glm::length(n);
  return own > 0 ? n / own : n;
}

// The UV set a primitive's mesh carries: the one its material's textures read (material_uv_set).
int primitive_uv_set(const import_context& ctx, const tinygltf::Primitive& primitive) {
  if (ctx.options.material_override >= 0 || primitive.material < 0 ||
      size_t(primitive.material) >= ctx.material_uv_sets.size())
    return 0;
  return ctx.material_uv_sets[size_t(primitive.material)];
}

// One polygon_mesh per (mesh, primitive, morph weights, skin), shared by every node that instances the
// mesh with those weights (none: all zero) and skin (-1: none; `joints` its joint matrices, from
// skin_joint_matrices). A skinned mesh's vertices are posed in the file's root space. Returns the
// scene mesh index, or -1 for a primitive that is skipped (points, lines).
int import_primitive(import_context& ctx, int mesh_index, int primitive_index, const std::vector<float>& weights,
                     int skin = -1, const std::vector<mat4>& joints = {}) {
  const import_context::primitive_key key{mesh_index, primitive_index, weights, skin};
  auto cached = ctx.primitive_meshes.find(key);
  if (cached != ctx.primitive_meshes.end()) return cached->second;
  int& result = ctx.primitive_meshes[key];
  result = -1;

  const tinygltf::Primitive& primitive =
      ctx.model.meshes[size_t(mesh_index)].primitives[size_t(primitive_index)];
  std::string where = indexed(indexed("meshes", size_t(mesh_index)) + ".primitives", size_t(primitive_index));

  int mode = primitive.mode < 0 ? TINYGLTF_MODE_TRIANGLES : primitive.mode;
  if (mode == TINYGLTF_MODE_POINTS || mode == TINYGLTF_MODE_LINE || mode == TINYGLTF_MODE_LINE_LOOP ||
      mode == TINYGLTF_MODE_LINE_STRIP) {
    if (ctx.warned_modes.insert(mode).second)
      warn(ctx, std::string(mode_name(mode)) + " primitives are skipped: Relief renders triangles only (first: " + where + ")");
    return -1;
  }
  if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
      mode != TINYGLTF_MODE_TRIANGLE_FAN)
    fail(ctx, where + ".mode", "unknown primitive mode " + std::to_string(mode));

  auto attribute = [&](const char* name) {
    auto it = primitive.attributes.find(name);
    return it == primitive.attributes.end() ? -1 : it->second;
  };
  std::string attributes = where + ".attributes";
  if (attribute("POSITION") < 0) fail(ctx, attributes, "the primitive has no POSITION attribute");

  // Core glTF keeps geometry in floats; other component types need KHR_mesh_quantization. They are
  // read the same either way, but a file that uses them without saying so was written wrongly.
  auto check_component_type = [&](const accessor_view& view, const std::string& name) {
    if (ctx.declares_quantization || view.component_type == TINYGLTF_COMPONENT_TYPE_FLOAT) return;
    bool core = (name.rfind("TEXCOORD_", 0) == 0 || name.rfind("COLOR_", 0) == 0) && view.normalized &&
                (view.component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                 view.component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT);
    if (!core)
      warn_once(ctx, ctx.warned_quantization,
                "attributes stored as integers need KHR_mesh_quantization, which the file does not list in "
                "extensionsUsed; read as that extension says (first: " + attributes + "." + name + ")");
  };
  accessor_view position_view = view_accessor(ctx, attribute("POSITION"), TINYGLTF_TYPE_VEC3, attributes + ".POSITION");
  check_component_type(position_view, "POSITION");
  std::vector<float> positions = read_floats(position_view);
  size_t vertex_count = positions.size() / 3;
  if (vertex_count == 0) fail(ctx, attributes + ".POSITION", "the primitive has no vertices");
  if (vertex_count > size_t(INT_MAX)) fail(ctx, attributes + ".POSITION", "too many vertices");

  // Morph targets at the instance's weights (spec 3.7.2.2): an attribute is its base value plus
  // sum_i w_i * (target i's delta). Deltas are VEC3; a TANGENT's w is not morphed.
  auto add_morph_deltas = [&](const char* name, std::vector<float>& values, int components) {
    for (size_t t = 0; t < weights.size(); ++t) {
      auto found = primitive.targets[t].find(name);
      if (weights[t] == 0 || found == primitive.targets[t].end()) continue;
      std::string at = indexed(where + ".targets", t) + "." + name;
      accessor_view view = view_accessor(ctx, found->second, TINYGLTF_TYPE_VEC3, at);
      check_component_type(view, name);
      if (view.count != vertex_count)
        fail(ctx, at, std::to_string(view.count) + " elements, but POSITION has " + std::to_string(vertex_count));
      std::vector<float> deltas = read_floats(view);
      for (size_t i = 0; i < vertex_count; ++i)
        for (size_t k = 0; k < 3; ++k) {
          if (!std::isfinite(deltas[3 * i + k]))
            fail(ctx, at, "element " + std::to_string(i) + " has a NaN or infinite value");
          float& value = values[i * size_t(components) + k];
          value += weights[t] * deltas[3 * i + k];
          // Large weights times large deltas can overflow (then NaN normals, or infinite positions).
          if (!std::isfinite(value))
            fail(ctx, at, "element " + std::to_string(i) + " times its weight " + std::to_string(weights[t]) +
                              " takes the " + name + " past a float's range");
        }
    }
  };
  for (size_t t = 0; t < weights.size(); ++t)
    for (const auto& [name, accessor] : primitive.targets[t])
      if (weights[t] != 0 && name != "POSITION" && name != "NORMAL" && name != "TANGENT")
        warn_once(ctx, ctx.warned_morph_attribute,
                  "morph targets of " + name + " are not applied, only those of POSITION, NORMAL and TANGENT (first: " +
                      indexed(where + ".targets", t) + "." + name + ")");
  add_morph_deltas("POSITION", positions, 3);
  for (size_t i = 0; i < positions.size(); ++i)
    if (!std::isfinite(positions[i]))
      fail(ctx, attributes + ".POSITION",
           "vertex " + std::to_string(i / 3) + " has a NaN or infinite coordinate");

  // Skinning follows morphing (spec 3.7.3): each vertex by its own blend of the joint matrices.
  const std::string skin_where = indexed("skins", size_t(std::max(skin, 0)));
  const std::vector<mat4> skinning =
      skin < 0 ? std::vector<mat4>() : vertex_skin_matrices(ctx, primitive, joints, skin_where, attributes, vertex_count);
  for (size_t i = 0; i < skinning.size(); ++i) {
    const vec3 p = vec3(skinning[i] * vec4(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2], 1));
    for (size_t k = 0; k < 3; ++k) {
      if (!std::isfinite(p[int(k)]))
        fail(ctx, attributes + ".POSITION", "vertex " + std::to_string(i) + " posed by " + skin_where + " is past a float's range");
      positions[3 * i + k] = p[int(k)];
    }
  }
  const auto mirrored = [&](int v) { return glm::determinant(glm::mat3(skinning[size_t(v)])) < 0; };

  // Other attributes must have one element per vertex, and finite values: a NaN UV made the
  // tangents NaN, and the normal map vanished without a word.
  auto read_attribute = [&](const char* name, int type) {
    std::string at = attributes + "." + name;
    accessor_view view = view_accessor(ctx, attribute(name), type, at);
    check_component_type(view, name);
    if (view.count != vertex_count)
      fail(ctx, at,
           std::to_string(view.count) + " elements, but POSITION has " + std::to_string(vertex_count));
    std::vector<float> values = read_floats(view);
    for (size_t i = 0; i < values.size(); ++i)
      if (!std::isfinite(values[i]))
        fail(ctx, at, "element " + std::to_string(i / size_t(view.components)) + " has a NaN or infinite value");
    return values;
  };

  std::vector<uint32_t> indices;
  if (primitive.indices >= 0) {
    std::string at = where + ".indices";
    indices = read_indices(ctx, view_accessor(ctx, primitive.indices, TINYGLTF_TYPE_SCALAR, at), at);
    for (size_t i = 0; i < indices.size(); ++i)
      if (indices[i] >= vertex_count)
        fail(ctx, at,
             "index " + std::to_string(i) + " is " + std::to_string(indices[i]) +
                 ", but the primitive has only " + std::to_string(vertex_count) + " vertices");
  } else {
    indices.resize(vertex_count);
    std::iota(indices.begin(), indices.end(), 0u);
  }
  if (mode == TINYGLTF_MODE_TRIANGLES && indices.size() % 3 != 0)
    warn(ctx, where + ": " + std::to_string(indices.size()) +
                  " indices is not a multiple of 3; the last partial triangle is dropped");

  polygon_mesh mesh;
  mesh.source = ctx.path;
  mesh.face_vertices = triangle_list(mode, indices);
  if (mesh.face_vertices.empty()) {
    warn(ctx, where + ": the primitive has no triangles; skipped");
    return -1;
  }
  // A mirroring pose reverses the winding, as a mirroring node transform does (render_scene's winding):
  // a triangle most of whose corners are mirrored is turned back, so its front stays the front.
  if (!skinning.empty())
    for (size_t f = 0; f + 2 < mesh.face_vertices.size(); f += 3) {
      int* corner = &mesh.face_vertices[f];
      if (int(mirrored(corner[0])) + int(mirrored(corner[1])) + int(mirrored(corner[2])) >= 2) std::swap(corner[1], corner[2]);
    }
  mesh.face_sizes.assign(mesh.face_vertices.size() / 3, 3);
  mesh.positions.resize(vertex_count);
  for (size_t i = 0; i < vertex_count; ++i)
    mesh.positions[i] = {positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]};

  const std::string uv_attribute = "TEXCOORD_" + std::to_string(primitive_uv_set(ctx, primitive));
  if (attribute(uv_attribute.c_str()) >= 0) {
    std::vector<float> uvs = read_attribute(uv_attribute.c_str(), TINYGLTF_TYPE_VEC2);
    mesh.uvs.resize(vertex_count);
    // glTF puts v = 0 at the top of the image, Relief at the bottom.
    for (size_t i = 0; i < vertex_count; ++i) mesh.uvs[i] = {uvs[2 * i], 1 - uvs[2 * i + 1]};
    mesh.face_uvs = mesh.face_vertices;
  }
  if (attribute("NORMAL") >= 0) {
    std::vector<float> normals = read_attribute("NORMAL", TINYGLTF_TYPE_VEC3);
    add_morph_deltas("NORMAL", normals, 3);
    mesh.normals.resize(vertex_count);
    for (size_t i = 0; i < vertex_count; ++i) {
      mesh.normals[i] = {normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]};
      if (!skinning.empty()) mesh.normals[i] = skinned_normal(skinning[i], mesh.normals[i]);
    }
    mesh.face_normals = mesh.face_vertices;
    // Tangents are indexed by face_normals, so they need normals. glTF's bitangent,
    // cross(normal, tangent) * w, points to increasing Relief v: the normal map's green is "up".
    if (attribute("TANGENT") >= 0) {
      std::vector<float> tangents = read_attribute("TANGENT", TINYGLTF_TYPE_VEC4);
      add_morph_deltas("TANGENT", tangents, 4);
      mesh.tangents.resize(vertex_count);
      // w must be +-1 (handedness); snapping it keeps quantized or rounded files exact.
      for (size_t i = 0; i < vertex_count; ++i) {
        mesh.tangents[i] = {tangents[4 * i], tangents[4 * i + 1], tangents[4 * i + 2],
                            tangents[4 * i + 3] < 0 ? -1.0f : 1.0f};
        if (skinning.empty()) continue;
        // A tangent lies in the surface: it moves with the skinning matrix itself; a mirror flips
        // the bitangent, as move_mesh_to_world does for a mirroring object transform.
        const vec3 t = glm::mat3(skinning[i]) * vec3(mesh.tangents[i]);
        const float length = glm::length(t);
        if (length > 0 && std::isfinite(length)) mesh.tangents[i] = vec4(t / length, mesh.tangents[i].w);
        if (mirrored(int(i))) mesh.tangents[i].w = -mesh.tangents[i].w;
      }
    }
  }

  if (attribute("COLOR_0") >= 0) {
    // RGB or RGBA, linear (glTF); indexed like the positions.
    int type = ctx.model.accessors[size_t(attribute("COLOR_0"))].type;
    int components = type == TINYGLTF_TYPE_VEC4 ? 4 : 3;
    std::vector<float> colors = read_attribute("COLOR_0", components == 4 ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_VEC3);
    mesh.colors.resize(vertex_count);
    for (size_t i = 0; i < vertex_count; ++i)
      mesh.colors[i] = {colors[components * i], colors[components * i + 1], colors[components * i + 2],
                        components == 4 ? colors[components * i + 3] : 1.0f};
  }

  // Only a cage is welded (after morphing): a plain mesh is traced with the file's vertices as they are.
  if (ctx.options.subdivision.scheme != subdivision_scheme::none) {
    weld_positions(mesh);
    // A triangle with two corners at one point (or a strip's joining triangle) repeats a cage vertex.
    repair_polygon_faces(mesh, where + " (welded by position as a subdivision cage)");
    if (mesh.face_sizes.empty()) {
      warn(ctx, where + ": every triangle collapses when its vertices are welded by position; skipped");
      return -1;
    }
  }

  ctx.scene.meshes.push_back(std::move(mesh));
  result = int(ctx.scene.meshes.size()) - 1;
  return result;
}

// ---- textures ----

std::string image_file(const import_context& ctx, int image_index) {
  const std::string& uri = ctx.model.images[size_t(image_index)].uri;
  if (uri.empty() || uri.rfind("data:", 0) == 0) return ctx.path + "#image" + std::to_string(image_index);
  return (ctx.base_dir / decode_uri(uri)).lexically_normal().string();
}

// Why image `image_index` has no pixels Relief can use: (JSON path, problem), or nullopt when it has.
std::optional<std::pair<std::string, std::string>> image_problem(const import_context& ctx, int image_index) {
  const tinygltf::Image& image = ctx.model.images[size_t(image_index)];
  const std::string where = indexed("images", size_t(image_index));
  const bool external = !image.uri.empty() && image.uri.rfind("data:", 0) != 0;
  const std::string file = image_file(ctx, image_index);
  const std::string what = external ? "image file " + file : std::string("the embedded image");
  const auto problem = [&](const std::string& text) {
    return std::make_pair(external ? where + ".uri" : where, text);
  };
  if (ctx.undecoded.count(image_index) || (!external && image.image.empty()))
    return problem(what + " could not be decoded (an unsupported or corrupt image format)");
  if (image.image.empty()) {  // tinygltf could not read the file
    std::error_code ec;
    if (!fs::exists(file, ec)) return problem("image file not found: " + file);
    if (!fs::is_regular_file(file, ec)) return problem(what + " is not a regular file");
    if (fs::file_size(file, ec) == 0) return problem(what + " is empty");
    return problem(what + " could not be read");
  }
  if (image.width <= 0 || image.height <= 0) return problem(what + " has no pixels");
  if (image.component < 1 || image.component > 4 || (image.bits != 8 && image.bits != 16))
    return problem(what + " has " + std::to_string(image.component) + " channels of " + std::to_string(image.bits) +
                   " bits; expected 1-4 channels of 8 or 16 bits");
  size_t needed = size_t(image.width) * size_t(image.height) * size_t(image.component) * size_t(image.bits / 8);
  if (image.image.size() < needed) return problem(what + ": decoded pixel data is too short");
  return std::nullopt;
}

std::shared_ptr<const texture_image> decode_image(import_context& ctx, int image_index,
                                                  texture_colorspace colorspace) {
  auto& cached = ctx.decoded[{image_index, colorspace}];
  if (cached) return cached;
  if (auto problem = image_problem(ctx, image_index)) fail(ctx, problem->first, problem->second);
  const tinygltf::Image& image = ctx.model.images[size_t(image_index)];
  cached = make_texture_image(image.image.data(), image.width, image.height, image.component,
                              image.bits, colorspace);
  return cached;
}

// An image that no imported texture reads is not refused for having no pixels, but said once.
void warn_unusable_images(const import_context& ctx) {
  for (size_t i = 0; i < ctx.model.images.size(); ++i) {
    const bool used = std::any_of(ctx.decoded.begin(), ctx.decoded.end(),
                                  [&](const auto& entry) { return entry.first.first == int(i) && entry.second; });
    if (used) continue;
    if (auto problem = image_problem(ctx, int(i)))
      warn(ctx, problem->first + ": " + problem->second + "; skipped, as nothing imported uses it");
  }
}

texture_wrap wrap_from_gl(int mode) {
  switch (mode) {
    case TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE: return texture_wrap::clamp;
    case TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT: return texture_wrap::mirror;
    default: return texture_wrap::repeat;  // 10497, and glTF's default (check_samplers refused others)
  }
}

// glTF's sampler filters as a texel interpolation, as Blender's importer reads them (Closest when the
// filters given, their MIP part set aside, are NEAREST), except that a NEAREST magFilter alone decides:
// it is what shows texels larger than pixels (three.js's pixel art pairs it with LINEAR_MIPMAP_LINEAR).
// The MIP part is not followed: the footprint picks the levels, as for every texture.
texture_interpolation interpolation_from_gl(int mag_filter, int min_filter) {
  const bool nearest_min = min_filter == TINYGLTF_TEXTURE_FILTER_NEAREST ||
                           min_filter == TINYGLTF_TEXTURE_FILTER_NEAREST_MIPMAP_NEAREST ||
                           min_filter == TINYGLTF_TEXTURE_FILTER_NEAREST_MIPMAP_LINEAR;
  const bool nearest = mag_filter == TINYGLTF_TEXTURE_FILTER_NEAREST || (mag_filter < 0 && nearest_min);
  return nearest ? texture_interpolation::closest : texture_interpolation::linear;
}

bool read_number(const tinygltf::Value& object, const char* key, double& out) {
  if (!object.Has(key)) return true;  // absent: keep the default
  const tinygltf::Value& v = object.Get(key);
  if (!v.IsNumber()) return false;
  out = v.GetNumberAsDouble();
  return std::isfinite(out);
}

bool read_vec2(const tinygltf::Value& object, const char* key, glm::dvec2& out) {
  if (!object.Has(key)) return true;
  const tinygltf::Value& v = object.Get(key);
  if (!v.IsArray() || v.ArrayLen() != 2 || !v.Get(0).IsNumber() || !v.Get(1).IsNumber()) return false;
  out = {v.Get(0).GetNumberAsDouble(), v.Get(1).GetNumberAsDouble()};
  return std::isfinite(out.x) && std::isfinite(out.y);
}

// The UV set (the n of TEXCOORD_n) each textureInfo of one material reads, with the textureInfo's
// JSON path, in import order: base colour first.
using uv_set_uses = std::vector<std::pair<std::string, int>>;

// A textureInfo (or normalTextureInfo) as a scene texture, one per (image, colorspace, wrap,
// interpolation, transform). `where` is the textureInfo's JSON path; the UV set it reads is added to
// `uv_sets`. Returns -1 when there is no texture.
int import_texture(import_context& ctx, int texture_index, double tex_coord,
                   const tinygltf::ExtensionMap& extensions, texture_colorspace colorspace,
                   const std::string& where, uv_set_uses& uv_sets) {
  if (texture_index < 0) return -1;
  const tinygltf::Model& model = ctx.model;
  if (size_t(texture_index) >= model.textures.size())
    fail(ctx, where + ".index", "texture " + std::to_string(texture_index) + " does not exist");
  const tinygltf::Texture& texture = model.textures[size_t(texture_index)];
  std::string texture_where = indexed("textures", size_t(texture_index));
  if (texture.source < 0 || size_t(texture.source) >= model.images.size())
    fail(ctx, texture_where + ".source",
         "the texture has no image that Relief can read (images in extensions are not supported)");

  texture_wrap wrap_u = texture_wrap::repeat, wrap_v = texture_wrap::repeat;
  texture_interpolation interpolation = texture_interpolation::linear;
  if (texture.sampler >= 0) {
    if (size_t(texture.sampler) >= model.samplers.size())
      fail(ctx, texture_where + ".sampler", "sampler " + std::to_string(texture.sampler) + " does not exist");
    const tinygltf::Sampler& sampler = model.samplers[size_t(texture.sampler)];
    wrap_u = wrap_from_gl(sampler.wrapS);
    wrap_v = wrap_from_gl(sampler.wrapT);
    interpolation = interpolation_from_gl(sampler.magFilter, sampler.minFilter);
  }

  uv_transform transform;
  auto found = extensions.find("KHR_texture_transform");
  if (found != extensions.end()) {
    const tinygltf::Value& ext = found->second;
    const std::string ext_where = where + ".extensions.KHR_texture_transform";
    glm::dvec2 offset(0), scale(1);
    double rotation = 0, set = tex_coord;
    if (ext.IsObject() && read_vec2(ext, "offset", offset) && read_vec2(ext, "scale", scale) &&
        read_number(ext, "rotation", rotation) && read_number(ext, "texCoord", set)) {
      // Past 2^24 a float texture coordinate tells no neighbouring texels apart, and from about 1e19
      // the lookup's footprint overflows: a scale or offset of 1e30 or 1e38 gave NaN samples.
      constexpr double largest = 16777216;
      for (const auto& [name, value] : {std::pair<const char*, glm::dvec2>("offset", offset), {"scale", scale}})
        for (int k = 0; k < 2; ++k)
          if (std::abs(value[k]) > largest)
            fail(ctx, indexed(ext_where + "." + name, size_t(k)),
                 "value " + number_text(value[k]) + " is outside [-2^24, 2^24] (16777216): float texture coordinates "
                 "lose every texel past it");
      // Radians, any number of turns: reduced to one turn, so that no float (in degrees) overflows.
      rotation = std::fmod(rotation, 2 * glm::pi<double>());
      transform = khr_texture_transform(offset, rotation, scale);
      tex_coord = set;
    } else {
      warn(ctx, where + ".extensions.KHR_texture_transform is malformed; ignored");
    }
  }
  // A non-negative integer (check_unsigned_members); past 2^30 no primitive has the set, and int(2^63)
  // was undefined.
  uv_sets.emplace_back(where, int(std::min(tex_coord, double(1 << 30))));

  import_context::texture_key key{texture.source,     colorspace,        wrap_u,
                                  wrap_v,             interpolation,     transform.offset.x,
                                  transform.offset.y, transform.scale.x, transform.scale.y,
                                  transform.rotation};
  auto existing = ctx.textures.find(key);
  if (existing != ctx.textures.end()) return existing->second;

  texture_data data;
  data.name = ctx.file_name + "#image" + std::to_string(texture.source);
  for (int k = 2; std::any_of(ctx.scene.textures.begin(), ctx.scene.textures.end(),
                              [&](const texture_data& t) { return t.name == data.name; });
       ++k)
    data.name = ctx.file_name + "#image" + std::to_string(texture.source) + "#" + std::to_string(k);
  data.file = image_file(ctx, texture.source);
  data.colorspace = colorspace;
  data.wrap_u = wrap_u;
  data.wrap_v = wrap_v;
  data.interpolation = interpolation;
  data.transform = transform;
  data.image = decode_image(ctx, texture.source, colorspace);
  ctx.scene.textures.push_back(std::move(data));
  int index = int(ctx.scene.textures.size()) - 1;
  ctx.textures[key] = index;
  return index;
}

// A textureInfo inside a material extension (KHR_materials_transmission's transmissionTexture), which
// tinygltf keeps as JSON: its index, texCoord and extensions (KHR_texture_transform) go through
// import_texture as a core textureInfo's do. `where` is the textureInfo's JSON path; -1 when absent.
int import_extension_texture(import_context& ctx, const tinygltf::Value& extension, const char* key,
                             texture_colorspace colorspace, const std::string& where, uv_set_uses& uv_sets) {
  if (!extension.Has(key)) return -1;
  const tinygltf::Value& info = extension.Get(key);
  if (!info.IsObject() || !info.Get("index").IsNumber()) {  // ids are non-negative integers: check_unsigned_members
    warn(ctx, where + " is not a textureInfo with an index; ignored");
    return -1;
  }
  double tex_coord = 0;
  if (info.Get("texCoord").IsNumber()) tex_coord = info.Get("texCoord").GetNumberAsDouble();
  tinygltf::ExtensionMap extensions;
  const tinygltf::Value& listed = info.Get("extensions");
  if (listed.IsObject())
    for (const std::string& name : listed.Keys()) extensions[name] = listed.Get(name);
  return import_texture(ctx, info.Get("index").GetNumberAsInt(), tex_coord, extensions, colorspace, where, uv_sets);
}

// ---- materials ----

bool material_name_taken(const scene_data& scene, const std::string& name) {
  return std::any_of(scene.materials.begin(), scene.materials.end(),
                     [&](const material_data& m) { return m.name == name; });
}

// The name as given if it is free, else prefixed with the file's stem (and numbered if need be).
std::string unique_material_name(const import_context& ctx, const std::string& name) {
  if (!material_name_taken(ctx.scene, name)) return name;
  std::string prefixed = ctx.stem + ":" + name;
  std::string candidate = prefixed;
  for (int k = 2; material_name_taken(ctx.scene, candidate); ++k)
    candidate = prefixed + "#" + std::to_string(k);
  return candidate;
}

// A factor the spec bounds (colours, metallic and roughness to [0, 1]), as a float; exporters' float
// rounding (1.0000000298) is let through, clamped.
float factor_in(const import_context& ctx, double value, const std::string& where, double lo, double hi) {
  if (!(value >= lo - 1e-6 && value <= hi + 1e-6)) {
    std::ostringstream text;
    text << "value " << value << " is outside [" << lo << ", " << hi << "]";
    fail(ctx, where, text.str());
  }
  return float(std::clamp(value, lo, hi));
}

vec3 color_from(const import_context& ctx, const std::vector<double>& values, const std::string& where) {
  if (values.size() < 3) fail(ctx, where, "expected 3 or 4 numbers");
  vec3 color;
  for (int k = 0; k < 3; ++k) color[k] = factor_in(ctx, values[size_t(k)], indexed(where, size_t(k)), 0, 1);
  return color;
}

// Relief's meshes carry one UV set: the one the material's textures read (occlusion, which Relief does
// not import, often reads its own). Where they disagree the first, base colour's, is read, with a
// warning naming them.
int material_uv_set(const import_context& ctx, const uv_set_uses& uv_sets, const std::string& where,
                    const std::string& name) {
  if (uv_sets.empty()) return 0;
  const int first = uv_sets.front().second;
  if (std::all_of(uv_sets.begin(), uv_sets.end(), [&](const auto& use) { return use.second == first; })) return first;
  std::string uses;
  for (const auto& [texture, set] : uv_sets)
    uses += (uses.empty() ? "" : ", ") + texture.substr(where.size() + 1) + " TEXCOORD_" + std::to_string(set);
  warn(ctx, where + (name.empty() ? "" : " (\"" + name + "\")") + ": its textures read different UV sets (" + uses +
                "); Relief meshes carry one, so all read TEXCOORD_" + std::to_string(first));
  return first;
}

material_data import_material(import_context& ctx, int index) {
  const tinygltf::Material& gltf = ctx.model.materials[size_t(index)];
  std::string where = indexed("materials", size_t(index));
  const tinygltf::PbrMetallicRoughness& pbr = gltf.pbrMetallicRoughness;
  std::string pbr_where = where + ".pbrMetallicRoughness";

  material_data material;
  material.name = unique_material_name(
      ctx, gltf.name.empty() ? ctx.file_name + "#material" + std::to_string(index) : gltf.name);
  material.type = material_type::pbr;

  uv_set_uses uv_sets;
  material.base_color.factor = color_from(ctx, pbr.baseColorFactor, pbr_where + ".baseColorFactor");
  material.base_color.texture =
      import_texture(ctx, pbr.baseColorTexture.index, pbr.baseColorTexture.texCoord,
                     pbr.baseColorTexture.extensions, texture_colorspace::srgb,
                     pbr_where + ".baseColorTexture", uv_sets);

  // glTF packs metallic in blue and roughness in green of one linear texture.
  int metal_rough = import_texture(ctx, pbr.metallicRoughnessTexture.index,
                                   pbr.metallicRoughnessTexture.texCoord,
                                   pbr.metallicRoughnessTexture.extensions, texture_colorspace::linear,
                                   pbr_where + ".metallicRoughnessTexture", uv_sets);
  material.metallic = {factor_in(ctx, pbr.metallicFactor, pbr_where + ".metallicFactor", 0, 1), metal_rough, 2};
  material.roughness = {factor_in(ctx, pbr.roughnessFactor, pbr_where + ".roughnessFactor", 0, 1), metal_rough, 1};

  material.emission.factor = color_from(ctx, gltf.emissiveFactor, where + ".emissiveFactor");
  auto strength = gltf.extensions.find("KHR_materials_emissive_strength");
  if (strength != gltf.extensions.end()) {
    double value = 1;
    if (strength->second.IsObject() && read_number(strength->second, "emissiveStrength", value) && value >= 0)
      for (int k = 0; k < 3; ++k)
        material.emission.factor[k] = to_float(ctx, material.emission.factor[k] * value,
                                               where + ".extensions.KHR_materials_emissive_strength (times emissiveFactor)");
    else
      warn(ctx, where + ".extensions.KHR_materials_emissive_strength is malformed; ignored");
  }
  material.emission.texture =
      import_texture(ctx, gltf.emissiveTexture.index, gltf.emissiveTexture.texCoord,
                     gltf.emissiveTexture.extensions, texture_colorspace::srgb, where + ".emissiveTexture", uv_sets);

  // Cut-outs: base colour alpha (factor times the base colour texture's alpha).
  if (gltf.alphaMode != "OPAQUE" && gltf.alphaMode != "MASK" && gltf.alphaMode != "BLEND")
    fail(ctx, where + ".alphaMode", "\"" + gltf.alphaMode + "\" is not OPAQUE, MASK or BLEND");
  if (gltf.alphaMode == "MASK" || gltf.alphaMode == "BLEND") {
    material.alpha = gltf.alphaMode == "MASK" ? alpha_mode::mask : alpha_mode::blend;
    material.alpha_cutoff.factor = factor_in(ctx, gltf.alphaCutoff, where + ".alphaCutoff", 0, 1e30);
    material.opacity = {pbr.baseColorFactor.size() > 3 ? factor_in(ctx, pbr.baseColorFactor[3], pbr_where + ".baseColorFactor[3]", 0, 1) : 1.0f,
                        material.base_color.texture, 3};
  }
  material.double_sided = gltf.doubleSided;

  auto transmission = gltf.extensions.find("KHR_materials_transmission");
  if (transmission != gltf.extensions.end() && transmission->second.IsObject()) {
    double factor = 0;
    read_number(transmission->second, "transmissionFactor", factor);
    const int texture = import_extension_texture(ctx, transmission->second, "transmissionTexture", texture_colorspace::linear,
                                                 where + ".extensions.KHR_materials_transmission.transmissionTexture",
                                                 uv_sets);
    material.transmission = {factor_in(ctx, factor, where + ".extensions.KHR_materials_transmission.transmissionFactor", 0, 1),
                             texture, 0};  // the red channel
  }
  auto ior = gltf.extensions.find("KHR_materials_ior");
  if (ior != gltf.extensions.end() && ior->second.IsObject()) {
    double value = 1.5;
    if (read_number(ior->second, "ior", value) && value >= 1) material.ior.factor = float(value);
    else warn(ctx, where + ".extensions.KHR_materials_ior is malformed; ignored");
  }

  const tinygltf::NormalTextureInfo& normal = gltf.normalTexture;
  int normal_texture = import_texture(ctx, normal.index, normal.texCoord, normal.extensions,
                                      texture_colorspace::linear, where + ".normalTexture", uv_sets);
  if (normal_texture >= 0) {
    const std::string scale_where = where + ".normalTexture.scale";
    const float scale = to_float(ctx, normal.scale, scale_where);
    // Legal, as the scaled normal is normalized, but past 100 every tilted normal lies almost in the
    // surface: more likely a mistake than a look (a scene file's normal map strength stops at 100).
    if (std::abs(scale) > 100)
      warn(ctx, scale_where + ": value " + number_text(normal.scale) +
                    " is outside [-100, 100], far past a normal map's usual strength (about 1); read as given");
    material.normal_map = {normal_texture, {scale, -1, 0}, normal_map_convention::opengl};
    material.detail = detail_mode::normal;
  }
  ctx.material_uv_sets[size_t(index)] = material_uv_set(ctx, uv_sets, where, gltf.name);
  return material;
}

// glTF's default material (spec 3.9.6): white, fully metallic, fully rough.
int default_material(import_context& ctx) {
  if (ctx.default_material >= 0) return ctx.default_material;
  material_data material;
  material.name = unique_material_name(ctx, ctx.file_name + "#default");
  material.type = material_type::pbr;
  material.base_color = {{1, 1, 1}, -1};
  material.metallic = {1, -1, 0};
  material.roughness = {1, -1, 0};
  ctx.scene.materials.push_back(std::move(material));
  ctx.default_material = int(ctx.scene.materials.size()) - 1;
  return ctx.default_material;
}

int primitive_material(import_context& ctx, const tinygltf::Primitive& primitive, const std::string& where) {
  if (ctx.options.material_override >= 0) return ctx.options.material_override;
  if (primitive.material < 0) return default_material(ctx);
  if (size_t(primitive.material) >= ctx.model.materials.size())
    fail(ctx, where + ".material", "material " + std::to_string(primitive.material) + " does not exist");
  return ctx.first_material + primitive.material;
}

// ---- nodes ----

// The node's parent_from_node: its matrix, or translation * rotation * scale.
mat4 local_transform(const import_context& ctx, const tinygltf::Node& node, const std::string& where) {
  mat4 m(1);
  if (!node.matrix.empty()) {
    if (node.matrix.size() != 16) fail(ctx, where + ".matrix", "expected 16 numbers");
    for (int column = 0; column < 4; ++column)  // glTF and glm are both column-major
      for (int row = 0; row < 4; ++row) m[column][row] = float(node.matrix[size_t(column * 4 + row)]);
    // The spec asks for a matrix that decomposes into translation, rotation and scale: no projection.
    if (m[0][3] != 0 || m[1][3] != 0 || m[2][3] != 0 || m[3][3] != 1)
      fail(ctx, where + ".matrix", "the last row must be (0, 0, 0, 1): glTF node matrices are affine");
  } else {
    if (!node.translation.empty()) {
      if (node.translation.size() != 3) fail(ctx, where + ".translation", "expected 3 numbers");
      m[3] = vec4(float(node.translation[0]), float(node.translation[1]), float(node.translation[2]), 1);
    }
    if (!node.rotation.empty()) {
      if (node.rotation.size() != 4) fail(ctx, where + ".rotation", "expected 4 numbers (x, y, z, w)");
      glm::dquat q(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);  // (w, x, y, z)
      // The spec asks for a unit quaternion. Exporters round, so a length within [0.9, 1.1] is
      // normalized without a word; any other (zero, [0, 0, 0, 2], an axis and angle) means no
      // rotation Relief could know, and is an error.
      double length = glm::length(q);
      if (!(length >= 0.9 && length <= 1.1))
        fail(ctx, where + ".rotation",
             "not a unit quaternion (its length is " + number_text(length) + "); glTF rotations are (x, y, z, w) of length 1");
      m = m * mat4(glm::mat4_cast(q / length));
    }
    if (!node.scale.empty()) {
      if (node.scale.size() != 3) fail(ctx, where + ".scale", "expected 3 numbers");
      m = m * glm::scale(mat4(1), vec3(float(node.scale[0]), float(node.scale[1]), float(node.scale[2])));
    }
  }
  for (int column = 0; column < 4; ++column)
    for (int row = 0; row < 4; ++row)
      if (!std::isfinite(m[column][row])) fail(ctx, where, "the transform has NaN or infinite values");
  return m;
}

// Node `index`'s root_from_node in the file's root space (options.parent not applied): its parents'
// transforms times its own, each node's computed once (a joint's parents are often other joints).
const mat4& node_world(import_context& ctx, int index) {
  std::vector<int> chain;  // the node and its ancestors not yet known, the node first
  for (int n = index; n >= 0 && !ctx.node_worlds.count(n); n = ctx.parent[size_t(n)]) chain.push_back(n);
  for (auto n = chain.rbegin(); n != chain.rend(); ++n) {
    const int up = ctx.parent[size_t(*n)];
    const mat4 parent_world = up >= 0 ? ctx.node_worlds.at(up) : mat4(1);
    ctx.node_worlds[*n] = parent_world * local_transform(ctx, ctx.model.nodes[size_t(*n)], indexed("nodes", size_t(*n)));
  }
  return ctx.node_worlds.at(index);
}

// Skin `skin_index`'s joint matrices (spec 3.7.3): each joint node's world matrix times its inverse
// bind matrix (identity without inverseBindMatrices), in the file's root space. The pose is the one the
// node transforms describe, as Blender and three.js show the file without animation.
const std::vector<mat4>& skin_joint_matrices(import_context& ctx, int skin_index, const std::string& node_where) {
  auto cached = ctx.joint_matrices.find(skin_index);
  if (cached != ctx.joint_matrices.end()) return cached->second;
  const tinygltf::Model& model = ctx.model;
  if (size_t(skin_index) >= model.skins.size())
    fail(ctx, node_where + ".skin", "skin " + std::to_string(skin_index) + " does not exist");
  const tinygltf::Skin& skin = model.skins[size_t(skin_index)];
  const std::string where = indexed("skins", size_t(skin_index));
  if (skin.joints.empty()) fail(ctx, where + ".joints", "a skin needs at least one joint");
  std::vector<float> inverse_binds;
  if (skin.inverseBindMatrices >= 0) {
    const std::string at = where + ".inverseBindMatrices";
    const accessor_view view = view_accessor(ctx, skin.inverseBindMatrices, TINYGLTF_TYPE_MAT4, at);
    if (view.component_type != TINYGLTF_COMPONENT_TYPE_FLOAT)
      fail(ctx, at, "inverse bind matrices must be floats (componentType 5126), not componentType " +
                        std::to_string(view.component_type));
    if (view.count < skin.joints.size())
      fail(ctx, at, "accessor " + std::to_string(skin.inverseBindMatrices) + " has " + std::to_string(view.count) +
                        " matrices, but the skin has " + std::to_string(skin.joints.size()) + " joints");
    inverse_binds = read_floats(view);
  }
  std::vector<mat4> matrices;
  std::set<int> listed;
  for (size_t j = 0; j < skin.joints.size(); ++j) {
    const int joint = skin.joints[j];
    const std::string at = indexed(where + ".joints", j);
    if (joint < 0 || size_t(joint) >= model.nodes.size()) fail(ctx, at, "node " + std::to_string(joint) + " does not exist");
    if (!listed.insert(joint).second) fail(ctx, at, indexed("nodes", size_t(joint)) + " is listed twice; a skin's joints are distinct");
    mat4 inverse_bind(1);
    if (!inverse_binds.empty()) {
      const std::string element = where + ".inverseBindMatrices (accessor " + std::to_string(skin.inverseBindMatrices) +
                                  ", element " + std::to_string(j) + ")";
      for (int column = 0; column < 4; ++column)  // glTF and glm are both column-major
        for (int row = 0; row < 4; ++row) {
          inverse_bind[column][row] = inverse_binds[16 * j + size_t(4 * column + row)];
          if (!std::isfinite(inverse_bind[column][row])) fail(ctx, element, "the matrix has NaN or infinite values");
        }
      if (std::abs(inverse_bind[0][3]) > 1e-5f || std::abs(inverse_bind[1][3]) > 1e-5f || std::abs(inverse_bind[2][3]) > 1e-5f ||
          std::abs(inverse_bind[3][3] - 1) > 1e-5f)
        fail(ctx, element, "the last row must be (0, 0, 0, 1): inverse bind matrices are affine");
      inverse_bind[0][3] = inverse_bind[1][3] = inverse_bind[2][3] = 0;
      inverse_bind[3][3] = 1;
    }
    const mat4 m = node_world(ctx, joint) * inverse_bind;
    for (int column = 0; column < 4; ++column)
      for (int row = 0; row < 4; ++row)
        if (!std::isfinite(m[column][row]))
          fail(ctx, at, "the joint's world matrix times its inverse bind matrix is past a float's range");
    matrices.push_back(m);
  }
  return ctx.joint_matrices[skin_index] = std::move(matrices);
}

// The morph weights of a node's mesh: the node's own, else the mesh's defaults (spec 3.7.2.2: node
// weights override mesh weights). Empty when every weight is zero or there are no targets.
std::vector<float> morph_weights(const import_context& ctx, int node_index) {
  const tinygltf::Node& node = ctx.model.nodes[size_t(node_index)];
  const tinygltf::Mesh& mesh = ctx.model.meshes[size_t(node.mesh)];
  const bool own = !node.weights.empty();
  const std::vector<double>& given = own ? node.weights : mesh.weights;
  const std::string where = (own ? indexed("nodes", size_t(node_index)) : indexed("meshes", size_t(node.mesh))) + ".weights";
  std::vector<float> weights(given.size());
  for (size_t i = 0; i < given.size(); ++i) weights[i] = to_float(ctx, given[i], indexed(where, i));
  // Every primitive of a mesh has as many targets as there are weights (spec: mesh.weights).
  for (size_t p = 0; p < mesh.primitives.size(); ++p) {
    const size_t targets = mesh.primitives[p].targets.size();
    if (targets != 0 && (given.empty() ? 0 : targets) != given.size())
      fail(ctx, where,
           std::to_string(given.size()) + " weights, but " + indexed(indexed("meshes", size_t(node.mesh)) + ".primitives", p) +
               " has " + std::to_string(targets) + " morph targets");
  }
  if (std::all_of(weights.begin(), weights.end(), [](float w) { return w == 0; })) weights.clear();
  return weights;
}

// The first textureInfo a material maps ("pbrMetallicRoughness.baseColorTexture"), or "".
std::string first_texture_of(const tinygltf::Material& material) {
  const tinygltf::PbrMetallicRoughness& pbr = material.pbrMetallicRoughness;
  if (pbr.baseColorTexture.index >= 0) return "pbrMetallicRoughness.baseColorTexture";
  if (pbr.metallicRoughnessTexture.index >= 0) return "pbrMetallicRoughness.metallicRoughnessTexture";
  if (material.normalTexture.index >= 0) return "normalTexture";
  if (material.emissiveTexture.index >= 0) return "emissiveTexture";
  auto transmission = material.extensions.find("KHR_materials_transmission");
  if (transmission != material.extensions.end() && transmission->second.IsObject() &&
      transmission->second.Get("transmissionTexture").IsObject())
    return "extensions.KHR_materials_transmission.transmissionTexture";
  return "";
}

// A textured material on a primitive without the UV set its textures read has nothing to map them
// with: every point read the texel(s) at UV (0, 0), without a word.
void warn_texture_without_uvs(import_context& ctx, const tinygltf::Primitive& primitive, const polygon_mesh& mesh,
                              const std::string& where) {
  if (ctx.warned_no_uvs || !mesh.uvs.empty() || ctx.options.material_override >= 0 || primitive.material < 0) return;
  const tinygltf::Material& material = ctx.model.materials[size_t(primitive.material)];  // checked by primitive_material
  const std::string texture = first_texture_of(material);
  if (texture.empty()) return;
  const std::string material_where = indexed("materials", size_t(primitive.material));
  warn_once(ctx, ctx.warned_no_uvs,
            where + " has no TEXCOORD_" + std::to_string(primitive_uv_set(ctx, primitive)) + ", but its material " +
                material_where +
                (material.name.empty() ? "" : " (\"" + material.name + "\")") + " has textures (" + material_where + "." +
                texture + "): without UVs they cannot be mapped, and every point reads them at UV (0, 0) (first such primitive)");
}

void import_mesh_instance(import_context& ctx, int node_index, const mat4& node_placement) {
  const tinygltf::Node& node = ctx.model.nodes[size_t(node_index)];
  std::string where = indexed("nodes", size_t(node_index));
  if (size_t(node.mesh) >= ctx.model.meshes.size())
    fail(ctx, where + ".mesh", "mesh " + std::to_string(node.mesh) + " does not exist");
  // A skinned mesh is posed by its joints alone, in the file's root space: the spec has the skinned
  // node's own transform ignored (it was applied, and the mesh drawn where the node is).
  const std::vector<mat4> no_joints;
  const std::vector<mat4>& joints = node.skin >= 0 ? skin_joint_matrices(ctx, node.skin, where) : no_joints;
  const mat4 world = node.skin >= 0 ? ctx.options.parent : node_placement;
  // A scale of zero (a common way to hide a node) flattens every triangle to nothing.
  float determinant = glm::determinant(glm::mat3(world));
  if (!(std::abs(determinant) > 0) || !std::isfinite(determinant)) {
    warn(ctx, where + ": the transform collapses the mesh (a scale of zero); skipped");
    return;
  }
  const tinygltf::Mesh& mesh = ctx.model.meshes[size_t(node.mesh)];
  if (mesh.primitives.empty())  // the spec asks for at least one
    warn(ctx, indexed("meshes", size_t(node.mesh)) + " has no primitives: " + where + " shows nothing");
  std::string base_name = !node.name.empty()   ? node.name
                          : !mesh.name.empty() ? mesh.name
                                               : ctx.file_name + "#node" + std::to_string(node_index);
  const std::vector<float> weights = morph_weights(ctx, node_index);
  for (size_t p = 0; p < mesh.primitives.size(); ++p) {
    const bool morphed = !mesh.primitives[p].targets.empty();
    int scene_mesh = import_primitive(ctx, node.mesh, int(p), morphed ? weights : std::vector<float>(), node.skin, joints);
    if (scene_mesh < 0) continue;
    const std::string primitive_where = indexed(indexed("meshes", size_t(node.mesh)) + ".primitives", p);
    object_data object;
    object.name = ctx.options.name_prefix + base_name;
    if (mesh.primitives.size() > 1) object.name += "." + std::to_string(p);
    object.mesh = scene_mesh;
    object.material = primitive_material(ctx, mesh.primitives[p], primitive_where);
    warn_texture_without_uvs(ctx, mesh.primitives[p], ctx.scene.meshes[size_t(scene_mesh)], primitive_where);
    object.world_from_object = world;
    object.subdivision = ctx.options.subdivision;
    ctx.scene.objects.push_back(std::move(object));
  }
}

// A direction of the node's frame in world space, or nullopt when the transform collapses it.
std::optional<vec3> world_axis(const mat4& world, int axis) {
  vec3 v(world[axis]);
  float length = glm::length(v);
  if (!(length > 0) || !std::isfinite(length)) return std::nullopt;
  return v / length;
}

void import_camera(import_context& ctx, int node_index, const mat4& world) {
  if (!ctx.options.import_camera || ctx.scene.camera) return;
  const tinygltf::Node& node = ctx.model.nodes[size_t(node_index)];
  std::string where = indexed("nodes", size_t(node_index)) + ".camera";
  if (size_t(node.camera) >= ctx.model.cameras.size())
    fail(ctx, where, "camera " + std::to_string(node.camera) + " does not exist");
  const tinygltf::Camera& camera = ctx.model.cameras[size_t(node.camera)];
  const bool orthographic = camera.type == "orthographic";
  if (camera.type != "perspective" && !orthographic) {
    warn(ctx, where + ": " + camera.type + " cameras are not supported; skipped (a later camera, else a "
                                          "default one framing the model, is used)");
    return;
  }
  std::optional<vec3> y = world_axis(world, 1), z = world_axis(world, 2);
  if (!y || !z) {
    warn(ctx, where + ": the camera's transform is degenerate; skipped");
    return;
  }
  const std::string camera_where = indexed("cameras", size_t(node.camera)) + (orthographic ? ".orthographic" : ".perspective");
  camera_data data;
  data.from = vec3(world[3]);
  data.to = data.from - *z;  // glTF cameras look down their local -Z, with +Y up
  data.up = *y;
  // The aspect ratio (width / height) the camera was made for: an orthographic camera's half extents
  // give it; a perspective camera's may (absent: the viewport's).
  double aspect = 0;
  double znear = 0;
  std::optional<double> zfar;  // required of orthographic cameras (check_cameras), optional of perspective ones
  if (orthographic) {
    // xmag and ymag are half extents, in world units as the axes above leave a camera node's scale out;
    // not 0 (check_cameras); a negative one (which the spec advises against) is taken by its size.
    const double xmag = std::abs(camera.orthographic.xmag), ymag = std::abs(camera.orthographic.ymag);
    if (camera.orthographic.xmag < 0 || camera.orthographic.ymag < 0)
      warn(ctx, camera_where + ": a negative xmag or ymag is taken by its size (the view is not mirrored)");
    data.projection = camera_projection::orthographic;
    data.ortho_height = to_float(ctx, 2 * ymag, camera_where + ".ymag");
    if (!(data.ortho_height >= 1e-9f))  // camera.ortho_height's floor: a pixel's width stays a float
      fail(ctx, camera_where + ".ymag",
           "value " + number_text(ymag) + " is too small: Relief's orthographic height is at least 1e-9");
    znear = camera.orthographic.znear;
    zfar = camera.orthographic.zfar;
    aspect = xmag / ymag;
    data.aspect_ratio_source = camera_where + " xmag / ymag";
  } else {
    data.yfov = float(glm::degrees(camera.perspective.yfov));  // radians, in (0, pi): check_cameras
    znear = camera.perspective.znear;
    if (camera.perspective.zfar > 0) zfar = camera.perspective.zfar;  // tinygltf's 0: absent (infinite)
    aspect = camera.perspective.aspectRatio;  // > 0 where given, else 0: check_cameras
    data.aspect_ratio_source = camera_where + ".aspectRatio";
  }
  // The clip planes, as Blender's importer sets clip start and end: znear in [0, max_near_clip] as
  // camera.near_clip, zfar (> znear: check_cameras) still above it as floats.
  if (znear > max_near_clip)
    fail(ctx, camera_where + ".znear",
         "value " + number_text(znear) + " is above " + number_text(max_near_clip) +
             ", the farthest near clip Relief takes (as camera.near_clip)");
  data.near_clip = to_float(ctx, znear, camera_where + ".znear");
  if (zfar) {
    data.far_clip = to_float(ctx, *zfar, camera_where + ".zfar");
    if (!(data.far_clip > data.near_clip))
      fail(ctx, camera_where + ".zfar",
           "value " + number_text(*zfar) + " is not above znear (" + number_text(znear) + ") as a 32-bit float");
  }
  data.aspect_ratio = float(aspect);
  ctx.scene.camera = data;

  // The camera's aspect ratio shapes a film still at its default size. A size set after loading
  // (--width and --height) wins; where the shape cannot be met, requested_film_size says so, once the
  // size is final.
  const film_settings defaults;
  film_settings& film = ctx.scene.film;
  if (!(aspect > 0) || film.width != defaults.width || film.height != defaults.height) return;
  const film_size shaped = default_film_for_aspect(aspect);
  film.width = shaped.width;
  film.height = shaped.height;
}

void import_light(import_context& ctx, int node_index, const mat4& world) {
  const tinygltf::Node& node = ctx.model.nodes[size_t(node_index)];
  auto found = node.extensions.find("KHR_lights_punctual");
  if (found == node.extensions.end() || !ctx.options.import_lights) return;
  std::string where = indexed("nodes", size_t(node_index)) + ".extensions.KHR_lights_punctual";
  const tinygltf::Value& ext = found->second;
  if (!ext.IsObject() || !ext.Get("light").IsNumber()) fail(ctx, where, "expected {\"light\": index}");
  int index = ext.Get("light").GetNumberAsInt();
  if (index < 0 || size_t(index) >= ctx.model.lights.size())
    fail(ctx, where + ".light", "light " + std::to_string(index) + " does not exist");
  const tinygltf::Light& light = ctx.model.lights[size_t(index)];
  std::string light_where = indexed("extensions.KHR_lights_punctual.lights", size_t(index));

  vec3 color(1);
  if (!light.color.empty()) {
    if (light.color.size() != 3) fail(ctx, light_where + ".color", "expected 3 numbers");
    for (int k = 0; k < 3; ++k) {
      std::string at = indexed(light_where + ".color", size_t(k));
      color[k] = to_float(ctx, light.color[size_t(k)], at);
      if (color[k] < 0) fail(ctx, at, "a light's colour cannot be negative");
    }
  }
  if (light.intensity < 0) fail(ctx, light_where + ".intensity", "a light's intensity cannot be negative");
  // glTF gives candela (point, spot) and lux (directional); 683 lm/W, the luminous efficacy that
  // defines the candela, turns them into W/sr and W/m^2 as Blender's importer does.
  vec3 radiometric = color * to_float(ctx, light.intensity / 683.0, light_where + ".intensity");

  light_data data;
  if (light.type == "point") {
    data.type = light_type::point;
    data.position = vec3(world[3]);
    data.intensity = radiometric;
  } else if (light.type == "spot") {
    std::optional<vec3> z = world_axis(world, 2);
    if (!z) {
      warn(ctx, where + ": the light's transform is degenerate; skipped");
      return;
    }
    data.type = light_type::spot;
    data.position = vec3(world[3]);
    data.direction = -*z;  // down the local -Z, like every glTF light
    data.intensity = radiometric;
    // glTF's defaults: inner 0, outer pi/4; half-angles from the axis, in radians, with
    // 0 <= inner < outer <= pi/2. Exporters write pi/2 as a float, a hair above the double.
    double outer = light.spot.outerConeAngle, inner = light.spot.innerConeAngle;
    if (!(outer > 0 && outer <= 0.5 * M_PI + 1e-6))
      fail(ctx, light_where + ".spot.outerConeAngle", "must be above 0 and at most pi/2");
    if (!(inner >= 0 && inner <= outer))
      fail(ctx, light_where + ".spot.innerConeAngle", "must be at least 0 and at most outerConeAngle");
    data.outer_angle = float(glm::degrees(std::clamp(outer, 1e-4, 0.5 * M_PI)));
    data.inner_angle = std::min(float(glm::degrees(inner)), data.outer_angle);
  } else if (light.type == "directional") {
    std::optional<vec3> z = world_axis(world, 2);
    if (!z) {
      warn(ctx, where + ": the light's transform is degenerate; skipped");
      return;
    }
    data.type = light_type::directional;
    data.direction = -*z;  // glTF lights shine down their local -Z
    data.irradiance = radiometric;
    data.angle = 0;
  } else {
    warn(ctx, light_where + ": unknown light type \"" + light.type + "\"; skipped");
    return;
  }
  ctx.scene.lights.push_back(data);
}

// glTF's nodes form disjoint trees: at most one parent each, and no node its own ancestor. A node
// under two parents was imported twice (and one shared at every level of a chain, 2^depth times);
// a cycle that no scene reaches was dropped without a word. Returns each node's parent, -1 for none.
std::vector<int> node_parents(const import_context& ctx) {
  const std::vector<tinygltf::Node>& nodes = ctx.model.nodes;
  std::vector<int> parent(nodes.size(), -1);
  for (size_t i = 0; i < nodes.size(); ++i)
    for (size_t k = 0; k < nodes[i].children.size(); ++k) {
      const int child = nodes[i].children[k];
      const std::string where = indexed(indexed("nodes", i) + ".children", k);
      if (child < 0 || size_t(child) >= nodes.size())
        fail(ctx, where, "node " + std::to_string(child) + " does not exist");
      const int first = parent[size_t(child)];
      if (first == int(i))
        fail(ctx, where, indexed("nodes", size_t(child)) + " appears twice in " + indexed("nodes", i) + ".children");
      if (first >= 0)
        fail(ctx, where,
             indexed("nodes", size_t(child)) + " appears as a child of " + indexed("nodes", size_t(first)) +
                 " and of " + indexed("nodes", i) + "; a glTF node has at most one parent");
      parent[size_t(child)] = int(i);
    }
  // With one parent each, a cycle is a chain of parents that comes back to itself. Each node's chain
  // is followed up to a root or to a node already known to reach one: every node is walked once.
  enum : char { unknown, on_walk, reaches_root };
  std::vector<char> state(nodes.size(), unknown);
  std::vector<size_t> walk;
  for (size_t i = 0; i < nodes.size(); ++i) {
    walk.clear();
    for (size_t n = i; state[n] != reaches_root;) {
      if (state[n] == on_walk)
        fail(ctx, indexed("nodes", n), "the node is its own ancestor (a cycle through children); glTF nodes form trees");
      state[n] = on_walk;
      walk.push_back(n);
      if (parent[n] < 0) break;
      n = size_t(parent[n]);
    }
    for (size_t n : walk) state[n] = reaches_root;
  }
  return parent;
}

// Depth-first, parents before children, with a stack of its own: a chain of 200,000 nodes, one
// call per level, overflowed the thread's stack. The hierarchy is a set of trees (node_parents).
void import_node(import_context& ctx, int root, const std::string& where, const mat4& parent) {
  if (root < 0 || size_t(root) >= ctx.model.nodes.size())
    fail(ctx, where, "node " + std::to_string(root) + " does not exist");
  std::vector<std::pair<int, mat4>> pending = {{root, parent}};  // a node and its parent's world
  while (!pending.empty()) {
    const auto [node_index, parent_world] = pending.back();
    pending.pop_back();
    const tinygltf::Node& node = ctx.model.nodes[size_t(node_index)];
    const mat4 world = parent_world * local_transform(ctx, node, indexed("nodes", size_t(node_index)));
    if (node.mesh >= 0) import_mesh_instance(ctx, node_index, world);
    if (node.camera >= 0) import_camera(ctx, node_index, world);
    import_light(ctx, node_index, world);
    for (auto child = node.children.rbegin(); child != node.children.rend(); ++child)  // first child on top
      pending.push_back({*child, world});
  }
}

// The default scene's nodes; without one, scene 0's, as three.js and Blender's importer load; and in a
// file without scenes, every node that is nobody's child.
std::vector<std::pair<int, std::string>> root_nodes(const import_context& ctx, const std::vector<int>& parent) {
  const tinygltf::Model& model = ctx.model;
  std::vector<std::pair<int, std::string>> roots;
  if (model.defaultScene >= 0 && size_t(model.defaultScene) >= model.scenes.size())
    fail(ctx, "scene", "scene " + std::to_string(model.defaultScene) + " does not exist");
  // Every scene lists root nodes, each once (a child or a repeat in the default scene was imported
  // twice, and the file is as wrong when another scene does it); the default scene's are imported.
  for (size_t s = 0; s < model.scenes.size(); ++s) {
    const tinygltf::Scene& scene = model.scenes[s];
    std::string where = indexed("scenes", s) + ".nodes";
    std::set<int> listed;
    for (size_t k = 0; k < scene.nodes.size(); ++k) {
      const int node = scene.nodes[k];
      const std::string at = indexed(where, k);
      if (node >= 0 && size_t(node) < model.nodes.size() && parent[size_t(node)] >= 0)
        fail(ctx, at,
             indexed("nodes", size_t(node)) + " is a child of " + indexed("nodes", size_t(parent[size_t(node)])) +
                 "; a scene lists root nodes only");
      if (!listed.insert(node).second) fail(ctx, at, indexed("nodes", size_t(node)) + " is listed twice");
      if (int(s) == std::max(model.defaultScene, 0)) roots.push_back({node, at});
    }
  }
  if (!model.scenes.empty()) return roots;
  for (size_t i = 0; i < model.nodes.size(); ++i)
    if (parent[i] < 0) roots.push_back({int(i), indexed("nodes", i)});
  return roots;
}

}  // namespace

void import_gltf(const std::string& path, scene_data& scene, const gltf_import_options& options) {
  undecoded_images undecoded;
  tinygltf::Model model = load_model(path, undecoded);
  import_context ctx(path, model, scene, options);
  ctx.undecoded = std::move(undecoded);
  for (const tinygltf::Buffer& buffer : model.buffers)  // the vertices a render's hash must cover
    if (!buffer.uri.empty() && buffer.uri.rfind("data:", 0) != 0)
      scene.other_inputs.push_back((ctx.base_dir / decode_uri(buffer.uri)).lexically_normal().string());
  check_version(ctx);
  check_required_extensions(ctx);
  warn_unsupported_extensions(ctx);
  ctx.parent = node_parents(ctx);
  const std::vector<int>& parent = ctx.parent;

  // Materials first, in the file's order, so that glTF material i is scene material first + i.
  if (options.material_override < 0) {
    ctx.first_material = int(scene.materials.size());
    ctx.material_uv_sets.assign(model.materials.size(), 0);
    for (size_t i = 0; i < model.materials.size(); ++i) {
      material_data material = import_material(ctx, int(i));
      scene.materials.push_back(std::move(material));
    }
  }

  for (const auto& [node, where] : root_nodes(ctx, parent)) import_node(ctx, node, where, options.parent);
  warn_unusable_images(ctx);
  for (size_t a = 0; a < model.animations.size(); ++a)
    for (size_t c = 0; c < model.animations[a].channels.size(); ++c)
      if (model.animations[a].channels[c].target_path == "weights")
        warn_once(ctx, ctx.warned_weight_animation,
                  "animated morph weights are not supported; meshes show their default weights (first: " +
                      indexed(indexed("animations", a) + ".channels", c) + ")");
}

}  // namespace relief
