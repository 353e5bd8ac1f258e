#include "lights.h"

#include "log.h"
#include "render_scene.h"
#include "scene_loader.h"
#include "sampling.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace relief {

constexpr float infinity = std::numeric_limits<float>::infinity();

static float emitter_weight(const render_scene& rs, int object, float area) {
  const material_data& m = rs.materials[rs.objects[object].material];
  return area * luminance(m.emission.factor);
}

static float rect_area(const light_data& l) { return 4 * glm::length(glm::cross(l.u, l.v)); }

float light_power(const light_data& l, float scene_radius) {
  switch (l.type) {
    case light_type::point: return 4 * pi * luminance(l.intensity);
    case light_type::spot: return 2 * pi * (1 - std::cos(glm::radians(l.outer_angle))) * luminance(l.intensity);
    case light_type::directional: return pi * scene_radius * scene_radius * luminance(l.irradiance);
    case light_type::rect: return pi * rect_area(l) * luminance(l.radiance);
    case light_type::sphere: return 4 * pi * pi * l.radius * l.radius * luminance(l.radiance);
  }
  return 0;
}

static light_shape make_light_shape(const light_data& l) {
  light_shape shape;
  if (l.type == light_type::directional && l.angle > 0) {
    float half = glm::radians(l.angle) * 0.5f;
    float sin_max = std::sin(half);
    shape.cos_max = std::cos(half);
    shape.cone_pdf = uniform_cone_pdf_sin2(sin_max * sin_max);
    shape.disc_radiance = l.irradiance / (pi * sin_max * sin_max);  // a disc of this radiance gives E at normal incidence
  }
  if (l.type == light_type::spot) {
    shape.cos_outer = std::cos(glm::radians(l.outer_angle));
    shape.falloff_scale = 1 / std::max(1e-3f, std::cos(glm::radians(l.inner_angle)) - shape.cos_outer);
  }
  if (l.type == light_type::rect) {
    shape.normal = glm::normalize(glm::cross(l.u, l.v));
    shape.area = rect_area(l);
  }
  return shape;
}

// glTF's spot falloff (KHR_lights_punctual): a smooth step in cos(angle) between the cones, squared.
static float spot_falloff(const light_data& l, const light_shape& shape, vec3 from_light) {
  float t = std::clamp((glm::dot(from_light, l.direction) - shape.cos_outer) * shape.falloff_scale, 0.0f, 1.0f);
  return t * t;
}

