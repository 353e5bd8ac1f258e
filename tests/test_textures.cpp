// Texture lookups through OpenImageIO's TextureSystem: file formats and bit depths, colour spaces,
// wrap modes, UV transforms, and MIP-mapped filtering by ray footprint that keeps a far checkerboard
// from aliasing.
#include "integrator.h"
#include "log.h"
#include "render_scene.h"
#include "scene_error.h"
#include "scene_loader.h"
#include "texture_loader.h"

#include <OpenImageIO/imagebuf.h>
#include <sys/stat.h>
#include <OpenImageIO/imagebufalgo.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

using namespace relief;
namespace fs = std::filesystem;

namespace {

fs::path temp_dir() {
  fs::path dir = fs::temp_directory_path() / "relief_texture_tests";
  fs::create_directories(dir);
  return dir;
}

// A w x h image whose texel (x, y) (row 0 at the top) holds (x / w, y / h, 0.25, 1).
std::string write_ramp(const std::string& name, int w, int h, OIIO::TypeDesc type) {
  OIIO::ImageBuf image(OIIO::ImageSpec(w, h, 3, OIIO::TypeDesc::FLOAT));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float rgb[3] = {float(x) / w, float(y) / h, 0.25f};
      image.setpixel(x, y, rgb);
    }
  std::string path = (temp_dir() / name).string();
  EXPECT_TRUE(image.write(path, type)) << image.geterror();
  return path;
}

texture_binding bind_texture(const std::string& path, texture_colorspace colorspace, texture_wrap wrap = texture_wrap::repeat) {
  auto image = load_texture_image(path, colorspace, "test", "texture");
  texture_binding b = bind_texture_file(make_mipmap(*image, stable_hash(image->texels.data(), image->texels.size() * 16), path));
  b.wrap_u = b.wrap_v = wrap;
  return b;
}

// The cache's MIP maps are float tiles stored uncompressed (each thread's TextureSystem reads the
// tiles it touches for itself: a zip tile would be inflated once per thread), under the path the
// cache names for the key, with every texel as it was.
TEST(Textures, CachedMipMapsAreUncompressedFloatTiles) {
  texture_image image;
  image.width = 96, image.height = 80;
  std::mt19937 random(7);
  std::uniform_real_distribution<float> value(0, 1);
  for (int i = 0; i < image.width * image.height; ++i) image.texels.push_back({value(random), value(random), value(random), 1});
  const std::string key = "layout_" + stable_hash(image.texels.data(), image.texels.size() * 16);
  fs::remove(mipmap_cache_path(key));  // made now, not left by an earlier run
  const std::string file = make_mipmap(image, key, "test");
  EXPECT_EQ(file, mipmap_cache_path(key));
  auto input = OIIO::ImageInput::open(file);
  ASSERT_TRUE(input) << OIIO::geterror();
  const OIIO::ImageSpec spec = input->spec(0, 0);
  EXPECT_EQ(spec.get_string_attribute("compression"), "none");
  EXPECT_EQ(spec.format, OIIO::TypeDesc::FLOAT);
  EXPECT_EQ(spec.tile_width, 64);
  EXPECT_EQ(spec.nchannels, 3);  // opaque colour: no alpha channel kept
  std::vector<float> level0(size_t(image.width) * image.height * 3);
  ASSERT_TRUE(input->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, level0.data()));
  for (size_t i = 0; i < image.texels.size(); ++i)
    for (int c = 0; c < 3; ++c) ASSERT_EQ(level0[3 * i + size_t(c)], image.texels[i][c]) << "texel " << i;
}

TEST(Textures, EveryFormatAndDepthLoads) {
  struct format {
    const char* name;
    OIIO::TypeDesc type;
    float tolerance;
  };
  for (const format& f : {format{"ramp8.png", OIIO::TypeDesc::UINT8, 3e-3f}, format{"ramp16.png", OIIO::TypeDesc::UINT16, 1e-4f},
                          format{"ramp_half.exr", OIIO::TypeDesc::HALF, 1e-3f}, format{"ramp_float.exr", OIIO::TypeDesc::FLOAT, 1e-6f},
                          format{"ramp.hdr", OIIO::TypeDesc::FLOAT, 1e-2f}, format{"ramp16.tif", OIIO::TypeDesc::UINT16, 1e-4f},
                          format{"ramp.jpg", OIIO::TypeDesc::UINT8, 2e-2f}}) {
    std::string path = write_ramp(f.name, 16, 8, f.type);
    texture_binding b = bind_texture(path, texture_colorspace::linear);
    // The centre of texel (3, 2) from the top is uv ((3.5)/16, 1 - 2.5/8).
    glm::vec4 c = lookup_texture(b, {3.5f / 16, 1 - 2.5f / 8});
    EXPECT_NEAR(c.x, 3.0f / 16, f.tolerance) << f.name;
    EXPECT_NEAR(c.y, 2.0f / 8, f.tolerance) << f.name;
    EXPECT_NEAR(c.z, 0.25f, f.tolerance) << f.name;
  }
}

