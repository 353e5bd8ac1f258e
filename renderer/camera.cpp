#include "camera.h"

namespace relief {

camera_model make_camera_model(const camera_data& camera, int width, int height) {
  camera_model m;
  m.position = camera.from;
  m.forward = glm::normalize(camera.to - camera.from);
  m.right = glm::normalize(glm::cross(m.forward, camera.up));
  m.up = glm::cross(m.right, m.forward);
  m.tan_half_yfov = std::tan(glm::radians(camera.yfov) * 0.5f);
  m.width = width;
  m.height = height;
  m.aspect = float(width) / float(height);
  m.lens_radius = camera.aperture * 0.5f;
  m.focus_distance = camera.focus_distance > 0 ? camera.focus_distance : glm::length(camera.to - camera.from);
  return m;
}

}  // namespace relief