light_table build_light_table(const render_scene& rs, const light_options& options) {
  light_table table;
  table.analytic = rs.scene->lights;
  // A sun smaller than this is sampled as a delta light: its cone would be below float precision.
  for (light_data& l : table.analytic)
    if (l.type == light_type::directional && l.angle < 0.05f) l.angle = 0;
  for (const light_data& l : table.analytic) {
    table.shapes.push_back(make_light_shape(l));
    table.has_area_lights = table.has_area_lights || l.type == light_type::rect || l.type == light_type::sphere;
  }
  const environment_data& env = rs.scene->environment;
  environment_light& e = table.environment;
  e.intensity = env.intensity;
  // A scene turns the sky about +Y as `rotate` turns an object (right-handed, as pbrt and Mitsuba
  // transform lights: +90 takes the map's centre from -Z to -X), which shrinks the azimuth
  // atan2(x, -z) that the map's rotation adds to. (It turned the other way, against the objects.)
  e.rotation = -glm::radians(env.rotation);
  if (env.texture >= 0 && rs.scene->textures[env.texture].image) {
    e.image = rs.scene->textures[env.texture].image.get();
    if (e.image->negative_texels > 0) {  // light is never negative (the scene loader warns)
      auto copy = std::make_shared<texture_image>(*e.image);
      for (glm::vec4& t : copy->texels) t = glm::vec4(glm::max(glm::vec3(t), glm::vec3(0)), t.a);
      copy->negative_texels = 0;
      e.clamped = copy;
      e.image = copy.get();
    }
    e.importance_sampled = options.environment_importance;
    if (e.importance_sampled) e.distribution = build_environment_distribution(*e.image, e.rotation);
  } else {
    e.color = env.color * env.intensity;
  }

  double emitted = 0;
  for (size_t o = 0; o < rs.objects.size(); ++o) {
    const render_object& object = rs.objects[o];
    if (!is_emissive(rs.materials[object.material])) continue;
    const triangle_mesh& mesh = object.mesh;
    // (Emissive subdivision objects stay with OpenSubdiv's triangles; curves have none.)
    if (!object.curve_segments.empty())
      log_warning("object '" + object.name +
                  "': emissive curves are not sampled as lights: only rays that hit them find their light, so it is noisier");
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      emissive_triangle tri;
      tri.object = int(o);
      tri.triangle = int(t);
      // Triangle meshes are in world space (move_mesh_to_world).
      tri.p0 = mesh.positions[mesh.triangles[t][0]];
      tri.p1 = mesh.positions[mesh.triangles[t][1]];
      tri.p2 = mesh.positions[mesh.triangles[t][2]];
      tri.area = 0.5f * glm::length(glm::cross(tri.p1 - tri.p0, tri.p2 - tri.p0));
      if (!(tri.area > 0)) continue;
      emitted += emitter_weight(rs, tri.object, tri.area);
      table.emitters.push_back(tri);
      table.emitter_cdf.push_back(emitted);
    }
  }

  // Choose lights by estimated power, so a dim fill light does not take half the samples.
  vec3 lo, hi;
  scene_bounds(*rs.scene, lo, hi);
  float radius = std::max(0.5f * glm::length(hi - lo), 1e-3f);
  std::vector<float> power;
  for (const light_data& l : table.analytic) {
    float p = light_power(l, radius);
    power.push_back(std::isfinite(p) ? std::max(p, 0.0f) : 0.0f);  // a broken light still gets its floor
  }
  if (e.present()) {
    table.environment_entry = int(power.size());
    float average = luminance(e.color);
    if (e.image) {
      double sum = 0;
      for (const glm::vec4& t : e.image->texels) sum += luminance(vec3(t));
      average = float(sum / std::max<size_t>(1, e.image->texels.size())) * e.intensity;
    }
    power.push_back(pi * radius * radius * pi * average);
  }
  if (!table.emitters.empty()) {
    table.emitter_entry = int(power.size());
    power.push_back(2 * pi * emitted);  // two-sided
  }
  double total = 0;
  for (float p : power) total += std::isfinite(p) ? std::max(p, 0.0f) : 0.0f;
  float running = 0;
  for (float p : power) {
    // Half by power, half uniform: power estimates of distant lights depend on a scene radius that a
    // large ground plane inflates, and no light should starve because of a rough estimate.
    float share = total <= 0 ? 1.0f / power.size() : std::isfinite(p) ? float(std::max(p, 0.0f) / total) : 0.0f;
    table.entry_pdf.push_back(0.5f * share + 0.5f / power.size());
    running += table.entry_pdf.back();
    table.entry_cdf.push_back(running);
  }
  if (!table.entry_cdf.empty()) table.entry_cdf.back() = 1;
  return table;
}

vec3 environment_radiance(const environment_light& env, vec3 d) {
  if (!env.image) return env.color;
  return environment_lookup(*env.image, env.rotation, d) * env.intensity;
}

// The entry for `u` and the remaining uniform number within it.
static int choose_entry(const light_table& table, float u, float& remainder) {
  int entry = int(std::upper_bound(table.entry_cdf.begin(), table.entry_cdf.end(), u) - table.entry_cdf.begin());
  entry = std::min(entry, table.entry_count() - 1);
  float start = entry > 0 ? table.entry_cdf[entry - 1] : 0;
  remainder = std::clamp((u - start) / std::max(table.entry_pdf[entry], 1e-12f), 0.0f, 0.99999994f);
  return entry;
}

