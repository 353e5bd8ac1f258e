// Everything derived from a scene for rendering it: the triangle meshes (cage polygons for now,
// tessellations later), world transforms, texture bindings, the light table and the Embree scene.
// Built once, read-only while rendering; the authored scene_data is never modified.
#pragma once

#include "camera.h"
#include "embree_scene.h"
#include "lights.h"
#include "render_mesh.h"
#include "scene.h"
#include "tessellation.h"

#include <memory>
#include <mutex>
#include <utility>
#include <vector>

namespace relief {

struct render_object {
  std::string name;
  triangle_mesh mesh;  // prepared: in world space, its transform below then the identity
  mat4 world_from_object = mat4(1);
  glm::mat3 normal_world_from_object = glm::mat3(1);  // inverse transpose
  // The linear part of the object's placement, kept when `mesh` moves to world space: heights and
  // displacements are in object units (as Cycles' object-space displacement), and bump and the
  // displacement AOV scale them to world units with it (object_height_scale).
  glm::mat3 linear_world_from_object = glm::mat3(1);
  float winding = 1;  // -1: a mirroring transform was moved into `mesh`, which reverses its triangles' winding
  int material = 0;  // index into render_scene::materials (never -1)
  detail_mode detail = detail_mode::none;  // how its material's detail is realised
  bool subdivided = false;  // tessellated by the dicer: subdivision cages, parametric shapes, Bezier patches
  shape_type shape = shape_type::mesh;
  // B-spline curve objects: Embree's round curves; per segment, its first control point and, for
  // the UVs, where it starts along its curve and the curve's segment count.
  std::vector<glm::vec4> curve_points;  // x, y, z, radius
  std::vector<uint32_t> curve_segments;
  std::vector<glm::vec2> segment_along;  // (index in its curve, segments in its curve)
  tessellation_stats tessellation;  // subdivided objects only
  // Rendered by Embree's own subdivision geometry (render.subdivision "embree"): `mesh` stays empty and
  // hits are evaluated on the limit surface at Embree's (face, u, v).
  bool embree_subdivision = false;
  const polygon_mesh* cage = nullptr;
  subdivision_settings subdivision;  // as tessellated (the scene's, resolved)
  embree_subdivision_cage embree_cage;     // Embree objects: the buffers handed to Embree
  displacement_function displace;   // the displacement shader bound to its textures (empty: none)
  bool smooth_displaced = false;    // displaced normals recomputed from the triangles
  std::vector<glm::vec2> face_micro_step;  // Embree objects: a micro-quad's size on each face's patch (micro_quad_size)
  std::vector<float> face_dicing_px;   // Embree objects: mean micro-quad edge on screen, per face
  // `normal` detail without a normal map: the bake of this object's displaced surface (texture -1: none).
  normal_map_data baked_normal_map = {-1, {1, -1, 0}, normal_map_convention::opengl};
};

// Where a ray hit, with everything shading needs, in world space.
struct surface_point {
  vec3 position;
  vec3 geometric_normal;  // unit, the triangle's side as wound (not flipped towards the ray)
  vec3 shading_normal;    // unit, interpolated vertex normal, or the geometric one
  vec2 uv = {0, 0};
  glm::vec4 color = {1, 1, 1, 1};  // interpolated vertex colour
  // World-space change of position per unit of texture u and v, from the triangle (the lecture's
  // 2x2 solve); zero when the triangle has no UVs or degenerate ones.
  vec3 dp_du = {0, 0, 0}, dp_dv = {0, 0, 0};
  vec3 dn_du = {0, 0, 0}, dn_dv = {0, 0, 0};  // the same for the interpolated vertex normal
  glm::vec4 tangent = {0, 0, 0, 0};           // interpolated vertex tangent (world xyz, w = sign); 0: none
  vec3 barycentric = {1, 0, 0};
  // Embree subdivision objects: the (displaced) limit surface's point at the hit's (face, u, v), which the
  // micro-triangle hit only approximates; rays leave from it as from Hanika's smooth surface.
  vec3 limit_position = {0, 0, 0};
  float displacement = 0;                      // the `displacement` AOV
  int object = -1;
  int triangle = -1;
  int material = 0;
};

struct render_scene {
  const scene_data* scene = nullptr;
  camera_model camera;
  std::vector<render_object> objects;
  std::vector<material_data> materials;  // the scene's, plus the default material last
  std::vector<texture_binding> textures;
  light_table lights;
  std::unique_ptr<embree_scene> embree;
  size_t triangle_count = 0;          // triangle meshes (tessellations included)
  size_t embree_grid_triangles = 0;   // estimated triangles in Embree's subdivision grids
  bool has_cutouts = false;  // some material is MASK or BLEND: shadow rays look through them
  // The least size ray margins are taken relative to (integrator.cpp, margin_scale): 1, or the scene's
  // size where that is smaller: margins of 1e-4 left a scene 1e-5 across without its shadows.
  float ray_offset_floor = 1;
};


// Tessellates subdivision objects for the scene's camera at width x height (`dicing` from the scene's
// render settings unless the caller overrides them), builds the Embree scene and the light table.
std::unique_ptr<render_scene> prepare_render_scene(const scene_data& scene, int width, int height);
std::unique_ptr<render_scene> prepare_render_scene(const scene_data& scene, int width, int height,
                                                   const dicing_settings& dicing);

// Benchmarks: every call the preparation makes to a displacement shader (the dicer's measuring and
// evaluating, Embree's displacement callback), with its material, so `relief bench` can time the
// displacement alone on the same inputs.
struct displacement_log {
  std::mutex mutex;
  std::vector<std::pair<int, displacement_input>> calls;  // (material, input)
};

struct prepare_options {
  dicing_settings dicing;
  detail_mode detail = detail_mode::scene;  // overrides every material unless `scene` (--detail)
  subdivision_backend backend = subdivision_backend::osd;  // render.subdivision / --subdivision
  displacement_log* record_displacement = nullptr;  // benchmarks only: recording costs time
};
std::unique_ptr<render_scene> prepare_render_scene(const scene_data& scene, int width, int height,
                                                   const prepare_options& options);
dicing_settings scene_dicing_settings(const scene_data& scene);
prepare_options scene_prepare_options(const scene_data& scene);  // the scene's dicing, detail and back end

// The displacement shader's input at a point of an Embree subdivision object.
displacement_input embree_displacement_input(const render_object& object, unsigned face, const subdivision_point& q);

surface_point make_surface_point(const render_scene& rs, const ray_hit& hit, vec3 origin, vec3 direction);

// World units per object unit of height along the unit world normal `n`: |L^T n| for the placement's
// linear part L (a scale s gives s; stretching an object 3x along its normal gives 3). Exact for
// heights along the normal under any scale along the normal; under a shear or a non-uniform scale
// the tangential part of the object-space offset is not modelled.
float object_height_scale(const render_object& object, vec3 n);

// The UV footprint of a ray cone of `width` (world units, perpendicular to the ray) on the surface:
// stretched along the ray's direction projected on the surface by 1/cos, as ray differentials are.
texture_footprint footprint_at(const surface_point& sp, vec3 direction, float width);

// The `dicing` AOV: mean projected length, in pixels, of the edges of the triangle hit.
float triangle_dicing_px(const render_scene& rs, int object_index, int triangle);

}  // namespace relief
