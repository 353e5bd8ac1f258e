// Microfacet-based normal mapping (Schüssler et al. 2017) with known answers: a white facet keeps all
// the energy at every tilt and view angle, where the bare perturbed normal loses it; the closed-form
// part (eval, pdf) is exactly the share of the random walk that scatters once on the perturbed facet;
// without perturbation the model is the plain BSDF.
#include "bsdf.h"
#include "microfacet_normals.h"
#include "sampler.h"
#include "sampling.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

using namespace relief;

namespace {

glm::vec3 tilted(float degrees, float azimuth_degrees = 0) {
  float t = glm::radians(degrees), a = glm::radians(azimuth_degrees);
  return {std::sin(t) * std::cos(a), std::sin(t) * std::sin(a), std::cos(t)};
}

bsdf_params white_lambert() {
  bsdf_params p;
  p.base_color = glm::vec3(1);
  p.lambert_only = true;
  return p;
}

bsdf_params white_plastic(float roughness) {
  bsdf_params p;
  p.base_color = glm::vec3(1);
  p.roughness = roughness;
  return p;
}

struct walk_estimate {
  double albedo = 0;          // E[weight]: what the full model reflects
  double single_albedo = 0;   // E[weight; one scattering on wp], the closed-form part
  double single_fraction = 0; // P(one scattering on wp)
};

walk_estimate walk(const bsdf_params& p, glm::vec3 wp, glm::vec3 wo, int n) {
  random_stream random{12345};
  walk_estimate e;
  for (int i = 0; i < n; ++i) {
    bsdf_sample s = sample_microfacet_normals(p, wp, wo, random);
    if (!(s.pdf > 0)) continue;
    EXPECT_GT(s.wi.z, 0);
    e.albedo += s.weight.y;
    if (std::isfinite(s.pdf)) e.single_albedo += s.weight.y, e.single_fraction += 1;
  }
  e.albedo /= n, e.single_albedo /= n, e.single_fraction /= n;
  return e;
}

// The integrals of f1 cos and p1 over the hemisphere, by a stratified grid in (cos theta, phi).
std::pair<double, double> closed_form_integrals(const bsdf_params& p, glm::vec3 wp, glm::vec3 wo) {
  const int nz = 400, nphi = 800;
  double f_sum = 0, pdf_sum = 0;
  for (int i = 0; i < nz; ++i)
    for (int j = 0; j < nphi; ++j) {
      float z = (i + 0.5f) / nz, phi = 2 * pi * (j + 0.5f) / nphi, r = std::sqrt(1 - z * z);
      glm::vec3 wi(r * std::cos(phi), r * std::sin(phi), z);
      f_sum += eval_microfacet_normals(p, wp, wo, wi).y * z;
      pdf_sum += pdf_microfacet_normals(p, wp, wo, wi);
    }
  double cell = 2 * pi / (double(nz) * nphi);
  return {f_sum * cell, pdf_sum * cell};
}

// What the integrator does with a bare perturbed normal: the BSDF in wp's frame, light from below
// the true surface rejected, and the geometric normal when wp faces away from the viewer.
double plain_albedo(const bsdf_params& p, glm::vec3 wp, glm::vec3 wo) {
  if (glm::dot(wo, wp) <= 0) wp = {0, 0, 1};
  frame f = make_frame(wp);
  const int nz = 400, nphi = 800;
  double sum = 0;
  glm::vec3 wo_p = f.to_local(wo);
  for (int i = 0; i < nz; ++i)
    for (int j = 0; j < nphi; ++j) {
      float z = (i + 0.5f) / nz, phi = 2 * pi * (j + 0.5f) / nphi, r = std::sqrt(1 - z * z);
      glm::vec3 wi(r * std::cos(phi), r * std::sin(phi), z);
      glm::vec3 wi_p = f.to_local(wi);
      if (wi_p.z > 0) sum += eval_bsdf(p, wo_p, wi_p).y * wi_p.z;
    }
  return sum * 2 * pi / (double(nz) * nphi);
}

}  // namespace

