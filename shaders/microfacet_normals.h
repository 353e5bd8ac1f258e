// Microfacet-based normal mapping (Schüssler, Hanika, Jung, Dachsbacher, EGSR 2017). The perturbed
// normal wp (from a bump or normal map) becomes a microsurface over the unperturbed surface made of two
// facets: wp itself, which carries the material's BSDF, and a vertical "tangent" facet
// wt = -(wp.x, wp.y, 0) / sin(theta_p), a mirror, which closes the surface. Their projected areas are
//   ap(w) = <w,wp>+ / cos(theta_p),   at(w) = <w,wt>+ sin(theta_p) / cos(theta_p)   (ap + at = 1 at w = z).
// A ray meets wp with probability lambda_p = ap / (ap + at), else wt; after each scattering it leaves
// with probability G1(w) = min(1, w.z+ / (ap(w) + at(w))), else it meets the other facet. Unlike a bare
// perturbed normal this leaks no light, has no black regions and keeps energy: a white Lambert
// facet reflects exactly 1, at every tilt and view angle.
//
// The full model is a random walk over the two facets: sample_microfacet_normals. The walks that
// scatter exactly once on wp (the mirror may come before and after) have a closed form:
// eval_microfacet_normals is that part of the BSDF (f1), pdf_microfacet_normals the density (p1) with
// which the walk makes such paths, so light sampling is combined with it by MIS. Walks with no
// scattering on wp (the mirror alone) or with several are only sampled: their samples come back with
// pdf = infinity, which the integrator's MIS reads as "no light-sampling technique covers this", and the
// weight the walk accumulated. Both parts together are the model, without the paper's truncation.
//
// Facets steeper than 85 degrees are tilted back to 85, where walks through the deep grooves stay short
// enough (microfacet_normals.cpp, max_events).
// Directions are in the frame of the UNPERTURBED normal (z), point away from the surface, and values
// exclude the cosine, as the BSDFs'. Reflection only: the caller keeps the plain perturbed normal
// for materials that transmit.
#pragma once

#include "bsdf.h"
#include "sampling.h"

namespace relief {

glm::vec3 eval_microfacet_normals(const bsdf_params& p, glm::vec3 wp, glm::vec3 wo, glm::vec3 wi);
float pdf_microfacet_normals(const bsdf_params& p, glm::vec3 wp, glm::vec3 wo, glm::vec3 wi);
bsdf_sample sample_microfacet_normals(const bsdf_params& p, glm::vec3 wp, glm::vec3 wo, random_stream& random);

// For tests: the probability that a walk from wo meets wp first, and that a ray leaving a facet in
// direction w leaves the surface (facet_is_wp: leaving wp, else wt).
float microfacet_lambda_p(glm::vec3 wp, glm::vec3 wo);
float microfacet_escape(glm::vec3 wp, glm::vec3 w, bool facet_is_wp);

}  // namespace relief