// Colour is read as the file stores it, not multiplied by alpha (OpenImageIO's default for PNG made a
// red texel with alpha 0.5 read as 0.5 red); two channels must be grey and alpha; an EXR whose data
// window covers part of its display window is black elsewhere, not stretched over it.
TEST(Textures, AlphaChannelsAndDataWindows) {
  OIIO::ImageSpec rgba(4, 4, 4, OIIO::TypeDesc::UINT8);
  rgba.attribute("oiio:UnassociatedAlpha", 1);  // the bytes written are as given
  OIIO::ImageBuf half_alpha(rgba);
  const float red[4] = {1, 0, 0, 128 / 255.0f};
  OIIO::ImageBufAlgo::fill(half_alpha, red);
  const std::string png = (temp_dir() / "red_half_alpha.png").string();
  ASSERT_TRUE(half_alpha.write(png));
  auto image = load_texture_image(png, texture_colorspace::linear, "test", "texture");
  EXPECT_FLOAT_EQ(image->texels[0].r, 1.0f);
  EXPECT_NEAR(image->texels[0].a, 128 / 255.0f, 1e-6f);

  OIIO::ImageBuf red_green(OIIO::ImageSpec(4, 4, 2, OIIO::TypeDesc::FLOAT));  // channels R, G: no alpha
  const float rg[2] = {0.5f, 0.2f};
  OIIO::ImageBufAlgo::fill(red_green, rg);
  const std::string exr = (temp_dir() / "red_green.exr").string();
  ASSERT_TRUE(red_green.write(exr));
  clear_recorded_warnings();  // read as grey and alpha (right for a roughness map), with a warning
  image = load_texture_image(exr, texture_colorspace::linear, "scene.json", "textures.t.file");
  EXPECT_EQ(image->texels[0], glm::vec4(0.5f, 0.5f, 0.5f, 0.2f));
  ASSERT_EQ(recorded_warnings().size(), 1u);
  EXPECT_NE(recorded_warnings()[0].find("has two channels (R, G), the second not named alpha: Relief reads them as grey and alpha"),
            std::string::npos)
      << recorded_warnings()[0];

  OIIO::ImageSpec corner(2, 2, 3, OIIO::TypeDesc::FLOAT);  // pixels (2..3, 0..1) of a 4x4 image
  corner.x = 2;
  corner.full_width = corner.full_height = 4;
  OIIO::ImageBuf window(corner);
  const float white[3] = {1, 1, 1};
  OIIO::ImageBufAlgo::fill(window, white);
  const std::string windowed = (temp_dir() / "data_window.exr").string();
  ASSERT_TRUE(window.write(windowed));
  image = load_texture_image(windowed, texture_colorspace::linear, "test", "texture");
  ASSERT_EQ(image->width, 4);
  ASSERT_EQ(image->height, 4);
  EXPECT_EQ(image->texels[0].r, 0.0f);           // (0, 0): outside the data window
  EXPECT_EQ(image->texels[2].r, 1.0f);           // (2, 0): inside
  EXPECT_EQ(image->texels[4 * 3 + 3].r, 0.0f);   // (3, 3): outside
}

