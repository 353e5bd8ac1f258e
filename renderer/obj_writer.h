// `relief tessellate`: writes the render meshes, exactly as they are traced, to one OBJ in world
// space with normals and UVs, one `o` group per object. Written to a temporary file and renamed.
#pragma once

#include "render_scene.h"

#include <string>
#include <vector>

namespace relief {

struct obj_write_stats {
  size_t objects = 0, triangles = 0;  // what the file holds
  std::vector<std::string> skipped;   // objects with no triangles to write (curves), by name
  size_t zero_normals = 0;            // vertex normals of zero length, written as their faces' normals
};

// Throws std::runtime_error naming `path` (and the system's reason) when the file cannot be written.
obj_write_stats write_render_meshes_obj(const render_scene& rs, const std::string& path);

}  // namespace relief
