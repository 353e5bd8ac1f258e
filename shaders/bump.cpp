#include "bump.h"

#include <algorithm>
#include <cmath>

namespace relief {

// Half a texel of `t` as steps along the mesh's u and v: through its UV transform, which a tiling
// of 8 makes 8 times smaller there (the floor was taken in the texture's own UVs: 4 texels then).
static vec2 half_texel_steps(const texture_binding& t) {
  const vec2 fallback(5e-4f);
  if (t.width <= 0 || t.height <= 0) return fallback;
  const vec2 o = apply_uv_transform(t.transform, vec2(0));
  const vec2 ju = apply_uv_transform(t.transform, vec2(1, 0)) - o, jv = apply_uv_transform(t.transform, vec2(0, 1)) - o;
  // Texels crossed per unit of u (of v), along the texture's two axes: the step keeps both within half.
  const float per_u = std::max(std::abs(ju.x) * float(t.width), std::abs(ju.y) * float(t.height));
  const float per_v = std::max(std::abs(jv.x) * float(t.width), std::abs(jv.y) * float(t.height));
  return {per_u > 0 ? 0.5f / per_u : fallback.x, per_v > 0 ? 0.5f / per_v : fallback.y};
}

// The least central-difference step for `t`. A `closest` texture is piecewise constant, its slope all
// at the texel edges: half a texel each side reached an edge from everywhere and smeared each step
// over its texel. Its floor is a sliver of a texel, so the edges show as lines as wide as the
// footprint (a pixel, as Cycles' Bump node shows them) and the treads stay flat.
static vec2 bump_step_floor(const texture_binding& t) {
  const float closest_sliver = 1.0f / 32;
  return t.interpolation == texture_interpolation::closest ? closest_sliver * half_texel_steps(t) : half_texel_steps(t);
}

vec3 bump_normal(const material_data& m, const std::vector<texture_binding>& textures, const bump_input& in) {
  if (m.height.texture < 0 || glm::length(glm::cross(in.dpdu, in.dpdv)) <= 0) return in.n;
  const texture_binding& texture = textures[m.height.texture];
  // Steps: half the footprint's extent along u and v, at least half a texel of the finest texture
  // the displacement reads (a textured scale or midlevel may be finer than the height).
  vec2 texel = bump_step_floor(texture);
  for (const float_param* p : {&m.height.scale, &m.height.midlevel})
    if (p->texture >= 0) texel = glm::min(texel, bump_step_floor(textures[size_t(p->texture)]));
  const float texel_u = texel.x, texel_v = texel.y;
  float du = std::max(0.5f * (std::abs(in.footprint.duv_dx.x) + std::abs(in.footprint.duv_dy.x)), texel_u);
  float dv = std::max(0.5f * (std::abs(in.footprint.duv_dx.y) + std::abs(in.footprint.duv_dy.y)), texel_v);
  auto d = [&](vec2 uv) {
    const shading_uv at{uv, in.footprint, {1, 1, 1, 1}};
    return in.height_scale * eval_float(m.height.scale, textures, at) *
           (lookup_texture(texture, uv, in.footprint).x - eval_float(m.height.midlevel, textures, at));
  };
  float d0 = d(in.uv);
  float dd_du = (d(in.uv + vec2(du, 0)) - d(in.uv - vec2(du, 0))) / (2 * du);
  float dd_dv = (d(in.uv + vec2(0, dv)) - d(in.uv - vec2(0, dv))) / (2 * dv);
  // The derivatives in the shading normal's tangent plane (pbrt-v4's shading dpdu, dpdv): on a
  // triangle with smooth vertex normals the facet's own dP/du would bring the facet back.
  vec3 dpdu = in.dpdu - in.n * glm::dot(in.n, in.dpdu) + dd_du * in.n + d0 * in.dndu;
  vec3 dpdv = in.dpdv - in.n * glm::dot(in.n, in.dpdv) + dd_dv * in.n + d0 * in.dndv;
  vec3 n = glm::cross(dpdu, dpdv);
  float length = glm::length(n);
  if (!(length > 0) || !std::isfinite(length)) return in.n;
  n /= length;
  // cross(dP/du, dP/dv) follows the UV layout's handedness; the bumped normal keeps the surface's side.
  if (glm::dot(glm::cross(in.dpdu, in.dpdv), in.n) < 0) n = -n;
  return n;
}

}  // namespace relief