// A cached copy damaged after it was made (cut short, emptied, a folder in its place) is made again,
// with a warning: it had rendered as OpenImageIO's magenta in every later run.
TEST(Textures, DamagedCachedCopiesAreMadeAgain) {
  texture_image image;
  image.width = 128, image.height = 128;
  for (int i = 0; i < image.width * image.height; ++i) image.texels.push_back({float(i % 7) / 7, 0.5f, 0.25f, 1});
  const std::string key = "damaged_" + stable_hash(image.texels.data(), image.texels.size() * 16);
  const std::string file = mipmap_cache_path(key);
  // Cut by a little, a copy lost its last MIP levels and still opened, with its other pixels; tiles
  // overwritten changed texels. The checksum read 4 KiB of every 64 KiB: 4 bytes changed at 5000,
  // between its first two samples, went unseen.
  for (const char* damage : {"cut short", "emptied", "a folder", "cut by 1000 bytes", "128 KiB zeroed", "4 bytes at 5000 changed"}) {
    fs::remove_all(file);
    make_mipmap(image, key, "test");
    ASSERT_FALSE(find_cached_mipmap(key).file.empty());
    const std::string what = damage;
    if (what == "cut short") fs::resize_file(file, fs::file_size(file) / 2);
    if (what == "emptied") fs::resize_file(file, 0);
    if (what == "a folder") fs::remove(file), fs::create_directories(fs::path(file) / "inside");
    if (what == "cut by 1000 bytes") fs::resize_file(file, fs::file_size(file) - 1000);
    if (what == "128 KiB zeroed") {
      std::fstream bytes(file, std::ios::in | std::ios::out | std::ios::binary);
      bytes.seekp(std::streamoff(fs::file_size(file) / 4));
      const std::string zeros(128 << 10, '\0');
      bytes.write(zeros.data(), std::streamsize(zeros.size()));
    }
    if (what == "4 bytes at 5000 changed") {
      ASSERT_GT(fs::file_size(file), 65536u);  // the old check's second sample starts at 64 KiB
      std::fstream bytes(file, std::ios::in | std::ios::out | std::ios::binary);
      char four[4];
      bytes.seekg(5000).read(four, 4);
      for (char& c : four) c = char(~c);  // changed whatever they were
      bytes.seekp(5000).write(four, 4);
    }
    clear_recorded_warnings();
    EXPECT_TRUE(find_cached_mipmap(key).file.empty()) << damage;
    ASSERT_EQ(recorded_warnings().size(), 1u) << damage;
    EXPECT_NE(recorded_warnings()[0].find("the cached MIP-mapped texture is damaged"), std::string::npos) << recorded_warnings()[0];
    EXPECT_EQ(make_mipmap(image, key, "test"), file);
    EXPECT_FALSE(find_cached_mipmap(key).file.empty()) << damage << ": not made again";
  }
}

// A FIFO is read once, and a texture file is read twice (hashed, then decoded): that waited forever.
TEST(Textures, OnlyRegularFiles) {
  const std::string fifo = (temp_dir() / "fifo.png").string();
  fs::remove(fifo);
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  try {
    file_texture_key(fifo, texture_colorspace::srgb, "scene.json", "textures.t.file");
    ADD_FAILURE() << "a FIFO was read";
  } catch (const scene_error& e) {
    EXPECT_NE(std::string(e.what()).find("the texture is not a regular file (a FIFO, device or socket)"), std::string::npos) << e.what();
  }
  fs::remove(fifo);
}

