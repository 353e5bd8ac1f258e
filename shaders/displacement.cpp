#include "displacement.h"

#include "tangents.h"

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
    // offset = s V(uv), in object space or in the frame (T, B, N), with its derivatives by the chain
    // rule through the texture coordinates, as the height's: dV/du = (dV/duv) duv/du per channel.
    const vector_displacement_data& vd = m.vector_displacement;
    const texture_binding& map = textures[vd.texture];
    const vec3 v = vec3(lookup_texture(map, in.uv, in.footprint));
    vec3 dv_du(0), dv_dv(0);
    for (int c = 0; c < 3; ++c) {
      const vec2 d_duv = lookup_texture_gradient(map, in.uv, in.footprint, c).d_duv;
      dv_du[c] = glm::dot(d_duv, in.duv_du);
      dv_dv[c] = glm::dot(d_duv, in.duv_dv);
    }
    // A textured scale by the product rule: d(s V)/du = s dV/du + (ds/du) V.
    const texture_gradient s = eval_float_gradient(vd.scale, textures, in.uv, in.footprint);
    vec3 offset = s.value * v;
    vec3 doffset_du = s.value * dv_du + glm::dot(s.d_duv, in.duv_du) * v;
    vec3 doffset_dv = s.value * dv_dv + glm::dot(s.d_duv, in.duv_dv) * v;
    if (vd.space == vector_space::tangent) {
      // The frame of normal mapping (and of Cycles' tangent-space vector displacement): T along
      // increasing texture u, B = w N x T along increasing v, N the normal. Without usable UVs, T
      // along dP/du and B on dP/dv's side.
      // The map is read at its UV transform of the UVs (rotated, mirrored, a mirror wrap's odd
      // repeats): its axes run along increasing s and t, whose derivatives on the patch go through
      // the transform's Jacobian (as normal maps' frames, texture_tangent_frame).
      const glm::mat2 st_from_uv = texture_st_jacobian(map, in.uv);
      const glm::vec4 tangent = uv_aligned_tangent(in.n, in.dpdu, in.dpdv, st_from_uv * in.duv_du, st_from_uv * in.duv_dv);
      vec3 t = vec3(tangent), b;
      if (tangent.w != 0) {
        b = tangent.w * glm::cross(in.n, t);
      } else {
        t = in.dpdu - in.n * glm::dot(in.n, in.dpdu);
        t = glm::length(t) > 0 ? glm::normalize(t) : vec3(1, 0, 0);
        b = glm::cross(in.n, t);
        if (glm::dot(b, in.dpdv) < 0) b = -b;
      }
      // d(V.x T + V.y B + V.z N)/du: the frame turns with the surface, N by dN/du, and T and B, which
      // stay orthogonal to N, by -(T . dN/du) N and -(B . dN/du) N (from d(T . N) = 0). Their turning
      // within the tangent plane (the UV directions rotating along the surface) is neglected: zero on
      // a flat patch with affine UVs and on a cylinder; largest near the poles of a sphere's UV grid.
      const vec3 scaled = offset;
      offset = scaled.x * t + scaled.y * b + scaled.z * in.n;
      auto frame_derivative = [&](vec3 dv, vec3 dn) {
        return dv.x * t + dv.y * b + dv.z * in.n + scaled.z * dn -
               (scaled.x * glm::dot(t, dn) + scaled.y * glm::dot(b, dn)) * in.n;
      };
      doffset_du = frame_derivative(doffset_du, in.dndu);
      doffset_dv = frame_derivative(doffset_dv, in.dndv);
    }
    out.p += offset;
    out.dpdu += doffset_du;
    out.dpdv += doffset_dv;
    out.amount += glm::dot(offset, in.n);
  }
  return out;
}

}  // namespace relief
