// Texture images and their lookups at a hit point: filtered lookups through OpenImageIO's
// TextureSystem (MIP-mapped, anisotropic, sized by the ray's footprint), or bilinear lookups in a
// decoded in-memory image; wrap modes; the UV transform of KHR_texture_transform. This module knows
// nothing of files: the renderer's texture loader makes the MIP maps and hands over handles.
#pragma once

#include <OpenImageIO/texture.h>
#include <glm/glm.hpp>

#include <cmath>
#include <vector>

namespace relief {

enum class texture_colorspace { linear, srgb };
enum class texture_wrap { repeat, clamp, mirror };
// Within a MIP level: bilinear, or the nearest texel (pixel art; glTF's NEAREST magFilter, Blender's
// Closest). MIP levels are chosen from the footprint either way.
enum class texture_interpolation { linear, closest };

// Linear RGBA floats, row 0 at the TOP of the image (as image files store it).
struct texture_image {
  int width = 0;
  int height = 0;
  std::vector<glm::vec4> texels;
  uint64_t nonfinite_texels = 0;  // texels of the file with a NaN or infinite value, kept as 0 there
  uint64_t negative_texels = 0;   // texels with a negative colour channel (data maps may have them; skies must not)
};

// Applied to UVs before the lookup, as KHR_texture_transform: scale, then rotate, then offset.
struct uv_transform {
  glm::vec2 offset = {0, 0};
  glm::vec2 scale = {1, 1};
  float rotation = 0;  // degrees
  bool is_identity() const { return offset == glm::vec2(0) && scale == glm::vec2(1) && rotation == 0; }
};

glm::vec2 rotated_uv_transform(const uv_transform& transform, glm::vec2 uv);
// KHR_texture_transform's offset, rotation (radians, counter-clockwise in glTF's v-down UVs) and
// scale as the uv_transform that reads the same texel in Relief's v-up UVs: glTF's and scene files'
// texture transforms alike.
uv_transform khr_texture_transform(glm::dvec2 offset, double rotation, glm::dvec2 scale);
// Inline: several times per lookup, in every displaced vertex's.
inline glm::vec2 apply_uv_transform(const uv_transform& transform, glm::vec2 uv) {
  if (transform.rotation == 0) return uv * transform.scale + transform.offset;  // identity and tiling: no sincos
  return rotated_uv_transform(transform, uv);
}
// The transform's linear part, d(st)/d(uv) = R(rotation) diag(scale): column 0 is d(st)/du, column
// 1 d(st)/dv. Diagonal (the scale) when the rotation is 0; a mirroring scale makes its determinant
// negative.
inline glm::mat2 uv_transform_jacobian(const uv_transform& transform) {
  if (transform.rotation == 0) return glm::mat2(transform.scale.x, 0, 0, transform.scale.y);
  const float angle = glm::radians(transform.rotation);
  const float c = std::cos(angle), s = std::sin(angle);  // as rotated_uv_transform
  return glm::mat2(c * transform.scale.x, s * transform.scale.x, -s * transform.scale.y, c * transform.scale.y);
}

// The change of UV across the pixel footprint at a hit (the ray differentials in x and y); zero
// asks for the finest level, bilinear (no filtering).
struct texture_footprint {
  glm::vec2 duv_dx = {0, 0};
  glm::vec2 duv_dy = {0, 0};
  // A uniform sample in [0, 1): the TextureSystem then reads one of the two MIP levels it would
  // blend, chosen at random with the blend's weights (OIIO's stochastic filtering), so the expected
  // value is the filtered one. Negative: blend them. Only for lookups that many samples average: the
  // dicer's displacement, looked up once a vertex, blends.
  float level_sample = -1;
};

// A texture as the shaders see it: a TextureSystem handle when filtered lookups are available, else
// the decoded image; and how to address it.
struct texture_binding {
  OIIO::TextureSystem* system = nullptr;
  OIIO::TextureSystem::TextureHandle* handle = nullptr;
  const texture_image* image = nullptr;
  int width = 0, height = 0;  // of the image, for texel-sized steps
  int channels = 4;           // in the TextureSystem's file: 1 grey, 3 opaque colour, 4 RGBA (bind_texture_file)
  texture_wrap wrap_u = texture_wrap::repeat;
  texture_wrap wrap_v = texture_wrap::repeat;
  texture_interpolation interpolation = texture_interpolation::linear;
  uv_transform transform;
};

// One channel and its gradient with respect to (u, v), filtered over `footprint`: from the
// TextureSystem's analytic derivatives of the filtered lookup, or from the bilinear patch.
struct texture_gradient {
  float value = 0;
  glm::vec2 d_duv = {0, 0};
};
texture_gradient lookup_texture_gradient(const texture_binding& texture, glm::vec2 uv, const texture_footprint& footprint,
                                         int channel);

// How the texture coordinates a lookup at `uv` reads change with uv: the UV transform's Jacobian,
// with the row of s (of t) negated where a mirror wrap reads that axis backwards (odd repeats). The
// axes of a tangent-space map run along these directions (a normal map's x along increasing s).
glm::mat2 texture_st_jacobian(const texture_binding& texture, glm::vec2 uv);

// RGBA at `uv` (OpenGL convention), filtered over `footprint` when a TextureSystem handle is bound.
glm::vec4 lookup_texture(const texture_binding& texture, glm::vec2 uv, const texture_footprint& footprint = {});

// Bilinear lookup; uv in the OpenGL convention (v = 0 at the bottom row), texel centres at (i + 0.5) / W.
glm::vec4 sample_bilinear(const texture_image& image, glm::vec2 uv, texture_wrap wrap_u, texture_wrap wrap_v);
// The texel that contains uv (the same convention).
glm::vec4 sample_closest(const texture_image& image, glm::vec2 uv, texture_wrap wrap_u, texture_wrap wrap_v);

float srgb_to_linear(float c);

}  // namespace relief
