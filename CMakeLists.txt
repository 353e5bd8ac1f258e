cmake_minimum_required(VERSION 3.18)
project(relief VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3")
# Determinism: no fused multiply-add contraction, no fast-math, so a render's bits do not depend on
# how the compiler schedules arithmetic.
add_compile_options(-Wall -Wextra -ffp-contract=off)

# scripts/sanitize.sh: AddressSanitizer + UndefinedBehaviorSanitizer on everything, and (with clang)
# libFuzzer targets for the scene, OBJ and glTF readers.
option(RELIEF_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(RELIEF_FUZZ "Build the libFuzzer targets (clang)" OFF)
if(RELIEF_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(RELIEF_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(PkgConfig REQUIRED)
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(glm REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(GTest REQUIRED)
# Debian's OpenImageIO CMake config points at a missing OpenCV path: use pkg-config.
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
# Debian's OpenSubdiv CMake config is broken: find the library and headers directly.
find_library(OSD_CPU_LIBRARY osdCPU REQUIRED)
find_path(OSD_INCLUDE_DIR opensubdiv/far/topologyRefiner.h PATHS /usr/include REQUIRED)
add_library(opensubdiv INTERFACE)
target_link_libraries(opensubdiv INTERFACE ${OSD_CPU_LIBRARY})
target_include_directories(opensubdiv INTERFACE ${OSD_INCLUDE_DIR})

add_subdirectory(shaders)
add_subdirectory(renderer)

enable_testing()
add_subdirectory(tests)
if(RELIEF_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
