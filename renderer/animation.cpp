#include "animation.h"

#include "read_file.h"
#include "scene_error.h"

#include <algorithm>
#include <cmath>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <vector>

namespace relief {
namespace {

using json = nlohmann::json;

struct keyed_value {
  int frame;
  json value;
};

// Leaves are everything but objects: a key's camera.from is one leaf, its 3 numbers move together.
// `at` grows and shrinks in place: a pointer built per level took gigabytes for a key 20,000 deep.
void collect_leaves(const json& j, json::json_pointer& at, int frame,
                    std::map<json::json_pointer, std::vector<keyed_value>>& curves) {
  if (j.is_object() && !j.empty()) {
    for (const auto& item : j.items()) {
      at.push_back(item.key());
      collect_leaves(item.value(), at, frame, curves);
      at.pop_back();
    }
    return;
  }
  curves[at].push_back({frame, j});
}

bool numeric(const json& j) {
  if (j.is_number()) return true;
  if (!j.is_array() || j.empty()) return false;
  return std::all_of(j.begin(), j.end(), [](const json& e) { return numeric(e); });
}

json lerp(const json& a, const json& b, double t) {
  if (a.is_number()) {
    const double value = a.get<double>() + (b.get<double>() - a.get<double>()) * t;
    // A whole value between two integers stays an integer: a subdivision level keyed 1 and 3 at
    // frames 1 and 3 was 2.0 at frame 2, which the readers of integers refused.
    if (a.is_number_integer() && b.is_number_integer() && value == std::floor(value) && std::abs(value) < 9e15)
      return json(std::llround(value));
    return value;
  }
  json out = json::array();
  for (size_t i = 0; i < a.size(); ++i) out.push_back(lerp(a[i], b[i], t));
  return out;
}

bool same_shape(const json& a, const json& b) {
  if (a.is_number() || b.is_number()) return a.is_number() && b.is_number();
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (!same_shape(a[i], b[i])) return false;
  return true;
}

// One curve at a frame; keys are sorted by frame.
json evaluate(const std::vector<keyed_value>& keys, int frame) {
  if (frame <= keys.front().frame) return keys.front().value;
  if (frame >= keys.back().frame) return keys.back().value;
  size_t next = 1;
  while (keys[next].frame < frame) ++next;
  const keyed_value& a = keys[next - 1];
  const keyed_value& b = keys[next];
  if (frame == b.frame) return b.value;
  if (!numeric(a.value) || !numeric(b.value) || !same_shape(a.value, b.value)) return a.value;
  return lerp(a.value, b.value, double(frame - a.frame) / double(b.frame - a.frame));
}

// Frame numbers, in the file as on the command line, lie within +-10^6: a key at frame 4294967298
// was read as frame 2.
constexpr long long frame_limit = 1000000;

bool is_frame_number(const json& j) {
  if (j.is_number_unsigned()) return j.get<uint64_t>() <= uint64_t(frame_limit);
  return j.is_number_integer() && j.get<long long>() >= -frame_limit && j.get<long long>() <= frame_limit;
}

int frame_number(const json& j, const std::string& path, const std::string& where) {
  if (!j.is_number_integer()) throw scene_error(path, where, "expected an integer frame");
  if (!is_frame_number(j)) throw scene_error(path, where, "frame " + j.dump() + " is outside -1000000..1000000");
  return j.get<int>();
}

const json& keys_of(const json& root, const std::string& path) {
  const json& animation = root.at("animation");
  if (!animation.is_object()) throw scene_error(path, "animation", "expected an object");
  for (const auto& item : animation.items())
    if (item.key() != "frames" && item.key() != "keys") throw scene_error(path, "animation." + item.key(), "unknown key");
  if (!animation.contains("keys") || !animation["keys"].is_array() || animation["keys"].empty())
    throw scene_error(path, "animation.keys", "expected a non-empty array of keys");
  return animation["keys"];
}

}  // namespace

frame_range animation_frames(const json& root, const std::string& path) {
  const json& keys = keys_of(root, path);
  const json& animation = root["animation"];
  if (animation.contains("frames")) {
    const json& f = animation["frames"];
    if (!f.is_array() || f.size() != 2 || !f[0].is_number_integer() || !f[1].is_number_integer() || f[1] < f[0])
      throw scene_error(path, "animation.frames", "expected [first, last] integers with first <= last");
    return {frame_number(f[0], path, "animation.frames[0]"), frame_number(f[1], path, "animation.frames[1]")};
  }
  frame_range range{INT32_MAX, INT32_MIN};
  for (const json& key : keys)
    if (key.is_object() && key.contains("frame") && is_frame_number(key["frame"])) {
      range.first = std::min(range.first, key["frame"].get<int>());
      range.last = std::max(range.last, key["frame"].get<int>());
    }
  if (range.first > range.last) throw scene_error(path, "animation.keys", "no key has an integer 'frame'");
  return range;
}

json scene_json_at_frame(const json& root, int frame, const std::string& path) {
  if (!root.is_object() || !root.contains("animation")) return root;
  const json& keys = keys_of(root, path);
  std::map<json::json_pointer, std::vector<keyed_value>> curves;
  std::vector<int> frames;
  for (size_t i = 0; i < keys.size(); ++i) {
    const std::string at = "animation.keys[" + std::to_string(i) + "]";
    const json& key = keys[i];
    if (!key.is_object()) throw scene_error(path, at, "expected an object");
    if (!key.contains("frame")) throw scene_error(path, at + ".frame", "expected an integer frame");
    int key_frame = frame_number(key["frame"], path, at + ".frame");
    if (std::count(frames.begin(), frames.end(), key_frame)) throw scene_error(path, at + ".frame", "two keys for frame " + std::to_string(key_frame));
    frames.push_back(key_frame);
    for (const auto& item : key.items()) {
      if (item.key() == "frame") continue;
      if (item.key() != "camera" && item.key() != "objects" && item.key() != "materials")
        throw scene_error(path, at + "." + item.key(), "unknown key (a key animates camera, objects and materials)");
      if (!item.value().is_object()) throw scene_error(path, at + "." + item.key(), "expected an object");
      if (item.key() == "objects")  // keys find objects by name: a renamed one was lost to every later key
        for (const auto& [name, changed] : item.value().items())
          if (changed.is_object() && changed.contains("name"))
            throw scene_error(path, at + ".objects." + name + ".name", "a key animates an object's values, not its name");
      // Nesting is bounded before the recursion here and in the copies and merges below.
      if (json_nests_deeper(item.value()))
        throw scene_error(path, at + "." + item.key(), "nested deeper than " + std::to_string(max_json_nesting) + " levels");
      json::json_pointer pointer("/" + item.key());
      collect_leaves(item.value(), pointer, key_frame, curves);
    }
  }
  json overrides = json::object();
  for (auto& [pointer, curve] : curves) {
    std::sort(curve.begin(), curve.end(), [](const keyed_value& a, const keyed_value& b) { return a.frame < b.frame; });
    overrides[pointer] = evaluate(curve, frame);
  }

  json scene = json::object();  // the scene without its animation block, which is not copied
  for (const auto& item : root.items()) {
    if (item.key() == "animation") continue;
    if (json_nests_deeper(item.value()))
      throw scene_error(path, item.key(), "nested deeper than " + std::to_string(max_json_nesting) + " levels");
    scene[item.key()] = item.value();
  }
  if (overrides.contains("camera")) {
    if (!scene.contains("camera")) throw scene_error(path, "animation", "animates the camera, but the scene has no camera block");
    scene["camera"].merge_patch(overrides["camera"]);
  }
  if (overrides.contains("materials")) {
    for (const auto& item : overrides["materials"].items())
      if (!scene.contains("materials") || !scene["materials"].contains(item.key()))
        throw scene_error(path, "animation", "animates material '" + item.key() + "', which the scene does not have");
    scene["materials"].merge_patch(overrides["materials"]);
  }
  if (overrides.contains("objects")) {
    for (const auto& item : overrides["objects"].items()) {
      json* target = nullptr;
      if (scene.contains("objects") && scene["objects"].is_array())
        for (json& object : scene["objects"])
          if (object.is_object() && object.value("name", std::string()) == item.key()) target = &object;
      if (!target) throw scene_error(path, "animation", "animates object '" + item.key() + "', which the scene does not have");
      target->merge_patch(item.value());
    }
  }
  return scene;
}

frame_range parse_frame_range(const std::string& text) {
  // Frame numbers within +-10^6: sscanf's %d wrapped 99999999999 to another frame, and a range
  // ending at INT_MAX looped forever.
  auto frame = [&](const std::string& part, int& out) {
    char* end = nullptr;
    errno = 0;
    long long value = std::strtoll(part.c_str(), &end, 10);
    if (part.empty() || end != part.c_str() + part.size() || errno == ERANGE || std::isspace((unsigned char)part[0]))
      return false;
    if (value < -frame_limit || value > frame_limit)
      throw std::runtime_error("--frames " + text + ": frame numbers must be within -1000000..1000000");
    out = int(value);
    return true;
  };
  frame_range r;
  const size_t dots = text.find("..");
  const bool ok = dots == std::string::npos
                      ? frame(text, r.first)
                      : frame(text.substr(0, dots), r.first) && frame(text.substr(dots + 2), r.last) && r.first <= r.last;
  if (!ok) throw std::runtime_error("--frames " + text + ": expected A..B (A <= B) or a single frame");
  if (dots == std::string::npos) r.last = r.first;
  return r;
}

std::string frame_output_path(const std::string& pattern, int frame) {
  // Zero-padded as printf's %0*d pads: a negative frame's sign takes one place ("-005"), as in Blender.
  // Every '#' is a digit, however many: a 16-digit cap gave "out_####################" 16.
  auto padded = [frame](size_t width) {
    std::string digits = std::to_string(std::abs(frame));
    const size_t sign = frame < 0;
    if (digits.size() + sign < width) digits.insert(0, width - sign - digits.size(), '0');
    return (sign ? "-" : "") + digits;
  };
  size_t end = pattern.find_last_of('#');
  if (end == std::string::npos) {
    std::filesystem::path p(pattern);
    return (p.parent_path() / (p.stem().string() + "_" + padded(4) + p.extension().string())).string();
  }
  size_t begin = end;
  while (begin > 0 && pattern[begin - 1] == '#') --begin;
  return pattern.substr(0, begin) + padded(end + 1 - begin) + pattern.substr(end + 1);
}

}  // namespace relief