// A file MIP-mapped by an earlier load is found by its bytes and not decoded again; an edited file,
// or the same file in another colourspace, is decoded and gets a copy of its own.
TEST(Textures, CachedFilesAreNotDecodedAgain) {
  // Bytes no earlier run of this test wrote, so the first load cannot find a copy.
  std::random_device entropy;
  float marker = float(entropy() % 1000000) / 1000000;
  const float salt[2] = {float(entropy() % 1000000), float(entropy() % 1000000)};  // 1e-12 odds of a repeat
  auto write = [&](float value) {
    OIIO::ImageBuf image(OIIO::ImageSpec(8, 4, 3, OIIO::TypeDesc::FLOAT));
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 8; ++x) {
        float rgb[3] = {x / 8.0f, y / 4.0f, x == 0 && y == 0 ? value : x == 7 && y < 2 ? salt[y] : 0.5f};
        image.setpixel(x, y, rgb);
      }
    std::string path = (temp_dir() / "cached.exr").string();
    EXPECT_TRUE(image.write(path, OIIO::TypeDesc::FLOAT)) << image.geterror();
    return path;
  };
  std::string path = write(marker);
  auto scene_with = [&](const std::string& colorspace, bool as_sky) {
    return R"({ "relief": 1, "textures": { "t": { "file": ")" + path + R"(", "colorspace": ")" + colorspace + R"(" } })" +
           (as_sky ? R"(, "environment": { "texture": "t" })" : "") + "}";
  };
  scene_data first = parse_scene_json(scene_with("linear", false), "test.json");
  ASSERT_TRUE(first.textures[0].image);  // decoded: nothing cached yet
  EXPECT_TRUE(first.textures[0].mipmap_file.empty());
  prepare_textures(first);
  ASSERT_FALSE(first.textures[0].mipmap_file.empty());

  scene_data again = parse_scene_json(scene_with("linear", false), "test.json");
  EXPECT_FALSE(again.textures[0].image);  // found by its bytes, not decoded
  EXPECT_EQ(again.textures[0].mipmap_file, first.textures[0].mipmap_file);
  EXPECT_EQ(again.textures[0].width, 8);
  EXPECT_EQ(again.textures[0].height, 4);
  prepare_textures(again);
  EXPECT_EQ(again.textures[0].mipmap_file, first.textures[0].mipmap_file);
  texture_binding b = bind_texture_file(again.textures[0].mipmap_file);
  EXPECT_NEAR(lookup_texture(b, {0.5f / 8, 1 - 0.5f / 4}).b, marker, 1e-6f);  // texel (0, 0), top left

  // An environment map keeps its texels for importance sampling, cached or not.
  scene_data sky = parse_scene_json(scene_with("linear", true), "test.json");
  EXPECT_TRUE(sky.textures[0].image);
  EXPECT_EQ(sky.textures[0].mipmap_file, first.textures[0].mipmap_file);

  // Another colourspace, or other bytes: decoded, under another key.
  scene_data srgb = parse_scene_json(scene_with("srgb", false), "test.json");
  EXPECT_TRUE(srgb.textures[0].image);
  EXPECT_NE(srgb.textures[0].mipmap_key, first.textures[0].mipmap_key);
  write(marker + 0.25f);
  scene_data edited = parse_scene_json(scene_with("linear", false), "test.json");
  EXPECT_TRUE(edited.textures[0].image);
  EXPECT_NE(edited.textures[0].mipmap_key, first.textures[0].mipmap_key);
  prepare_textures(edited);
  EXPECT_NEAR(lookup_texture(bind_texture_file(edited.textures[0].mipmap_file), {0.5f / 8, 1 - 0.5f / 4}).b,
              marker + 0.25f, 1e-6f);
}

// NaN and infinite texels read as 0, with a warning naming the file and the count, and the warning
// comes again when a later run reads the cached copy instead of the file.
TEST(Textures, NonFiniteTexelsWarnFromTheFileAndFromItsCopy) {
  std::random_device entropy;
  const float salt = float(entropy() % 1000000);  // bytes no earlier run wrote: the first load decodes
  OIIO::ImageBuf image(OIIO::ImageSpec(4, 4, 3, OIIO::TypeDesc::FLOAT));
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) {
      float rgb[3] = {0.5f, salt, 0.25f};
      if (x == 1 && y == 0) rgb[0] = std::nanf("");
      if (x == 2 && y == 3) rgb[2] = INFINITY, rgb[1] = -INFINITY;  // one texel, two values
      image.setpixel(x, y, rgb);
    }
  const std::string path = (temp_dir() / "nonfinite.exr").string();
  ASSERT_TRUE(image.write(path, OIIO::TypeDesc::FLOAT)) << image.geterror();
  const std::string scene = R"({ "relief": 1, "textures": { "t": { "file": ")" + path + R"(" } } })";
  const std::string warning = "test.json: textures.t.file: 2 texel(s) of " + path + " are NaN or infinite; they read as 0";
  auto warned = [&] {
    auto warnings = recorded_warnings();
    return std::count(warnings.begin(), warnings.end(), "relief: warning: " + warning) +
           std::count(warnings.begin(), warnings.end(), warning);
  };
  clear_recorded_warnings();
  scene_data first = parse_scene_json(scene, "test.json");
  ASSERT_TRUE(first.textures[0].image);
  EXPECT_EQ(first.textures[0].image->texels[1].r, 0);
  EXPECT_EQ(warned(), 1) << (recorded_warnings().empty() ? "" : recorded_warnings()[0]);
  prepare_textures(first);
  clear_recorded_warnings();
  scene_data again = parse_scene_json(scene, "test.json");
  EXPECT_FALSE(again.textures[0].image);  // the cached copy, not the file
  EXPECT_EQ(warned(), 1);
  texture_binding b = bind_texture_file(again.textures[0].mipmap_file);
  EXPECT_EQ(lookup_texture(b, {1.5f / 4, 1 - 0.5f / 4}).r, 0);  // texel (1, 0)
}

