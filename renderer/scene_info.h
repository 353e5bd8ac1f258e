// `relief info`: per object, what the cage is (faces by arity, extraordinary vertices, creases,
// holes) and what this camera's tessellation made of it (vertices, triangles, edge rates, time,
// memory), as text or as one JSON document for scripts.
#pragma once

#include "render_scene.h"

#include <map>
#include <string>

namespace relief {

struct cage_stats {
  std::map<int, size_t> faces_by_arity;
  size_t vertices = 0, edges = 0, boundary_edges = 0, nonmanifold_edges = 0;
  size_t extraordinary_vertices = 0;  // interior vertices of valence != 4 (quad-dominant) or != 6 (all triangles)
  size_t creases = 0, corners = 0, holes = 0;
};

cage_stats compute_cage_stats(const polygon_mesh& cage, const subdivision_settings& settings);

// `max_level_override` is the one the scene was prepared with (--max-level; -1: none): the levels
// shown are the ones the tessellation used.
std::string scene_info_text(const scene_data& scene, const render_scene& rs, double prepare_seconds, int max_level_override = -1);
std::string scene_info_json(const scene_data& scene, const render_scene& rs, double prepare_seconds, int max_level_override = -1);

// Bytes held by a render mesh's arrays.
size_t mesh_bytes(const triangle_mesh& mesh);

}  // namespace relief
