#include "texture_loader.h"

#include "atomic_write.h"
#include "scene_error.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <vector>
#include <mutex>

namespace relief {

// The MIP-mapped copy's record of texture_image::nonfinite_texels, in the one free-text field that
// its TIFF keeps ("relief:" attributes are dropped): "relief nonfinite_texels N".
static const char* const nonfinite_prefix = "relief nonfinite_texels ";

static void require_texture_file(const std::string& path, const std::string& referenced_from, const std::string& where) {
  if (!std::filesystem::exists(path)) throw scene_error(referenced_from, where, "texture file not found: " + path);
  // A folder (or an empty name, which resolves to the scene's folder) read as "cannot read texture".
  if (std::filesystem::is_directory(path)) throw scene_error(referenced_from, where, "the texture is a folder, not an image file: " + path);
}

// Expand 1-4 channel float pixels to RGBA (grey to RGB, missing alpha to 1), decoding sRGB colour.
static std::shared_ptr<texture_image> to_rgba(const float* pixels, int width, int height,
                                              int channels, texture_colorspace colorspace) {
  auto image = std::make_shared<texture_image>();
  image->width = width;
  image->height = height;
  image->texels.resize(size_t(width) * height);
  for (size_t i = 0; i < image->texels.size(); ++i) {
    const float* p = pixels + i * channels;
    glm::vec4 c;
    if (channels == 1) c = {p[0], p[0], p[0], 1};
    else if (channels == 2) c = {p[0], p[0], p[0], p[1]};
    else if (channels == 3) c = {p[0], p[1], p[2], 1};
    else c = {p[0], p[1], p[2], p[3]};
    if (colorspace == texture_colorspace::srgb)
      for (int k = 0; k < 3; ++k) c[k] = srgb_to_linear(c[k]);
    bool finite = true;
    for (int k = 0; k < 4; ++k)
      if (!std::isfinite(c[k])) c[k] = 0, finite = false;  // NaN/Inf texels would poison the film
    image->nonfinite_texels += !finite;
    image->negative_texels += c.r < 0 || c.g < 0 || c.b < 0;
    image->texels[i] = c;
  }
  return image;
}

std::shared_ptr<const texture_image> load_texture_image(const std::string& path,
                                                        texture_colorspace colorspace,
                                                        const std::string& referenced_from,
                                                        const std::string& where) {
  require_texture_file(path, referenced_from, where);
  OIIO::ImageBuf buffer(path);
  if (!buffer.read(0, 0, true, OIIO::TypeDesc::FLOAT))
    throw scene_error(referenced_from, where,
                      "cannot read texture " + path + ": " + buffer.geterror());
  const OIIO::ImageSpec& spec = buffer.spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
    throw scene_error(referenced_from, where, "texture " + path + " is empty");
  int channels = std::min(spec.nchannels, 4);
  std::vector<float> pixels(size_t(spec.width) * spec.height * channels);
  OIIO::ROI roi = buffer.roi();
  roi.chbegin = 0;
  roi.chend = channels;
  buffer.get_pixels(roi, OIIO::TypeDesc::FLOAT, pixels.data());
  return to_rgba(pixels.data(), spec.width, spec.height, channels, colorspace);
}

std::shared_ptr<const texture_image> make_texture_image(const unsigned char* pixels, int width,
                                                        int height, int channels, int bits,
                                                        texture_colorspace colorspace) {
  size_t count = size_t(width) * height * channels;
  std::vector<float> values(count);
  for (size_t i = 0; i < count; ++i) {
    if (bits == 16) {
      uint16_t v;
      std::memcpy(&v, pixels + 2 * i, 2);
      values[i] = v / 65535.0f;
    } else {
      values[i] = pixels[i] / 255.0f;
    }
  }
  return to_rgba(values.data(), width, height, channels, colorspace);
}

std::string stable_hash(const void* data, size_t size, uint64_t seed) {
  // FNV-1a over 8-byte words, then the tail bytes: textures hash 8x faster than byte by byte.
  uint64_t h = seed;
  const unsigned char* bytes = static_cast<const unsigned char*>(data);
  size_t i = 0;
  for (; i + 8 <= size; i += 8) {
    uint64_t word;
    std::memcpy(&word, bytes + i, 8);
    h = (h ^ word) * 0x100000001b3ULL;
  }
  for (; i < size; ++i) h = (h ^ bytes[i]) * 0x100000001b3ULL;
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", (unsigned long long)h);
  return text;
}

std::string file_texture_key(const std::string& path, texture_colorspace colorspace, const std::string& referenced_from,
                             const std::string& where) {
  require_texture_file(path, referenced_from, where);
  std::error_code error;
  const uintmax_t size = std::filesystem::file_size(path, error);
  std::vector<char> bytes(error ? 0 : size_t(size));
  std::ifstream file(path, std::ios::binary);
  if (error || !file.read(bytes.data(), std::streamsize(bytes.size())))
    throw scene_error(referenced_from, where, "cannot read texture " + path);
  // The seed names what else the copy depends on: the colourspace it is decoded in, and this
  // scheme's version (raise it when decoding or MIP-map making changes what a file turns into).
  const uint64_t version = 2;  // 2: copies record the source's NaN and infinite texels
  uint64_t seed = 0xcbf29ce484222325ULL ^ (version << 32) ^ (uint64_t(colorspace) + 1);
  return "file-" + stable_hash(bytes.data(), bytes.size(), seed);
}

std::string mipmap_cache_path(const std::string& key) {
  // The suffix names the tiles' storage: copies from before they were stored uncompressed (plain
  // `.tx`) are not read any more.
  return (std::filesystem::path(texture_cache_folder()) / (key + ".raw.tx")).string();
}

cached_texture find_cached_mipmap(const std::string& key) {
  namespace fs = std::filesystem;
  fs::path target = mipmap_cache_path(key);
  if (!fs::exists(target)) return {};
  auto input = OIIO::ImageInput::open(target.string());
  if (!input) {
    OIIO::geterror();  // an unreadable copy (a crash mid-write cannot leave one): made again
    return {};
  }
  const OIIO::ImageSpec& spec = input->spec();
  const std::string description = spec.get_string_attribute("ImageDescription");
  const bool counted = description.rfind(nonfinite_prefix, 0) == 0;
  return {target.string(), spec.width, spec.height,
          counted ? std::strtoull(description.c_str() + std::strlen(nonfinite_prefix), nullptr, 10) : 0};
}

std::string texture_cache_folder() {
  namespace fs = std::filesystem;
  static std::mutex mutex;
  static std::string folder;
  std::lock_guard<std::mutex> lock(mutex);
  if (!folder.empty()) return folder;
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("RELIEF_TEXTURE_CACHE")) candidates.push_back(env);
  if (const char* xdg = std::getenv("XDG_CACHE_HOME")) candidates.push_back(fs::path(xdg) / "relief" / "textures");
  if (const char* home = std::getenv("HOME")) candidates.push_back(fs::path(home) / ".cache" / "relief" / "textures");
  candidates.push_back(fs::temp_directory_path() / "relief-textures");
  for (const fs::path& c : candidates) {
    std::error_code ec;
    fs::create_directories(c, ec);
    if (fs::is_directory(c) && access(c.c_str(), W_OK) == 0) return folder = c.string();
  }
  throw scene_error("", "", "no writable folder for the texture cache (set RELIEF_TEXTURE_CACHE)");
}

