#include "bsdf.h"

#include "sampling.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace relief {

// Below this alpha the lobe is treated as very sharp but still sampled as a microfacet lobe.
constexpr float min_alpha = 1e-3f;
// An index of exactly 1 makes the refraction half vector degenerate (wi = -wo).
constexpr float min_ior = 1.001f;

// ---- GGX (Trowbridge-Reitz) with height-correlated Smith shadowing ---------------------------------

float ggx_alpha(float roughness) { return std::max(roughness * roughness, min_alpha); }

float ggx_d(glm::vec3 h, float alpha) {
  if (h.z <= 0) return 0;
  float a2 = alpha * alpha;
  float t = h.z * h.z * (a2 - 1) + 1;
  return a2 / (pi * t * t);
}

float ggx_lambda(glm::vec3 w, float alpha) {
  float cos2 = w.z * w.z;
  if (cos2 <= 0) return 1e30f;
  float tan2 = std::max(0.0f, 1 - cos2) / cos2;
  return 0.5f * (-1 + std::sqrt(1 + alpha * alpha * tan2));
}

// Heitz, "Sampling the GGX Distribution of Visible Normals", JCGT 2018.
glm::vec3 sample_ggx_visible_normal(glm::vec3 wo, float alpha, glm::vec2 u) {
  glm::vec3 vh = glm::normalize(glm::vec3(alpha * wo.x, alpha * wo.y, wo.z));
  float len2 = vh.x * vh.x + vh.y * vh.y;
  glm::vec3 t1 = len2 > 0 ? glm::vec3(-vh.y, vh.x, 0) / std::sqrt(len2) : glm::vec3(1, 0, 0);
  glm::vec3 t2 = glm::cross(vh, t1);
  float r = std::sqrt(u.x);
  float phi = 2 * pi * u.y;
  float p1 = r * std::cos(phi), p2 = r * std::sin(phi);
  float s = 0.5f * (1 + vh.z);
  p2 = (1 - s) * std::sqrt(std::max(0.0f, 1 - p1 * p1)) + s * p2;
  glm::vec3 nh = p1 * t1 + p2 * t2 + std::sqrt(std::max(0.0f, 1 - p1 * p1 - p2 * p2)) * vh;
  return glm::normalize(glm::vec3(alpha * nh.x, alpha * nh.y, std::max(1e-6f, nh.z)));
}

// The functions below take D(h) and Lambda(wo) from their caller: a shading point computes Lambda(wo)
// once, and the BSDF's value and pdf at a direction share D.

// Pdf of the visible normal h seen from wo: G1(wo) max(0, wo.h) D(h) / wo.z (Heitz 2018, eq. 2).
static float visible_normal_pdf(glm::vec3 wo, glm::vec3 h, float d, float lambda_o) {
  float g1 = 1 / (1 + lambda_o);
  return g1 * std::max(0.0f, glm::dot(wo, h)) * d / wo.z;
}

static float smith_g2(float lambda_o, glm::vec3 wi, float alpha) { return 1 / (1 + lambda_o + ggx_lambda(wi, alpha)); }

// Microfacet reflection without Fresnel, D G2 / (4 wo.z wi.z); both directions above the surface.
static float ggx_reflection(glm::vec3 wo, glm::vec3 wi, float d, float alpha, float lambda_o) {
  return d * smith_g2(lambda_o, wi, alpha) / (4 * wo.z * wi.z);
}

// Microfacet transmission without Fresnel (Walter et al., "Microfacet Models for Refraction through
// Rough Surfaces", EGSR 2007, eq. 21), wo above and wi below; eta = n(wi side) / n(wo side):
//   |wi.h| |wo.h| D G2 / (|wi.z| wo.z (wi.h + wo.h / eta)^2) / eta^2.
// The 1 / eta^2 is the radiance convention: radiance over n^2 is what stays constant across the
// interface, so light entering glass is concentrated by eta^2 and leaving it is spread by 1/eta^2.
// (Importance, i.e. flux, would not have it; then f(wo, wi) / n(wo)^2 = f(wi, wo) / n(wi)^2 below.)
// G2 is the same height-correlated form as for reflection, as in pbrt-v4 and Mitsuba 3.
static float ggx_transmission(glm::vec3 wo, glm::vec3 wi, glm::vec3 h, float eta, float d, float alpha, float lambda_o) {
  float denom = glm::dot(wi, h) + glm::dot(wo, h) / eta;
  return d * smith_g2(lambda_o, wi, alpha) * std::abs(glm::dot(wi, h) * glm::dot(wo, h)) /
         (std::abs(wi.z) * wo.z * denom * denom * eta * eta);
}

