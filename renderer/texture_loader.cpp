#include "texture_loader.h"

#include "atomic_write.h"
#include "log.h"
#include "read_file.h"
#include "scene_error.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <cstring>
#include <cstdlib>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <vector>

namespace relief {

// The MIP-mapped copy's record of texture_image's nonfinite_texels and negative_texels, in the one
// free-text field that its TIFF keeps ("relief:" attributes are dropped).
static const char* const texel_counts_format = "relief nonfinite_texels %llu negative_texels %llu";

static void require_texture_file(const std::string& path, const std::string& referenced_from, const std::string& where) {
  if (!std::filesystem::exists(path)) throw scene_error(referenced_from, where, "texture file not found: " + path);
  // A folder (or an empty name, which resolves to the scene's folder) read as "cannot read texture".
  if (std::filesystem::is_directory(path)) throw scene_error(referenced_from, where, "the texture is a folder, not an image file: " + path);
  // A texture file is read twice (hashed, then decoded): a FIFO's second read waited forever.
  if (!std::filesystem::is_regular_file(path))
    throw scene_error(referenced_from, where, "the texture is not a regular file (a FIFO, device or socket): " + path);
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

bool holds_float_pixels(const std::string& path) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) return false;
  auto input = OIIO::ImageInput::open(path);
  if (!input) {
    (void)OIIO::geterror();  // reading the file reports it
    return false;
  }
  const OIIO::TypeDesc format = input->spec().format;
  return format.basetype == OIIO::TypeDesc::FLOAT || format.basetype == OIIO::TypeDesc::HALF ||
         format.basetype == OIIO::TypeDesc::DOUBLE;
}

std::shared_ptr<const texture_image> load_texture_image(const std::string& path,
                                                        texture_colorspace colorspace,
                                                        const std::string& referenced_from,
                                                        const std::string& where) {
  require_texture_file(path, referenced_from, where);
  // Colour as stored: OpenImageIO multiplies a PNG's colour by its alpha unless asked not to, and a
  // base colour with alpha 0.2 rendered 5x too dark (glTF and PNG keep alpha unassociated).
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  OIIO::ImageBuf buffer(path, 0, 0, nullptr, &config);
  if (!buffer.read(0, 0, true, OIIO::TypeDesc::FLOAT))
    throw scene_error(referenced_from, where,
                      "cannot read texture " + path + ": " + buffer.geterror());
  if (buffer.roi() != buffer.roi_full()) {
    // An EXR whose pixels cover part of its image (a --region render): the rest is black, not
    // the data stretched over it.
    buffer = OIIO::ImageBufAlgo::crop(buffer, buffer.roi_full());
    if (buffer.has_error())
      throw scene_error(referenced_from, where, "cannot read texture " + path + ": " + buffer.geterror());
  }
  const OIIO::ImageSpec& spec = buffer.spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
    throw scene_error(referenced_from, where, "texture " + path + " is empty");
  auto channel_list = [&] {
    std::string names;
    for (int c = 0; c < spec.nchannels; ++c) names += std::string(c ? ", " : "") + std::string(spec.channel_name(c));
    return names;
  };
  // Two channels are read as grey and alpha (as PNG stores them): right for a roughness or height
  // map's first channel, but R and G meant as colour or a normal map read as grey. Said once here.
  if (spec.nchannels == 2 && spec.alpha_channel != 1)
    log_warning(referenced_from + ": " + where + ": texture " + path + " has two channels (" + channel_list() +
                "), the second not named alpha: Relief reads them as grey and alpha (a colour or normal map needs RGB)");
  if (buffer.nsubimages() > 1)
    log_warning(referenced_from + ": " + where + ": texture " + path + " has " + std::to_string(buffer.nsubimages()) +
                " parts (subimages); Relief reads the first, with channels " + channel_list());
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
  std::string bytes;
  try {
    bytes = read_file(path);  // the one reader of whole input files
  } catch (const scene_error& e) {
    throw scene_error(referenced_from, where, "cannot read texture " + path + ": " + e.problem);
  }
  // The seed names what else the copy depends on: the colourspace it is decoded in, and this
  // scheme's version (raise it when decoding or MIP-map making changes what a file turns into).
  // 2: copies record the source's NaN and infinite texels; 3: colour is read unassociated from alpha,
  // and a partial data window is placed in its display window; 4: copies record negative texels too
  const uint64_t version = 4;
  uint64_t seed = 0xcbf29ce484222325ULL ^ (version << 32) ^ (uint64_t(colorspace) + 1);
  return "file-" + stable_hash(bytes.data(), bytes.size(), seed);
}