std::string make_mipmap(const texture_image& image, const std::string& key, const std::string& source) {
  namespace fs = std::filesystem;
  fs::path target = mipmap_cache_path(key);
  if (fs::exists(target)) return target.string();
  // The file keeps only the channels that carry something: grey opaque images one, opaque colour
  // three. A height map's tiles are then a quarter as big, for the tile caches and the CPU's.
  bool grey = true, opaque = true;
  for (const glm::vec4& t : image.texels) {
    grey = grey && t.r == t.g && t.r == t.b;
    opaque = opaque && t.a == 1;
  }
  const int channels = !opaque ? 4 : grey ? 1 : 3;
  std::vector<float> values;
  values.reserve(image.texels.size() * size_t(channels));
  for (const glm::vec4& t : image.texels)
    for (int k = 0; k < channels; ++k) values.push_back(t[k]);
  OIIO::ImageSpec spec(image.width, image.height, channels, OIIO::TypeDesc::FLOAT);
  if (channels == 1) spec.channelnames = {"Y"};
  if (channels == 3) spec.channelnames = {"R", "G", "B"};
  if (channels == 4) spec.channelnames = {"R", "G", "B", "A"};
  spec.alpha_channel = -1;  // alpha is data here (a cut-out mask), never premultiplied
  // Kept so that a later run, which reads this copy and not the source, still warns about them.
  if (image.nonfinite_texels > 0) spec.attribute("ImageDescription", nonfinite_prefix + std::to_string(image.nonfinite_texels));
  OIIO::ImageBuf buffer(spec, values.data());
  OIIO::ImageSpec config;
  config.tile_width = config.tile_height = 64;
  config.attribute("maketx:filtername", "box");
  config.attribute("maketx:fixnan", "box3");
  config.attribute("maketx:forcefloat", 1);
  // Uncompressed tiles: each thread's TextureSystem reads every tile it touches for itself, so a
  // zip tile is inflated once per thread. Tessellating the default scene on 2 threads spent 88.7 M
  // instructions reading its height map's zip tiles (52.1 M on one thread), 6.0 M reading them
  // uncompressed; the colour texture's first reads cost each rendering thread 122 M. The price is
  // disk: that scene's two copies take 18.5 MB instead of 1.5 MB.
  config.attribute("compression", "none");
  // Another run may make the same file at the same time: each writes privately, then renames.
  write_atomically(target.string(), [&](const std::string& temporary) {
    std::stringstream log;
    if (!OIIO::ImageBufAlgo::make_texture(OIIO::ImageBufAlgo::MakeTxTexture, buffer, temporary, config, &log))
      throw scene_error(source, "", "cannot make a MIP-mapped texture in " + target.parent_path().string() + ": " +
                                        OIIO::geterror() + log.str());
  });
  return target.string();
}

OIIO::TextureSystem* shared_texture_system() {
  static OIIO::TextureSystem* system = [] {
    OIIO::TextureSystem* ts = OIIO::TextureSystem::create(true);
    ts->attribute("max_memory_MB", 2048.0f);
    ts->attribute("autotile", 64);
    // Lookups that carry a random sample (texture_footprint::level_sample) read one of the two MIP
    // levels instead of blending them (bit 1): on the default scene OIIO's bilinear interpolations drop
    // from 2.7 M to 1.9 M and the render runs 8-11% faster, for 0.02% more RMS error at 32 spp. Bit 2
    // would also pick one anisotropic probe, no faster here, and at 1 spp it left a grazing
    // checkerboard 280x noisier. Lookups without a sample are unchanged.
    ts->attribute("stochastic", 1);
    return ts;
  }();
  return system;
}

texture_binding bind_texture_file(const std::string& file) {
  texture_binding b;
  b.system = shared_texture_system();
  b.handle = b.system->get_texture_handle(OIIO::ustring(file));
  if (!b.system->get_texture_info(b.handle, nullptr, 0, OIIO::ustring("channels"), OIIO::TypeInt, &b.channels))
    b.channels = 4;  // unreadable: every lookup then fails and says so
  return b;
}

}  // namespace relief
