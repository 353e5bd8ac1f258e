#include "material.h"

#include <algorithm>

namespace relief {

vec3 eval_color(const color_param& param, const std::vector<texture_binding>& textures, const shading_uv& at) {
  if (param.texture < 0) return param.factor;
  return param.factor * vec3(lookup_texture(textures[param.texture], at.uv, at.footprint));
}

float eval_float(const float_param& param, const std::vector<texture_binding>& textures, const shading_uv& at) {
  if (param.texture < 0) return param.factor;
  return param.factor * lookup_texture(textures[param.texture], at.uv, at.footprint)[param.channel];
}

texture_gradient eval_float_gradient(const float_param& param, const std::vector<texture_binding>& textures, vec2 uv,
                                     const texture_footprint& footprint) {
  if (param.texture < 0) return {param.factor, {0, 0}};
  texture_gradient g = lookup_texture_gradient(textures[param.texture], uv, footprint, param.channel);
  return {param.factor * g.value, param.factor * g.d_duv};
}

bsdf_params eval_bsdf_params(const material_data& material, const std::vector<texture_binding>& textures,
                             const shading_uv& uv) {
  bsdf_params p;
  p.base_color = glm::clamp(eval_color(material.base_color, textures, uv) * vec3(uv.vertex_color), 0.0f, 1.0f);
  p.lambert_only = material.type == material_type::diffuse;
  p.metallic = std::clamp(eval_float(material.metallic, textures, uv), 0.0f, 1.0f);
  p.roughness = std::clamp(eval_float(material.roughness, textures, uv), 0.0f, 1.0f);
  p.transmission = std::clamp(eval_float(material.transmission, textures, uv), 0.0f, 1.0f);
  p.ior = std::clamp(eval_float(material.ior, textures, uv), 1.0f, 5.0f);  // a texture's, as a constant's range
  return p;
}

vec3 eval_emission(const material_data& material, const std::vector<texture_binding>& textures, const shading_uv& uv) {
  return glm::max(eval_color(material.emission, textures, uv), vec3(0));
}

float eval_opacity(const material_data& material, const std::vector<texture_binding>& textures, const shading_uv& at) {
  if (material.alpha == alpha_mode::opaque) return 1;
  float opacity = std::clamp(eval_float(material.opacity, textures, at) * at.vertex_color.w, 0.0f, 1.0f);
  if (material.alpha == alpha_mode::mask) return opacity >= eval_float(material.alpha_cutoff, textures, at) ? 1.0f : 0.0f;
  return opacity;
}

detail_mode resolve_detail(const material_data& m, detail_mode render_detail) {
  bool height = m.height.texture >= 0;
  detail_mode mode = render_detail != detail_mode::scene
                         ? render_detail
                         : m.detail.value_or(height ? detail_mode::bump
                                                    : m.normal_map.texture >= 0 ? detail_mode::normal : detail_mode::none);
  switch (mode) {
    case detail_mode::bump: return height ? mode : detail_mode::none;
    case detail_mode::normal: return height || m.normal_map.texture >= 0 ? mode : detail_mode::none;
    case detail_mode::displacement:
      return height || m.vector_displacement.texture >= 0 ? mode : detail_mode::none;
    default: return detail_mode::none;
  }
}

bool is_emissive(const material_data& material) {
  return glm::any(glm::greaterThan(material.emission.factor, vec3(0)));
}

}  // namespace relief
