// Tangent generation after MikkTSpace (Mikkelsen, "Simulation of Wrinkled Surfaces Revisited", 2008;
// mikktspace.c as used by Blender and the glTF tools), reduced to one tangent per vertex.
#include "tangents.h"

#include "sampling.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace relief {

namespace {

// UV Jacobians whose determinant is this small relative to its terms are treated as degenerate: the
// UVs are collinear (or coincide) up to float rounding, and dPdu would point anywhere.
constexpr double degenerate_uv_ratio = 1e-6;

// Per-vertex accumulators, one per handedness sign (index 0: w = +1, index 1: w = -1).
struct tangent_sums {
  glm::dvec3 sum[2] = {glm::dvec3(0), glm::dvec3(0)};
  double weight[2] = {0, 0};
};

// `v` without its component along the unit vector `n`, normalised; zero if nothing is left.
glm::dvec3 project_normalize(glm::dvec3 v, glm::dvec3 n) {
  glm::dvec3 p = v - n * glm::dot(n, v);
  double len = glm::length(p);
  return len > 1e-12 * glm::length(v) && len > 0 ? p / len : glm::dvec3(0);
}

// The vertex normal as a unit vector, or zero if it cannot be normalised.
glm::dvec3 unit_normal(glm::vec3 n) {
  glm::dvec3 d(n);
  double len = glm::length(d);
  return len > 0 && std::isfinite(len) ? d / len : glm::dvec3(0);
}

// Some unit vector orthogonal to the unit vector `n` (+x when n is unusable).
glm::vec3 any_tangent(glm::vec3 n) {
  if (!(glm::dot(n, n) > 0.5f)) return {1, 0, 0};
  return glm::normalize(make_frame(n).t);
}

}  // namespace