// The microfacet normal that refracts wo (above) into wi (below): the generalized half vector
// eta wi + wo, turned up; false for pairs that no microfacet facing both directions can connect.
static bool refraction_half_vector(glm::vec3 wo, glm::vec3 wi, float eta, glm::vec3& h) {
  h = eta * wi + wo;
  float len2 = glm::dot(h, h);
  if (!(len2 > 1e-12f)) return false;
  h /= std::sqrt(len2);
  if (h.z < 0) h = -h;
  return glm::dot(wo, h) > 0 && glm::dot(wi, h) < 0;
}

// Refracts wo through a microfacet h with wo.h > 0; false under total internal reflection.
static bool refract(glm::vec3 wo, glm::vec3 h, float eta, glm::vec3& wi) {
  float cos_o = glm::dot(wo, h);
  float sin2_t = std::max(0.0f, 1 - cos_o * cos_o) / (eta * eta);
  if (sin2_t >= 1) return false;
  float cos_t = std::sqrt(1 - sin2_t);
  wi = -wo / eta + (cos_o / eta - cos_t) * h;
  return true;
}

// Jacobian of the refraction half-vector map, |dh / dwi| (Walter et al. 2007, eq. 17).
static float refraction_jacobian(glm::vec3 wo, glm::vec3 wi, glm::vec3 h, float eta) {
  float denom = glm::dot(wi, h) + glm::dot(wo, h) / eta;
  return std::abs(glm::dot(wi, h)) / (denom * denom);
}

// ---- Fresnel ----------------------------------------------------------------------------------------

float dielectric_f0(float ior) {
  float r = (ior - 1) / (ior + 1);
  return r * r;
}

static float schlick_weight(float cos_theta) {
  float m = std::clamp(1 - cos_theta, 0.0f, 1.0f);
  float m2 = m * m;
  return m2 * m2 * m;
}
static float schlick(float f0, float cos_theta) { return f0 + (1 - f0) * schlick_weight(cos_theta); }
static glm::vec3 schlick(glm::vec3 f0, float cos_theta) {
  return f0 + (glm::vec3(1) - f0) * schlick_weight(cos_theta);
}

// Schlick's approximation at a dielectric interface, as glTF uses it. It takes the cosine on the side
// of the lower index, so both directions through the interface see the same F (which transmission's
// reciprocity needs), and is 1 under total internal reflection. eta = n(other side) / n(wo side).
static float fresnel_dielectric(float cos_o, float eta, float f0) {
  if (eta >= 1) return schlick(f0, cos_o);
  float sin2_t = std::max(0.0f, 1 - cos_o * cos_o) / (eta * eta);
  if (sin2_t >= 1) return 1;
  return schlick(f0, std::sqrt(1 - sin2_t));
}

// ---- Albedo tables for energy compensation ---------------------------------------------------------
// Kulla & Conty, "Revisiting Physically Based Shading at Imageworks", SIGGRAPH 2017 course. Single-
// scattering GGX loses the light that bounces between microfacets: at wo it reflects E(wo) < 1 with
// F = 1. The lost energy comes back as a diffuse-like lobe (1 - E(wo)) (1 - E(wi)) / (pi (1 - E_avg)),
// reciprocal and integrating to exactly 1 - E(wo). E is tabulated over (roughness, mu); with Schlick
// Fresnel, the Fresnel-weighted albedo is linear in F0 (the split sum of Karis 2013), so a second table
// of the albedo weighted by (1 - wo.h)^5 gives it for every F0: E_F = F0 E + (1 - F0) E_schlick.
// Rough glass instead has its single-scattering lobes scaled by 1 / E_glass(wo), E_glass being the
// reflected plus transmitted energy (Turquin, "Practical multiple scattering compensation for
// microfacet models", 2019; Cycles does the same for glass); that needs an ior axis and both sides.