// Negative texels are counted on load, and a sky with some says so (data maps may have them).
TEST(Textures, NegativeSkyTexelsWarn) {
  OIIO::ImageBuf image(OIIO::ImageSpec(4, 2, 3, OIIO::TypeDesc::FLOAT));
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x) {
      float rgb[3] = {x == 0 ? -1.0f : 1.0f, 1, y == 1 && x == 3 ? -0.5f : 1.0f};
      image.setpixel(x, y, rgb);
    }
  const std::string path = (temp_dir() / "negative_sky.exr").string();
  ASSERT_TRUE(image.write(path, OIIO::TypeDesc::FLOAT)) << image.geterror();
  clear_recorded_warnings();
  scene_data s = parse_scene_json(R"({ "relief": 1, "textures": { "sky": { "file": ")" + path +
                                      R"(" } }, "environment": { "texture": "sky" } })", "sky.json");
  EXPECT_EQ(s.textures[0].image->negative_texels, 3u);
  auto warnings = recorded_warnings();
  EXPECT_NE(std::find(warnings.begin(), warnings.end(),
                      "sky.json: environment.texture: 3 texel(s) of " + path + " are negative: the sky emits no negative light, so they read as 0"),
            warnings.end());
}

// A colour or [0, 1] amount read from a texture with negative texels says they read as 0, from the
// file and again from its cached copy; a height map may hold negative values without a word.
TEST(Textures, NegativeColourTexelsWarnFromTheFileAndFromItsCopy) {
  std::random_device entropy;
  const float salt = float(entropy() % 1000000) * 1e-7f;  // bytes no earlier run wrote: the first load decodes
  OIIO::ImageBuf image(OIIO::ImageSpec(4, 4, 3, OIIO::TypeDesc::FLOAT));
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) {
      float rgb[3] = {0.5f, 0.25f + salt, x == 3 && y < 2 ? -0.5f : 0.5f};
      image.setpixel(x, y, rgb);
    }
  const std::string path = (temp_dir() / "negative_colour.exr").string();
  ASSERT_TRUE(image.write(path, OIIO::TypeDesc::FLOAT)) << image.geterror();
  auto scene = [&](const std::string& material) {
    return R"({ "relief": 1, "textures": { "t": { "file": ")" + path + R"(" } }, "materials": { "m": )" + material + " } }";
  };
  auto negatives = [] {
    std::vector<std::string> said;
    for (const std::string& w : recorded_warnings())
      if (w.find("negative") != std::string::npos) said.push_back(w);
    return said;
  };
  clear_recorded_warnings();
  scene_data first = parse_scene_json(scene(R"({ "base_color": "t", "roughness": "t" })"), "c.json");
  ASSERT_TRUE(first.textures[0].image);
  std::vector<std::string> expected = {"c.json: materials.m.base_color: 2 texel(s) of " + path + " are negative; they read as 0",
                                       "c.json: materials.m.roughness: 2 texel(s) of " + path + " are negative; they read as 0"};
  EXPECT_EQ(negatives(), expected);
  prepare_textures(first);
  clear_recorded_warnings();
  scene_data again = parse_scene_json(scene(R"({ "emission": "t" })"), "e.json");
  EXPECT_FALSE(again.textures[0].image);  // the cached copy, not the file
  EXPECT_EQ(negatives(), std::vector<std::string>{"e.json: materials.m.emission: 2 texel(s) of " + path + " are negative; they read as 0"});
  clear_recorded_warnings();
  parse_scene_json(scene(R"({ "height": { "texture": "t" } })"), "h.json");
  EXPECT_TRUE(negatives().empty());
}

TEST(Textures, SrgbIsDecodedAndLinearIsNot) {
  OIIO::ImageBuf grey(OIIO::ImageSpec(4, 4, 3, OIIO::TypeDesc::UINT8));
  float half[3] = {128 / 255.0f, 128 / 255.0f, 128 / 255.0f};
  OIIO::ImageBufAlgo::fill(grey, half);
  std::string path = (temp_dir() / "grey.png").string();
  ASSERT_TRUE(grey.write(path));
  EXPECT_NEAR(lookup_texture(bind_texture(path, texture_colorspace::srgb), {0.5f, 0.5f}).x, 0.2158f, 1e-3f);
  EXPECT_NEAR(lookup_texture(bind_texture(path, texture_colorspace::linear), {0.5f, 0.5f}).x, 0.502f, 1e-3f);
}