std::string mipmap_cache_path(const std::string& key) {
  // The suffix names the copy's form: copies from before their tiles were stored uncompressed (plain
  // `.tx`), before they ended in a record of their size and checksum (`.raw.tx`), or when that
  // checksum read 4 KiB of every 64 KiB (`.raw.sized.tx`), are not read.
  return (std::filesystem::path(texture_cache_folder()) / (key + ".raw.summed.tx")).string();
}

// A copy ends in a record of its length and a checksum, appended when it is made (TIFF readers find
// everything by offsets and never read it): a copy cut short by 100,000 bytes had lost its last MIP
// levels and still opened, rendering other pixels without a word.
static const char* const copy_record_format = "relief-tx %020llu %16s\n";  // the hash has 16 hex digits
constexpr size_t copy_record_size = 48;  // the format's length: 10 + 20 + 1 + 16 + 1

// A checksum of the whole of the first `size` bytes: FNV-1a over 64-bit words in four lanes, which
// run side by side (one lane is a chain of dependent multiplies), read in 1 MiB blocks. The default
// scene's 17 MB copy, in the page cache: 2.1 ms (one lane: about 12 ms); the check it replaced read
// 4 KiB of every 64 KiB in 0.9 ms and missed an overwrite between its samples. "" on a read error.
static std::string copy_checksum(const std::string& path, uintmax_t size) {
  constexpr uint64_t prime = 0x100000001b3ULL;
  uint64_t lanes[4] = {0xcbf29ce484222325ULL, 1, 2, 3};
  std::ifstream file(path, std::ios::binary);
  std::vector<char> block(size_t(1) << 20);  // a multiple of the lanes' 32 bytes
  for (uintmax_t done = 0; done < size;) {
    const size_t count = size_t(std::min<uintmax_t>(block.size(), size - done));
    if (!file.read(block.data(), std::streamsize(count))) return "";
    size_t i = 0;
    for (; i + 32 <= count; i += 32) {
      uint64_t words[4];
      std::memcpy(words, block.data() + i, 32);
      for (int k = 0; k < 4; ++k) lanes[k] = (lanes[k] ^ words[k]) * prime;
    }
    for (; i < count; ++i) lanes[0] = (lanes[0] ^ uint64_t((unsigned char)block[i])) * prime;  // the file's last bytes
    done += count;
  }
  return stable_hash(lanes, sizeof lanes);
}

static bool append_copy_record(const std::string& path) {
  std::error_code ec;
  const uintmax_t size = std::filesystem::file_size(path, ec);
  const std::string hash = ec ? "" : copy_checksum(path, size);
  if (hash.empty()) return false;
  char record[copy_record_size + 1];
  std::snprintf(record, sizeof record, copy_record_format, (unsigned long long)size, hash.c_str());
  std::ofstream file(path, std::ios::binary | std::ios::app);
  return file.write(record, std::streamsize(copy_record_size)) && file.flush();
}