namespace {

constexpr int table_size = 32;       // the reflection tables: roughness by sqrt(mu)
constexpr int glass_size = 16;       // the glass tables: side by ior by roughness by sqrt(mu)
constexpr int glass_iors = 12;
constexpr float glass_max_r = 0.6f;  // the ior axis is r = (ior - 1) / (ior + 1) in [0, 0.6]: ior 1 to 4

struct reflection_tables {
  float e[table_size][table_size];  // [roughness][sqrt(mu)], F = 1
  float e_schlick[table_size][table_size];
  float e_avg[table_size];          // 2 int E(mu) mu dmu of each row's interpolant
  float e_schlick_avg[table_size];
};

struct glass_tables {
  float e[2][glass_iors][glass_size][glass_size];  // [inside][r][roughness][sqrt(mu)]
};

struct albedo {
  float e = 1, e_schlick = 0;
};

// Where x in [0, 1] falls on a grid of n values at i / (n - 1): cell and weight for linear interpolation.
struct grid_position {
  int i;
  float t;
};
grid_position locate(float x, int n) {
  float s = std::clamp(x, 0.0f, 1.0f) * (n - 1);
  int i = std::min(int(s), n - 2);
  return {i, s - i};
}
float lerp_at(const float* v, grid_position g) { return v[g.i] * (1 - g.t) + v[g.i + 1] * g.t; }

// The mu axis is sqrt(mu): GGX albedos change fastest at grazing angles.
float grid_mu(int j, int n) {
  float x = float(j) / (n - 1);
  return std::max(x * x, 1e-3f);  // stay just off mu = 0, where wo lies in the surface
}
float interpolate_row(const float* row, float mu) { return lerp_at(row, locate(std::sqrt(mu), table_size)); }

// The integrals below are midpoint rules over the unit square of visible-normal sampling (Heitz
// 2018), whose sample weight for reflection with F = 1 is G2 / G1. The radial coordinate u.x is
// midpoint i of m through u.x = 1 - (1 - s)^4 (weight du / ds): steeply tilted microfacets, where
// single scattering loses its energy, come from u.x near 1 (GGX's long tail), and a uniform grid would
// lump them into one cell. wo lies in the xz plane, so the integrand is mirror-symmetric in y and only
// half the azimuths, u.y in [0.25, 0.75], are needed.
float radial_point(int i, int m, float& du) {
  float s = (i + 0.5f) / m;
  float r = 1 - s;
  du = 4 * r * r * r;
  return 1 - r * r * r * r;
}
glm::vec2 grid_point(float u_radial, int j, int n) { return {u_radial, 0.25f + 0.5f * (j + 0.5f) / n}; }

// GGX reflection's albedo at (mu, alpha), and the same weighted by the Schlick term (1 - wo.h)^5.
albedo integrate_albedo(float mu, float alpha) {
  const int m = 32, n = 16;
  glm::vec3 wo(std::sqrt(1 - mu * mu), 0, mu);
  float lambda_o = ggx_lambda(wo, alpha);
  double sum = 0, sum_schlick = 0, total = 0;
  for (int i = 0; i < m; ++i) {
    float du, u = radial_point(i, m, du);
    total += du * n;  // normalising by the weights makes a constant integrand exact
    for (int j = 0; j < n; ++j) {
      glm::vec3 h = sample_ggx_visible_normal(wo, alpha, grid_point(u, j, n));
      glm::vec3 wi = glm::reflect(-wo, h);
      if (wi.z <= 0) continue;
      double w = du * (1 + lambda_o) / (1 + lambda_o + ggx_lambda(wi, alpha));
      sum += w;
      sum_schlick += w * schlick_weight(glm::dot(wo, h));
    }
  }
  return {float(sum / total), float(sum_schlick / total)};
}

// The energy a rough dielectric interface reflects and transmits at (mu, alpha), as flux (without the
// radiance convention's 1 / eta^2), for every ior on the grid and both sides. The sample weights are
// F G2 / G1 for reflection and (1 - F) G2 / G1 for transmission.
void integrate_glass(float mu, float alpha, int roughness_index, int mu_index, glass_tables& t) {
  const int m = 64, n = 8;
  glm::vec3 wo(std::sqrt(1 - mu * mu), 0, mu);
  float lambda_o = ggx_lambda(wo, alpha);
  double sum[2][glass_iors] = {}, total = 0;
  for (int i = 0; i < m; ++i) {
    float du, u = radial_point(i, m, du);
    total += du * n;
    for (int j = 0; j < n; ++j) {
      glm::vec3 h = sample_ggx_visible_normal(wo, alpha, grid_point(u, j, n));
      float cos_h = glm::dot(wo, h);
      if (cos_h <= 0) continue;
      glm::vec3 wr = glm::reflect(-wo, h);
      float g_reflect = wr.z > 0 ? (1 + lambda_o) / (1 + lambda_o + ggx_lambda(wr, alpha)) : 0;
      for (int side = 0; side < 2; ++side)
        for (int k = 0; k < glass_iors; ++k) {
          float r = glass_max_r * k / (glass_iors - 1);
          float ior = std::max((1 + r) / (1 - r), min_ior);
          float eta = side ? 1 / ior : ior;
          float f = fresnel_dielectric(cos_h, eta, dielectric_f0(ior));
          double e = f * g_reflect;
          glm::vec3 wt;
          if (f < 1 && refract(wo, h, eta, wt) && wt.z < 0)
            e += (1 - f) * (1 + lambda_o) / (1 + lambda_o + ggx_lambda(wt, alpha));
          sum[side][k] += du * e;
        }
    }
  }
  for (int side = 0; side < 2; ++side)
    for (int k = 0; k < glass_iors; ++k) t.e[side][k][roughness_index][mu_index] = float(sum[side][k] / total);
}

// The average of the interpolated row, so that the compensation lobe built from the same lookups
// integrates to exactly what it should, whatever the tables' own error.
float row_average(const float* row) {
  const int k = 1024;
  double sum = 0;
  for (int s = 0; s < k; ++s) {
    float mu = (s + 0.5f) / k;
    sum += 2 * mu * interpolate_row(row, mu);
  }
  return float(sum / k);
}

// The tables, integrated entry by entry (offline: by make_bsdf_tables, and by the test).
reflection_tables build_reflection_tables() {
  reflection_tables t;
  for (int i = 0; i < table_size; ++i) {
    float alpha = ggx_alpha(float(i) / (table_size - 1));
    for (int j = 0; j < table_size; ++j) {
      albedo a = integrate_albedo(grid_mu(j, table_size), alpha);
      t.e[i][j] = a.e;
      t.e_schlick[i][j] = a.e_schlick;
    }
    t.e_avg[i] = row_average(t.e[i]);
    t.e_schlick_avg[i] = row_average(t.e_schlick[i]);
  }
  return t;
}

glass_tables build_glass_tables() {
  glass_tables t;
  for (int i = 0; i < glass_size; ++i)
    for (int j = 0; j < glass_size; ++j)
      integrate_glass(grid_mu(j, glass_size), ggx_alpha(float(i) / (glass_size - 1)), i, j, t);
  return t;
}

// The tables as shipped: integrated once by the functions above and stored as data, because
// integrating them took every render 160 M instructions at start-up, 474 M with glass (a quarter of
// a small glass scene's render). shipped_bsdf_tables_error checks the data against the integrals.
#include "bsdf_tables.inc"

// Six to a line, nine significant digits: a float prints and reads back to the same bits.
void append_floats(std::string& out, const float* values, int count, const std::string& indent) {
  char text[32];
  for (int i = 0; i < count; ++i) {
    if (i % 6 == 0) out += indent;
    std::snprintf(text, sizeof(text), "%.8ef,", values[i]);
    out += text;
    out += i % 6 == 5 || i + 1 == count ? "\n" : " ";
  }
}

// A braced list of `count` rows of `size` floats each, at `indent`.
void append_rows(std::string& out, const float* rows, int count, int size, const std::string& indent) {
  for (int i = 0; i < count; ++i) {
    out += indent + "{\n";
    append_floats(out, rows + size_t(i) * size, size, indent + "  ");
    out += indent + "},\n";
  }
}

}  // namespace

