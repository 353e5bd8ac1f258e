// BSDF energy and sampling: white Lambert, white plastic, white metal and white glass reflect (and
// transmit) everything in a furnace at every roughness; nothing returns more than it receives; the
// sampling routine's weights and pdfs agree with eval/pdf, and the pdf integrates to 1; reflection is
// reciprocal and transmission obeys the radiance form of reciprocity; total internal reflection; ior.
#include "bsdf.h"
#include "sampler.h"
#include "sampling.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

using namespace relief;

namespace {

// Directions in the xz plane; a negative cosine is inside the solid.
glm::vec3 direction_at(float cos_theta) { return {std::sqrt(1 - cos_theta * cos_theta), 0, cos_theta}; }

glm::vec3 random_direction(pixel_sampler& rng) {
  glm::vec2 u = rng.next_2d();
  float z = 1 - 2 * u.x, r = std::sqrt(std::max(0.0f, 1 - z * z)), phi = 2 * pi * u.y;
  return {r * std::cos(phi), r * std::sin(phi), z};
}

bsdf_params white(float roughness, float metallic = 0, float transmission = 0) {
  bsdf_params p;
  p.base_color = glm::vec3(1);
  p.roughness = roughness;
  p.metallic = metallic;
  p.transmission = transmission;
  return p;
}

// Directional albedo by importance sampling: E[f |cos| / pdf], in radiance units.
glm::vec3 sampled_albedo(const bsdf_params& p, glm::vec3 wo, int n) {
  pixel_sampler rng(11, 1, 2, 3);
  glm::dvec3 sum(0);
  for (int i = 0; i < n; ++i) {
    float u_lobe = rng.next_1d();
    bsdf_sample s = sample_bsdf(p, wo, u_lobe, rng.next_2d());
    if (s.pdf > 0) sum += glm::dvec3(s.weight);
  }
  return glm::vec3(sum / double(n));
}

// The energy that leaves, as flux: radiance refracted into a medium of relative index eta is scaled
// by 1 / eta^2 (the BSDF's radiance convention), so that factor is taken out again.
glm::vec3 sampled_energy(const bsdf_params& p, glm::vec3 wo, int n) {
  pixel_sampler rng(11, 1, 2, 3);
  glm::dvec3 sum(0);
  for (int i = 0; i < n; ++i) {
    float u_lobe = rng.next_1d();
    bsdf_sample s = sample_bsdf(p, wo, u_lobe, rng.next_2d());
    if (s.pdf > 0) sum += glm::dvec3(s.weight * (s.eta * s.eta));
  }
  return glm::vec3(sum / double(n));
}

// The same integral by uniform hemisphere sampling: independent of the BSDF's own sampler.
glm::vec3 uniform_albedo(const bsdf_params& p, glm::vec3 wo, int n) {
  pixel_sampler rng(5, 6, 7, 8);
  glm::dvec3 sum(0);
  for (int i = 0; i < n; ++i) {
    glm::vec2 u = rng.next_2d();
    float z = u.x, r = std::sqrt(std::max(0.0f, 1 - z * z)), phi = 2 * pi * u.y;
    glm::vec3 wi(r * std::cos(phi), r * std::sin(phi), z);
    sum += glm::dvec3(eval_bsdf(p, wo, wi) * wi.z * (2 * pi));
  }
  return glm::vec3(sum / double(n));
}

// And over the whole sphere, for transmission, by a stratified grid in (cos theta, phi).
glm::vec3 sphere_grid_albedo(const bsdf_params& p, glm::vec3 wo, int nz, int nphi) {
  glm::dvec3 sum(0);
  for (int i = 0; i < nz; ++i)
    for (int j = 0; j < nphi; ++j) {
      float z = -1 + 2 * (i + 0.5f) / nz, phi = 2 * pi * (j + 0.5f) / nphi, r = std::sqrt(1 - z * z);
      glm::vec3 wi(r * std::cos(phi), r * std::sin(phi), z);
      sum += glm::dvec3(eval_bsdf(p, wo, wi) * std::abs(z));
    }
  return glm::vec3(sum * (4 * pi / (double(nz) * nphi)));
}

const float furnace_roughness[] = {0.1f, 0.3f, 0.6f, 1.0f};
const float furnace_cosines[] = {1.0f, 0.5f, 0.2f};

TEST(Bsdf, LambertWhiteFurnaceIsOne) {
  bsdf_params p;
  p.base_color = glm::vec3(1);
  p.lambert_only = true;
  for (float c : {1.0f, 0.5f, 0.2f, 0.1f}) {
    glm::vec3 a = sampled_albedo(p, direction_at(c), 20000);
    EXPECT_NEAR(a.x, 1, 1e-4) << "cosine sampling of Lambert has zero variance";
    EXPECT_NEAR(uniform_albedo(p, direction_at(c), 200000).x, 1, 0.01);
  }
}

TEST(Bsdf, WhitePlasticAndMetalFurnaceIsOne) {
  // The compensation lobe restores what single-scattering GGX loses (Kulla & Conty 2017), and the
  // diffuse base gets what the specular layer does not reflect.
  for (float metallic : {0.0f, 1.0f}) {
    std::printf("  white %s, sampled albedo at cos", metallic > 0 ? "metal  " : "plastic");
    for (float c : furnace_cosines) std::printf(" %.1f", c);
    std::printf(":");
    for (float roughness : furnace_roughness) {
      std::printf("  r%.1f", roughness);
      for (float c : furnace_cosines) {
        float a = sampled_albedo(white(roughness, metallic), direction_at(c), 20000).x;
        std::printf(" %.4f", a);
        EXPECT_NEAR(a, 1, 0.01) << "metallic " << metallic << " roughness " << roughness << " cos " << c;
      }
    }
    std::printf("\n");
  }
}

TEST(Bsdf, WhiteGlassConservesEnergy) {
  // Reflection plus transmission, as flux, from outside (cos > 0) and from inside (cos < 0). The
  // single-scattering lobes are divided by the tabulated E_glass(wo) (Turquin 2019).
  for (float roughness : {0.0f, 0.1f, 0.3f, 0.6f, 1.0f}) {
    std::printf("  white glass r%.1f, energy at cos 1 0.5 0.2 -1 -0.5 -0.2:", roughness);
    for (float c : {1.0f, 0.5f, 0.2f, -1.0f, -0.5f, -0.2f}) {
      float e = sampled_energy(white(roughness, 0, 1), direction_at(c), 20000).x;
      std::printf(" %.4f", e);
      EXPECT_NEAR(e, 1, roughness <= 0.1f ? 0.005f : 0.02f) << "roughness " << roughness << " cos " << c;
    }
    std::printf("\n");
  }
}

TEST(Bsdf, NothingReturnsMoreThanItReceives) {
  struct material {
    float metallic, transmission;
    glm::vec3 color;
  };
  const material materials[] = {{0, 0, glm::vec3(1)},           {1, 0, glm::vec3(1)},
                                {0.5f, 0.5f, glm::vec3(1)},     {0, 1, glm::vec3(1)},
                                {0, 0.5f, {0.9f, 0.4f, 0.1f}}, {1, 0, {0.95f, 0.6f, 0.3f}}};
  for (const material& m : materials)
    for (float roughness : {0.05f, 0.2f, 0.5f, 0.8f, 1.0f})
      for (float c : {1.0f, 0.7f, 0.3f, 0.05f, -1.0f, -0.6f, -0.2f}) {
        bsdf_params p = white(roughness, m.metallic, m.transmission);
        p.base_color = m.color;
        if (c < 0 && !bsdf_transmits(p)) continue;
        glm::vec3 e = sampled_energy(p, direction_at(c), 20000);
        for (int k = 0; k < 3; ++k)
          EXPECT_LE(e[k], 1.015f) << "metallic " << m.metallic << " transmission " << m.transmission
                                  << " roughness " << roughness << " cos " << c;
        // White loses nothing, from inside too: the opaque part of a partly transmitting mix reflects
        // back into the solid (it absorbed half the light at metallic 0.5, transmission 0.5).
        if (m.color == glm::vec3(1)) {
          EXPECT_GT(e.x, 0.97f) << "metallic " << m.metallic << " roughness " << roughness << " cos " << c;
        }
      }
}

TEST(Bsdf, SamplingAgreesWithEvaluation) {
  // The importance-sampled and the uniformly sampled albedo estimate the same integral.
  for (float metallic : {0.0f, 0.5f, 1.0f}) {
    for (float roughness : {0.3f, 0.6f, 1.0f}) {
      bsdf_params p;
      p.base_color = {0.9f, 0.5f, 0.2f};
      p.metallic = metallic;
      p.roughness = roughness;
      glm::vec3 wo = direction_at(0.6f);
      glm::vec3 a = sampled_albedo(p, wo, 100000);
      glm::vec3 b = uniform_albedo(p, wo, 400000);
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(a[k], b[k], 0.02f * std::max(b[k], 0.1f)) << "metallic " << metallic << " roughness " << roughness;
    }
  }
}

TEST(Bsdf, TransmissionSamplingAgreesWithEvaluation) {
  // Over the whole sphere, from outside and from inside, for glass and for a partly transmitting mix.
  for (float transmission : {1.0f, 0.6f})
    for (float roughness : {0.5f, 1.0f})
      for (float c : {0.6f, -0.8f, -0.5f}) {
        bsdf_params p;
        p.base_color = {0.9f, 0.5f, 0.2f};
        p.metallic = transmission < 1 ? 0.3f : 0;
        p.transmission = transmission;
        p.roughness = roughness;
        glm::vec3 wo = direction_at(c);
        glm::vec3 a = sampled_albedo(p, wo, 100000);
        glm::vec3 b = sphere_grid_albedo(p, wo, 600, 600);
        for (int k = 0; k < 3; ++k)
          EXPECT_NEAR(a[k], b[k], 0.01f * std::max(b[k], 0.1f))
              << "transmission " << transmission << " roughness " << roughness << " cos " << c;
      }
}

TEST(Bsdf, SampleWeightMatchesEvalOverPdf) {
  bsdf_params opaque;
  opaque.base_color = {0.7f, 0.6f, 0.5f};
  opaque.metallic = 0.3f;
  opaque.roughness = 0.4f;
  bsdf_params glass = opaque;
  glass.transmission = 0.8f;
  glass.ior = 1.7f;
  pixel_sampler rng(1, 2, 3, 4);
  for (const bsdf_params& p : {opaque, glass})
    for (glm::vec3 wo : {glm::vec3(0.3f, -0.2f, 0.8f), glm::vec3(-0.5f, 0.1f, -0.6f)}) {
      wo = glm::normalize(wo);
      if (wo.z < 0 && !bsdf_transmits(p)) continue;
      for (int i = 0; i < 1000; ++i) {
        float u_lobe = rng.next_1d();
        bsdf_sample s = sample_bsdf(p, wo, u_lobe, rng.next_2d());
        if (!(s.pdf > 0)) continue;
        EXPECT_NEAR(s.pdf, pdf_bsdf(p, wo, s.wi), 1e-4f * s.pdf);
        glm::vec3 expected = eval_bsdf(p, wo, s.wi) * std::abs(s.wi.z) / s.pdf;
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(s.weight[k], expected[k], 1e-4f * std::max(1.0f, expected[k]));
        EXPECT_TRUE(s.spread == 1.0f || s.spread == ggx_alpha(p.roughness)) << s.spread;
        bool transmitted = s.wi.z * wo.z < 0;
        EXPECT_EQ(s.eta, transmitted ? (wo.z > 0 ? p.ior : 1 / p.ior) : 1.0f);
      }
    }
}

// The pdf summed over a fine stratified grid in (cos theta, phi) on one hemisphere.
double pdf_over_hemisphere(const bsdf_params& p, glm::vec3 wo, float side, int nz, int nphi) {
  double sum = 0;
  for (int i = 0; i < nz; ++i)
    for (int j = 0; j < nphi; ++j) {
      float z = (i + 0.5f) / nz, phi = 2 * pi * (j + 0.5f) / nphi, r = std::sqrt(1 - z * z);
      sum += pdf_bsdf(p, wo, {r * std::cos(phi), r * std::sin(phi), side * z});
    }
  return sum * 2 * pi / (double(nz) * nphi);
}

// Samples that go below the surface (reflections) or above it (refractions) are discarded by the
// sampler, so the pdf integrates to 1 minus the fraction of failed samples.
double sample_success(const bsdf_params& p, glm::vec3 wo, int n) {
  pixel_sampler rng(4, 4, 4, 4);
  int failed = 0;
  for (int i = 0; i < n; ++i) {
    float u_lobe = rng.next_1d();
    if (!(sample_bsdf(p, wo, u_lobe, rng.next_2d()).pdf > 0)) ++failed;
  }
  return 1.0 - double(failed) / n;
}

TEST(Bsdf, PdfIntegratesToOne) {
  // A fine stratified grid over the hemisphere: narrow lobes need no luck.
  for (float roughness : {0.2f, 0.5f, 1.0f}) {
    bsdf_params p;
    p.metallic = 0.5f;
    p.roughness = roughness;
    glm::vec3 wo = direction_at(0.5f);
    EXPECT_NEAR(pdf_over_hemisphere(p, wo, 1, 2000, 2000), sample_success(p, wo, 400000), 0.005) << "roughness " << roughness;
  }
  // With transmission, over the sphere, from both sides.
  for (float roughness : {0.3f, 1.0f})
    for (float c : {0.5f, -0.5f, -0.9f}) {
      bsdf_params p;
      p.transmission = 0.7f;
      p.roughness = roughness;
      glm::vec3 wo = direction_at(c);
      double sum = pdf_over_hemisphere(p, wo, 1, 600, 600) + pdf_over_hemisphere(p, wo, -1, 600, 600);
      EXPECT_NEAR(sum, sample_success(p, wo, 100000), 0.005) << "roughness " << roughness << " cos " << c;
    }
}

TEST(Bsdf, ReflectionIsReciprocal) {
  pixel_sampler rng(3, 3, 3, 3);
  for (float metallic : {0.0f, 0.4f, 1.0f})
    for (float roughness : {0.1f, 0.5f, 1.0f}) {
      bsdf_params p;
      p.base_color = {0.8f, 0.5f, 0.3f};
      p.metallic = metallic;
      p.roughness = roughness;
      p.ior = 1.6f;
      for (int i = 0; i < 200; ++i) {
        glm::vec3 a = random_direction(rng), b = random_direction(rng);
        a.z = std::abs(a.z), b.z = std::abs(b.z);
        glm::vec3 fab = eval_bsdf(p, a, b), fba = eval_bsdf(p, b, a);
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(fab[k], fba[k], 2e-4f * std::max(fab[k], 1.0f));
      }
    }
}

TEST(Bsdf, TransmissionObeysRadianceReciprocity) {
  // Walter et al. 2007 in the radiance convention: f(wo, wi) / n(wo)^2 = f(wi, wo) / n(wi)^2. The
  // glass lobes are divided by E_glass at wo, so that factor is put back first.
  pixel_sampler rng(6, 6, 6, 6);
  for (float roughness : {0.2f, 0.6f}) {
    bsdf_params p;
    p.base_color = {0.9f, 0.7f, 0.5f};
    p.transmission = 1;
    p.roughness = roughness;
    p.ior = 1.5f;
    int nonzero = 0;
    for (int i = 0; i < 400; ++i) {
      glm::vec3 out = random_direction(rng), in = random_direction(rng);
      out.z = std::abs(out.z), in.z = -std::abs(in.z);  // out: outside (n = 1); in: inside (n = ior)
      glm::vec3 f_oi = eval_bsdf(p, out, in) * glass_albedo(roughness, out.z, p.ior);
      glm::vec3 f_io = eval_bsdf(p, in, out) * glass_albedo(roughness, -in.z, 1 / p.ior);
      if (f_oi.x > 0) ++nonzero;
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(f_oi[k] * p.ior * p.ior, f_io[k], 1e-3f * std::max(f_io[k], 1e-2f));
    }
    EXPECT_GT(nonzero, 40);
  }
}

TEST(Bsdf, TotalInternalReflection) {
  bsdf_params p = white(0, 0, 1);  // smooth glass, ior 1.5: critical angle at cos = 0.745
  glm::vec3 beyond = direction_at(-0.5f);
  pixel_sampler rng(8, 8, 8, 8);
  for (int i = 0; i < 2000; ++i) {
    float u_lobe = rng.next_1d();
    bsdf_sample s = sample_bsdf(p, beyond, u_lobe, rng.next_2d());
    ASSERT_GT(s.pdf, 0);
    EXPECT_LT(s.wi.z, 0) << "every sample reflects back into the solid";
    EXPECT_NEAR(s.weight.x, 1, 1e-3);
  }
  // Nothing leaves, but for the few microfacets of GGX's far tail tilted enough to refract.
  EXPECT_LT(uniform_albedo(p, beyond, 100000).x, 1e-4f);
  // Within the critical angle most of the light leaves.
  int transmitted = 0;
  glm::vec3 within = direction_at(-0.9f);
  for (int i = 0; i < 2000; ++i) {
    float u_lobe = rng.next_1d();
    if (sample_bsdf(p, within, u_lobe, rng.next_2d()).wi.z > 0) ++transmitted;
  }
  EXPECT_GT(transmitted, 1800);
}

TEST(Bsdf, IorSetsF0) {
  EXPECT_NEAR(dielectric_f0(1.5f), 0.04f, 1e-6f);
  for (float ior : {1.33f, 1.5f, 2.0f, 2.4f}) {
    bsdf_params p;
    p.base_color = glm::vec3(0);  // only the specular layer reflects
    p.roughness = 0;
    p.ior = ior;
    float f0 = dielectric_f0(ior);
    EXPECT_NEAR(sampled_albedo(p, direction_at(1), 4000).x, f0, 0.02f * f0) << "ior " << ior;
  }
}

TEST(Bsdf, AlbedoTablesMatchIntegration) {
  for (float mu : {1.0f, 0.35f, 0.05f}) EXPECT_NEAR(ggx_albedo(0, mu), 1, 2e-3) << "a mirror loses nothing";
  EXPECT_NEAR(glass_albedo(0, 0.5f, 1.5f), 1, 1e-3);
  EXPECT_NEAR(glass_albedo(0, 0.3f, 1 / 1.5f), 1, 1e-3) << "total internal reflection loses nothing either";
  for (float roughness : {0.45f, 0.85f})
    for (float mu : {0.9f, 0.35f, 0.12f}) {
      // Single-scattering albedo with F = 1 by visible-normal sampling: weight G2 / G1.
      float alpha = ggx_alpha(roughness);
      glm::vec3 wo = direction_at(mu);
      pixel_sampler rng(2, 2, 2, 2);
      double sum = 0;
      const int n = 100000;
      for (int i = 0; i < n; ++i) {
        glm::vec3 wi = glm::reflect(-wo, sample_ggx_visible_normal(wo, alpha, rng.next_2d()));
        if (wi.z > 0) sum += (1 + ggx_lambda(wo, alpha)) / (1 + ggx_lambda(wo, alpha) + ggx_lambda(wi, alpha));
      }
      EXPECT_NEAR(ggx_albedo(roughness, mu), sum / n, 0.005) << "roughness " << roughness << " mu " << mu;
    }
  EXPECT_GT(ggx_average_albedo(0.3f), ggx_average_albedo(0.7f));
}

// The tables ship as data (shaders/bsdf_tables.inc): they must be what bsdf.cpp's integrals give.
// Bit for bit with the same compiler and libm; the tolerance leaves room for another libm's last bit.
// Fails when the integration changes and the file is not regenerated (shaders/make_bsdf_tables.cpp).
TEST(Bsdf, ShippedTablesAreTheIntegrals) { EXPECT_LE(shipped_bsdf_tables_error(), 1e-6f); }

TEST(Bsdf, SpreadIsTheSampledLobeWidth) {
  bsdf_params lambert;
  lambert.lambert_only = true;
  EXPECT_EQ(sample_bsdf(lambert, direction_at(0.7f), 0.5f, {0.3f, 0.3f}).spread, 1.0f);
  bsdf_params metal = white(0.2f, 1);
  EXPECT_EQ(sample_bsdf(metal, direction_at(0.7f), 0.1f, {0.3f, 0.3f}).spread, ggx_alpha(0.2f));
  bsdf_params glass = white(0.2f, 0, 1);
  EXPECT_EQ(sample_bsdf(glass, direction_at(0.7f), 0.9f, {0.3f, 0.3f}).spread, ggx_alpha(0.2f));
  EXPECT_TRUE(bsdf_transmits(glass));
  EXPECT_FALSE(bsdf_transmits(metal));
  EXPECT_FALSE(bsdf_transmits(white(0.2f, 1, 1)));
}

TEST(Bsdf, GgxDistributionIsNormalized) {
  // The projected area of the microfacets is the macro surface: integral of D(h) h.z over the hemisphere = 1.
  for (float alpha : {0.1f, 0.4f, 1.0f}) {
    pixel_sampler rng(9, 9, 9, 9);
    double sum = 0;
    const int n = 400000;
    for (int i = 0; i < n; ++i) {
      glm::vec3 h = sample_cosine_hemisphere(rng.next_2d());
      if (h.z > 0) sum += ggx_d(h, alpha) * h.z / cosine_hemisphere_pdf(h.z);
    }
    EXPECT_NEAR(sum / n, 1.0, 0.03) << "alpha " << alpha;
  }
}

}  // namespace
