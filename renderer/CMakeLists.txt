add_library(relief_renderer STATIC
  camera.cpp embree_scene.cpp film.cpp gltf_loader.cpp image_diff.cpp integrator.cpp lights.cpp log.cpp
  obj_loader.cpp progress.cpp render_mesh.cpp render_scene.cpp scene_loader.cpp subdivision.cpp
  tessellation.cpp texture_loader.cpp scene_info.cpp obj_writer.cpp lecture_subdivision.cpp
  environment_sampling.cpp bench.cpp compare.cpp normal_bake.cpp flip.cpp regress.cpp
  animation.cpp parametric.cpp)
target_include_directories(relief_renderer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(relief_renderer PUBLIC
  relief_shaders embree TBB::tbb PkgConfig::OIIO nlohmann_json::nlohmann_json
  tinyobjloader::tinyobjloader TinyGLTF::TinyGLTF opensubdiv glm::glm early_loaded_libraries)
target_compile_definitions(relief_renderer PUBLIC RELIEF_VERSION="${PROJECT_VERSION}")

add_executable(relief main.cpp)
target_link_libraries(relief PRIVATE relief_renderer CLI11::CLI11)