std::string integrated_bsdf_tables_source() {
  const reflection_tables r = build_reflection_tables();
  const glass_tables g = build_glass_tables();
  std::string out =
      "// The energy-compensation tables of bsdf.cpp, integrated by its build_reflection_tables and\n"
      "// build_glass_tables. Generated: build/shaders/make_bsdf_tables > shaders/bsdf_tables.inc\n\n"
      "constexpr reflection_tables shipped_reflection_tables = {\n";
  for (const auto* table : {&r.e, &r.e_schlick}) {
    out += "  {\n";
    append_rows(out, &(*table)[0][0], table_size, table_size, "    ");
    out += "  },\n";
  }
  append_rows(out, r.e_avg, 1, table_size, "  ");
  append_rows(out, r.e_schlick_avg, 1, table_size, "  ");
  out += "};\n\nconstexpr glass_tables shipped_glass_tables = {{\n";
  for (const auto& side : g.e) {
    out += "  {\n";
    for (const auto& ior : side) {
      out += "    {\n";
      append_rows(out, &ior[0][0], glass_size, glass_size, "      ");
      out += "    },\n";
    }
    out += "  },\n";
  }
  out += "}};\n";
  return out;
}

float shipped_bsdf_tables_error() {
  const reflection_tables r = build_reflection_tables();
  const glass_tables g = build_glass_tables();
  const reflection_tables& rs = shipped_reflection_tables;
  const glass_tables& gs = shipped_glass_tables;
  float error = 0;
  auto compare = [&](const float* a, const float* b, size_t count) {
    for (size_t i = 0; i < count; ++i) error = std::max(error, std::abs(a[i] - b[i]));
  };
  compare(&r.e[0][0], &rs.e[0][0], sizeof(r.e) / sizeof(float));
  compare(&r.e_schlick[0][0], &rs.e_schlick[0][0], sizeof(r.e_schlick) / sizeof(float));
  compare(r.e_avg, rs.e_avg, table_size);
  compare(r.e_schlick_avg, rs.e_schlick_avg, table_size);
  compare(&g.e[0][0][0][0], &gs.e[0][0][0][0], sizeof(g.e) / sizeof(float));
  return error;
}

