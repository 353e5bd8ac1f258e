add_library(relief_shaders STATIC bsdf.cpp bump.cpp displacement.cpp material.cpp microfacet_normals.cpp tangents.cpp terminator.cpp texture.cpp)
target_include_directories(relief_shaders PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(relief_shaders PUBLIC glm::glm PkgConfig::OIIO)

add_executable(make_bsdf_tables make_bsdf_tables.cpp)
target_link_libraries(make_bsdf_tables PRIVATE relief_shaders)
