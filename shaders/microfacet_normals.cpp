#include "microfacet_normals.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace relief {

namespace {

// A walk longer than this is counted as absorbed. Steep facets make deep grooves (the wall is tan(theta_p)
// times the facet's width): at 85 degrees 64 events lost 5% of a white facet's energy and 256 still lost
// one walk in a million (a visible dropout where the image is otherwise noise-free); 4096 lost none of
// 2 million random walks. Long walks are rare, so the cap costs nothing on average.
constexpr int max_events = 4096;

struct microsurface {
  glm::vec3 wp = {0, 0, 1}, wt = {0, 0, 0};
  float cos_p = 1, sin_p = 0;
  frame facet = make_frame({0, 0, 1});
};

// The steepest facet modelled: beyond it the grooves are so deep that walks outgrow max_events.
const float min_cos_p = std::cos(85.0f * 3.14159265f / 180);

microsurface make_microsurface(glm::vec3 wp) {
  microsurface m;
  float xy = std::sqrt(wp.x * wp.x + wp.y * wp.y);
  if (!(wp.z > 0) || xy < 1e-6f) return m;  // unperturbed: the plain BSDF (G1 = 1, lambda_p = 1)
  wp = glm::normalize(wp);
  if (wp.z < min_cos_p) {  // steeper than 85 degrees: tilted back to 85, in the same azimuth
    float sin_p = std::sqrt(1 - min_cos_p * min_cos_p);
    wp = glm::vec3(wp.x / xy * sin_p, wp.y / xy * sin_p, min_cos_p);
  }
  m.wp = glm::normalize(wp);
  m.cos_p = m.wp.z;
  m.sin_p = std::sqrt(std::max(0.0f, 1 - m.cos_p * m.cos_p));
  m.wt = glm::vec3(-wp.x / xy, -wp.y / xy, 0);
  m.facet = make_frame(m.wp);
  return m;
}

float area_p(const microsurface& m, glm::vec3 w) { return std::max(0.0f, glm::dot(w, m.wp)) / m.cos_p; }
float area_t(const microsurface& m, glm::vec3 w) { return std::max(0.0f, glm::dot(w, m.wt)) * m.sin_p / m.cos_p; }

float lambda_p(const microsurface& m, glm::vec3 w) {
  float a = area_p(m, w), sum = a + area_t(m, w);
  return sum > 0 ? a / sum : 0;
}

// G1: the chance that a ray leaving facet `normal` in direction w escapes the microsurface.
float escape(const microsurface& m, glm::vec3 w, glm::vec3 normal) {
  if (glm::dot(w, normal) <= 0 || w.z <= 0) return 0;
  float sum = area_p(m, w) + area_t(m, w);
  return sum > 0 ? std::min(1.0f, w.z / sum) : 0;
}

// M, the reflection of a direction across the tangent facet's plane: a ray that arrives at wt from
// direction w (pointing back along the ray) leaves it in direction -M(w). M is its own inverse and
// keeps solid angle, so densities carry over unchanged.
glm::vec3 mirror_t(const microsurface& m, glm::vec3 w) { return w - 2 * glm::dot(w, m.wt) * m.wt; }

struct facet_scattering {
  glm::vec3 value{0};  // f * <out, wp>: the density of the energy wp's BSDF sends from `from` to `out`
  float pdf = 0;       // the density with which the BSDF's sampler picks `out`
};

facet_scattering scatter_on_p(const bsdf_params& p, const microsurface& m, glm::vec3 from, glm::vec3 out) {
  glm::vec3 a = m.facet.to_local(from), b = m.facet.to_local(out);
  if (a.z <= 0 || b.z <= 0) return {};
  return {eval_bsdf(p, a, b) * b.z, pdf_bsdf(p, a, b)};
}

// The four walks from wo to wi with one scattering on wp: [wt] wp [wt]. Returns f1 * wi.z and p1.
facet_scattering single_scattering(const bsdf_params& p, const microsurface& m, glm::vec3 wo, glm::vec3 wi) {
  facet_scattering total;
  if (wo.z <= 0 || wi.z <= 0) return total;
  auto add = [&](float probability, const facet_scattering& s) {
    if (probability <= 0) return;
    total.value += probability * s.value;
    total.pdf += probability * s.pdf;
  };
  float first_p = lambda_p(m, wo);
  glm::vec3 wi_mirrored = mirror_t(m, wi);  // the direction wp must send the ray for wt to turn it into wi
  float through_t = escape(m, wi, m.wt) * (1 - escape(m, wi_mirrored, m.wp));
  if (first_p > 0) {
    add(first_p * escape(m, wi, m.wp), scatter_on_p(p, m, wo, wi));
    add(first_p * through_t, scatter_on_p(p, m, wo, wi_mirrored));
  }
  if (first_p < 1) {
    glm::vec3 wo_mirrored = mirror_t(m, wo);  // where the ray seems to come from after the mirror
    float reach_p = (1 - first_p) * (1 - escape(m, -wo_mirrored, m.wt));
    add(reach_p * escape(m, wi, m.wp), scatter_on_p(p, m, wo_mirrored, wi));
    add(reach_p * through_t, scatter_on_p(p, m, wo_mirrored, wi_mirrored));
  }
  return total;
}

}  // namespace