namespace {

// Bilinear in (roughness, sqrt(mu)); the four rows read share one position on the mu axis.
albedo lookup_albedo(float roughness, float mu) {
  const reflection_tables& tab = shipped_reflection_tables;
  grid_position g = locate(roughness, table_size), m = locate(std::sqrt(mu), table_size);
  return {lerp_at(tab.e[g.i], m) * (1 - g.t) + lerp_at(tab.e[g.i + 1], m) * g.t,
          lerp_at(tab.e_schlick[g.i], m) * (1 - g.t) + lerp_at(tab.e_schlick[g.i + 1], m) * g.t};
}

// Linear in roughness like the rows, so it stays the exact average of lookup_albedo.
albedo lookup_average(float roughness) {
  const reflection_tables& tab = shipped_reflection_tables;
  grid_position g = locate(roughness, table_size);
  return {lerp_at(tab.e_avg, g), lerp_at(tab.e_schlick_avg, g)};
}

// Trilinear in (ior, roughness, sqrt(mu)); eta = n(other side) / n(wo side).
float lookup_glass(float roughness, float mu, float eta) {
  const glass_tables& tab = shipped_glass_tables;
  int side = eta < 1;
  float ior = side ? 1 / eta : eta;
  grid_position gk = locate((ior - 1) / (ior + 1) / glass_max_r, glass_iors);
  grid_position gr = locate(roughness, glass_size), gm = locate(std::sqrt(mu), glass_size);
  float result = 0;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) {
      float w = (a ? gk.t : 1 - gk.t) * (b ? gr.t : 1 - gr.t);
      result += w * lerp_at(tab.e[side][gk.i + a][gr.i + b], gm);
    }
  return result;
}

// Kulla & Conty's Fresnel tint of the multiple-scattering lobe: each bounce between microfacets
// keeps F_avg, a fraction E_avg of the light leaves after each, F_ms = F_avg^2 E_avg / (1 - F_avg (1 - E_avg)).
// F_avg = 2 int F(mu) mu dmu, which for Schlick is F0 + (1 - F0) / 21.
float multiple_scattering_tint(float f0, float e_avg) {
  float f_avg = f0 + (1 - f0) / 21.0f;
  return f_avg * f_avg * e_avg / (1 - f_avg * (1 - e_avg));
}
glm::vec3 multiple_scattering_tint(glm::vec3 f0, float e_avg) {
  return {multiple_scattering_tint(f0.x, e_avg), multiple_scattering_tint(f0.y, e_avg), multiple_scattering_tint(f0.z, e_avg)};
}

