#include "camera.h"

#include "log.h"
#include "scene_error.h"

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
  m.far_clip = camera.far_clip;
  return m;
}

namespace {

// A warning about the film, naming the scene's file where there is one.
void warn_of_film(const scene_data& scene, const std::string& message) {
  log_warning(scene.path.empty() ? message : scene.path + ": " + message);
}

// What a warning about the camera's shape calls it: its glTF key where known.
std::string aspect_ratio_name(const camera_data& camera) {
  return (camera.aspect_ratio_source.empty() ? "the camera's aspect ratio" : camera.aspect_ratio_source) + " " +
         number_text(camera.aspect_ratio);
}

}  // namespace

film_size default_film_for_aspect(double aspect) {
  constexpr double largest = max_film_side;
  const double default_height = film_settings{}.height;
  double width = std::round(default_height * aspect), height = default_height;
  if (width > largest) width = largest, height = std::max(1.0, std::round(largest / aspect));
  if (width < 1) width = 1, height = std::min(largest, std::round(1 / aspect));
  return {int(width), int(height), std::abs(width / height / aspect - 1) > 0.01};
}

film_size requested_film_size(const scene_data& scene, int width, int height) {
  film_size size{width > 0 ? width : scene.film.width, height > 0 ? height : scene.film.height};
  const double aspect = scene.camera ? scene.camera->aspect_ratio : 0;
  if (!(aspect > 0)) return size;
  if (width <= 0 && height <= 0) {
    // The film the camera shaped at import (a glTF file renders on no other): said here, where the
    // size is final, as --width or --height would have replaced it.
    const film_size shaped = default_film_for_aspect(aspect);
    if (shaped.clamped && size.width == shaped.width && size.height == shaped.height) {
      size.clamped = true;
      warn_of_film(scene, aspect_ratio_name(*scene.camera) + " cannot be met within " +
                  std::to_string(max_film_side) + " pixels a side; the film is " + std::to_string(size.width) + "x" +
                  std::to_string(size.height));
    }
    return size;
  }
  if (width > 0 && height > 0) return size;  // both asked for: as asked
  const bool width_asked = width > 0;
  const double other = width_asked ? width / aspect : height * aspect;
  const double rounded = std::round(other);
  (width_asked ? size.height : size.width) = int(std::clamp(rounded, 1.0, double(max_film_side)));
  if (rounded < 1 || rounded > max_film_side) {
    size.clamped = true;
    warn_of_film(scene, aspect_ratio_name(*scene.camera) + " with " + (width_asked ? "--width " : "--height ") +
                std::to_string(width_asked ? width : height) + " asks for a " + (width_asked ? "height" : "width") + " of " +
                number_text(other) + " pixels, outside [1, " + std::to_string(max_film_side) + "]; the film is " +
                std::to_string(size.width) + "x" + std::to_string(size.height) + ", not the camera's shape");
  }
  return size;
}

}  // namespace relief
