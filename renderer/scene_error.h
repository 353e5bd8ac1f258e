// The one error type of scene loading: it carries the file and the place in it (a JSON path such as
// `objects[2].subdivision.sheme`, or `line 12`). Loaders throw; only `main` turns it into a message
// and an exit code, so tests can assert on the message.
#pragma once

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace relief {

struct scene_error : std::runtime_error {
  std::string file;
  std::string where;
  std::string problem;
  scene_error(std::string file_, std::string where_, std::string problem_)
      : std::runtime_error(format(file_, where_, problem_)),
        file(std::move(file_)),
        where(std::move(where_)),
        problem(std::move(problem_)) {}

  static std::string format(const std::string& file, const std::string& where,
                            const std::string& problem) {
    std::string out = file.empty() ? std::string("<scene>") : file;
    if (!where.empty()) out += ": " + where;
    return out + ": " + problem;
  }
};

// Scene numbers are kept as floats: a finite double past a float's range (1e39) would turn
// infinite, which every loader reports as an error ("does not fit a 32-bit float").
inline bool fits_float(double v) { return std::isfinite(v) && std::abs(v) <= double(std::numeric_limits<float>::max()); }

// A number as messages quote it ("1e+30", "0.5"): the stream's shortest form.
inline std::string number_text(double value) {
  std::ostringstream text;
  text << value;
  return text.str();
}

// nlohmann::json's messages start "[json.exception.parse_error.101] "; users get the words after it.
inline std::string json_message(const std::string& what) {
  const size_t bracket = what.find("] ");
  return what.rfind("[json.exception.", 0) == 0 && bracket != std::string::npos ? what.substr(bracket + 2) : what;
}

}  // namespace relief
