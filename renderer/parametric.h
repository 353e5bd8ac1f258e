// The lecture's smooth shapes that are not subdivision surfaces, as surfaces for the dicer
// (tessellation.h: the same view-dependent, crack-free edge rates): parametric p(u, v) shapes
// (sphere, torus, cylinder), each split into a grid of faces over its (u, v) domain, with exact
// position, dP/du, dP/dv, second derivatives and UVs; and bicubic Bezier patches, whose shared
// edges and corners are found from their control points so that C0-joined patches meet vertex
// for vertex. And the lecture's subdivision rule for B-spline curves, as a reference.
#pragma once

#include "scene.h"
#include "tessellation.h"

#include <string>
#include <vector>

namespace relief {

// The shape at (u, v) in [0, 1]^2 of its whole domain: derivatives are per unit of u and v.
void evaluate_parametric(shape_type type, const parametric_shape& shape, float u, float v, patch_sample& out);

// Bernstein evaluation of one patch at (u, v), second derivatives included; n from dP/du x dP/dv,
// or, where that vanishes (a collapsed edge), from a point a little towards the patch's centre.
void evaluate_bezier(const bezier_patch& patch, float u, float v, patch_sample& out);

// A sphere, torus or cylinder as a grid of faces of its domain (periodic directions wrap, the
// sphere's pole rows collapse onto one vertex each).
patch_surface parametric_patches(shape_type type, const parametric_shape& shape, const std::string& source,
                                 const std::string& object_name);

// Bezier patches as faces: corners with equal control points are one vertex, boundary curves with
// equal control points (either direction) are one edge. `patches` must outlive the result.
patch_surface bezier_patches(const bezier_patch_set& patches, const std::string& object_name);

// The patch surface of a sphere, torus, cylinder or Bezier object.
patch_surface object_patches(const scene_data& scene, const object_data& object);

// A .bpt file (count, then per patch "3 3" and 16 points); errors name the file and line.
bezier_patch_set load_bpt(const std::string& path);

// The lecture's B-spline curve subdivision, one step: each segment split at its midpoint (odd
// points, (p_i + p_i+1) / 2) and each old point moved to (p_i-1 + 6 p_i + p_i+1) / 8 (even points).
// The refined polygon (2n - 1 points from n) defines the same uniform cubic B-spline with twice the
// segments, and its points converge to the curve (their distance to it drops 4x a step).
std::vector<glm::vec4> subdivide_bspline(const std::vector<glm::vec4>& points);

// The uniform cubic B-spline at t in [0, segments], segments = points - 3 (x, y, z and radius).
glm::vec4 evaluate_bspline(const std::vector<glm::vec4>& points, float t);

// World-space bounds of a shape object (control hull for patches and curves, radius for curves).
void shape_bounds(const scene_data& scene, const object_data& object, vec3& lo, vec3& hi);

}  // namespace relief
