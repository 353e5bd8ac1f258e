// True displacement, run at each tessellated vertex: the scalar height field `height` (displaced
// distance scale * (h - midlevel) along the limit normal) and the vector displacement map (object
// space, or tangent space: x along increasing texture u, y along v, z along N, as normal maps), with
// the displaced surface's derivatives for analytic normals: dP'/du = dP/du + (dd/du) N + d dN/du,
// likewise v (the lecture's formula), plus d(offset)/du for a vector. It knows nothing of meshes.
#pragma once

#include "material.h"

namespace relief {

// A point on the undisplaced limit surface, with derivatives with respect to the patch (u, v).
struct displacement_input {
  vec3 p, n;               // position, unit normal
  vec3 dpdu, dpdv;         // dP/du, dP/dv
  vec3 dndu = {0, 0, 0}, dndv = {0, 0, 0};  // dN/du, dN/dv (0 when unknown: the term is dropped)
  vec2 uv;                 // texture coordinates
  vec2 duv_du = {1, 0}, duv_dv = {0, 1};    // d(uv)/du, d(uv)/dv on the patch
  texture_footprint footprint;             // the micro-triangle's extent in uv: the height lookup's filter
};

struct displacement_output {
  vec3 p;           // displaced position
  vec3 dpdu, dpdv;  // derivatives of the displaced surface
  float amount = 0; // signed distance moved along the normal (the `displacement` AOV)
};

// The input at a point of a limit surface from its patch derivatives, first and second (dN/du from
// d(dP/du x dP/dv)/du); `micro_step` is the micro-quad's size on the patch along u and v, which
// filters the height lookup. One construction for both subdivision back ends.
// Inline: once per displaced vertex, and the arguments would otherwise all go through memory.
inline displacement_input limit_displacement_input(vec3 p, vec3 n, vec3 dpdu, vec3 dpdv, vec3 dpduu, vec3 dpduv,
                                                   vec3 dpdvv, vec2 uv, vec2 duv_du, vec2 duv_dv, vec2 micro_step) {
  displacement_input in;
  vec3 c = glm::cross(dpdu, dpdv);
  float length = glm::length(c);
  if (length > 0) {  // N = c / |c|: dN/du = (dc/du - N (N . dc/du)) / |c|
    vec3 dc_du = glm::cross(dpduu, dpdv) + glm::cross(dpdu, dpduv);
    vec3 dc_dv = glm::cross(dpduv, dpdv) + glm::cross(dpdu, dpdvv);
    in.dndu = (dc_du - n * glm::dot(n, dc_du)) / length;
    in.dndv = (dc_dv - n * glm::dot(n, dc_dv)) / length;
  }
  in.p = p;
  in.n = n;
  in.dpdu = dpdu;
  in.dpdv = dpdv;
  in.uv = uv;
  in.duv_du = duv_du;
  in.duv_dv = duv_dv;
  in.footprint.duv_dx = duv_du * micro_step.x;
  in.footprint.duv_dy = duv_dv * micro_step.y;
  return in;
}

// Whether the material displaces geometry at all.
bool displaces(const material_data& material);

displacement_output displace(const material_data& material, const std::vector<texture_binding>& textures,
                             const displacement_input& in);

// Largest distance any point can move: the displacement bound (for dicing and culling).
float displacement_bound(const material_data& material);

}  // namespace relief
