// The camera (perspective: pinhole or thin lens; or orthographic; both with near and far clip planes),
// its rays, its projection of world points onto the film (one place, for the dicer and the render), and
// the film size a camera's shape gives. Pixel (0, 0) is the top-left corner.
#pragma once

#include "scene.h"

#include <glm/gtc/constants.hpp>

#include <cmath>
#include <limits>

namespace relief {

struct ray_data {
  vec3 origin;
  vec3 direction;  // unit length
};

struct camera_model {
  vec3 position, forward, right, up;  // right-handed: forward = -z of the camera frame
  camera_projection projection = camera_projection::perspective;
  float tan_half_yfov = 0;  // perspective
  float half_height = 0;    // orthographic: half the film's vertical extent in world units
  float aspect = 1;
  float lens_radius = 0;
  float focus_distance = 1;
  float near_clip = 0;  // along `forward`: camera rays start on this plane
  float far_clip = 0;   // along `forward`: camera rays see nothing past this plane; 0: no far clip
  int width = 1, height = 1;
};

camera_model make_camera_model(const camera_data& camera, int width, int height);

struct film_size {
  int width = 0, height = 0;
  bool clamped = false;  // a side the camera's shape gave was held within [1, max_film_side]: not that shape
};

// The default film shaped by a camera made for `aspect` (width / height, > 0): the default height and
// the width that gives the shape; past max_film_side a side, the largest (or smallest) film of that
// shape, and where no film of [1, max_film_side] sides has it, `clamped`. (A glTF camera's film.)
film_size default_film_for_aspect(double aspect);

// The film's size with a width and a height asked for (--width, --height; 0: not asked) over the
// scene's. With one side asked for, a camera made for a shape (camera_data::aspect_ratio, a glTF
// camera's) gives the other, within [1, max_film_side], as it gave both when neither was. A film that
// could not keep the camera's shape within those bounds is warned of, naming what was asked and the
// size used.
film_size requested_film_size(const scene_data& scene, int width, int height);

// A world point in the camera's frame: x right, y up, z along the view (in front: z > 0).
inline vec3 camera_space(const camera_model& c, vec3 p) {
  const vec3 d = p - c.position;
  return {glm::dot(d, c.right), glm::dot(d, c.up), glm::dot(d, c.forward)};
}

// Where a camera-space point in front of the camera (q.z > 0) lies on the screen: [-1, 1] across the
// film, x right, y up; past +-1 when it is out of the frame. Perspective divides by depth;
// orthographic does not.
inline glm::vec2 screen_position(const camera_model& c, vec3 q) {
  if (c.projection == camera_projection::orthographic) return {q.x / (c.half_height * c.aspect), q.y / c.half_height};
  return {q.x / (q.z * c.tan_half_yfov * c.aspect), q.y / (q.z * c.tan_half_yfov)};
}

// The same point on the film, in pixels from its top-left corner.
inline glm::vec2 film_position(const camera_model& c, vec3 q) {
  const glm::vec2 s = screen_position(c, q);
  return {(s.x + 1) * 0.5f * c.width, (1 - s.y) * 0.5f * c.height};
}

// Pixels per world unit of a length facing the camera `distance` away: shrinking with distance under
// perspective, the same everywhere under orthographic.
inline float pixels_per_unit(const camera_model& c, float distance) {
  if (c.projection == camera_projection::orthographic) return c.height / (2 * c.half_height);
  return c.height / (2 * distance * c.tan_half_yfov);
}

// Half the width and height of what the camera sees at camera-space depth z, in world units, times
// `margin`: the sides of the view volume, a frustum under perspective and a box under orthographic.
inline glm::vec2 view_half_extent(const camera_model& c, float z, float margin = 1) {
  if (c.projection == camera_projection::orthographic) return glm::vec2(c.aspect, 1) * (margin * c.half_height);
  const float sy = margin * c.tan_half_yfov;
  return glm::vec2(sy * c.aspect, sy) * z;
}

// How far along a camera ray, from its origin (on the near plane), the far clip plane lies: hits past
// it are not seen. Infinity without a far clip.
inline float camera_ray_far_distance(const camera_model& c, const ray_data& ray) {
  if (!(c.far_clip > 0)) return std::numeric_limits<float>::infinity();
  return (c.far_clip - c.near_clip) / glm::dot(ray.direction, c.forward);
}

// A ray through film position (x, y) in pixels (continuous: pixel centres at i + 0.5), lens
// position `lens` in [0, 1)^2. Inline: once per sample, and a returned ray_data read back from
// memory in other widths than it was written stalled the tile loop.
inline ray_data generate_camera_ray(const camera_model& c, glm::vec2 film, glm::vec2 lens) {
  if (c.projection == camera_projection::orthographic) {
    // Parallel rays along the view, from the plane through the camera's position (then the near clip).
    const float sx = (2 * film.x / c.width - 1) * c.half_height * c.aspect, sy = (1 - 2 * film.y / c.height) * c.half_height;
    return {c.position + sx * c.right + sy * c.up + c.forward * c.near_clip, c.forward};
  }
  // Film position to [-1, 1] screen coordinates, y up.
  float sx = (2 * film.x / c.width - 1) * c.tan_half_yfov * c.aspect;
  float sy = (1 - 2 * film.y / c.height) * c.tan_half_yfov;
  vec3 direction = glm::normalize(c.forward + sx * c.right + sy * c.up);
  vec3 origin = c.position;
  if (c.lens_radius > 0) {
    // Thin lens: all rays through a film point meet on the plane of focus.
    float t = c.focus_distance / glm::dot(direction, c.forward);
    vec3 focus_point = c.position + direction * t;
    float r = c.lens_radius * std::sqrt(lens.x), phi = 2 * glm::pi<float>() * lens.y;
    origin = c.position + c.right * (r * std::cos(phi)) + c.up * (r * std::sin(phi));
    direction = glm::normalize(focus_point - origin);
  }
  // The near clip is a plane, as Blender's clip start and a rasterizer's znear: the ray starts where it
  // crosses it (the lens lies in the plane through the camera's position, so from there it is
  // near_clip / cos away along the ray).
  if (c.near_clip > 0) origin += direction * (c.near_clip / glm::dot(direction, c.forward));
  return {origin, direction};
}

}  // namespace relief
