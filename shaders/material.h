// Materials as authored and their evaluation at a hit point: parameters that are constants or
// texture lookups, turned into the BSDF parameters and the emission at a surface point. The height,
// normal-map and vector-displacement descriptions live here too; realizing them is the detail code.
#pragma once

#include "bsdf.h"
#include "texture.h"

#include <glm/glm.hpp>

#include <optional>
#include <string>
#include <vector>

namespace relief {

using glm::vec2;
using glm::vec3;

enum class detail_mode { scene, none, bump, normal, displacement };
enum class material_type { pbr, diffuse };
enum class normal_map_convention { opengl, directx };
enum class vector_space { tangent, object };
enum class alpha_mode { opaque, mask, blend };

// A colour that is a constant, a texture, or (glTF) a factor times a texture.
struct color_param {
  vec3 factor = {1, 1, 1};
  int texture = -1;
};
// A scalar that is a constant or a factor times one channel of a texture.
struct float_param {
  float factor = 0;
  int texture = -1;
  int channel = 0;
};

// Displacement d = scale * (height - midlevel); scale and midlevel may be textures too.
struct height_data {
  int texture = -1;  // -1: no height field
  float_param scale = {0.1f, -1, 0};
  float_param midlevel = {0, -1, 0};
};
struct normal_map_data {
  int texture = -1;
  float_param strength = {1, -1, 0};
  normal_map_convention convention = normal_map_convention::opengl;
};
struct vector_displacement_data {
  int texture = -1;
  vector_space space = vector_space::tangent;
  float_param scale = {1, -1, 0};
};

struct material_data {
  std::string name;
  material_type type = material_type::pbr;
  color_param base_color = {{0.8f, 0.8f, 0.8f}, -1};
  float_param metallic = {0, -1, 0};
  float_param roughness = {0.5f, -1, 0};
  color_param emission = {{0, 0, 0}, -1};
  height_data height;
  // How `height` is realized. Unset: bump when a height is given (Cycles' default), else none.
  std::optional<detail_mode> detail;
  // Extension: how displaced normals are made, `analytic` (from the displaced surface's
  // derivatives) or `smooth` (recomputed from the displaced triangles).
  bool smooth_displaced_normals = false;
  // Extension: bump- and normal-mapped normals shade through Schüssler et al.'s two-facet microsurface
  // (microfacet_normals.h) instead of as a bare perturbed normal. Reflecting materials only.
  bool microfacet_normals = false;
  // KHR_materials_transmission and KHR_materials_ior: the dielectric base transmits instead of
  // scattering diffusely; glass is transmission 1, metallic 0.
  float_param transmission = {0, -1, 0};
  float_param ior = {1.5f, -1, 0};
  // Cut-outs (glTF alphaMode): `mask` drops the surface where opacity < alpha_cutoff; `blend` lets
  // light through with probability 1 - opacity. Opacity is base colour alpha times `opacity`.
  alpha_mode alpha = alpha_mode::opaque;
  float_param opacity = {1, -1, 3};
  float_param alpha_cutoff = {0.5f, -1, 0};
  bool double_sided = true;  // glTF doubleSided; Relief shades both sides either way (as Cycles)
  normal_map_data normal_map;
  vector_displacement_data vector_displacement;
};


// Where a material is evaluated: the UV and its footprint (zero footprint: unfiltered).
struct shading_uv {
  vec2 uv = {0, 0};
  texture_footprint footprint;
  glm::vec4 vertex_color = {1, 1, 1, 1};  // glTF COLOR_0, multiplies the base colour and opacity
};

vec3 eval_color(const color_param& param, const std::vector<texture_binding>& textures, const shading_uv& at);
float eval_float(const float_param& param, const std::vector<texture_binding>& textures, const shading_uv& at);
// The value and its gradient with respect to (u, v); a constant's gradient is zero.
texture_gradient eval_float_gradient(const float_param& param, const std::vector<texture_binding>& textures, vec2 uv,
                                     const texture_footprint& footprint);

bsdf_params eval_bsdf_params(const material_data& material, const std::vector<texture_binding>& textures,
                             const shading_uv& at);
vec3 eval_emission(const material_data& material, const std::vector<texture_binding>& textures, const shading_uv& at);
bool is_emissive(const material_data& material);

// How the material's detail is realised: `render_detail` (render.detail / --detail) overrides the
// material unless it is `scene`; a mode the material has no data for becomes `none`.
detail_mode resolve_detail(const material_data& material, detail_mode render_detail);

// The surface's opacity in [0, 1] (1 for opaque materials), and whether the material cuts out.
float eval_opacity(const material_data& material, const std::vector<texture_binding>& textures, const shading_uv& at);
inline bool has_cutout(const material_data& material) { return material.alpha != alpha_mode::opaque; }

}  // namespace relief
