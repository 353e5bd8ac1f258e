#include "camera.h"

#include <algorithm>

namespace relief {

camera_model make_camera_model(const camera_data& camera, int width, int height) {
  camera_model m;
  m.position = camera.from;
  m.forward = glm::normalize(camera.to - camera.from);
  m.right = glm::normalize(glm::cross(m.forward, camera.up));
  m.up = glm::cross(m.right, m.forward);
  m.projection = camera.projection;
  m.tan_half_yfov = std::tan(glm::radians(camera.yfov) * 0.5f);
  m.half_height = camera.ortho_height * 0.5f;
  m.width = width;
  m.height = height;
  m.aspect = float(width) / float(height);
  // Orthographic cameras are pinholes here (the scene loader warns of an aperture).
  m.lens_radius = camera.projection == camera_projection::orthographic ? 0 : camera.aperture * 0.5f;
  m.focus_distance = camera.focus_distance > 0 ? camera.focus_distance : glm::length(camera.to - camera.from);
  m.near_clip = camera.near_clip;
  return m;
}

film_size requested_film_size(const scene_data& scene, int width, int height) {
  film_size size{width > 0 ? width : scene.film.width, height > 0 ? height : scene.film.height};
  const double aspect = scene.camera ? scene.camera->aspect_ratio : 0;
  if (!(aspect > 0) || (width > 0) == (height > 0)) return size;
  constexpr double largest = 1 << 15;  // the largest film side --width and a scene file's film take
  if (width > 0) size.height = int(std::clamp(std::round(width / aspect), 1.0, largest));
  else size.width = int(std::clamp(std::round(height * aspect), 1.0, largest));
  return size;
}

}  // namespace relief