light_sample sample_light(const render_scene& rs, vec3 position, vec3 normal, float u_select, glm::vec2 u) {
  const light_table& table = rs.lights;
  light_sample s;
  if (table.entry_count() == 0) return s;
  float remainder;
  int entry = choose_entry(table, u_select, remainder);
  float select_pdf = table.entry_pdf[entry];

  if (entry < int(table.analytic.size())) {
    const light_data& l = table.analytic[entry];
    const light_shape& shape = table.shapes[entry];
    switch (l.type) {
      case light_type::point:
      case light_type::spot: {
        vec3 to = l.position - position;
        float d2 = glm::dot(to, to);
        if (!(d2 > 0)) return s;
        s.distance = std::sqrt(d2);
        s.wi = to / s.distance;
        s.radiance = l.intensity / d2;
        if (l.type == light_type::spot) s.radiance *= spot_falloff(l, shape, -s.wi);
        s.pdf = select_pdf;
        s.is_delta = true;
        return s;
      }
      case light_type::directional: {
        s.distance = infinity;
        if (l.angle <= 0) {
          s.wi = -l.direction;
          s.radiance = l.irradiance;
          s.pdf = select_pdf;
          s.is_delta = true;
          return s;
        }
        s.wi = make_frame(-l.direction).to_world(sample_uniform_cone(u, shape.cos_max));
        s.radiance = shape.disc_radiance;
        s.pdf = select_pdf * shape.cone_pdf;
        return s;
      }
      case light_type::rect: {
        vec3 p = l.center + (2 * u.x - 1) * l.u + (2 * u.y - 1) * l.v;
        vec3 to = p - position;
        float d2 = glm::dot(to, to);
        if (!(d2 > 0)) return s;
        s.distance = std::sqrt(d2);
        s.wi = to / s.distance;
        float cos_light = -glm::dot(shape.normal, s.wi);
        if (cos_light <= 0) return s;  // behind the emitting side
        s.radiance = l.radiance;
        s.pdf = select_pdf * d2 / (cos_light * shape.area);
        return s;
      }
      case light_type::sphere: {
        // Uniform in the cone the sphere subtends (pbrt's Sphere::Sample by solid angle).
        vec3 to = l.center - position;
        float d2 = glm::dot(to, to);
        if (d2 <= l.radius * l.radius) return s;  // inside the light: it emits outwards only
        float d = std::sqrt(d2);
        float sin2 = l.radius * l.radius / d2;
        float cos_max = std::sqrt(std::max(0.0f, 1 - sin2));
        s.wi = make_frame(to / d).to_world(sample_uniform_cone(u, cos_max));
        // Distance to the near intersection along wi.
        float b = glm::dot(s.wi, to);
        float disc = std::max(0.0f, b * b - (d2 - l.radius * l.radius));
        s.distance = b - std::sqrt(disc);
        s.radiance = l.radiance;
        s.pdf = select_pdf * uniform_cone_pdf_sin2(sin2);
        return s;
      }
    }
  }
  if (entry == table.environment_entry) {
    const environment_light& env = table.environment;
    s.distance = infinity;
    if (env.image && env.importance_sampled) {
      environment_sample e = sample_environment(env.distribution, u);
      s.wi = e.direction;
      s.pdf = select_pdf * e.pdf;
    } else {
      s.wi = make_frame(normal).to_world(sample_cosine_hemisphere(u));
      s.pdf = select_pdf * cosine_hemisphere_pdf(glm::dot(s.wi, normal));
    }
    s.radiance = environment_radiance(env, s.wi);
    return s;
  }
  // The emitter set: a triangle by area times power, then a uniform point on it.
  double total = table.emitter_cdf.back();
  size_t index = std::min(size_t(std::upper_bound(table.emitter_cdf.begin(), table.emitter_cdf.end(), remainder * total) -
                                 table.emitter_cdf.begin()),
                          table.emitters.size() - 1);
  const emissive_triangle& e = table.emitters[index];
  float su = std::sqrt(u.x);
  float b1 = 1 - su, b2 = u.y * su;  // uniform on the triangle
  vec3 p = e.p0 * (1 - b1 - b2) + e.p1 * b1 + e.p2 * b2;
  vec3 to = p - position;
  float d2 = glm::dot(to, to);
  if (!(d2 > 0)) return s;
  s.distance = std::sqrt(d2);
  s.wi = to / s.distance;
  vec3 n = glm::normalize(glm::cross(e.p1 - e.p0, e.p2 - e.p0));
  float cos_light = std::abs(glm::dot(n, s.wi));  // emission is two-sided
  if (cos_light <= 0) return s;
  const render_object& object = rs.objects[e.object];
  const material_data& m = rs.materials[object.material];
  vec2 uv(0);
  if (!object.mesh.uvs.empty()) {
    const glm::uvec3& tri = object.mesh.triangles[e.triangle];
    uv = object.mesh.uvs[tri[0]] * (1 - b1 - b2) + object.mesh.uvs[tri[1]] * b1 + object.mesh.uvs[tri[2]] * b2;
  }
  glm::vec4 color(1);
  if (!object.mesh.colors.empty()) {
    const glm::uvec3& tri = object.mesh.triangles[e.triangle];
    color = object.mesh.colors[tri[0]] * (1 - b1 - b2) + object.mesh.colors[tri[1]] * b1 + object.mesh.colors[tri[2]] * b2;
  }
  shading_uv at{uv, {}, color};
  // A cut-out emitter shines where it is there: the same opacity the camera and BSDF rays see.
  s.radiance = eval_emission(m, rs.textures, at) * eval_opacity(m, rs.textures, at);
  float tri_pdf = float(emitter_weight(rs, e.object, e.area) / total);
  s.pdf = select_pdf * tri_pdf * d2 / (cos_light * e.area);
  return s;
}