// What is wrong with the copy's record of itself, or "". A copy checked once in this run is not read
// again while its size and time stay the same (--frames loads the scene once per frame).
static std::string damage_to_copy_record(const std::string& path, uintmax_t size) {
  namespace fs = std::filesystem;
  static std::mutex mutex;
  static std::map<std::string, std::pair<uintmax_t, fs::file_time_type>> checked;
  std::error_code ec;
  const fs::file_time_type time = fs::last_write_time(path, ec);
  {
    std::lock_guard<std::mutex> lock(mutex);
    auto found = checked.find(path);
    if (!ec && found != checked.end() && found->second == std::make_pair(size, time)) return "";
  }
  char record[copy_record_size + 1] = {};
  std::ifstream file(path, std::ios::binary);
  if (size < copy_record_size || !file.seekg(std::streamoff(size - copy_record_size)) || !file.read(record, copy_record_size))
    return "it has " + std::to_string(size) + " bytes, too few to end in the record of its size";
  unsigned long long recorded = 0;
  char hash[17] = {};
  if (std::sscanf(record, "relief-tx %20llu %16s", &recorded, hash) != 2) return "it does not end in the record of its size (cut short?)";
  if (recorded != size - copy_record_size)
    return "it has " + std::to_string(size - copy_record_size) + " bytes of image, its record says " + std::to_string(recorded);
  if (copy_checksum(path, recorded) != hash) return "its bytes do not match their checksum";
  std::lock_guard<std::mutex> lock(mutex);
  if (!ec) checked[path] = {size, time};
  return "";
}

// Why the cached copy at `path` cannot be used, or "" when it can. Relief's own writes never leave a
// partial copy (they are renamed into place whole), but a copy damaged since (cut short, emptied, a
// folder in its place) had rendered as OpenImageIO's error colour, magenta, in every later run.
static std::string damage_to_cached_copy(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return "it is not a file";
  auto input = OIIO::ImageInput::open(path);
  if (!input) return "it does not open as an image: " + OIIO::geterror();
  // Every level's tiles are stored whole, uncompressed: the file is at least that long.
  uintmax_t tile_bytes = 0;
  OIIO::ImageSpec level;
  for (int m = 0; input->seek_subimage(0, m, level); ++m) {
    if (level.tile_width <= 0 || level.tile_height <= 0) return "its level " + std::to_string(m) + " is not tiled";
    const uintmax_t tiles = uintmax_t((level.width + level.tile_width - 1) / level.tile_width) *
                            uintmax_t((level.height + level.tile_height - 1) / level.tile_height);
    tile_bytes += tiles * level.tile_bytes();
  }
  input->geterror();
  const uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec || size < tile_bytes)
    return "it has " + std::to_string(ec ? 0 : size) + " bytes, fewer than its tiles' " + std::to_string(tile_bytes);
  return damage_to_copy_record(path, size);
}

cached_texture find_cached_mipmap(const std::string& key) {
  namespace fs = std::filesystem;
  fs::path target = mipmap_cache_path(key);
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(target, ec))) return {};
  const std::string damage = damage_to_cached_copy(target.string());
  if (!damage.empty()) {
    log_warning(target.string() + ": the cached MIP-mapped texture is damaged (" + damage + "): it is made again");
    fs::remove_all(target, ec);  // the cache's own name: whatever is there is not a copy anyone can use
    if (ec) throw scene_error(target.string(), "", "cannot remove the damaged cached texture: " + ec.message());
    return {};
  }
  auto input = OIIO::ImageInput::open(target.string());
  if (!input) {
    OIIO::geterror();
    return {};
  }
  const OIIO::ImageSpec& spec = input->spec();
  unsigned long long nonfinite = 0, negative = 0;  // no record: none of either
  std::sscanf(spec.get_string_attribute("ImageDescription").c_str(), texel_counts_format, &nonfinite, &negative);
  return {target.string(), spec.width, spec.height, nonfinite, negative};
}