// (1 - a)(1 - b) / (pi (1 - avg)): the reciprocal lobe that reflects 1 - a of the light arriving at a
// direction whose "albedo" is a, when a(mu) averages to avg (Kulla & Conty 2017).
float energy_lobe(float a_o, float a_i, float avg) {
  return 1 - avg > 1e-6f ? (1 - a_o) * (1 - a_i) / (pi * (1 - avg)) : 0;
}

// ---- The glTF metallic-roughness model ------------------------------------------------------------
// f = metallic metal + (1 - metallic) ((1 - transmission) plastic + transmission glass), where
//   metal   = Schlick(base colour) GGX + the compensation lobe tinted by F_ms;
//   plastic = Schlick(F0 of ior) GGX + its compensation lobe + base colour times the energy lobe of
//             the specular layer, which gives the diffuse base what the layer does not reflect;
//   glass   = (Schlick GGX reflection + base colour (1 - Schlick) GGX refraction) / E_glass(wo).
// glTF's fresnel_mix is linear in its base, so this is its mix(diffuse, btdf, transmission).

glm::vec3 mirror(glm::vec3 w) { return {w.x, w.y, -w.z}; }

// The plastic's specular layer's total albedo (single scattering with Fresnel plus its compensation).
float layer_albedo(const bsdf_context& c, albedo a) {
  return c.f0 * a.e + (1 - c.f0) * a.e_schlick + c.dielectric_ms_tint * (1 - a.e);
}

bsdf_context make_context(const bsdf_params& p, glm::vec3 wo) {
  bsdf_context c;
  float ior = std::max(p.ior, min_ior);
  c.inside = wo.z < 0;
  c.wo = c.inside ? mirror(wo) : wo;
  c.eta = c.inside ? 1 / ior : ior;
  c.alpha = ggx_alpha(p.roughness);
  c.lambda_o = ggx_lambda(c.wo, c.alpha);
  c.f0 = dielectric_f0(ior);
  c.metallic = std::clamp(p.metallic, 0.0f, 1.0f);
  c.transmission = std::clamp(p.transmission, 0.0f, 1.0f);
  c.transmissive = (1 - c.metallic) * c.transmission;
  if (c.transmissive > 0) c.glass_scale = 1 / std::max(lookup_glass(p.roughness, c.wo.z, c.eta), 0.05f);

  albedo ao = lookup_albedo(p.roughness, c.wo.z);
  albedo avg = lookup_average(p.roughness);
  c.e_o = ao.e;
  c.e_avg = avg.e;
  c.metal_ms_tint = multiple_scattering_tint(p.base_color, avg.e);
  c.dielectric_ms_tint = multiple_scattering_tint(c.f0, avg.e);
  c.layer_o = layer_albedo(c, ao);
  c.layer_avg = c.f0 * avg.e + (1 - c.f0) * avg.e_schlick + c.dielectric_ms_tint * (1 - avg.e);

  // Lobe selection in proportion to the lobes' albedos at wo.
  float metal_single = luminance(p.base_color * ao.e + (glm::vec3(1) - p.base_color) * ao.e_schlick);
  float dielectric_single = c.f0 * ao.e + (1 - c.f0) * ao.e_schlick;
  float glass = dielectric_single + luminance(p.base_color) * (1 - dielectric_single);
  float microfacet = c.metallic * metal_single +
                     (1 - c.metallic) * ((1 - c.transmission) * dielectric_single + c.transmission * glass);
  float cosine = (1 - ao.e) * (c.metallic * luminance(c.metal_ms_tint) +
                               (1 - c.metallic) * (1 - c.transmission) * c.dielectric_ms_tint) +
                 (1 - c.metallic) * (1 - c.transmission) * luminance(p.base_color) * (1 - c.layer_o);
  c.microfacet_probability = microfacet + cosine > 0 ? microfacet / (microfacet + cosine) : 1;
  return c;
}