std::vector<glm::vec4> generate_tangents(const std::vector<glm::vec3>& positions, const std::vector<glm::vec3>& normals,
                                         const std::vector<glm::vec2>& uvs, const std::vector<glm::uvec3>& triangles) {
  const size_t n_vertices = positions.size();
  if (normals.size() != n_vertices || uvs.size() != n_vertices)
    throw std::invalid_argument("generate_tangents: " + std::to_string(n_vertices) + " positions but " +
                                std::to_string(normals.size()) + " normals and " + std::to_string(uvs.size()) + " uvs");
  std::vector<tangent_sums> sums(n_vertices);

  for (size_t f = 0; f < triangles.size(); ++f) {
    const glm::uvec3 tri = triangles[f];
    for (int k = 0; k < 3; ++k)
      if (tri[k] >= n_vertices)
        throw std::out_of_range("generate_tangents: triangle " + std::to_string(f) + " has vertex index " +
                                std::to_string(tri[k]) + " of " + std::to_string(n_vertices));

    // Solve dP = dPdu du + dPdv dv on the triangle's edges (in double, so the result does not depend on
    // which corner the edges start from beyond ~1e-12).
    const glm::dvec3 p0(positions[tri[0]]), p1(positions[tri[1]]), p2(positions[tri[2]]);
    const glm::dvec2 t0(uvs[tri[0]]), t1(uvs[tri[1]]), t2(uvs[tri[2]]);
    const glm::dvec3 e1 = p1 - p0, e2 = p2 - p0;
    const glm::dvec2 d1 = t1 - t0, d2 = t2 - t0;
    const double a = d1.x * d2.y, b = d2.x * d1.y, det = a - b;
    if (!(std::abs(det) > degenerate_uv_ratio * (std::abs(a) + std::abs(b)))) continue;  // also catches NaN
    const glm::dvec3 dpdu = (d2.y * e1 - d1.y * e2) / det;
    const glm::dvec3 dpdv = (d1.x * e2 - d2.x * e1) / det;
    if (!std::isfinite(glm::dot(dpdu, dpdu)) || !std::isfinite(glm::dot(dpdv, dpdv))) continue;

    for (int k = 0; k < 3; ++k) {
      const unsigned v = tri[k];
      const glm::dvec3 n = unit_normal(normals[v]);
      if (n == glm::dvec3(0)) continue;
      // MikkTSpace: the triangle's tangent is projected into the vertex's tangent plane and normalised,
      // then weighted by the corner angle measured between the edges projected into the same plane.
      const glm::dvec3 t = project_normalize(dpdu, n);
      if (t == glm::dvec3(0)) continue;  // zero-area triangle, or dPdu along the normal
      const glm::dvec3 p(positions[v]);
      const glm::dvec3 to_next = project_normalize(glm::dvec3(positions[tri[(k + 1) % 3]]) - p, n);
      const glm::dvec3 to_prev = project_normalize(glm::dvec3(positions[tri[(k + 2) % 3]]) - p, n);
      if (to_next == glm::dvec3(0) || to_prev == glm::dvec3(0)) continue;
      const double angle = std::acos(glm::clamp(glm::dot(to_next, to_prev), -1.0, 1.0));
      // Handedness relative to this vertex normal: is (n, dPdu, dPdv) right-handed? Equivalent to
      // MikkTSpace's sign of the UV area for consistently wound meshes, and independent of winding.
      const int side = glm::dot(glm::cross(n, dpdu), dpdv) >= 0 ? 0 : 1;
      sums[v].sum[side] += angle * t;
      sums[v].weight[side] += angle;
    }
  }

  // A vertex shared by mirrored and non-mirrored triangles (UVs not split at a mirror seam) would need
  // two tangent spaces; MikkTSpace emits one per face corner and so splits it. With one tangent per
  // vertex we keep the two handedness groups apart and take the one with the larger total corner angle
  // (ties go to w = +1): averaging across the groups would tilt or cancel the tangent and leave w
  // meaningless, whereas this way the dominant side is exact and only the other side is wrong.
  std::vector<glm::vec4> tangents(n_vertices);
  for (size_t v = 0; v < n_vertices; ++v) {
    const glm::dvec3 n = unit_normal(normals[v]);
    const tangent_sums& s = sums[v];
    const int first = s.weight[1] > s.weight[0] ? 1 : 0;
    glm::vec4 result(0);
    for (int side : {first, 1 - first}) {
      if (!(s.weight[side] > 0)) continue;
      glm::dvec3 t = n == glm::dvec3(0) ? s.sum[side] : s.sum[side] - n * glm::dot(n, s.sum[side]);
      const double len = glm::length(t);
      if (!(len > 1e-12 * s.weight[side])) continue;  // the contributions cancel out
      result = glm::vec4(glm::vec3(t / len), side == 0 ? 1.0f : -1.0f);
      break;
    }
    if (result.w == 0) result = glm::vec4(any_tangent(glm::vec3(n)), 1.0f);
    tangents[v] = result;
  }
  return tangents;
}

tangent_frame make_tangent_frame(glm::vec3 interpolated_normal, glm::vec4 interpolated_tangent) {
  // MikkTSpace's decoder uses the unnormalised interpolants directly; we orthonormalise so the frame
  // can serve as a shading frame too. Within a triangle whose vertex tangents are orthogonal to their
  // normals the two differ by the interpolants' small deviation from unit length and orthogonality.
  const float n_len = glm::length(interpolated_normal);
  const glm::vec3 n = n_len > 0 && std::isfinite(n_len) ? interpolated_normal / n_len : glm::vec3(0, 0, 1);
  const glm::vec3 tangent(interpolated_tangent);
  glm::vec3 t = tangent - n * glm::dot(n, tangent);
  const float t_len = glm::length(t);
  t = t_len > 1e-6f * glm::length(tangent) && std::isfinite(t_len) ? t / t_len : any_tangent(n);
  const float sign = interpolated_tangent.w < 0 ? -1.0f : 1.0f;
  return {t, sign * glm::cross(n, t), n};
}