std::string texture_cache_folder() {
  namespace fs = std::filesystem;
  static std::mutex mutex;
  static std::string folder;
  std::lock_guard<std::mutex> lock(mutex);
  if (!folder.empty()) return folder;
  auto usable = [](const fs::path& c) {
    std::error_code ec;
    fs::create_directories(c, ec);
    return fs::is_directory(c, ec) && access(c.c_str(), W_OK) == 0;
  };
  // The folder the user names is the one they mean: when it cannot be used, that is an error, not a
  // quiet fall back to another (which had filled $HOME/.cache unasked). A folder that exists but
  // cannot be written to serves the copies it holds (a farm's shared cache); making another fails.
  if (const char* env = std::getenv("RELIEF_TEXTURE_CACHE"); env && *env) {
    std::error_code ec;
    if (!usable(env) && !fs::is_directory(env, ec))
      throw scene_error(env, "", "RELIEF_TEXTURE_CACHE names this folder for the texture cache, but it is not a folder and cannot be made one");
    return folder = env;
  }
  std::vector<fs::path> candidates;
  // The XDG base directory spec: a relative XDG_CACHE_HOME is invalid and ignored.
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && fs::path(xdg).is_absolute())
    candidates.push_back(fs::path(xdg) / "relief" / "textures");
  if (const char* home = std::getenv("HOME"); home && *home) candidates.push_back(fs::path(home) / ".cache" / "relief" / "textures");
  std::error_code ec;
  const fs::path temporary = fs::temp_directory_path(ec);
  if (!ec) candidates.push_back(temporary / "relief-textures");
  std::string tried;
  for (const fs::path& c : candidates) {
    if (usable(c)) return folder = c.string();
    tried += (tried.empty() ? "" : ", ") + c.string();
  }
  throw std::runtime_error("no writable folder for the texture cache (tried " + tried + "): set RELIEF_TEXTURE_CACHE to one");
}

std::string make_mipmap(const texture_image& image, const std::string& key, const std::string& source) {
  namespace fs = std::filesystem;
  fs::path target = mipmap_cache_path(key);
  if (!find_cached_mipmap(key).file.empty()) return target.string();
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
  if (image.nonfinite_texels > 0 || image.negative_texels > 0) {
    char counts[96];
    std::snprintf(counts, sizeof counts, texel_counts_format, (unsigned long long)image.nonfinite_texels,
                  (unsigned long long)image.negative_texels);
    spec.attribute("ImageDescription", counts);
  }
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
  if (access(target.parent_path().c_str(), W_OK) != 0)  // a read-only cache serves its copies, but takes no new one
    throw scene_error(source, "", "cannot make a MIP-mapped texture in " + target.parent_path().string() +
                                      ": the folder is read-only (a RELIEF_TEXTURE_CACHE shared read-only must already hold every copy)");
  // Another run may make the same file at the same time: each writes privately, then renames.
  write_atomically(target.string(), [&](const std::string& temporary) {
    std::stringstream log;
    if (!OIIO::ImageBufAlgo::make_texture(OIIO::ImageBufAlgo::MakeTxTexture, buffer, temporary, config, &log)) {
      // libtiff's reasons come as several lines about the temporary file; the first says enough,
      // and a full disk, the likely cause, is said plainly.
      std::string reason = OIIO::geterror() + log.str();
      reason = reason.substr(0, reason.find('\n'));
      std::error_code ec;
      const fs::space_info space = fs::space(target.parent_path(), ec);
      const uintmax_t needed = uintmax_t(values.size()) * sizeof(float) * 4 / 3;  // the MIP chain
      if (!ec && space.available < needed)  // then the reason is libtiff's about a temporary file
        reason = "the disk is full (" + std::to_string(space.available) + " bytes free, the copy needs about " +
                 std::to_string(needed) + ")";
      throw scene_error(source, "", "cannot make a MIP-mapped texture in " + target.parent_path().string() + ": " + reason);
    }
    if (!append_copy_record(temporary))
      throw scene_error(source, "", "cannot make a MIP-mapped texture in " + target.parent_path().string() +
                                        ": cannot write the record of its size (is the disk full?)");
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