// The dielectric Fresnel terms at a microfacet with cos_h = wo.h. The glass sees the interface from
// the side wo is on (inverted eta inside, with total internal reflection); the opaque plastic is
// two-sided, as Cycles' Principled BSDF and pbrt's diffuse are, so it sees the same F from either side.
struct facet_fresnel {
  float glass, plastic;
};
facet_fresnel fresnel_at(const bsdf_context& c, float cos_h) {
  float glass = fresnel_dielectric(cos_h, c.eta, c.f0);
  return {glass, c.inside ? schlick(c.f0, cos_h) : glass};
}

// Within the GGX lobes, the chance that the microfacet h reflects rather than refracts, from the
// reflected and transmitted fractions there.
float reflect_probability(const bsdf_context& c, const bsdf_params& p, float cos_h, facet_fresnel f) {
  float reflected = c.metallic * luminance(schlick(p.base_color, cos_h)) +
                    (1 - c.metallic) * ((1 - c.transmission) * f.plastic + c.transmission * c.glass_scale * f.glass);
  float transmitted = (1 - f.glass) * luminance(p.base_color) * c.transmissive * c.glass_scale;
  return reflected + transmitted > 0 ? reflected / (reflected + transmitted) : 1;
}

// f(wo, wi) and the pdf of sampling wi, as asked, with wo and wi in the context's (possibly
// mirrored) frame: one function, so that a BSDF sample, which needs both, computes the half vector,
// D and the Fresnel term once.
struct bsdf_value {
  glm::vec3 f{0};
  float pdf = 0;
};
// (A template: each of the three callers gets its own copy, without the branches it does not need.)
template <bool want_f, bool want_any_pdf>
bsdf_value evaluate_context(const bsdf_context& c, const bsdf_params& p, glm::vec3 wi) {
  bsdf_value v;
  const glm::vec3 wo = c.wo;
  const float ps = c.microfacet_probability;
  const bool want_pdf = want_any_pdf;
  if (wi.z > 0) {
    glm::vec3 h = glm::normalize(wo + wi);
    float cos_h = glm::dot(wo, h);
    float d = ggx_d(h, c.alpha);
    const facet_fresnel fresnel = fresnel_at(c, cos_h);
    if (want_pdf) {
      v.pdf += (1 - ps) * cosine_hemisphere_pdf(wi.z);
      v.pdf += ps * reflect_probability(c, p, cos_h, fresnel) * visible_normal_pdf(wo, h, d, c.lambda_o) / (4 * cos_h);
    }
    if constexpr (!want_f) return v;
    float specular = ggx_reflection(wo, wi, d, c.alpha, c.lambda_o);
    float glass = c.glass_scale * fresnel.glass * specular;
    albedo ai = lookup_albedo(p.roughness, wi.z);
    float ms = energy_lobe(c.e_o, ai.e, c.e_avg);
    glm::vec3 metal = schlick(p.base_color, cos_h) * specular + c.metal_ms_tint * ms;
    glm::vec3 diffuse = p.base_color * energy_lobe(c.layer_o, layer_albedo(c, ai), c.layer_avg);
    glm::vec3 plastic = glm::vec3(fresnel.plastic * specular + c.dielectric_ms_tint * ms) + diffuse;
    v.f = c.metallic * metal + (1 - c.metallic) * ((1 - c.transmission) * plastic + glm::vec3(c.transmission * glass));
    return v;
  }
  // Refraction, tinted by the base colour (KHR_materials_transmission).
  glm::vec3 h;
  if (!want_pdf && c.transmissive <= 0) return v;
  if (wi.z == 0 || !refraction_half_vector(wo, wi, c.eta, h)) return v;
  float cos_h = glm::dot(wo, h);
  const facet_fresnel fresnel = fresnel_at(c, cos_h);
  float d = ggx_d(h, c.alpha);
  if (want_pdf)
    v.pdf += ps * (1 - reflect_probability(c, p, cos_h, fresnel)) * visible_normal_pdf(wo, h, d, c.lambda_o) *
             refraction_jacobian(wo, wi, h, c.eta);
  if (want_f && c.transmissive > 0)
    v.f = p.base_color * (c.transmissive * c.glass_scale * (1 - fresnel.glass) * ggx_transmission(wo, wi, h, c.eta, d, c.alpha, c.lambda_o));
  return v;
}

}  // namespace