tangent_frame texture_tangent_frame(const tangent_frame& frame, glm::vec3 dp_du, glm::vec3 dp_dv, glm::mat2 st_from_uv) {
  const glm::mat2& m = st_from_uv;
  if (m[1][0] == 0 && m[0][1] == 0 && m[0][0] > 0 && m[1][1] > 0) return frame;  // directions unchanged
  const float det = m[0][0] * m[1][1] - m[1][0] * m[0][1];
  if (!(std::abs(det) > 0) || !std::isfinite(det)) return frame;
  const glm::vec3 n = frame.n;
  const float w = glm::dot(glm::cross(n, frame.t), frame.b) >= 0 ? 1.0f : -1.0f;
  // The metric [dP/du dP/dv] in the frame's (t, b) coordinates, dP/du along t: its QR decomposition.
  glm::mat2 a(1.0f);
  const glm::vec3 du = dp_du - n * glm::dot(n, dp_du), dv = dp_dv - n * glm::dot(n, dp_dv);
  const float du_length = glm::length(du), dv_length = glm::length(dv);
  if (du_length > 0 && dv_length > 0 && std::isfinite(du_length * dv_length)) {
    const glm::vec3 e1 = du / du_length, e2 = w * glm::cross(n, e1);
    const float along = glm::dot(dv, e1), across = glm::dot(dv, e2);
    if (across > 1e-6f * dv_length) a = glm::mat2(du_length, 0, along, across);  // else mixed handedness: none
  }
  // In (t, b) coordinates: dP/ds and dP/dt, the columns of A M^-1.
  const glm::mat2 g = a * glm::inverse(m);
  const glm::vec3 ds = g[0][0] * frame.t + g[0][1] * frame.b;
  const float ds_length = glm::length(ds);
  if (!(ds_length > 0) || !std::isfinite(ds_length)) return frame;
  const glm::vec3 t = ds / ds_length;
  const float sign = det < 0 ? -w : w;
  return {t, sign * glm::cross(n, t), n};
}

glm::vec3 apply_normal_map(const tangent_frame& frame, glm::vec3 texel, float strength, bool green_down) {
  glm::vec3 c = 2.0f * texel - 1.0f;  // tangent space: +x along t, +y along b, +z along n
  if (green_down) c.y = -c.y;
  // (s x, s y, z) points as (x, y, z / s) does for s > 0 (and as (-x, -y, z / |s|) for s < 0): past a
  // strength of 1, z is scaled down instead, and glTF's 1e30 (any float is legal) does not overflow
  // to the unmapped normal.
  if (std::abs(strength) > 1) {
    const float sign = strength < 0 ? -1.0f : 1.0f;
    c = {sign * c.x, sign * c.y, c.z / std::abs(strength)};
  } else {
    c.x *= strength;
    c.y *= strength;
  }
  const glm::vec3 n = c.x * frame.t + c.y * frame.b + c.z * frame.n;
  const float len = glm::length(n);
  return len > 0 && std::isfinite(len) ? n / len : frame.n;
}

bool uv_derivatives(glm::vec3 dpdu, glm::vec3 dpdv, glm::vec2 duv_du, glm::vec2 duv_dv, glm::vec3& dp_ds, glm::vec3& dp_dt) {
  float det = duv_du.x * duv_dv.y - duv_dv.x * duv_du.y;
  if (!(std::abs(det) > 1e-20f)) return false;
  dp_ds = (dpdu * duv_dv.y - dpdv * duv_du.y) / det;
  dp_dt = (dpdv * duv_du.x - dpdu * duv_dv.x) / det;
  return true;
}

glm::vec4 uv_aligned_tangent(glm::vec3 n, glm::vec3 dpdu, glm::vec3 dpdv, glm::vec2 duv_du, glm::vec2 duv_dv) {
  glm::vec3 dp_ds, dp_dt;
  if (!uv_derivatives(dpdu, dpdv, duv_du, duv_dv, dp_ds, dp_dt)) return glm::vec4(0);
  glm::vec3 t = dp_ds - n * glm::dot(n, dp_ds);
  if (!(glm::length(t) > 0)) return glm::vec4(0);
  t = glm::normalize(t);
  return glm::vec4(t, glm::dot(glm::cross(n, t), dp_dt) >= 0 ? 1.0f : -1.0f);
}

}  // namespace relief
