// libFuzzer: the OBJ reader (tinyobjloader and Relief's checks, OpenSubdiv tags) on arbitrary text.
#include "log.h"
#include "obj_loader.h"

#include <cstdint>
#include <exception>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    relief::polygon_mesh mesh = relief::parse_obj(std::string(reinterpret_cast<const char*>(data), size), "fuzz.obj");
  } catch (const std::exception&) {
  }
  relief::clear_recorded_warnings();
  return 0;
}