// MIP-mapped files keep only the channels that carry something, and lookups give back RGBA as the
// image had it: grey as (v, v, v, 1), opaque colour with alpha 1.
TEST(Textures, FilesKeepTheChannelsThatCarrySomething) {
  auto image_of = [](auto texel) {
    texture_image image;
    image.width = image.height = 8;
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 8; ++x) image.texels.push_back(texel(x, y));
    return image;
  };
  const texture_image grey = image_of([](int x, int y) { float v = (x + 8 * y) / 64.0f; return glm::vec4(v, v, v, 1); });
  const texture_image colour = image_of([](int x, int y) { return glm::vec4(x / 8.0f, y / 8.0f, 0.25f, 1); });
  const texture_image masked = image_of([](int x, int y) { return glm::vec4(0.5f, 0.5f, 0.5f, (x + y) % 2 ? 1.0f : 0.0f); });
  struct expectation {
    const texture_image* image;
    int channels;
  };
  for (const expectation& e : {expectation{&grey, 1}, expectation{&colour, 3}, expectation{&masked, 4}}) {
    texture_binding b = bind_texture_file(make_mipmap(*e.image, "channels_" + std::to_string(e.channels) + "_" +
                                                      stable_hash(e.image->texels.data(), e.image->texels.size() * 16), "test"));
    EXPECT_EQ(b.channels, e.channels);
    for (glm::vec2 uv : {glm::vec2(2.5f / 8, 1 - 3.5f / 8), glm::vec2(0.3f, 0.71f)}) {
      glm::vec4 expected = sample_bilinear(*e.image, uv, texture_wrap::repeat, texture_wrap::repeat);
      glm::vec4 found = lookup_texture(b, uv);
      for (int k = 0; k < 4; ++k) {
        EXPECT_NEAR(found[k], expected[k], 1e-6f) << e.channels << " channels, channel " << k;
        EXPECT_NEAR(lookup_texture_gradient(b, uv, {}, k).value, expected[k], 1e-6f) << e.channels << " channels, channel " << k;
      }
    }
  }
}

TEST(Textures, WrapModesAndUvTransform) {
  std::string path = write_ramp("wrap.exr", 8, 8, OIIO::TypeDesc::FLOAT);
  glm::vec2 inside = {1.5f / 8, 0.5f};
  float expected = 1.0f / 8;
  EXPECT_NEAR(lookup_texture(bind_texture(path, texture_colorspace::linear, texture_wrap::repeat), inside + glm::vec2(2, 0)).x, expected, 1e-5f);
  EXPECT_NEAR(lookup_texture(bind_texture(path, texture_colorspace::linear, texture_wrap::clamp), {3.0f, 0.5f}).x, 7.0f / 8, 1e-5f);
  // Mirror: u = 2 - 1.5/8 reads texel 1 again.
  EXPECT_NEAR(lookup_texture(bind_texture(path, texture_colorspace::linear, texture_wrap::mirror), {2 - 1.5f / 8, 0.5f}).x, expected, 1e-5f);
  texture_binding tiled = bind_texture(path, texture_colorspace::linear);
  tiled.transform.scale = {4, 4};
  EXPECT_NEAR(lookup_texture(tiled, inside / 4.0f + glm::vec2(0.25f, 0)).x, expected, 1e-5f);
}

// The sky is read bilinearly whatever its texture asks: `closest` on it says so rather than doing nothing.
TEST(Textures, ClosestOnTheSkyWarns) {
  clear_recorded_warnings();
  const std::string sky = std::string(RELIEF_SOURCE_DIR) + "/scenes/assets/envmaps/venice_sunset_1k.hdr";
  parse_scene_json(R"({ "relief": 1, "textures": { "sky": { "file": ")" + sky + R"(", "interpolation": "closest" } },
                        "environment": { "texture": "sky" } })",
                   "t.json");
  const std::vector<std::string> warnings = recorded_warnings();
  EXPECT_NE(std::find(warnings.begin(), warnings.end(),
                      "t.json: environment.texture: texture 'sky' is given 'interpolation' 'closest', which the sky does not use "
                      "(it is read bilinearly)"),
            warnings.end());
  clear_recorded_warnings();
}

