// The lights of a render scene and their sampling for next-event estimation: point and spot
// (delta), directional (delta or a cone of `angle`), one-sided rect lights, sphere lights,
// emissive triangles (sampled by area times emitted power) and the environment (a constant sky
// cosine-sampled, or a map importance-sampled by luminance). One light is chosen per estimate in
// proportion to its estimated power. Every light has a pdf for the directions a BSDF sample can
// reach, so both strategies combine by MIS. Rect and sphere lights are not in the Embree scene: like
// Cycles' lamps they are invisible to camera rays and cast no shadows of their own.
#pragma once

#include "environment_sampling.h"
#include "material.h"
#include "scene.h"

#include <memory>
#include <vector>

namespace relief {

struct render_scene;

struct emissive_triangle {
  int object = -1, triangle = -1;
  vec3 p0, p1, p2;  // world space
  float area = 0;
};

struct environment_light {
  vec3 color = {0, 0, 0};                // constant sky (times intensity), when there is no map
  const texture_image* image = nullptr;  // equirectangular map
  std::shared_ptr<const texture_image> clamped;  // the map with negative texels set to 0, when it has any
  float intensity = 1;
  float rotation = 0;  // radians about +Y
  environment_distribution distribution;  // for the map
  bool importance_sampled = true;          // false: the map is cosine-sampled too (for A/B tests)
  bool present() const { return image || glm::any(glm::greaterThan(color, vec3(0))); }
};

// What sampling and hits need of an analytic light, derived once instead of per ray.
struct light_shape {
  float cos_max = 1, cone_pdf = 0;         // directional with an angle: the cone and its pdf
  vec3 disc_radiance = {0, 0, 0};          // ... and the radiance of the sun's disc
  float cos_outer = 0, falloff_scale = 1;  // spot: glTF's smooth falloff
  vec3 normal = {0, 0, 1};                 // rect: emitting side
  float area = 0;                          // rect
};

struct light_table {
  std::vector<light_data> analytic;  // point, spot, directional, rect, sphere, in world space
  std::vector<light_shape> shapes;   // one per analytic light
  environment_light environment;
  std::vector<emissive_triangle> emitters;
  std::vector<double> emitter_cdf;  // unnormalized running sum of area * luminance(emission)
  // Entries: the analytic lights, then the environment, then the emitter set (when present).
  std::vector<float> entry_pdf;  // selection probability of each entry, by estimated power
  std::vector<float> entry_cdf;  // running sum, entry_cdf.back() == 1
  int environment_entry = -1, emitter_entry = -1;
  bool has_area_lights = false;  // rect or sphere lights: only then can a ray hit a light Embree does not hold
  int entry_count() const { return int(entry_pdf.size()); }
};

struct light_sample {
  vec3 wi = {0, 0, 1};        // towards the light
  float distance = 0;         // to the light; infinity for distant lights
  vec3 radiance = {0, 0, 0};  // arriving along -wi
  float pdf = 0;              // solid angle, including the light's selection probability
  bool is_delta = false;      // no BSDF sample can hit it: no MIS
};

struct light_options {
  bool environment_importance = true;  // false: cosine-sample the environment map (A/B tests)
};

light_table build_light_table(const render_scene& rs, const light_options& options = {});

// `normal` is the shading normal facing the outgoing direction (cosine sampling of a constant sky).
light_sample sample_light(const render_scene& rs, vec3 position, vec3 normal, float u_select, glm::vec2 u);

// A BSDF-sampled ray (solid-angle pdf `bsdf_pdf`; infinity: no MIS) that escapes the scene: the
// environment and every sun disc it sees, each weighted by MIS against its own light-sampling pdf, as
// pbrt-v4 weighs each light it finds. (Weighting their sum by the sum of their pdfs does not: where a
// sun overlaps the sky, its weights and the sky's no longer sum to 1.) `normal` as sample_light's.
vec3 escaped_light(const render_scene& rs, vec3 normal, vec3 direction, float bsdf_pdf);

// A BSDF-sampled ray that hits an emissive triangle at `distance`: the light-sampling pdf.
float emitter_hit_pdf(const render_scene& rs, int object, int triangle, vec3 direction, float distance);

// Rect and sphere lights along a BSDF-sampled ray, closer than `tmax`: every one it passes (they block
// nothing, not even each other), each weighted by MIS against its own light-sampling pdf. `before` is
// the distance already travelled from the last scattering vertex (through cut-outs).
vec3 area_lights_along(const render_scene& rs, vec3 origin, vec3 direction, float tmax, float before, float bsdf_pdf);

vec3 environment_radiance(const environment_light& env, vec3 direction);

// Estimated emitted power of a light (for choosing among lights); `scene_radius` bounds the scene.
float light_power(const light_data& light, float scene_radius);

}  // namespace relief
