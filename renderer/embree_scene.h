// The Embree side of rendering: one device and one top-level scene, holding the triangle meshes
// themselves (in world space) and an instance per subdivision or curve object. Only rays in, hits
// out; shading data stays with the render meshes.
#pragma once

#include "render_mesh.h"

#include <embree3/rtcore.h>

#include <cmath>
#include <functional>
#include <memory>
#include <vector>

namespace relief {

struct ray_hit {
  float t = 0;
  int object = -1;  // index into the render objects; -1: no hit
  int triangle = -1;
  float b1 = 0, b2 = 0;  // barycentrics of vertices 1 and 2; Embree's face (u, v) on subdivision objects
  vec3 ng = {0, 0, 0};   // Embree's geometric normal, unnormalised, object space (read on subdivision and curve objects)
};

// Embree rejects rays whose origin or direction has a coordinate past about 1.8e18 (its FLT_LARGE), or
// not finite, and Debian's build aborts on them: ray origins are the camera and points on the
// geometry, both kept within 1e18, and the queries below answer such a ray as a miss (occluded) themselves.
inline bool within_embree_range(vec3 p) {
  constexpr float limit = 1e18f;
  return std::abs(p.x) <= limit && std::abs(p.y) <= limit && std::abs(p.z) <= limit;  // false for NaN
}

// A Catmull-Clark cage for Embree's own subdivision geometry (RTC_GEOMETRY_TYPE_SUBDIVISION).
struct embree_subdivision_cage {
  std::vector<uint32_t> face_sizes, indices;  // topology 0: the cage (faces of 3 to 15 vertices)
  std::vector<vec3> positions;
  std::vector<uint32_t> uv_indices;  // topology 1, for face-varying UVs; empty: no UVs
  std::vector<vec2> uvs;
  std::vector<float> levels;  // one per face corner: the edge to the next corner (Embree's level buffer)
  std::vector<glm::uvec2> crease_edges;
  std::vector<float> crease_weights;  // infinity: infinitely sharp
  std::vector<uint32_t> crease_vertices;
  std::vector<float> vertex_weights;
  std::vector<uint32_t> holes;
  RTCSubdivisionMode boundary = RTC_SUBDIVISION_MODE_PIN_CORNERS, uv_boundary = RTC_SUBDIVISION_MODE_PIN_CORNERS;
};

// The undisplaced limit surface of a subdivision object at Embree's (face, u, v), with derivatives.
struct subdivision_point {
  vec3 p, dpdu, dpdv, dpduu, dpduv, dpdvv;
  vec2 uv = {0, 0}, duv_du = {0, 0}, duv_dv = {0, 0};
  bool has_uv = false;
};
// Displacement for Embree to apply at commit: the displaced position of a limit point. Called on
// Embree's threads; what it throws is rethrown by commit (the first exception).
using subdivision_displacement = std::function<vec3(unsigned face, const subdivision_point&)>;

class embree_scene {
 public:
  embree_scene();
  ~embree_scene();
  embree_scene(const embree_scene&) = delete;
  embree_scene& operator=(const embree_scene&) = delete;

  // Adds a triangle-mesh object, in world space; its index is the order of calls. `mesh` must
  // outlive this scene.
  void add_object(const triangle_mesh& mesh);
  // Adds an object rendered by Embree's subdivision geometry, optionally displaced.
  void add_subdivision_object(const embree_subdivision_cage& cage, const mat4& world_from_object,
                              subdivision_displacement displace = {});
  // Adds an object of round cubic B-spline curves (Embree's RTC_GEOMETRY_TYPE_ROUND_BSPLINE_CURVE):
  // control points (x, y, z, radius) and, per segment, the index of its first control point.
  void add_curve_object(const std::vector<glm::vec4>& points, const std::vector<uint32_t>& segments,
                        const mat4& world_from_object);
  void commit();

  // A curve object's centre line and radius on `segment` at u, and their derivative (rtcInterpolate).
  void evaluate_curve(int object, unsigned segment, float u, glm::vec4& p, glm::vec4& dp_du) const;

  // Object `object` must have been added by add_subdivision_object.
  subdivision_point evaluate_subdivision(int object, unsigned face, float u, float v) const;
  // Where the displacement callback puts (face, u, v): points on a cage face's edges and corners
  // (triangles and n-gons in Embree's sub-patch encoding too) are evaluated by one owner face, so both
  // faces of a UV seam move them to the same place. The object must have been added with a
  // displacement.
  vec3 displaced_point(int object, unsigned face, float u, float v) const;

  ray_hit intersect(vec3 origin, vec3 direction, float tmin, float tmax) const;
  // Up to 8 rays from tmin = 0 at once (rtcIntersect8, flagged coherent): one pixel's camera rays
  // traverse the BVH together, about 3x faster than one by one. The hits are intersect()'s but for
  // which of two triangles a ray exactly through their shared edge finds (4 of the default scene's
  // 5.5 M camera rays).
  void intersect8(int count, const vec3* origins, const vec3* directions, float tmax, ray_hit* hits) const;
  bool occluded(vec3 origin, vec3 direction, float tmin, float tmax) const;

 private:
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  std::vector<RTCScene> object_scenes_;  // per object; null for triangle meshes (in scene_ itself)
  size_t triangles_ = 0;                 // in scene_, for the choice of its compact layout
  struct subdivision_record;
  std::vector<std::unique_ptr<subdivision_record>> subdivisions_;  // per object; null for triangle meshes
  std::vector<RTCGeometry> curves_;  // per object; null but for curve objects
  void add_instance(RTCScene object_scene, const mat4& world_from_object);
};

}  // namespace relief
