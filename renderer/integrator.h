// The unidirectional path tracer: next-event estimation and BSDF sampling combined by multiple
// importance sampling (power heuristic), Russian roulette after three bounces, `max_bounces`
// counted as Cycles does. Pixels are rendered in tiles over TBB; each pixel's samples are summed in
// index order from a sampler that depends on (seed, pixel, sample) only, so the image has the same
// bits for any thread count.
#pragma once

#include "film.h"
#include "render_scene.h"
#include "sampler.h"

#include <cstdint>
#include <atomic>
#include <vector>

namespace relief {

// Rays as traced, for `relief bench` to replay them through bare Embree.
struct recorded_ray {
  vec3 origin, direction;
  float tmax;
  bool occlusion;  // rtcOccluded1 instead of rtcIntersect1
};

enum class ray_kind { camera, bounce, shadow };

// Rays traced, by kind.
struct ray_counts {
  uint64_t camera = 0, bounce = 0, shadow = 0;
  uint64_t total() const { return camera + bounce + shadow; }
  std::vector<recorded_ray>* record = nullptr;  // when set, every ray is also appended here
  void trace(vec3 o, vec3 d, float tmax, ray_kind kind, bool occlusion) {
    (kind == ray_kind::shadow ? shadow : kind == ray_kind::camera ? camera : bounce)++;
    if (record) record->push_back({o, d, tmax, occlusion});
  }
};

struct render_options {
  int spp = 16;
  int max_bounces = 8;
  uint32_t seed = 1;
  int threads = 0;  // 0: all cores
  bool quiet = false;
  bool texture_filtering = true;  // false: every lookup bilinear at full resolution (for A/B tests)
  sample_pattern sampler = sample_pattern::sobol;  // how each pixel's samples are spread (sampler.h)
  bool stochastic_textures = true;  // each shading lookup reads one of its two MIP levels at random (texture_footprint)
  bool bump_shadowing = true;     // Conty Estevez term where bump or normal maps tilt the normal
  bool terminator_offset = true;  // Hanika's shadow-ray origins for smooth-shaded triangles
  std::vector<recorded_ray>* record_rays = nullptr;  // benchmarks: collect every ray traced
  // Set (by a signal handler, say) to stop: tiles in flight finish, the others are left black.
  const std::atomic<bool>* cancel = nullptr;
  // Only these pixels (the rest stay black); the same pixels, bit for bit, as in the whole image.
  pixel_region region;
};

struct render_stats {
  double seconds = 0;
  uint64_t camera_rays = 0;
  uint64_t rays = 0;  // all rays: camera, bounce and shadow
  uint64_t bounce_rays = 0, shadow_rays = 0;
  uint64_t nonfinite_samples = 0;  // NaN/Inf radiance samples dropped before the film
  int tiles = 0, tiles_rendered = 0;  // fewer rendered than tiles: cancelled
  uint64_t pixels_rendered = 0;
};

film render_image(const render_scene& rs, const render_options& options, render_stats& stats);

// Radiance along one camera ray; exposed for tests. `rays` counts the rays traced.
struct first_hit {
  bool hit = false;
  vec3 albedo = {0, 0, 0};
  vec3 normal = {0, 0, 0};
  float depth = background_depth;
  int object = -1, triangle = -1;  // what was hit, for the dicing AOV (the caller measures it once per triangle)
  vec3 geometric_normal = {0, 0, 0};
  float displacement = 0;
};
// The camera ray cone that sizes texture footprints: a perspective camera's spreads (the angle a pixel
// subtends, radians per unit distance) from zero width at the camera; an orthographic camera's keeps
// a pixel's width and does not spread. Both 0 turn filtering off.
struct pixel_cone {
  float width = 0;
  float spread = 0;
};
// `camera_hit`: the camera ray's hit, when the caller traced it already (with other camera rays in a
// packet).
vec3 trace_path(const render_scene& rs, const ray_data& camera_ray, pixel_sampler& sampler, const render_options& options,
                pixel_cone pixel, first_hit& aov, ray_counts& rays, const ray_hit* camera_hit = nullptr);

// The shading normal at a hit after the material's bump or normal map (unit, on the side of
// sp.shading_normal); sp.shading_normal itself when the object's detail is neither.
vec3 detailed_shading_normal(const render_scene& rs, const surface_point& sp, const shading_uv& at);

}  // namespace relief
