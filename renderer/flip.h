// FLIP, the perceptual difference evaluator (Andersson, Nilsson, Akenine-Moller, Oskarsson, Astrom and
// Fairchild, "FLIP: A Difference Evaluator for Alternating Images", HPG 2020) and its HDR extension
// (Andersson, Nilsson, Shirley, Akenine-Moller, "Visualizing Errors in Rendered High Dynamic Range
// Images", Eurographics 2021), written from the papers. Per pixel, in [0, 1]:
//   colour: both images to YCxCz, filtered by the contrast sensitivity functions of the achromatic and
//   the two chromatic channels for the viewing distance (pixels per degree), to CIELAB with the Hunt
//   adjustment, HyAB distance raised to 0.7 and remapped to [0, 1];
//   features: edges and points of the achromatic channel (first and second derivatives of a Gaussian of
//   0.082 degrees peak to trough), their magnitude difference raised to 0.5;
//   FLIP = colour ^ (1 - features).
// HDR-FLIP tone maps both images with the ACES fit at exposures from the reference's brightest pixel
// to its median, and keeps each pixel's largest LDR-FLIP.
#pragma once

#include <glm/glm.hpp>

#include <vector>

namespace relief {

// A 0.7 m wide 4K monitor seen from 0.7 m, the papers' default: about 67 pixels per degree.
float flip_default_pixels_per_degree();

// sRGB-encoded images in [0, 1], row-major width x height.
std::vector<float> ldr_flip(const std::vector<glm::vec3>& reference, const std::vector<glm::vec3>& test, int width,
                            int height, float pixels_per_degree = flip_default_pixels_per_degree());

// The false-colour scale Relief shows FLIP maps in (an inferno-like ramp: black, purple, orange,
// pale yellow), sRGB-encoded, for an error in [0, 1] (clamped).
glm::vec3 flip_false_colour(float error);

// Linear, non-negative HDR images.
std::vector<float> hdr_flip(const std::vector<glm::vec3>& reference, const std::vector<glm::vec3>& test, int width,
                            int height, float pixels_per_degree = flip_default_pixels_per_degree());

}  // namespace relief
