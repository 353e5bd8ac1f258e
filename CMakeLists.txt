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

# Start-up time. Debian's OpenImageIO loads about 260 shared libraries, and the dynamic loader binds
# their 155,000 symbol references at start-up by searching the loaded libraries in load order for
# each. A few libraries take most of the bindings, many of them references to themselves (OpenVDB
# 57,000, Xerces 8,600, GDAL 6,500), yet load 30th to 260th, so each such lookup first passes every
# library before them. Linking them first puts them at the front of that search: `relief --help`
# went from 975 M to 595 M instructions (0.40 s to 0.30 s, means of 10), and every relief run and
# test process starts that much sooner. The list is the top of scripts/rank_startup_libraries.sh on
# Debian 12; libraries not installed are skipped. Of the bindings, 559 now go to another library's copy
# of the same symbol (LD_DEBUG=bindings before and after): 554 weak C++ copies (inline functions,
# templates, typeinfo), and BLAS's and LAPACK's duplicate xerbla_/lsame_ and NetCDF's own strlcat,
# which only linear-algebra and NetCDF code inside GDAL and OpenCV reaches.
# Not with the sanitizers, whose runtime must load first.
set(RELIEF_EARLY_LIBRARIES libopenvdb.so.10.0 libxerces-c-3.2.so libc.so.6 libgdal.so.32 libstdc++.so.6
    libgeos.so.3.11.1 libcrypto.so.3 libproj.so.25 libOpenImageIO.so.2.4 libdcmdata.so.17 libpoppler.so.126
    libgdcmMSFF.so.3.0)
add_library(early_loaded_libraries INTERFACE)
if(NOT RELIEF_SANITIZE AND NOT RELIEF_FUZZ)
  set(early_paths "")
  foreach(name IN LISTS RELIEF_EARLY_LIBRARIES)
    string(MAKE_C_IDENTIFIER "EARLY_${name}" variable)
    find_library(${variable} NAMES ${name})
    if(${variable})
      list(APPEND early_paths "${${variable}}")
    endif()
  endforeach()
  if(early_paths)
    target_link_options(early_loaded_libraries INTERFACE "LINKER:--push-state,--no-as-needed" ${early_paths}
                        "LINKER:--pop-state")
  endif()
endif()

add_subdirectory(shaders)
add_subdirectory(renderer)

enable_testing()
add_subdirectory(tests)
if(RELIEF_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
