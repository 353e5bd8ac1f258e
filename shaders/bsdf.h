// The surface BSDFs: Lambert, and glTF's metallic-roughness model (glTF 2.0 spec, Appendix B, with
// KHR_materials_ior and KHR_materials_transmission): a GGX microfacet specular layer (height-correlated
// Smith, visible-normal sampling, Schlick Fresnel) over a base that is Lambert or a rough dielectric
// transmission lobe, mixed with a GGX metal by `metallic`. Energy lost by single-scattering GGX is
// restored (Kulla & Conty 2017), so white rough metal and white plastic reflect 1 in a furnace.
// Directions are in the local shading frame (z = shading normal) and point away from the surface;
// values exclude the cosine. Light transport and geometry live in the renderer.
//
// Transmission treats the surface as the boundary of a solid of index `ior` in vacuum: wo.z > 0 means
// the ray arrives from outside, wo.z < 0 from inside. wi may then lie on either side. Seen from inside,
// the transmitting fraction (1 - metallic) * transmission is the interface with eta inverted, and the
// opaque rest (metal, plastic) reflects back inside as it does outside: two-sided, as Cycles' Principled
// BSDF on a back face and pbrt's mixes, so a white mix loses nothing either way. Non-transmitting BSDFs
// are zero unless wo.z > 0 and wi.z > 0.
#pragma once

#include <glm/glm.hpp>

#include <string>

namespace relief {

struct bsdf_params {
  glm::vec3 base_color = {0.8f, 0.8f, 0.8f};
  float metallic = 0;
  float roughness = 0.5f;
  float ior = 1.5f;          // KHR_materials_ior: dielectric F0 = ((ior - 1) / (ior + 1))^2, and refraction
  float transmission = 0;    // KHR_materials_transmission: the part of the dielectric base that refracts
  bool lambert_only = false;  // the `diffuse` material type
};

struct bsdf_sample {
  glm::vec3 wi = {0, 0, 1};
  glm::vec3 weight = {0, 0, 0};  // f * |cos| / pdf
  float pdf = 0;                 // solid angle; 0 means the sample failed
  float spread = 0;              // width of the lobe sampled, for ray cones: GGX alpha, or 1 for diffuse
  float eta = 1;                 // n(wi side) / n(wo side) when the sample refracted, else 1
};

// What the mixture needs that depends on wo alone. When the ray is inside the solid, both directions
// are mirrored to the upper hemisphere: the interface looks the same from there with eta inverted.
struct bsdf_context {
  bool inside = false;   // wo.z < 0
  glm::vec3 wo;          // wo, mirrored up when inside
  float eta = 1;         // n(other side) / n(wo side)
  float alpha = 1;
  float lambda_o = 0;    // Smith's Lambda(wo), in every G1 and G2 at this point
  float f0 = 0.04f;      // dielectric F0
  float metallic = 0, transmission = 0;
  float transmissive = 0;  // (1 - metallic) transmission: the glass part
  float glass_scale = 1;   // 1 / E_glass(wo)
  // Energy compensation of reflection (the opaque lobes', on either side).
  float e_o = 1, e_avg = 1;           // F = 1 single-scattering albedo at wo, and its average
  glm::vec3 metal_ms_tint{0};
  float dielectric_ms_tint = 0;
  float layer_o = 0, layer_avg = 0;   // albedo of the plastic's specular layer (single + multiple)
  float microfacet_probability = 1;   // the sampler's chance of the GGX lobes over the cosine lobe
};

// The BSDF at one shading point with wo fixed: the albedo-table lookups and lobe probabilities that
// evaluation, pdf and sampling share, computed once for all three (a path vertex needs each).
struct bsdf_closure {
  bsdf_params params;
  glm::vec3 wo = {0, 0, 1};
  bsdf_context context;
  bool has_context = false;  // false for Lambert, and where the BSDF is zero whatever wi
};
// The energy-compensation tables are integrated offline and shipped as data (bsdf_tables.inc).
// The integrals as that file's C++ source (shaders/make_bsdf_tables.cpp prints it), and the largest
// difference between them and the shipped data (a test: they must agree).
std::string integrated_bsdf_tables_source();
float shipped_bsdf_tables_error();

bsdf_closure prepare_bsdf(const bsdf_params& p, glm::vec3 wo);
glm::vec3 eval_bsdf(const bsdf_closure& b, glm::vec3 wi);
float pdf_bsdf(const bsdf_closure& b, glm::vec3 wi);
bsdf_sample sample_bsdf(const bsdf_closure& b, float u_lobe, glm::vec2 u);

// The same for a single query.
glm::vec3 eval_bsdf(const bsdf_params& p, glm::vec3 wo, glm::vec3 wi);
float pdf_bsdf(const bsdf_params& p, glm::vec3 wo, glm::vec3 wi);
// `u_lobe` picks a lobe, `u` places the direction in it.
bsdf_sample sample_bsdf(const bsdf_params& p, glm::vec3 wo, float u_lobe, glm::vec2 u);

// True when light can pass through the surface (wi below the horizon, or wo inside the solid).
bool bsdf_transmits(const bsdf_params& p);

// The GGX pieces, exposed for tests (alpha = roughness^2, as glTF).
float ggx_alpha(float roughness);
float ggx_d(glm::vec3 h, float alpha);
float ggx_lambda(glm::vec3 w, float alpha);
glm::vec3 sample_ggx_visible_normal(glm::vec3 wo, float alpha, glm::vec2 u);
float dielectric_f0(float ior);
// Tabulated directional albedo E(mu) of single-scattering GGX with F = 1, and its cosine-weighted
// average E_avg = 2 int E(mu) mu dmu (Kulla & Conty 2017).
float ggx_albedo(float roughness, float mu);
float ggx_average_albedo(float roughness);
// Tabulated energy (flux) a smooth-to-rough dielectric interface reflects plus transmits with single
// scattering, seen from wo with mu = |wo.z|; eta = n(other side) / n(wo side). Glass divides by it.
float glass_albedo(float roughness, float mu, float eta);

}  // namespace relief
