#include "film.h"

#include "atomic_write.h"

#include <OpenImageIO/imageio.h>

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <stdexcept>

namespace relief {

namespace fs = std::filesystem;

void check_output_path(const std::string& path) {
  if (path.empty()) throw std::runtime_error("the output path is empty");
  fs::path folder = fs::path(path).parent_path();
  if (folder.empty()) folder = ".";
  if (!fs::is_directory(folder)) throw std::runtime_error(path + ": output folder does not exist: " + folder.string());
  if (access(folder.c_str(), W_OK) != 0) throw std::runtime_error(path + ": output folder is not writable: " + folder.string());
  if (fs::is_directory(path)) throw std::runtime_error(path + ": is a directory");
}

void check_output_path(const std::string& path, const std::vector<std::string>& extensions, const std::string& what) {
  check_output_path(path);
  std::string extension = fs::path(path).extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (std::find(extensions.begin(), extensions.end(), extension) == extensions.end()) throw std::runtime_error(path + ": " + what);
}

void check_exr_output_path(const std::string& path) {
  check_output_path(path, {".exr"}, "the render's 16 channels (beauty and AOVs) need an .exr file; --png writes a preview");
}

static void write_image(const std::string& path, const OIIO::ImageSpec& spec, const void* pixels, OIIO::TypeDesc type) {
  auto out = OIIO::ImageOutput::create(path);
  if (!out) throw std::runtime_error(path + ": cannot create an image writer: " + OIIO::geterror());
  if (!out->open(path, spec)) throw std::runtime_error(path + ": cannot open for writing: " + out->geterror());
  if (!out->write_image(type, pixels)) throw std::runtime_error(path + ": write failed: " + out->geterror());
  if (!out->close()) throw std::runtime_error(path + ": close failed: " + out->geterror());
}

void write_exr(const film& f, const std::string& path, const film_metadata& metadata, pixel_region region) {
  const int channels = 16;
  if (region.whole()) region = {0, 0, f.width, f.height};
  OIIO::ImageSpec spec(region.x1 - region.x0, region.y1 - region.y0, channels, OIIO::TypeDesc::FLOAT);
  spec.x = region.x0, spec.y = region.y0;
  spec.full_x = 0, spec.full_y = 0, spec.full_width = f.width, spec.full_height = f.height;
  spec.channelnames = {"R", "G", "B", "A", "albedo.R", "albedo.G", "albedo.B", "N.X", "N.Y", "N.Z", "Z", "dicing",
                      "Ng.X", "Ng.Y", "Ng.Z", "displacement"};
  spec.alpha_channel = 3;
  spec.z_channel = 10;
  spec.attribute("compression", "zip");
  for (const auto& [key, value] : metadata) spec.attribute("relief:" + key, value);
  std::vector<float> pixels(size_t(spec.width) * spec.height * channels);
  for (size_t j = 0; j < size_t(spec.width) * spec.height; ++j) {
    size_t i = size_t(region.y0 + int(j) / spec.width) * f.width + size_t(region.x0 + int(j) % spec.width);
    float* p = &pixels[j * channels];
    p[0] = f.color[i].x, p[1] = f.color[i].y, p[2] = f.color[i].z, p[3] = 1;
    p[4] = f.albedo[i].x, p[5] = f.albedo[i].y, p[6] = f.albedo[i].z;
    p[7] = f.normal[i].x, p[8] = f.normal[i].y, p[9] = f.normal[i].z;
    p[10] = f.depth[i];
    p[11] = f.dicing[i];
    p[12] = f.geometric_normal[i].x, p[13] = f.geometric_normal[i].y, p[14] = f.geometric_normal[i].z;
    p[15] = f.displacement[i];
  }
  write_atomically(path, [&](const std::string& temporary) {
    write_image(temporary, spec, pixels.data(), OIIO::TypeDesc::FLOAT);
  });
}

float linear_to_srgb(float c) {
  c = std::clamp(c, 0.0f, 1.0f);
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1 / 2.4f) - 0.055f;
}

void write_png_preview(const film& f, const std::string& path) {
  OIIO::ImageSpec spec(f.width, f.height, 3, OIIO::TypeDesc::UINT8);
  std::vector<unsigned char> pixels(size_t(f.width) * f.height * 3);
  for (size_t i = 0; i < f.color.size(); ++i)
    for (int k = 0; k < 3; ++k) pixels[3 * i + k] = (unsigned char)std::lround(255 * linear_to_srgb(f.color[i][k]));
  write_atomically(path, [&](const std::string& temporary) {
    write_image(temporary, spec, pixels.data(), OIIO::TypeDesc::UINT8);
  });
}

}  // namespace relief
