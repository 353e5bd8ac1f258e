// Tangent-space normal maps baked from true displacement: the displaced limit surface's normals
// (the analytic ones, from the displacement shader) expressed in the tangent frames of the
// undisplaced surface that Relief's `normal` mode decodes with (UV-aligned limit tangents, the
// bitangent sign in w), over the object's own UV layout. Decoding the bake in `normal` mode gives back
// the displaced shading normals without moving the geometry.
#pragma once

#include "render_mesh.h"
#include "scene.h"
#include "texture.h"

#include <memory>
#include <string>
#include <vector>

namespace relief {

struct normal_bake_settings {
  int resolution = 1024;  // square, covering UV [0, 1]^2
  normal_map_convention convention = normal_map_convention::opengl;
  // The object's placement (its linear part): the displacement happens in object units, and the
  // normals are encoded in the world tangent frames `normal` mode decodes with, so a non-uniform
  // scale (a plane stretched 3x along u) changes the slopes as it changes displacement's.
  glm::mat3 world_from_object = glm::mat3(1);
};

// Bakes `cage` (subdivided as `subdivision` says; a plain mesh is displaced on its flat patches) with
// `material`'s height or vector displacement. Texels no triangle covers are filled from their baked
// neighbours (16 texels of dilation, so filtering does not bleed across UV seams), then flat
// (0.5, 0.5, 1). Throws scene_error when the cage has no UVs or the material does not displace.
// Warns where the cage's UV charts overlap (more than 1% of the area they cover), which one baked map
// cannot represent. bake_normal_map says it; a render that finds the bake cached says it again.
void warn_if_uv_charts_overlap(const polygon_mesh& cage, const std::string& object_name);

std::shared_ptr<texture_image> bake_normal_map(const polygon_mesh& cage, const subdivision_settings& subdivision,
                                               const material_data& material, const std::vector<texture_binding>& textures,
                                               const normal_bake_settings& settings, const std::string& object_name);

// A key for the bake's cache entry: everything the bake depends on (the cage, its subdivision, the
// material's displacement and the identity of its textures, the settings, the baker's version).
std::string normal_bake_key(const polygon_mesh& cage, const subdivision_settings& subdivision, const material_data& material,
                            const std::vector<std::string>& texture_identities, const normal_bake_settings& settings);

// Writes the bake as float RGB EXR or 16-bit PNG (by extension), atomically.
void write_normal_map(const texture_image& image, const std::string& path);

}  // namespace relief
