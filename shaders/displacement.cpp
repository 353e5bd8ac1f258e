#include "displacement.h"

#include <algorithm>
#include <cmath>

namespace relief {

bool displaces(const material_data& m) { return m.height.texture >= 0 || m.vector_displacement.texture >= 0; }

float displacement_bound(const material_data& m) {
  float bound = 0;
  // Height textures, and textures for scale and midlevel (times their factors), are taken to hold [0, 1].
  const float_param &scale = m.height.scale, &midlevel = m.height.midlevel;
  float mid = midlevel.factor;
  float reach = midlevel.texture < 0 ? std::max(std::abs(1 - mid), std::abs(mid)) : std::max({1.0f, std::abs(mid), std::abs(1 - mid)});
  if (m.height.texture >= 0) bound += std::abs(scale.factor) * reach;
  if (m.vector_displacement.texture >= 0) bound += std::abs(m.vector_displacement.scale.factor) * std::sqrt(3.0f);
  return bound;
}

displacement_output displace(const material_data& m, const std::vector<texture_binding>& textures,
                             const displacement_input& in) {
  displacement_output out{in.p, in.dpdu, in.dpdv, 0};
  if (m.height.texture >= 0) {
    texture_gradient h = lookup_texture_gradient(textures[m.height.texture], in.uv, in.footprint, 0);
    texture_gradient s = eval_float_gradient(m.height.scale, textures, in.uv, in.footprint);
    texture_gradient mid = eval_float_gradient(m.height.midlevel, textures, in.uv, in.footprint);
    float d = s.value * (h.value - mid.value);
    // dd/du by the product and chain rules through the texture coordinates (constant scale and
    // midlevel: s * dh/du).
    float dd_du = s.value * (glm::dot(h.d_duv, in.duv_du) - glm::dot(mid.d_duv, in.duv_du));
    float dd_dv = s.value * (glm::dot(h.d_duv, in.duv_dv) - glm::dot(mid.d_duv, in.duv_dv));
    if (m.height.scale.texture >= 0) {
      dd_du += glm::dot(s.d_duv, in.duv_du) * (h.value - mid.value);
      dd_dv += glm::dot(s.d_duv, in.duv_dv) * (h.value - mid.value);
    }
    out.p += d * in.n;
    out.dpdu += dd_du * in.n + d * in.dndu;
    out.dpdv += dd_dv * in.n + d * in.dndv;
    out.amount = d;
  }
  if (m.vector_displacement.texture >= 0) {
    const float scale = eval_float(m.vector_displacement.scale, textures, shading_uv{in.uv, in.footprint, {1, 1, 1, 1}});
    vec3 v = vec3(lookup_texture(textures[m.vector_displacement.texture], in.uv, in.footprint)) * scale;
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
