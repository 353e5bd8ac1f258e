# libFuzzer targets (RELIEF_FUZZ, clang): the scene parser, the OBJ reader and the glTF reader, each fed
# arbitrary bytes; any crash, sanitizer report or leak is a failure. scripts/sanitize.sh runs them.
foreach(name fuzz_scene fuzz_obj fuzz_gltf)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE relief_renderer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