TEST(MicrofacetNormals, WhiteFacetKeepsAllTheEnergyWhereThePerturbedNormalLosesIt) {
  std::printf("albedo of a white Lambert surface, microfacet model / bare perturbed normal:\n");
  double worst_plain = 1;
  for (float tilt : {0.0f, 20.0f, 45.0f, 70.0f, 85.0f, 89.5f}) {  // 89.5: modelled as 85
    std::printf("  tilt %2.0f:", tilt);
    for (float view : {0.0f, 50.0f, -50.0f, 80.0f, -80.0f}) {  // negative: the viewer on the side wp leans away from
      glm::vec3 wp = tilted(tilt), wo = tilted(std::abs(view), view < 0 ? 180.0f : 0.0f);
      walk_estimate e = walk(white_lambert(), wp, wo, 40000);
      double plain = plain_albedo(white_lambert(), wp, wo);
      std::printf("  %+3.0f: %.4f / %.3f", view, e.albedo, plain);
      EXPECT_NEAR(e.albedo, 1, 2e-3) << "tilt " << tilt << " view " << view;
      worst_plain = std::min(worst_plain, plain);
    }
    std::printf("\n");
  }
  EXPECT_LT(worst_plain, 0.6);  // what the model fixes: the bare normal loses light below the horizon
}

TEST(MicrofacetNormals, WhitePlasticFacetKeepsTheEnergyTheBsdfKeeps) {
  for (float roughness : {0.2f, 0.6f})
    for (float tilt : {30.0f, 70.0f}) {
      glm::vec3 wp = tilted(tilt), wo = tilted(60, 180);
      walk_estimate e = walk(white_plastic(roughness), wp, wo, 40000);
      EXPECT_NEAR(e.albedo, 1, 0.02) << "roughness " << roughness << " tilt " << tilt;
    }
}

TEST(MicrofacetNormals, ClosedFormIsTheWalksSingleScatteringPart) {
  struct config {
    bsdf_params p;
    float tilt, view, azimuth;
  };
  for (const config& c : {config{white_lambert(), 45, 60, 0}, config{white_lambert(), 70, 40, 180},
                          config{white_plastic(0.4f), 50, 70, 90}, config{white_plastic(0.7f), 30, 20, 180}}) {
    glm::vec3 wp = tilted(c.tilt, 30), wo = tilted(c.view, c.azimuth);
    walk_estimate e = walk(c.p, wp, wo, 200000);
    auto [f_integral, pdf_integral] = closed_form_integrals(c.p, wp, wo);
    std::printf("tilt %.0f view %.0f: single-scattering albedo walk %.4f, closed form %.4f; probability walk %.4f, closed form %.4f\n",
                c.tilt, c.view, e.single_albedo, f_integral, e.single_fraction, pdf_integral);
    EXPECT_NEAR(f_integral, e.single_albedo, 0.01);
    EXPECT_NEAR(pdf_integral, e.single_fraction, 0.01);
    EXPECT_GT(e.single_fraction, 0.3);
  }
}

TEST(MicrofacetNormals, UnperturbedIsThePlainBsdf) {
  bsdf_params p = white_plastic(0.3f);
  p.base_color = {0.7f, 0.5f, 0.2f};
  glm::vec3 wo = tilted(40, 10), wi = tilted(65, 200);
  glm::vec3 f = eval_microfacet_normals(p, {0, 0, 1}, wo, wi), plain = eval_bsdf(p, wo, wi);
  EXPECT_NEAR(f.x, plain.x, 1e-6f);
  EXPECT_NEAR(f.z, plain.z, 1e-6f);
  EXPECT_NEAR(pdf_microfacet_normals(p, {0, 0, 1}, wo, wi), pdf_bsdf(p, wo, wi), 1e-6f);
  // And every sample then scatters once: all of them are covered by MIS.
  random_stream random{7};
  for (int i = 0; i < 1000; ++i) {
    bsdf_sample s = sample_microfacet_normals(p, {0, 0, 1}, wo, random);
    if (s.pdf > 0) {
      EXPECT_TRUE(std::isfinite(s.pdf));
    }
  }
}

TEST(MicrofacetNormals, FacetSelectionAndMasking) {
  glm::vec3 wp = tilted(40);
  EXPECT_NEAR(microfacet_lambda_p(wp, {0, 0, 1}), 1, 1e-6f);   // seen from above, only wp shows
  // From behind, wp and the wall share the view (ap = 0.446, at = 0.420 here); grazing, only the wall.
  EXPECT_NEAR(microfacet_lambda_p(wp, tilted(30, 180)), 0.515, 0.002);
  EXPECT_EQ(microfacet_lambda_p(wp, tilted(70, 180)), 0);
  EXPECT_NEAR(microfacet_escape(wp, tilted(30, 180), true), 1, 1e-6f);  // away from the wall: always out
  EXPECT_LT(microfacet_escape(wp, tilted(60, 0), true), 1);              // towards it: sometimes caught
  EXPECT_EQ(microfacet_escape(wp, tilted(91, 0), true), 0);              // below the surface: never out
}