// `interpolation: closest` reads the texel a UV falls in, through the TextureSystem and from the
// decoded image alike; linear blends the four nearest.
TEST(Textures, ClosestInterpolationReadsOneTexel) {
  fs::path dir = temp_dir();
  std::string ramp = write_ramp("closest.exr", 8, 8, OIIO::TypeDesc::FLOAT);
  auto interpolation_of = [&](const std::string& value) {
    std::ofstream(dir / "closest.json") << R"({ "relief": 1, "textures": { "t": { "file": ")" << ramp
                                        << R"(", "interpolation": )" << value << R"( } } })";
    return load_scene((dir / "closest.json").string()).textures.at(0).interpolation;
  };
  EXPECT_EQ(interpolation_of(R"("closest")"), texture_interpolation::closest);
  EXPECT_EQ(interpolation_of(R"("linear")"), texture_interpolation::linear);
  EXPECT_THROW(interpolation_of(R"("nearest")"), scene_error);
  const glm::vec2 uv = {2.2f / 8, 0.5f};  // in texel 2, a fifth of a texel from texel 1
  texture_binding filtered = bind_texture(ramp, texture_colorspace::linear);
  EXPECT_NEAR(lookup_texture(filtered, uv).x, 1.7f / 8, 1e-5f);
  filtered.interpolation = texture_interpolation::closest;
  EXPECT_EQ(lookup_texture(filtered, uv).x, 2.0f / 8);
  texture_footprint close;  // a tenth of a texel
  close.duv_dx = {0.0125f, 0};
  close.duv_dy = {0, 0.0125f};
  for (const texture_footprint& footprint : {texture_footprint{}, close}) {
    const texture_gradient g = lookup_texture_gradient(filtered, uv, footprint, 0);
    EXPECT_EQ(g.value, 2.0f / 8);
    EXPECT_EQ(g.d_duv, glm::vec2(0)) << "nearest texels are piecewise constant";
  }
  auto image = load_texture_image(ramp, texture_colorspace::linear, "test", "texture");
  texture_binding decoded;
  decoded.image = image.get();
  decoded.interpolation = texture_interpolation::closest;
  EXPECT_EQ(lookup_texture(decoded, uv).x, 2.0f / 8);
  EXPECT_EQ(lookup_texture_gradient(decoded, uv, {}, 0).d_duv, glm::vec2(0));
  decoded.interpolation = texture_interpolation::linear;
  EXPECT_NEAR(lookup_texture(decoded, uv).x, 1.7f / 8, 1e-5f);
}

// A scene file's texture transform is KHR_texture_transform's, as the contract says: the extension's
// own example (offset (0, 1), rotation 90 degrees, scale 0.5) shows the image's lower-left quadrant,
// which is u and Relief's v in [0, 0.5]. Taken in Relief's v-up UVs the same numbers showed the
// lower-right one. And the numbers of a glTF map the same in a scene file.
TEST(Textures, SceneUvTransformIsKhrTextureTransform) {
  fs::path dir = temp_dir();
  std::string ramp = write_ramp("khr.exr", 8, 8, OIIO::TypeDesc::FLOAT);
  auto transform_of = [&](const std::string& numbers) {
    std::ofstream(dir / "khr.json") << R"({ "relief": 1, "textures": { "t": { "file": ")" << ramp << R"(", "colorspace": "linear", )"
                                    << numbers << R"( } } })";
    return load_scene((dir / "khr.json").string()).textures.at(0).transform;
  };
  const uv_transform quadrant = transform_of(R"("offset": [0, 1], "rotation": 90, "scale": [0.5, 0.5])");
  for (float u : {0.05f, 0.5f, 0.95f})
    for (float v : {0.05f, 0.5f, 0.95f}) {
      const glm::vec2 st = apply_uv_transform(quadrant, {u, v});
      EXPECT_TRUE(st.x > -1e-5f && st.x < 0.5f + 1e-5f && st.y > -1e-5f && st.y < 0.5f + 1e-5f)
          << "uv (" << u << ", " << v << ") reads (" << st.x << ", " << st.y << ")";
    }
  const uv_transform any = transform_of(R"("offset": [0.1, 0.2], "rotation": 30, "scale": [2, 3])");
  const uv_transform gltf = khr_texture_transform({0.1, 0.2}, glm::radians(30.0), {2, 3});
  EXPECT_NEAR(any.offset.x, gltf.offset.x, 1e-6f);
  EXPECT_NEAR(any.offset.y, gltf.offset.y, 1e-6f);
  EXPECT_NEAR(any.rotation, gltf.rotation, 1e-4f);
  EXPECT_EQ(any.scale, gltf.scale);
  EXPECT_TRUE(transform_of(R"("scale": [1, 1])").is_identity());
}