bool bsdf_transmits(const bsdf_params& p) { return !p.lambert_only && p.transmission > 0 && p.metallic < 1; }

float ggx_albedo(float roughness, float mu) { return lookup_albedo(roughness, mu).e; }
float ggx_average_albedo(float roughness) { return lookup_average(roughness).e; }
float glass_albedo(float roughness, float mu, float eta) { return lookup_glass(roughness, mu, std::max(eta, 1e-3f)); }

bsdf_closure prepare_bsdf(const bsdf_params& p, glm::vec3 wo) {
  bsdf_closure b;
  b.params = p;
  b.wo = wo;
  if (p.lambert_only || wo.z == 0 || (wo.z < 0 && !bsdf_transmits(p))) return b;
  b.context = make_context(p, wo);
  b.has_context = true;
  return b;
}

glm::vec3 eval_bsdf(const bsdf_closure& b, glm::vec3 wi) {
  const bsdf_params& p = b.params;
  if (p.lambert_only) return b.wo.z > 0 && wi.z > 0 ? p.base_color * inv_pi : glm::vec3(0);
  if (!b.has_context) return glm::vec3(0);
  const bsdf_context& c = b.context;
  return evaluate_context<true, false>(c, p, c.inside ? mirror(wi) : wi).f;
}

float pdf_bsdf(const bsdf_closure& b, glm::vec3 wi) {
  const bsdf_params& p = b.params;
  if (p.lambert_only) return b.wo.z > 0 ? cosine_hemisphere_pdf(wi.z) : 0;
  if (!b.has_context) return 0;
  const bsdf_context& c = b.context;
  return evaluate_context<false, true>(c, p, c.inside ? mirror(wi) : wi).pdf;
}

bsdf_sample sample_bsdf(const bsdf_closure& b, float u_lobe, glm::vec2 u) {
  const bsdf_params& p = b.params;
  bsdf_sample s;
  if (p.lambert_only) {
    if (b.wo.z <= 0) return s;
    s.wi = sample_cosine_hemisphere(u);
    s.pdf = cosine_hemisphere_pdf(s.wi.z);
    if (!(s.pdf > 0)) return bsdf_sample{};
    s.weight = p.base_color;
    s.spread = 1;
    return s;
  }
  if (!b.has_context) return s;
  const bsdf_context& c = b.context;
  glm::vec3 wi;
  if (u_lobe < c.microfacet_probability) {
    glm::vec3 h = sample_ggx_visible_normal(c.wo, c.alpha, u);
    float cos_h = glm::dot(c.wo, h);
    if (!(cos_h > 0)) return s;
    // u_lobe is uniform in [0, microfacet_probability) here: reuse it to choose reflect or refract.
    if (u_lobe < c.microfacet_probability * reflect_probability(c, p, cos_h, fresnel_at(c, cos_h))) {
      wi = glm::reflect(-c.wo, h);
      if (wi.z <= 0) return s;  // reflected below the surface
    } else {
      if (!refract(c.wo, h, c.eta, wi) || wi.z >= 0) return s;
      s.eta = c.eta;
    }
    s.spread = c.alpha;
  } else {
    wi = sample_cosine_hemisphere(u);
    if (wi.z <= 0) return s;
    s.spread = 1;
  }
  bsdf_value v = evaluate_context<true, true>(c, p, wi);
  if (!(v.pdf > 0)) return bsdf_sample{};
  s.pdf = v.pdf;
  s.weight = v.f * (std::abs(wi.z) / v.pdf);
  s.wi = c.inside ? mirror(wi) : wi;
  return s;
}

glm::vec3 eval_bsdf(const bsdf_params& p, glm::vec3 wo, glm::vec3 wi) { return eval_bsdf(prepare_bsdf(p, wo), wi); }
float pdf_bsdf(const bsdf_params& p, glm::vec3 wo, glm::vec3 wi) { return pdf_bsdf(prepare_bsdf(p, wo), wi); }
bsdf_sample sample_bsdf(const bsdf_params& p, glm::vec3 wo, float u_lobe, glm::vec2 u) {
  return sample_bsdf(prepare_bsdf(p, wo), u_lobe, u);
}

}  // namespace relief
