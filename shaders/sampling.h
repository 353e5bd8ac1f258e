// Warps from the unit square to directions, and orthonormal frames. Small inline functions shared by
// the BSDFs and the light samplers.
#pragma once

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace relief {

constexpr float pi = 3.14159265358979323846f;
constexpr float inv_pi = 1 / pi;

// `v` at unit length, or `fallback` where it has none (zero or not finite). A vector whose squared
// length leaves a float's range is scaled by its largest component first: a triangle's normal is the
// cross product of its edges, 1e22 in a scene 1e11 across, whose square overflowed and whose normal
// came out (0, 0, 0), shading the surface black.
inline glm::vec3 unit_or(glm::vec3 v, glm::vec3 fallback) {
  const float length = glm::length(v);
  if (length > 0 && std::isfinite(length) && length >= 1e-18f) return v / length;
  const float largest = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
  if (!(largest > 0) || !std::isfinite(largest)) return fallback;
  v /= largest;
  return v / glm::length(v);
}

// An orthonormal frame around `n` (Duff et al., "Building an Orthonormal Basis, Revisited", 2017).
struct frame {
  glm::vec3 t, b, n;
  glm::vec3 to_local(glm::vec3 w) const { return {glm::dot(w, t), glm::dot(w, b), glm::dot(w, n)}; }
  glm::vec3 to_world(glm::vec3 w) const { return t * w.x + b * w.y + n * w.z; }
};

inline frame make_frame(glm::vec3 n) {
  float sign = std::copysign(1.0f, n.z);
  float a = -1.0f / (sign + n.z);
  float b = n.x * n.y * a;
  return {{1 + sign * n.x * n.x * a, sign * b, -sign * n.x}, {b, sign + n.y * n.y * a, -n.y}, n};
}

inline glm::vec3 sample_cosine_hemisphere(glm::vec2 u) {
  // Concentric disk mapping (Shirley-Chiu), then project up.
  glm::vec2 d = 2.0f * u - 1.0f;
  float r, phi;
  if (d.x == 0 && d.y == 0) return {0, 0, 1};
  if (std::abs(d.x) > std::abs(d.y)) r = d.x, phi = (pi / 4) * (d.y / d.x);
  else r = d.y, phi = (pi / 2) - (pi / 4) * (d.x / d.y);
  float x = r * std::cos(phi), y = r * std::sin(phi);
  return {x, y, std::sqrt(std::fmax(0.0f, 1 - x * x - y * y))};
}
inline float cosine_hemisphere_pdf(float cos_theta) { return cos_theta > 0 ? cos_theta * inv_pi : 0; }

inline glm::vec3 sample_uniform_cone(glm::vec2 u, float cos_max) {
  float cos_theta = 1 - u.x * (1 - cos_max);
  float sin_theta = std::sqrt(std::fmax(0.0f, 1 - cos_theta * cos_theta));
  float phi = 2 * pi * u.y;
  return {sin_theta * std::cos(phi), sin_theta * std::sin(phi), cos_theta};
}
inline float uniform_cone_pdf(float cos_max) { return 1 / (2 * pi * (1 - cos_max)); }
// The same from sin^2 of the cone's half-angle: exact for tiny cones, where 1 - cos rounds to 0.
inline float uniform_cone_pdf_sin2(float sin2_max) {
  float one_minus_cos = sin2_max / (1 + std::sqrt(std::fmax(0.0f, 1 - sin2_max)));
  return 1 / (2 * pi * one_minus_cos);
}

// A stream of uniform numbers for samplers that need an unbounded count (random walks), seeded from
// the path tracer's deterministic sampler so images stay independent of threads.
struct random_stream {
  uint64_t state;
  float next() {
    uint64_t z = (state += 0x9e3779b97f4a7c15ULL);  // SplitMix64
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return float((z ^ (z >> 31)) >> 40) * 0x1p-24f;
  }
};

inline float luminance(glm::vec3 c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; }

// Power heuristic with beta = 2 (Veach 1997).
// Written as a ratio so that huge pdfs (tiny lights) do not overflow to inf / inf.
inline float power_heuristic(float pdf_a, float pdf_b) {
  if (!(pdf_a > 0)) return 0;
  if (!(pdf_b > 0)) return 1;
  float r = pdf_b / pdf_a;
  return 1 / (1 + r * r);
}

}  // namespace relief
