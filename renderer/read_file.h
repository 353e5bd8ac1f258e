// Reading a whole input file (scene, suite, OBJ, glTF JSON) as bytes for a parser. One reader, so
// that every input says the same thing when it is a folder or cannot be read: a folder opens as a
// stream on Linux and reads as nothing, which the OBJ loader reported as "the OBJ has no faces";
// a FIFO hung.
#pragma once

#include "scene_error.h"

#include <nlohmann/json.hpp>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace relief {

// `pipes_too`: a FIFO or pipe (`relief render <(...)`) is read too. A pipe gives its bytes once, so
// they are kept: a later read of the same path (the scene again for each of --frames) gets them again.
inline std::string read_file(const std::string& path, bool pipes_too = false) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) throw scene_error(path, "", "file not found");
  if (fs::is_directory(status)) throw scene_error(path, "", "is a folder, not a file");
  // A FIFO can be read once, and some inputs are read twice (a scene again for its render hash):
  // the second read waited forever for a writer.
  if (!fs::is_regular_file(status) && !(pipes_too && fs::is_fifo(status)))
    throw scene_error(path, "", "is not a regular file (a FIFO, device or socket)");
  static std::mutex piped_mutex;
  static std::map<std::string, std::string> piped;
  std::unique_lock<std::mutex> lock(piped_mutex, std::defer_lock);
  if (fs::is_fifo(status)) {
    lock.lock();
    if (auto found = piped.find(path); found != piped.end()) return found->second;
  }
  std::ifstream file(path, std::ios::binary);
  if (!file) throw scene_error(path, "", std::string("cannot open: ") + std::strerror(errno));
  std::string text;
  char buffer[1 << 16];
  while (file.read(buffer, sizeof buffer) || file.gcount() > 0) text.append(buffer, size_t(file.gcount()));
  if (file.bad()) throw scene_error(path, "", "cannot read the whole file (a read error)");
  if (lock.owns_lock()) piped[path] = text;
  return text;
}

// JSON nested deeper than this is refused before it is copied, merged or dumped: nlohmann::json does
// each by recursion, and an animation key or suite patch nested 20,000 deep overflowed the stack.
// (Its parser and destructor do not recurse: a 1,000,000-deep unknown key is refused by its name.)
constexpr size_t max_json_nesting = 1000;

// Whether `j` nests objects and arrays deeper than `limit` levels ({} and [1] are one, 1 is none),
// found without recursion.
inline bool json_nests_deeper(const nlohmann::json& j, size_t limit = max_json_nesting) {
  std::vector<std::pair<const nlohmann::json*, size_t>> pending = {{&j, 0}};
  while (!pending.empty()) {
    const auto [value, depth] = pending.back();
    pending.pop_back();
    if (!value->is_structured()) continue;
    if (depth == limit) return true;
    for (const nlohmann::json& element : *value) pending.emplace_back(&element, depth + 1);
  }
  return false;
}

// A JSON number read as an integer of [lo, hi], for the scene loader and the regression suite alike.
// A number with a whole value is an integer: Python's json module writes a float 64 as 64.0. So is a
// whole number past 64 bits, which reads as a double (1e23): out of range, not "not an integer".
enum class json_integer_fault { none, not_a_number, not_whole, outside };
struct json_integer {
  long long value = 0;
  json_integer_fault fault = json_integer_fault::none;
};
inline json_integer read_json_integer(const nlohmann::json& j, long long lo, long long hi) {
  if (j.is_number_float()) {
    const double v = j.get<double>();
    if (!std::isfinite(v) || std::floor(v) != v) return {0, json_integer_fault::not_whole};
    if (v < double(lo) || v > double(hi)) return {0, json_integer_fault::outside};
    return {(long long)v, json_integer_fault::none};
  }
  if (!j.is_number_integer()) return {0, json_integer_fault::not_a_number};
  // A value of 2^63 or more read as a long long wraps (2^64 became -1): those compare unsigned.
  bool inside;
  if (j.is_number_unsigned()) {
    const unsigned long long v = j.get<unsigned long long>();
    inside = hi >= 0 && v <= (unsigned long long)hi && (lo <= 0 || v >= (unsigned long long)lo);
  } else {
    const long long v = j.get<long long>();
    inside = v >= lo && v <= hi;
  }
  if (!inside) return {0, json_integer_fault::outside};
  return {j.get<long long>(), json_integer_fault::none};
}

// Text as the line-based readers (OBJ, Bezier patches) take it: a UTF-8 byte-order mark, which some
// Windows tools write, is no part of the first line, and a lone CR (classic Mac OS) ends a line as LF
// does. unix_lines(text) == text exactly when has_unix_lines(text).
inline bool has_unix_lines(const std::string& text) {
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) return false;
  for (size_t i = text.find('\r'); i != std::string::npos; i = text.find('\r', i + 1))
    if (i + 1 == text.size() || text[i + 1] != '\n') return false;
  return true;
}
inline std::string unix_lines(std::string text) {
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);
  for (size_t i = 0; i < text.size(); ++i)
    if (text[i] == '\r' && (i + 1 == text.size() || text[i + 1] != '\n')) text[i] = '\n';
  return text;
}

}  // namespace relief