glm::vec3 eval_microfacet_normals(const bsdf_params& p, glm::vec3 wp, glm::vec3 wo, glm::vec3 wi) {
  if (wi.z <= 0) return glm::vec3(0);
  return single_scattering(p, make_microsurface(wp), wo, wi).value / wi.z;
}

float pdf_microfacet_normals(const bsdf_params& p, glm::vec3 wp, glm::vec3 wo, glm::vec3 wi) {
  return single_scattering(p, make_microsurface(wp), wo, wi).pdf;
}

bsdf_sample sample_microfacet_normals(const bsdf_params& p, glm::vec3 wp, glm::vec3 wo, random_stream& random) {
  bsdf_sample result;
  if (wo.z <= 0) return result;
  microsurface m = make_microsurface(wp);
  bool on_p = random.next() < lambda_p(m, wo);
  glm::vec3 from = wo, weight(1);
  int scatterings = 0;
  float spread = 0;
  for (int event = 0; event < max_events; ++event) {
    glm::vec3 out;
    if (on_p) {
      float u_lobe = random.next();
      glm::vec2 u(random.next(), random.next());
      bsdf_sample s = sample_bsdf(p, m.facet.to_local(from), u_lobe, u);
      if (!(s.pdf > 0) || s.wi.z <= 0) return bsdf_sample{};  // absorbed (or refracted: not modelled)
      weight *= s.weight;
      out = m.facet.to_world(s.wi);
      spread = std::max(spread, s.spread);
      ++scatterings;
    } else {
      out = -mirror_t(m, from);
    }
    if (random.next() < escape(m, out, on_p ? m.wp : m.wt)) {
      result.wi = out;
      result.spread = spread;
      if (scatterings == 1) {
        // The closed-form part: weight by its marginal density, so MIS with light sampling holds.
        facet_scattering f1 = single_scattering(p, m, wo, out);
        if (!(f1.pdf > 0)) return bsdf_sample{};
        result.weight = f1.value / f1.pdf;
        result.pdf = f1.pdf;
      } else {
        result.weight = weight;
        result.pdf = std::numeric_limits<float>::infinity();
      }
      return result;
    }
    from = -out;
    on_p = !on_p;
  }
  return bsdf_sample{};
}

float microfacet_lambda_p(glm::vec3 wp, glm::vec3 wo) { return lambda_p(make_microsurface(wp), wo); }

float microfacet_escape(glm::vec3 wp, glm::vec3 w, bool facet_is_wp) {
  microsurface m = make_microsurface(wp);
  return escape(m, w, facet_is_wp ? m.wp : m.wt);
}

}  // namespace relief
