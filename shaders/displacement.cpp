#include "displacement.h"

#include <algorithm>
#include <cmath>

namespace relief {

bool displaces(const material_data& m) { return m.height.texture >= 0 || m.vector_displacement.texture >= 0; }

float displacement_bound(const material_data& m) {
  float bound = 0;
  // Height textures are taken to hold [0, 1].
  if (m.height.texture >= 0) bound += std::abs(m.height.scale) * std::max(std::abs(1 - m.height.midlevel), std::abs(m.height.midlevel));
  if (m.vector_displacement.texture >= 0) bound += std::abs(m.vector_displacement.scale) * std::sqrt(3.0f);
  return bound;
}

displacement_output displace(const material_data& m, const std::vector<texture_binding>& textures,
                             const displacement_input& in) {
  displacement_output out{in.p, in.dpdu, in.dpdv, 0};
  if (m.height.texture >= 0) {
    texture_gradient h = lookup_texture_gradient(textures[m.height.texture], in.uv, in.footprint, 0);
    float d = m.height.scale * (h.value - m.height.midlevel);
    // dd/du by the chain rule through the texture coordinates.
    float dd_du = m.height.scale * glm::dot(h.d_duv, in.duv_du);
    float dd_dv = m.height.scale * glm::dot(h.d_duv, in.duv_dv);
    out.p += d * in.n;
    out.dpdu += dd_du * in.n + d * in.dndu;
    out.dpdv += dd_dv * in.n + d * in.dndv;
    out.amount = d;
  }
  if (m.vector_displacement.texture >= 0) {
    vec3 v = vec3(lookup_texture(textures[m.vector_displacement.texture], in.uv, in.footprint)) * m.vector_displacement.scale;
    vec3 offset = v;
    if (m.vector_displacement.space == vector_space::tangent) {
      // Tangent frame: T along dP/du, B = N x T, as the normal-map convention (x = u, y = v, z = N).
      vec3 t = in.dpdu - in.n * glm::dot(in.n, in.dpdu);
      t = glm::length(t) > 0 ? glm::normalize(t) : vec3(1, 0, 0);
      vec3 b = glm::cross(in.n, t);
      if (glm::dot(b, in.dpdv) < 0) b = -b;
      offset = v.x * t + v.y * b + v.z * in.n;
    }
    out.p += offset;
    out.amount += glm::dot(offset, in.n);
    // Derivatives of a vector displacement are not modelled: normals come from the displaced mesh.
  }
  return out;
}

}  // namespace relief