// Stochastic filtering: with a random sample the TextureSystem returns one of the two MIP levels it
// would blend, so a lookup between levels gives one level's value or the other's, and samples spread
// over [0, 1) average to the blended value. Without a sample the lookup blends, as before.
TEST(Textures, StochasticLevelsAverageToTheBlend) {
  texture_image checks;  // 1-texel checks: level 0 reads 0 or 1 at a texel centre, every coarser level 0.5
  checks.width = checks.height = 64;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      float v = (x + y) % 2 ? 1.0f : 0.0f;
      checks.texels.push_back(glm::vec4(v, v, v, 1));
    }
  texture_binding b = bind_texture_file(make_mipmap(checks, "stochastic_" + stable_hash(checks.texels.data(), checks.texels.size() * 16), "test"));
  const glm::vec2 uv = {9.5f / 64, 1 - 4.5f / 64};  // the centre of a white texel
  texture_footprint between;  // 1.4 texels across: between levels 0 and 1
  between.duv_dx = {1.4f / 64, 0};
  between.duv_dy = {0, 1.4f / 64};
  const float blended = lookup_texture(b, uv, between).x;
  ASSERT_GT(blended, 0.55f);
  ASSERT_LT(blended, 0.95f);
  double sum = 0;
  int fine = 0, coarse = 0;
  const int n = 256;
  for (int i = 0; i < n; ++i) {
    texture_footprint f = between;
    f.level_sample = (i + 0.5f) / n;  // stratified
    float v = lookup_texture(b, uv, f).x;
    sum += v;
    fine += std::abs(v - 1) < 1e-4f;
    coarse += std::abs(v - 0.5f) < 1e-4f;
  }
  EXPECT_EQ(fine + coarse, n) << "each lookup reads one level, not a blend";
  EXPECT_GT(fine, 0);
  EXPECT_GT(coarse, 0);
  EXPECT_NEAR(sum / n, blended, 2.0 / n);
  texture_footprint unset = between;
  unset.level_sample = -1;
  EXPECT_EQ(lookup_texture(b, uv, unset).x, blended);
}

// A plane tiled with a fine checkerboard, seen at a grazing angle: far away, many checks fall in
// one pixel. Filtered lookups average them (grey, low variance); unfiltered ones alias.
TEST(Textures, FilteringRemovesAliasingAtGrazingAngles) {
  OIIO::ImageBuf checks(OIIO::ImageSpec(64, 64, 3, OIIO::TypeDesc::UINT8));
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      float v = ((x / 8 + y / 8) % 2) ? 1.0f : 0.0f;
      float rgb[3] = {v, v, v};
      checks.setpixel(x, y, rgb);
    }
  fs::path dir = temp_dir();
  ASSERT_TRUE(checks.write((dir / "checks.png").string()));
  std::ofstream(dir / "checks.json") << R"({ "relief": 1,
    "camera": { "from": [0, 0.3, 4], "to": [0, 0, -20], "yfov": 40 },
    "film": { "width": 96, "height": 64 },
    "textures": { "checks": { "file": "checks.png", "colorspace": "linear", "scale": [200, 200] } },
    "materials": { "floor": { "type": "diffuse", "base_color": "checks" } },
    "objects": [ { "material": "floor", "mesh": { "positions": [[-50, 0, 50], [50, 0, 50], [50, 0, -50], [-50, 0, -50]],
                   "faces": [[0, 1, 2, 3]], "uvs": [[0, 0], [1, 0], [1, 1], [0, 1]] } } ],
    "environment": { "color": [1, 1, 1] } })";
  scene_data s = load_scene((dir / "checks.json").string());
  auto rs = prepare_render_scene(s, 96, 64);
  auto far_variance = [&](bool filtering) {
    render_options options;
    options.spp = 1;
    options.max_bounces = 0;
    options.quiet = true;
    options.texture_filtering = filtering;
    render_stats stats;
    film f = render_image(*rs, options, stats);
    // Rows just below the horizon: the far floor.
    double sum = 0, sum2 = 0;
    int n = 0;
    for (int y = 33; y < 38; ++y)
      for (int x = 0; x < 96; ++x) {
        double v = f.albedo[size_t(y) * 96 + x].x;
        sum += v, sum2 += v * v, ++n;
      }
    double mean = sum / n;
    return std::make_pair(sum2 / n - mean * mean, mean);
  };
  auto [filtered, filtered_mean] = far_variance(true);
  auto [aliased, aliased_mean] = far_variance(false);
  std::printf("far checkerboard albedo variance: filtered %.5f (mean %.3f), unfiltered %.5f (mean %.3f), ratio %.0f\n",
              filtered, filtered_mean, aliased, aliased_mean, aliased / std::max(filtered, 1e-9));
  EXPECT_LT(filtered * 20, aliased);
  EXPECT_NEAR(filtered_mean, 0.5, 0.1) << "the filtered checks average to grey";
}

}  // namespace
