// Reads image files (PNG, JPEG, EXR, HDR, TIFF, ... through OpenImageIO) into linear RGBA
// `texture_image`s, decoding sRGB when asked. Errors are scene_errors naming the file.
#pragma once

#include "texture.h"

#include <OpenImageIO/texture.h>

#include <memory>
#include <string>

namespace relief {

// `referenced_from` is the scene file named in messages; `where` its JSON path.
std::shared_ptr<const texture_image> load_texture_image(const std::string& path,
                                                        texture_colorspace colorspace,
                                                        const std::string& referenced_from,
                                                        const std::string& where);

// Whether the file stores floating-point pixels (EXR, HDR, float TIFF, ...): such files hold linear
// values. False when it cannot be opened; reading it reports why.
bool holds_float_pixels(const std::string& path);

// The folder of MIP-mapped texture copies: $RELIEF_TEXTURE_CACHE, else $XDG_CACHE_HOME/relief/textures,
// else $HOME/.cache/relief/textures, else <temp>/relief-textures. Created on first use.
std::string texture_cache_folder();

// A tiled, MIP-mapped, linear float copy of `image` with uncompressed tiles (made with OIIO's
// make_texture, as `maketx` does), named by `key` (a stable hash of where the texels came from) in
// the cache folder and reused by later runs. Returns its path; throws scene_error naming `source`
// when it cannot be made.
std::string make_mipmap(const texture_image& image, const std::string& key, const std::string& source);

// A stable 64-bit FNV-1a hash (over 8-byte words) as hex, for cache keys.
std::string stable_hash(const void* data, size_t size, uint64_t seed = 0xcbf29ce484222325ULL);

// The MIP-map cache key of an image file read in `colorspace`: a hash of the file's bytes, so a run
// can find the copy an earlier run made without decoding the file, and an edited file gets a new one.
// Throws scene_error naming `referenced_from` and `where` when the file cannot be read.
std::string file_texture_key(const std::string& path, texture_colorspace colorspace, const std::string& referenced_from,
                             const std::string& where);

// Where the cache folder keeps the MIP map made under `key`.
std::string mipmap_cache_path(const std::string& key);
// The path of the cached MIP map made under `key`, with its resolution; empty when there is none yet.
struct cached_texture {
  std::string file;
  int width = 0, height = 0;
  uint64_t nonfinite_texels = 0;  // the source image's (texture_image::nonfinite_texels), kept in the copy
  uint64_t negative_texels = 0;   // and its texture_image::negative_texels
};
cached_texture find_cached_mipmap(const std::string& key);

// The process-wide TextureSystem that reads those copies.
OIIO::TextureSystem* shared_texture_system();

// A binding to a MIP-mapped file in the shared TextureSystem, with the channels the file stores.
texture_binding bind_texture_file(const std::string& file);

// From already decoded 8-bit (or 16-bit when bits == 16) pixels, e.g. a glTF image.
std::shared_ptr<const texture_image> make_texture_image(const unsigned char* pixels, int width,
                                                        int height, int channels, int bits,
                                                        texture_colorspace colorspace);

}  // namespace relief
