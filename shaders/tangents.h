// Tangent frames for tangent-space normal maps: per-vertex tangents for indexed triangle meshes in the
// spirit of MikkTSpace (which glTF prescribes when a mesh has no TANGENT), the per-point shading frame
// built from interpolated normal and tangent, and the decoding of a normal-map texel into that frame.
// It does not split vertices (the caller splits at UV seams), read textures, or interpolate attributes.
#pragma once

#include <glm/glm.hpp>

#include <vector>

namespace relief {

// Per-vertex tangents: xyz unit and orthogonal to the vertex normal; w = +1 or -1 is the bitangent sign,
// so that bitangent = w * cross(normal, tangent) points along increasing v (glTF's TANGENT convention).
// Per triangle, the 2x2 solve dP = dPdu du + dPdv dv (the lecture's); each corner's dPdu is projected
// into the plane of the vertex normal, normalised and weighted by the triangle's angle at the vertex
// (as MikkTSpace does), summed per vertex and per handedness sign, and the dominant sign wins.
// Triangles with degenerate UVs (or positions) contribute nothing; a vertex with no contribution gets
// some unit vector orthogonal to its normal and w = +1. Sizes: normals and uvs as positions; indices
// must be in range (checked, std::out_of_range otherwise).
std::vector<glm::vec4> generate_tangents(const std::vector<glm::vec3>& positions, const std::vector<glm::vec3>& normals,
                                         const std::vector<glm::vec2>& uvs, const std::vector<glm::uvec3>& triangles);

// Derivatives with respect to the texture coordinates (s, t) from those with respect to a patch's
// (u, v): [dP/ds dP/dt] = [dP/du dP/dv] J^-1, J = d(s,t)/d(u,v). False when J is singular.
bool uv_derivatives(glm::vec3 dpdu, glm::vec3 dpdv, glm::vec2 duv_du, glm::vec2 duv_dv, glm::vec3& dp_ds, glm::vec3& dp_dt);

// The UV-aligned tangent of a parametric surface point: dP/ds made orthogonal to the unit normal n, w
// = +1 when dP/dt lies along n x T, else -1. Zero when the UVs are degenerate.
glm::vec4 uv_aligned_tangent(glm::vec3 n, glm::vec3 dpdu, glm::vec3 dpdv, glm::vec2 duv_du, glm::vec2 duv_dv);

// The shading frame for normal mapping at a point, from the barycentrically interpolated (unnormalised)
// vertex normal and tangent: bitangent = sign(w) * cross(N, T), as glTF and MikkTSpace decode it.
// Returned orthonormalised: n = normalize(N), t = T made orthogonal to n and normalised, b = sign
// * cross(n, t). A tangent that is zero or parallel to N is replaced by some vector orthogonal to n.
struct tangent_frame {
  glm::vec3 t, b, n;
};
tangent_frame make_tangent_frame(glm::vec3 interpolated_normal, glm::vec4 interpolated_tangent);

// The frame of a map read at st = M uv + offset (M = st_from_uv, uv_transform_jacobian) from the frame
// of the surface's own UVs (t along increasing u, b on increasing v's side, n): the map's x and y run
// along increasing s and t, T' = dP/ds and B' = dP/dt, [dP/ds dP/dt] = [dP/du dP/dv] M^-1. dP/du and
// dP/dv (the triangle's, or the patch's) give the UV layout's metric: their lengths and angle, laid in
// the frame with dP/du along t, so vertex tangents keep their direction. Without them (zero, or not on
// the frame's side) the metric is taken as the frame's own. t' = T' (in the tangent plane),
// normalised; b' = w' n x t', where w' is w (the frame's handedness) times the sign of det M: a
// mirroring transform flips the handedness. The frame itself, bit for bit, when M is diagonal and
// positive (no rotation or mirroring: t and b keep their directions), and when M is singular.
tangent_frame texture_tangent_frame(const tangent_frame& frame, glm::vec3 dp_du, glm::vec3 dp_dv, glm::mat2 st_from_uv);

// Decode a tangent-space normal-map texel (linear rgb in [0,1]): c = 2 rgb - 1; `green_down` (the
// DirectX convention) negates c.y; `strength` scales c.x and c.y (glTF normalTexture.scale). Returns
// normalize(c.x t + c.y b + c.z n), the unit shading normal in the frame's space (world, usually);
// a texel that decodes to the zero vector returns n.
glm::vec3 apply_normal_map(const tangent_frame& frame, glm::vec3 texel, float strength, bool green_down);

}  // namespace relief