vec3 escaped_light(const render_scene& rs, vec3 normal, vec3 direction, float bsdf_pdf) {
  const light_table& table = rs.lights;
  vec3 radiance(0);
  if (table.environment_entry >= 0) {
    const environment_light& env = table.environment;
    float p = env.image && env.importance_sampled ? environment_pdf(env.distribution, direction)
                                                   : cosine_hemisphere_pdf(glm::dot(normal, direction));
    radiance += environment_radiance(env, direction) * power_heuristic(bsdf_pdf, table.entry_pdf[table.environment_entry] * p);
  }
  for (size_t i = 0; i < table.analytic.size(); ++i) {
    const light_data& l = table.analytic[i];
    if (l.type == light_type::directional && l.angle > 0 && glm::dot(direction, -l.direction) >= table.shapes[i].cos_max)
      radiance += table.shapes[i].disc_radiance * power_heuristic(bsdf_pdf, table.entry_pdf[i] * table.shapes[i].cone_pdf);
  }
  return radiance;
}

float emitter_hit_pdf(const render_scene& rs, int object, int triangle, vec3 direction, float distance) {
  const light_table& table = rs.lights;
  const render_object& o = rs.objects[object];
  // Curves have no triangles and are not in the emitter set: no light sample finds them, so a BSDF
  // ray that does takes all of their light.
  if (table.emitter_entry < 0 || size_t(triangle) >= o.mesh.triangles.size()) return 0;
  const glm::uvec3& tri = o.mesh.triangles[triangle];
  vec3 p0 = o.mesh.positions[tri[0]], p1 = o.mesh.positions[tri[1]], p2 = o.mesh.positions[tri[2]];  // world space
  vec3 cross = glm::cross(p1 - p0, p2 - p0);
  float area = 0.5f * glm::length(cross);
  if (!(area > 0)) return 0;
  float cos_light = std::abs(glm::dot(cross / (2 * area), direction));
  if (cos_light <= 0) return 0;
  float tri_pdf = float(emitter_weight(rs, object, area) / table.emitter_cdf.back());
  return table.entry_pdf[table.emitter_entry] * tri_pdf * distance * distance / (cos_light * area);
}

vec3 area_lights_along(const render_scene& rs, vec3 origin, vec3 direction, float tmax, float before, float bsdf_pdf) {
  vec3 radiance(0);
  const light_table& table = rs.lights;
  for (size_t i = 0; i < table.analytic.size(); ++i) {
    const light_data& l = table.analytic[i];
    float pdf = 0;
    if (l.type == light_type::rect) {
      const vec3& n = table.shapes[i].normal;
      float denom = glm::dot(n, direction);
      if (denom >= 0) continue;  // parallel, or seen from behind: rect lights emit from one side only
      float t = glm::dot(l.center - origin, n) / denom;
      if (!(t > 0) || t >= tmax) continue;
      vec3 local = origin + direction * t - l.center;
      float a = glm::dot(local, l.u) / glm::dot(l.u, l.u);
      float b = glm::dot(local, l.v) / glm::dot(l.v, l.v);
      if (std::abs(a) > 1 || std::abs(b) > 1) continue;
      float distance = before + t;
      pdf = table.entry_pdf[i] * distance * distance / (-denom * table.shapes[i].area);
    } else if (l.type == light_type::sphere) {
      vec3 to = l.center - origin;
      float d2 = glm::dot(to, to);
      if (d2 <= l.radius * l.radius) continue;
      float b = glm::dot(direction, to);
      float disc = b * b - (d2 - l.radius * l.radius);
      if (disc < 0) continue;
      float t = b - std::sqrt(disc);
      if (!(t > 0) || t >= tmax) continue;
      vec3 from_vertex = l.center - (origin - direction * before);  // as the light sampler saw it
      pdf = table.entry_pdf[i] * uniform_cone_pdf_sin2(l.radius * l.radius / glm::dot(from_vertex, from_vertex));
    } else {
      continue;
    }
    if (pdf > 0) radiance += l.radiance * power_heuristic(bsdf_pdf, pdf);
  }
  return radiance;
}

}  // namespace relief
