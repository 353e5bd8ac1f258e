// libFuzzer: Relief's JSON scene parser on arbitrary text. Errors must be scene_errors (or other
// exceptions with a message), never crashes, leaks or undefined behaviour.
#include "log.h"
#include "scene_loader.h"

#include <cstdint>
#include <exception>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static bool quiet = (relief::set_quiet(true), true);
  (void)quiet;
  try {
    relief::scene_data scene = relief::parse_scene_json(std::string(reinterpret_cast<const char*>(data), size), "fuzz.json");
  } catch (const std::exception&) {
  }
  relief::clear_recorded_warnings();
  return 0;
}
