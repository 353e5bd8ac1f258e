#include "integrator.h"

#include "bump.h"
#include "microfacet_normals.h"
#include "progress.h"
#include "tangents.h"
#include "terminator.h"
#include "sampler.h"
#include "sampling.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <mutex>
#include <chrono>
#include <cmath>
#include <limits>

namespace relief {

constexpr float infinity = std::numeric_limits<float>::infinity();
constexpr int tile_size = 16;
constexpr int packet_size = 8;  // camera rays per rtcIntersect8
constexpr int min_packet = 4;   // fewer go one by one: as a packet, 1-3 spp closeup renders took 2-4% longer

// What ray margins near `p` are relative to: its coordinates (a float's spacing grows with them), and at
// least the scene's floor (render_scene::ray_offset_floor).
static float margin_scale(const render_scene& rs, vec3 p) {
  return std::max({rs.ray_offset_floor, std::abs(p.x), std::abs(p.y), std::abs(p.z)});
}

// Moves a ray origin off the surface along the geometric normal, to the side the ray leaves by.
static vec3 offset_origin(const render_scene& rs, vec3 p, vec3 ng, vec3 direction) {
  float eps = 1e-4f * margin_scale(rs, p);
  return p + ng * (glm::dot(direction, ng) > 0 ? eps : -eps);
}

static bool is_finite(vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

static vec3 facing_ng(vec3 ng, vec3 wo) { return glm::dot(ng, wo) >= 0 ? ng : -ng; }

// Whether rays leave this point from the smooth surface its vertex normals describe (Hanika 2021), or
// on Embree's grids the limit surface itself: then directions below the flat facet but above the
// shading normal are traced, not rejected.
static bool lifts_rays(const render_scene& rs, const surface_point& sp, bool transmits, const render_options& options) {
  const render_object& object = rs.objects[sp.object];
  return options.terminator_offset && !transmits && (!object.mesh.normals.empty() || object.embree_subdivision);
}

// Where shadow and bounce rays start on smooth-shaded triangles: lifted to that smooth surface, so
// coarse meshes lose the hard shadow terminator; then moved off the facet on the viewer's side.
// The lifted origin depends on the vertex alone, so a path vertex computes it once for both rays.
struct ray_origins {
  ray_origins(const render_scene& rs, const surface_point& sp, vec3 ng, vec3 wo) : rs(rs), sp(sp), ng(ng), wo(wo) {}
  const render_scene& rs;
  const surface_point& sp;
  vec3 ng, wo;
  bool has_lifted = false;
  vec3 lifted{0};
  vec3 operator()(vec3 wi, bool lift) {
    if (!lift) return offset_origin(rs, sp.position, ng, wi);
    if (!has_lifted) lifted = lifted_origin(), has_lifted = true;
    return lifted;
  }
  vec3 lifted_origin() const {
    const render_object& object = rs.objects[sp.object];
    if (object.embree_subdivision) {
      // The smooth surface is at hand: the limit point, where it lies off the facet on our side (as
      // Hanika's construction only lifts), the way a finer tessellation would place the hit.
      const vec3 up = glm::dot(sp.limit_position - sp.position, facing_ng(ng, wo)) > 0 ? sp.limit_position : sp.position;
      return offset_origin(rs, up, ng, wo);
    }
    const triangle_mesh& mesh = object.mesh;
    const glm::uvec3& tri = mesh.triangles[sp.triangle];
    float side = glm::dot(sp.geometric_normal, wo) >= 0 ? 1.0f : -1.0f;  // normals of the side we are on
    vec3 positions[3], normals[3];
    for (int k = 0; k < 3; ++k) {  // triangle meshes are in world space (move_mesh_to_world)
      positions[k] = mesh.positions[tri[k]];
      normals[k] = side * glm::normalize(mesh.normals[tri[k]]);
    }
    return offset_origin(rs, hanika_shadow_origin(sp.position, sp.barycentric, positions, normals), ng, wo);
  }
};

// The fraction of light a shadow ray carries to `tmax`: 0 when opaque geometry is in the way.
// Cut-out surfaces (glTF MASK and BLEND) let their transparent part through.
static float shadow_transmittance(const render_scene& rs, vec3 origin, vec3 direction, float tmax, ray_counts& rays) {
  if (!rs.has_cutouts) {
    rays.trace(origin, direction, tmax, ray_kind::shadow, true);
    return rs.embree->occluded(origin, direction, 0, tmax) ? 0.0f : 1.0f;
  }
  float transmittance = 1;
  const bool bounded = std::isfinite(tmax);
  const vec3 end = bounded ? origin + direction * tmax : vec3(0);  // remaining lengths are measured to here
  for (int crossing = 0; crossing < 64; ++crossing) {
    rays.trace(origin, direction, tmax, ray_kind::shadow, false);  // through cut-outs: an intersect query
    ray_hit hit = rs.embree->intersect(origin, direction, 0, tmax);
    if (hit.object < 0) return transmittance;
    surface_point sp = make_surface_point(rs, hit, origin, direction);
    const material_data& m = rs.materials[sp.material];
    if (!has_cutout(m)) return 0;
    transmittance *= 1 - eval_opacity(m, rs.textures, shading_uv{sp.uv, {}, sp.color});
    if (transmittance <= 0) return 0;
    origin = offset_origin(rs, sp.position, sp.geometric_normal, direction);
    if (bounded) {
      tmax = glm::dot(end - origin, direction);
      if (!(tmax > 0)) return transmittance;
    }
  }
  return 0;
}

// Texture footprints come from a ray cone (Amanatides 1984; Akenine-Moller et al., "Improved Shader
// and Texture Level of Detail Using Ray Cones", 2021): the camera cone spreads by the pixel's angle,
// and after each bounce the spread grows by the width of the lobe sampled (the GGX alpha for
// specular lobes, 1 radian for diffuse), so glossy reflections of a texture blur it as they should.
vec3 detailed_shading_normal(const render_scene& rs, const surface_point& sp, const shading_uv& at) {
  const render_object& object = rs.objects[sp.object];
  const material_data& m = rs.materials[sp.material];
  vec3 n = sp.shading_normal;
  if (object.detail == detail_mode::bump)
    return bump_normal(m, rs.textures, {n, sp.dp_du, sp.dp_dv, sp.dn_du, sp.dn_dv, sp.uv, at.footprint, object_height_scale(object, n)});
  const normal_map_data& normal_map = object.baked_normal_map.texture >= 0 ? object.baked_normal_map : m.normal_map;
  if (object.detail == detail_mode::normal && normal_map.texture >= 0) {
    // The vertex tangents when there are any (glTF's, or generated), else the triangle's dP/du.
    glm::vec4 tangent = sp.tangent;
    if (tangent.w == 0) {
      if (sp.dp_du == vec3(0)) return n;
      float sign = glm::dot(glm::cross(n, sp.dp_du), sp.dp_dv) >= 0 ? 1.0f : -1.0f;
      tangent = glm::vec4(sp.dp_du, sign);
    }
    const texture_binding& map = rs.textures[normal_map.texture];
    // That frame follows the mesh's UVs; the map is read at its transform of them (rotated, mirrored,
    // or in a mirror wrap's odd repeats), so its x and y run along increasing s and t there.
    const tangent_frame frame = texture_tangent_frame(make_tangent_frame(n, tangent), sp.dp_du, sp.dp_dv,
                                                      texture_st_jacobian(map, sp.uv));
    vec3 texel = vec3(lookup_texture(map, sp.uv, at.footprint));
    vec3 mapped = apply_normal_map(frame, texel, eval_float(normal_map.strength, rs.textures, at),
                                   normal_map.convention == normal_map_convention::directx);
    return glm::dot(mapped, n) > 0 ? mapped : n;  // a mapped normal through the surface is not kept
  }
  return n;
}

vec3 trace_path(const render_scene& rs, const ray_data& camera_ray, pixel_sampler& sampler, const render_options& options,
                pixel_cone pixel, first_hit& aov, ray_counts& rays, const ray_hit* camera_hit) {
  const int max_bounces = options.max_bounces;
  // Camera rays start on the near clip plane: the cone is already that wide there.
  const float near_distance = rs.camera.near_clip > 0 ? rs.camera.near_clip / glm::dot(camera_ray.direction, rs.camera.forward) : 0;
  // And see nothing past the far clip plane (Cycles' clip end): a hit there is a miss, through cut-outs too.
  const float far_distance = camera_ray_far_distance(rs.camera, camera_ray);
  float cone_width = pixel.width + pixel.spread * near_distance, cone_spread = pixel.spread;
  const bool filtered = pixel.width > 0 || pixel.spread > 0;
  vec3 radiance(0), throughput(1);
  vec3 origin = camera_ray.origin, direction = camera_ray.direction;
  float previous_pdf = 0;      // solid-angle pdf of the BSDF sample that made this ray (inf: no MIS)
  vec3 previous_normal(0, 0, 1);
  float eta_scale = 1;  // radiance scaling by refraction (1/eta^2), undone for Russian roulette
  float crossed = 0;    // distance travelled through cut-outs since the last scattering vertex
  int crossings = 0;    // passes through cut-out surfaces, which are not bounces
  for (int depth = 0;; ++depth) {
    bool camera = depth == 0;
    ray_hit hit = camera_hit ? *camera_hit : rs.embree->intersect(origin, direction, 0, infinity);
    camera_hit = nullptr;  // only the first ray was traced by the caller
    if (camera && hit.object >= 0 && crossed + hit.t > far_distance) hit = ray_hit{};
    rays.trace(origin, direction, camera ? far_distance - crossed : infinity,
               camera && crossings == 0 ? ray_kind::camera : ray_kind::bounce, false);
    // Rect and sphere lights are not in the Embree scene and are invisible to camera rays, as in Cycles.
    if (!camera && rs.lights.has_area_lights)
      radiance += throughput * area_lights_along(rs, origin, direction, hit.object >= 0 ? hit.t : infinity, crossed, previous_pdf);
    if (hit.object < 0) {
      if (camera) {
        radiance += throughput * (rs.lights.environment.present() ? environment_radiance(rs.lights.environment, direction) : vec3(0));
      } else {
        radiance += throughput * escaped_light(rs, previous_normal, direction, previous_pdf);
      }
      break;
    }

    const material_data& material = rs.materials[rs.objects[hit.object].material];
    // Past the last bounce a hit only adds what it emits: a plain surface there needs no shading.
    if (depth > max_bounces && !is_emissive(material) && !has_cutout(material)) break;
    surface_point sp = make_surface_point(rs, hit, origin, direction);
    float width = cone_width + cone_spread * hit.t;
    shading_uv at{sp.uv, filtered ? footprint_at(sp, direction, width) : texture_footprint{}, sp.color};
    if (filtered && options.stochastic_textures) at.footprint.level_sample = sampler.next_texture_1d();
    // Cut-outs: the transparent part lets the ray through, without counting a bounce.
    if (has_cutout(material) && crossings < 64) {
      float opacity = eval_opacity(material, rs.textures, at);
      if (opacity < 1 && (opacity <= 0 || sampler.next_1d() >= opacity)) {
        origin = offset_origin(rs, sp.position, sp.geometric_normal, direction);
        cone_width = width;
        crossed += hit.t;
        ++crossings;
        --depth;
        continue;
      }
    }
    vec3 wo = -direction;
    bsdf_params bsdf = eval_bsdf_params(material, rs.textures, at);
    // Two-sided shading: turn both normals to the side the ray arrives from. A transmitting
    // surface keeps its outward normal instead, so the BSDF knows inside from outside.
    vec3 ng = sp.geometric_normal, ns = detailed_shading_normal(rs, sp, at), n_base = sp.shading_normal;
    bool perturbed = ns != sp.shading_normal;
    bool transmits = bsdf_transmits(bsdf);
    if (!transmits && glm::dot(ng, wo) < 0) ng = -ng, ns = -ns, n_base = -n_base;
    // Microfacet normal mapping shades the detail normal as a facet of a microsurface over the
    // unperturbed one; it needs no hemisphere fix-up of its own, only a base normal facing the viewer.
    bool microfacet = material.microfacet_normals && perturbed && !transmits && glm::dot(n_base, wo) > 0;
    if (!microfacet && glm::dot(ns, wo) * glm::dot(ng, wo) <= 0) ns = ng;  // a shading normal on the wrong side would leak light

    if (is_emissive(material)) {
      vec3 emitted = eval_emission(material, rs.textures, at);
      float weight = camera ? 1 : power_heuristic(previous_pdf, emitter_hit_pdf(rs, sp.object, sp.triangle, direction, crossed + hit.t));
      radiance += throughput * emitted * weight;
    }
    if (camera) {
      aov.hit = true;
      aov.albedo = bsdf.base_color;
      aov.normal = glm::dot(ns, wo) >= 0 ? ns : -ns;
      aov.geometric_normal = glm::dot(ng, wo) >= 0 ? ng : -ng;
      // In world units: the scale along the displaced normal, where the height went along the base one
      // (the same under a uniform scale).
      aov.displacement = sp.displacement * object_height_scale(rs.objects[sp.object], sp.shading_normal);
      aov.depth = (near_distance + crossed + hit.t) * glm::dot(direction, rs.camera.forward);  // from the camera, through cut-outs
      aov.object = hit.object, aov.triangle = hit.triangle;
    }
    if (depth > max_bounces) break;

    frame shading = make_frame(microfacet ? n_base : ns);
    vec3 wo_local = shading.to_local(wo);
    vec3 wp = microfacet ? shading.to_local(ns) : vec3(0, 0, 1);  // the detail normal, in that frame
    const bsdf_closure closure = microfacet ? bsdf_closure{} : prepare_bsdf(bsdf, wo_local);
    auto eval_f = [&](vec3 wi_local) {
      return microfacet ? eval_microfacet_normals(bsdf, wp, wo_local, wi_local) : eval_bsdf(closure, wi_local);
    };
    auto pdf_f = [&](vec3 wi_local) {
      return microfacet ? pdf_microfacet_normals(bsdf, wp, wo_local, wi_local) : pdf_bsdf(closure, wi_local);
    };
    bool conty = perturbed && options.bump_shadowing && !microfacet;  // the microsurface shadows itself
    ray_origins origins(rs, sp, ng, wo);

    // Next-event estimation.
    float u_select = sampler.next_1d();
    glm::vec2 u_light = sampler.next_2d();
    vec3 facing = microfacet ? n_base : glm::dot(ns, wo) >= 0 ? ns : -ns;  // cosine-sampled skies sample around this
    light_sample ls = sample_light(rs, sp.position, facing, u_select, u_light);
    if (ls.pdf > 0 && glm::any(glm::greaterThan(ls.radiance, vec3(0)))) {
      vec3 wi_local = shading.to_local(ls.wi);
      // The light must be on the same side of the true surface as of the shading frame, and, for
      // surfaces that do not transmit, on the side the ray came from.
      // (With lifted rays, light below the flat facet but above the shading normal counts: the shadow
      // ray from the smooth surface decides.)
      bool lift = lifts_rays(rs, sp, transmits, options);
      bool consistent = transmits ? glm::dot(ls.wi, ng) * wi_local.z > 0
                                  : wi_local.z > 0 && (lift || glm::dot(ls.wi, ng) > 0);
      vec3 f = consistent ? eval_f(wi_local) : vec3(0);
      if (conty && wi_local.z > 0) f *= conty_shadowing(facing_ng(ng, wo), facing, ls.wi);
      if (glm::any(glm::greaterThan(f, vec3(0)))) {
        vec3 shadow_origin = origins(ls.wi, lift);
        vec3 shadow_direction = ls.wi;
        float tmax = infinity;
        if (std::isfinite(ls.distance)) {
          // Aim from the moved origin at the light point itself, and stop short of it by the same
          // kind of margin the origin was moved by: otherwise an emitter can shadow its own sample.
          vec3 target = sp.position + ls.wi * ls.distance;
          vec3 to = target - shadow_origin;
          float length = glm::length(to);
          shadow_direction = to / length;
          tmax = length - 2e-4f * margin_scale(rs, target);
        }
        float visible = tmax > 0 ? shadow_transmittance(rs, shadow_origin, shadow_direction, tmax, rays) : 1.0f;
        if (visible > 0) {
          float weight = ls.is_delta ? 1 : power_heuristic(ls.pdf, pdf_f(wi_local));
          radiance += throughput * f * (std::abs(wi_local.z) * visible) * ls.radiance * (weight / ls.pdf);
        }
      }
    }

    // Continue the path by sampling the BSDF.
    float u_lobe = sampler.next_1d();
    glm::vec2 u_bsdf = sampler.next_2d();
    bsdf_sample bs;
    if (microfacet) {
      random_stream walk{sampler.next_bits()};
      bs = sample_microfacet_normals(bsdf, wp, wo_local, walk);  // pdf = inf: not covered by light sampling
    } else {
      bs = sample_bsdf(closure, u_lobe, u_bsdf);
    }
    if (!(bs.pdf > 0)) break;
    vec3 wi = shading.to_world(bs.wi);
    bool lift = lifts_rays(rs, sp, transmits, options);
    if (glm::dot(wi, ng) * bs.wi.z <= 0 && !(lift && bs.wi.z > 0)) break;  // frame and surface disagree
    throughput *= bs.weight;
    if (conty && bs.wi.z > 0) throughput *= conty_shadowing(facing_ng(ng, wo), facing, wi);
    eta_scale *= bs.eta * bs.eta;
    cone_width = width;
    cone_spread += bs.spread;
    previous_pdf = bs.pdf;
    crossed = 0;
    previous_normal = facing;  // the normal the light sampler used here, so MIS pdfs agree
    origin = origins(wi, lift && bs.wi.z > 0);
    direction = wi;

    if (depth >= 3) {  // Russian roulette, unbiased: survivors are reweighted
      // On the throughput without refraction's 1/eta^2, as pbrt-v4 does, so paths inside glass live on.
      float survive = std::min(0.95f, std::max({throughput.x, throughput.y, throughput.z}) * eta_scale);
      if (sampler.next_1d() >= survive) break;
      throughput /= survive;
    }
  }
  return radiance;
}

film render_image(const render_scene& rs, const render_options& options, render_stats& stats) {
  const camera_model& camera = rs.camera;
  film out(camera.width, camera.height);
  int tiles_x = (camera.width + tile_size - 1) / tile_size;
  int tiles_y = (camera.height + tile_size - 1) / tile_size;
  int tile_count = tiles_x * tiles_y;
  // The angle one pixel subtends (orthographic: its width), narrowed with more samples as pbrt-v4 does
  // (the samples already average over the pixel): max(1/8, 1/sqrt(spp)).
  const float narrowing = std::max(0.125f, 1 / std::sqrt(float(options.spp)));
  pixel_cone pixel;
  if (options.texture_filtering && camera.projection == camera_projection::orthographic)
    pixel.width = 2 * camera.half_height / camera.height * narrowing;
  else if (options.texture_filtering)
    pixel.spread = 2 * camera.tan_half_yfov / camera.height * narrowing;
  std::atomic<uint64_t> camera_rays{0}, bounce_rays{0}, shadow_rays{0}, nonfinite{0};
  std::mutex record_mutex;
  // Tiles outside the region are not part of this render: the progress, and `tiles`, count the ones inside it.
  const pixel_region& region = options.region;
  auto inside_region = [&](int tile) {
    int x0 = (tile % tiles_x) * tile_size, y0 = (tile / tiles_x) * tile_size;
    return region.whole() || (x0 < region.x1 && x0 + tile_size > region.x0 && y0 < region.y1 && y0 + tile_size > region.y0);
  };
  int inside = 0;
  for (int tile = 0; tile < tile_count; ++tile) inside += inside_region(tile);
  progress_bar progress("rendering", inside, options.quiet);
  auto start = std::chrono::steady_clock::now();

  std::atomic<int> tiles_rendered{0};
  std::atomic<uint64_t> pixels_rendered{0};
  auto render_tile = [&](int tile) {
    if (options.cancel && options.cancel->load()) return;
    if (!inside_region(tile)) return;  // not counted by the progress either
    int x0 = (tile % tiles_x) * tile_size, y0 = (tile / tiles_x) * tile_size;
    int x1 = std::min(x0 + tile_size, camera.width), y1 = std::min(y0 + tile_size, camera.height);
    if (!region.whole()) {
      x0 = std::max(x0, region.x0), y0 = std::max(y0, region.y0);
      x1 = std::min(x1, region.x1), y1 = std::min(y1, region.y1);
    }
    ray_counts tile_rays;
    std::vector<recorded_ray> tile_record;
    if (options.record_rays) tile_rays.record = &tile_record;
    uint64_t tile_nonfinite = 0;
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        glm::dvec3 color(0), albedo(0), normal(0);
        float depth = background_depth;
        double dicing = 0, displacement_sum = 0;
        glm::dvec3 ng_sum(0);
        int hits = 0;
        // A pixel's samples hit a few triangles, in turn: their dicing rates are kept at hand, not
        // projected again (keeping the last one only, the default scene at 32 spp projected four
        // times as often).
        struct dicing_entry {
          int object = -1, triangle = -1;
          float px = 0;
        };
        std::array<dicing_entry, 8> dicing_seen;
        int dicing_next = 0;
        // Camera rays go to Embree eight at a time: one pixel's samples are coherent rays, which a
        // packet traverses about 3x faster. Paths then continue one by one, in sample order.
        std::array<pixel_sampler, packet_size> samplers;
        pixel_dimension_hashes dimension_hashes;  // this pixel's, shared by its samples
        std::array<ray_data, packet_size> rays;
        std::array<ray_hit, packet_size> first_hits;
        for (int s = 0; s < options.spp; ++s) {
          const int lane = s % packet_size;
          if (lane == 0) {
            const int count = std::min(packet_size, options.spp - s);
            std::array<vec3, packet_size> origins, directions;
            for (int k = 0; k < count; ++k) {
              pixel_sampler& sampler = samplers[size_t(k)] = pixel_sampler(options.seed, uint32_t(x), uint32_t(y), uint32_t(s + k), options.sampler,
                                                                                     &dimension_hashes);
              glm::vec2 film_position = glm::vec2(x, y) + sampler.next_2d();  // 1-pixel box filter
              glm::vec2 lens = sampler.next_2d();
              rays[size_t(k)] = generate_camera_ray(camera, film_position, lens);
              origins[size_t(k)] = rays[size_t(k)].origin, directions[size_t(k)] = rays[size_t(k)].direction;
            }
            if (count >= min_packet) rs.embree->intersect8(count, origins.data(), directions.data(), infinity, first_hits.data());
            else
              for (int k = 0; k < count; ++k)
                first_hits[size_t(k)] = rs.embree->intersect(origins[size_t(k)], directions[size_t(k)], 0, infinity);
          }
          first_hit aov;
          vec3 L = trace_path(rs, rays[size_t(lane)], samplers[size_t(lane)], options, pixel, aov, tile_rays,
                              &first_hits[size_t(lane)]);
          // A NaN or an infinity (a poisoned material, say) drops the whole sample, its AOVs with
          // it: the albedo AOV is that very colour.
          if (!is_finite(L) || !is_finite(aov.albedo) || !is_finite(aov.normal) || !is_finite(aov.geometric_normal) ||
              !std::isfinite(aov.displacement) || !std::isfinite(aov.depth)) {
            ++tile_nonfinite;
            L = vec3(0);
            aov = first_hit{};
          }
          color += glm::dvec3(L);
          albedo += glm::dvec3(aov.albedo);
          normal += glm::dvec3(aov.normal);
          ng_sum += glm::dvec3(aov.geometric_normal);
          displacement_sum += aov.displacement;
          if (aov.hit) {
            auto seen = std::find_if(dicing_seen.begin(), dicing_seen.end(), [&](const dicing_entry& e) {
              return e.object == aov.object && e.triangle == aov.triangle;
            });
            if (seen == dicing_seen.end()) {
              seen = dicing_seen.begin() + dicing_next;
              dicing_next = (dicing_next + 1) % int(dicing_seen.size());
              *seen = {aov.object, aov.triangle, triangle_dicing_px(rs, aov.object, aov.triangle)};
            }
            depth = std::min(depth, aov.depth), dicing += seen->px, ++hits;
          }
        }
        size_t i = size_t(y) * camera.width + x;
        out.geometric_normal[i] = glm::length(ng_sum) > 0 ? vec3(glm::normalize(ng_sum)) : vec3(0);
        out.displacement[i] = hits > 0 ? float(displacement_sum / hits) : 0;
        double inv = 1.0 / options.spp;
        out.color[i] = vec3(color * inv);
        out.albedo[i] = vec3(albedo * inv);
        glm::dvec3 n = normal * inv;
        out.normal[i] = glm::length(n) > 0 ? vec3(glm::normalize(n)) : vec3(0);
        out.depth[i] = depth;
        out.dicing[i] = hits > 0 ? float(dicing / hits) : 0;
      }
    camera_rays += tile_rays.camera;
    bounce_rays += tile_rays.bounce;
    shadow_rays += tile_rays.shadow;
    if (options.record_rays) {
      std::lock_guard<std::mutex> lock(record_mutex);
      options.record_rays->insert(options.record_rays->end(), tile_record.begin(), tile_record.end());
    }
    nonfinite += tile_nonfinite;
    ++tiles_rendered;
    pixels_rendered += uint64_t(x1 - x0) * uint64_t(y1 - y0);
    progress.advance();
  };

  int threads = options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, tile_count, 1), [&](const tbb::blocked_range<int>& range) {
      for (int tile = range.begin(); tile != range.end(); ++tile) render_tile(tile);
    });
  });
  progress.finish();
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  stats.camera_rays = camera_rays;
  stats.bounce_rays = bounce_rays;
  stats.shadow_rays = shadow_rays;
  stats.rays = camera_rays + bounce_rays + shadow_rays;
  stats.nonfinite_samples = nonfinite;
  stats.tiles = inside;
  stats.tiles_rendered = tiles_rendered;
  stats.pixels_rendered = pixels_rendered;
  return out;
}

}  // namespace relief
