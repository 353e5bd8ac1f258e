// The perspective camera (pinhole or thin lens, with a near clip plane) and its rays, and the film size
// a camera's shape gives. Pixel (0, 0) is the top-left corner.
#pragma once

#include "scene.h"

#include <glm/gtc/constants.hpp>

#include <cmath>

namespace relief {

struct ray_data {
  vec3 origin;
  vec3 direction;  // unit length
};

struct camera_model {
  vec3 position, forward, right, up;  // right-handed: forward = -z of the camera frame
  float tan_half_yfov = 0;
  float aspect = 1;
  float lens_radius = 0;
  float focus_distance = 1;
  float near_clip = 0;  // along `forward`: camera rays start on this plane
  int width = 1, height = 1;
};

camera_model make_camera_model(const camera_data& camera, int width, int height);

// The film's size with a width and a height asked for (--width, --height; 0: not asked) over the
// scene's. With one side asked for, a camera made for a shape (camera_data::aspect_ratio, a glTF
// camera's) gives the other, within [1, 2^15], as it gave both when neither was.
struct film_size {
  int width = 0, height = 0;
};
film_size requested_film_size(const scene_data& scene, int width, int height);

// A world point in the camera's frame: x right, y up, z along the view (in front: z > 0).
inline vec3 camera_space(const camera_model& c, vec3 p) {
  const vec3 d = p - c.position;
  return {glm::dot(d, c.right), glm::dot(d, c.up), glm::dot(d, c.forward)};
}

// Where a camera-space point in front of the camera (q.z > 0) lies on the film, in pixels from its
// top-left corner; past the film's edges when it is out of the frame.
inline glm::vec2 film_position(const camera_model& c, vec3 q) {
  const float sx = q.x / (q.z * c.tan_half_yfov * c.aspect), sy = q.y / (q.z * c.tan_half_yfov);
  return {(sx + 1) * 0.5f * c.width, (1 - sy) * 0.5f * c.height};
}

// A ray through film position (x, y) in pixels (continuous: pixel centres at i + 0.5), lens
// position `lens` in [0, 1)^2. Inline: once per sample, and a returned ray_data read back from
// memory in other widths than it was written stalled the tile loop.
inline ray_data generate_camera_ray(const camera_model& c, glm::vec2 film, glm::vec2 lens) {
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
