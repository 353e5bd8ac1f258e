// libFuzzer: the glTF reader (tinygltf and Relief's accessor and hierarchy checks) on arbitrary bytes,
// as .glb when they start with the binary magic, else as .gltf JSON. tinygltf reads files, so each
// input goes through a private temporary file.
#include "gltf_loader.h"
#include "log.h"

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  bool binary = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
  std::string path = "/tmp/relief_fuzz_" + std::to_string(getpid()) + (binary ? ".glb" : ".gltf");
  if (FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  try {
    relief::scene_data scene;
    relief::import_gltf(path, scene, relief::gltf_import_options{});
  } catch (const std::exception&) {
  }
  relief::clear_recorded_warnings();
  return 0;
}
