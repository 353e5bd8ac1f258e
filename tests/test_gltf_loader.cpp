#include "gltf_loader.h"

#include "camera.h"
#include "embree_scene.h"
#include "film.h"
#include "integrator.h"
#include "log.h"
#include "render_scene.h"
#include "scene_loader.h"
#include "scene_error.h"
#include "scene_info.h"

#include <gtest/gtest.h>

#include <OpenImageIO/imagebuf.h>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#ifndef RELIEF_SOURCE_DIR
#error "RELIEF_SOURCE_DIR must be defined (the repository root)"
#endif

namespace fs = std::filesystem;
using namespace relief;

namespace {

const std::string assets = std::string(RELIEF_SOURCE_DIR) + "/scenes/assets/gltf/";
const std::string box_path = assets + "BoxTextured/BoxTextured.gltf";
const std::string mirror_path = assets + "NormalTangentMirrorTest/NormalTangentMirrorTest.glb";

std::string base64(const std::vector<unsigned char>& bytes) {
  static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t n = uint32_t(bytes[i]) << 16;
    if (i + 1 < bytes.size()) n |= uint32_t(bytes[i + 1]) << 8;
    if (i + 2 < bytes.size()) n |= bytes[i + 2];
    out += digits[(n >> 18) & 63];
    out += digits[(n >> 12) & 63];
    out += i + 1 < bytes.size() ? digits[(n >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? digits[n & 63] : '=';
  }
  return out;
}

template <typename T> void append(std::vector<unsigned char>& out, const std::vector<T>& values) {
  size_t at = out.size();
  out.resize(at + values.size() * sizeof(T));
  std::memcpy(out.data() + at, values.data(), values.size() * sizeof(T));
}

// A unit quad in the XY plane as one buffer: positions (48 bytes at 0), UVs (32 bytes at 48),
// unsigned short indices (at 80), as a data URI.
struct quad_buffer {
  std::vector<float> positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  std::vector<float> uvs = {0, 0, 1, 0, 0.25f, 0.75f, 1, 1};
  std::vector<uint16_t> indices = {0, 1, 2, 3};
  std::vector<unsigned char> bytes() const {  // positions at 0, UVs at 48, indices at 80
    std::vector<unsigned char> out;
    append(out, positions);
    append(out, uvs);
    append(out, indices);
    return out;
  }
  std::string uri() const { return "data:application/octet-stream;base64," + base64(bytes()); }
  size_t byte_length() const { return 80 + indices.size() * 2; }
};

// A glTF around the quad buffer; `extra` adds top-level members (after a comma).
std::string quad_gltf(const quad_buffer& buffer, int position_count, const std::string& mesh,
                      const std::string& extra) {
  return R"({ "asset": {"version": "2.0"},
  "buffers": [{"byteLength": )" + std::to_string(buffer.byte_length()) + R"(, "uri": ")" + buffer.uri() + R"("}],
  "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48},
                  {"buffer": 0, "byteOffset": 48, "byteLength": 32},
                  {"buffer": 0, "byteOffset": 80, "byteLength": )" + std::to_string(buffer.indices.size() * 2) + R"(}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": )" + std::to_string(position_count) + R"(, "type": "VEC3"},
                {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
                {"bufferView": 2, "componentType": 5123, "count": )" + std::to_string(buffer.indices.size()) + R"(, "type": "SCALAR"}],
  "meshes": [)" + mesh + "]" + (extra.empty() ? "" : ",\n" + extra) + "\n}\n";
}

const std::string strip_mesh =
    R"({"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "mode": 5}]})";

bool any_warning_contains(const std::string& text) {
  auto warnings = recorded_warnings();
  return std::any_of(warnings.begin(), warnings.end(),
                     [&](const std::string& w) { return w.find(text) != std::string::npos; });
}

void expect_near(vec3 a, vec3 b, float tolerance = 1e-5f) {
  EXPECT_NEAR(a.x, b.x, tolerance);
  EXPECT_NEAR(a.y, b.y, tolerance);
  EXPECT_NEAR(a.z, b.z, tolerance);
}

class GltfLoaderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device rd;
    dir_ = fs::temp_directory_path() / ("relief_gltf_loader_" + std::to_string(rd()));
    fs::create_directories(dir_);
    clear_recorded_warnings();
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& contents) {
    std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << contents;
    return path;
  }

  // Expects import_gltf to throw a scene_error naming the file; returns its message.
  std::string import_error(const std::string& path) {
    scene_data scene;
    try {
      import_gltf(path, scene, {});
    } catch (const scene_error& e) {
      EXPECT_NE(std::string(e.what()).find(fs::path(path).filename().string()), std::string::npos)
          << e.what();
      return e.what();
    }
    ADD_FAILURE() << "no scene_error for " << path;
    return "";
  }

  fs::path dir_;
};

TEST_F(GltfLoaderTest, BoxTexturedGeometryAndUvs) {
  scene_data scene;
  import_gltf(box_path, scene, {});
  ASSERT_EQ(scene.meshes.size(), 1u);
  ASSERT_EQ(scene.objects.size(), 1u);
  const polygon_mesh& mesh = scene.meshes[0];
  EXPECT_EQ(mesh.source, box_path);
  EXPECT_EQ(mesh.positions.size(), 24u);
  EXPECT_EQ(mesh.face_sizes.size(), 12u);
  EXPECT_TRUE(std::all_of(mesh.face_sizes.begin(), mesh.face_sizes.end(), [](int n) { return n == 3; }));
  ASSERT_EQ(mesh.face_vertices.size(), 36u);
  EXPECT_EQ(mesh.face_uvs, mesh.face_vertices);
  EXPECT_EQ(mesh.face_normals, mesh.face_vertices);
  EXPECT_EQ(mesh.normals.size(), 24u);
  EXPECT_TRUE(mesh.tangents.empty());  // the file has no TANGENT
  // The first triangle of the index buffer is 0, 1, 2.
  EXPECT_EQ(mesh.face_vertices[0], 0);
  EXPECT_EQ(mesh.face_vertices[1], 1);
  EXPECT_EQ(mesh.face_vertices[2], 2);
  // The file gives vertex 0 the UV (6, 0) and vertex 2 (6, 0.99999988): v is flipped.
  ASSERT_EQ(mesh.uvs.size(), 24u);
  EXPECT_FLOAT_EQ(mesh.uvs[0].x, 6);
  EXPECT_FLOAT_EQ(mesh.uvs[0].y, 1);
  EXPECT_FLOAT_EQ(mesh.uvs[2].x, 6);
  EXPECT_NEAR(mesh.uvs[2].y, 0, 1e-6);
  expect_near(mesh.positions[0], {-0.5f, -0.5f, 0.5f});
}

TEST_F(GltfLoaderTest, BoxTexturedMaterialAndTexture) {
  scene_data scene;
  import_gltf(box_path, scene, {});
  ASSERT_EQ(scene.materials.size(), 1u);
  const material_data& material = scene.materials[0];
  EXPECT_EQ(material.name, "Texture");
  EXPECT_EQ(material.type, material_type::pbr);
  EXPECT_EQ(scene.objects[0].material, 0);
  EXPECT_FLOAT_EQ(material.metallic.factor, 0);
  EXPECT_FLOAT_EQ(material.roughness.factor, 1);
  EXPECT_EQ(material.metallic.texture, -1);
  EXPECT_EQ(material.normal_map.texture, -1);
  EXPECT_FALSE(material.detail.has_value());
  ASSERT_EQ(scene.textures.size(), 1u);
  ASSERT_EQ(material.base_color.texture, 0);
  const texture_data& texture = scene.textures[0];
  EXPECT_EQ(texture.colorspace, texture_colorspace::srgb);
  EXPECT_EQ(texture.wrap_u, texture_wrap::mirror);  // the sampler's wrapS is 33648
  EXPECT_EQ(texture.wrap_v, texture_wrap::clamp);   // and its wrapT 33071
  EXPECT_EQ(fs::path(texture.file).filename(), "CesiumLogoFlat.png");
  EXPECT_TRUE(fs::exists(texture.file));
  EXPECT_TRUE(texture.transform.is_identity());
  ASSERT_TRUE(texture.image);
  EXPECT_EQ(texture.image->width, 211);
  EXPECT_EQ(texture.image->height, 211);
  EXPECT_EQ(texture.image->texels.size(), 211u * 211u);
  EXPECT_FALSE(scene.camera.has_value());
  EXPECT_TRUE(scene.lights.empty());
}

TEST_F(GltfLoaderTest, NodeTransformAndParent) {
  // The root node's matrix turns +Y into -Z and +Z into +Y (a -90 degree turn about X).
  scene_data scene;
  import_gltf(box_path, scene, {});
  const mat4& world = scene.objects[0].world_from_object;
  expect_near(vec3(world * vec4(-0.5f, -0.5f, 0.5f, 1)), {-0.5f, 0.5f, 0.5f});
  expect_near(vec3(world * vec4(0, 1, 0, 0)), {0, 0, -1});

  gltf_import_options options;
  options.parent = glm::translate(mat4(1), vec3(1, 2, 3));
  options.name_prefix = "box/";
  options.subdivision.scheme = subdivision_scheme::loop;
  scene_data placed;
  import_gltf(box_path, placed, options);
  const object_data& object = placed.objects[0];
  expect_near(vec3(object.world_from_object * vec4(-0.5f, -0.5f, 0.5f, 1)), {0.5f, 2.5f, 3.5f});
  EXPECT_EQ(object.name.rfind("box/", 0), 0u) << object.name;
  EXPECT_EQ(object.subdivision.scheme, subdivision_scheme::loop);
}

TEST_F(GltfLoaderTest, MaterialOverrideAndNameClash) {
  scene_data scene;
  scene.materials.push_back({});
  scene.materials[0].name = "Texture";
  gltf_import_options options;
  options.material_override = 0;
  import_gltf(box_path, scene, options);
  EXPECT_EQ(scene.materials.size(), 1u);  // nothing imported
  EXPECT_TRUE(scene.textures.empty());
  EXPECT_EQ(scene.objects[0].material, 0);

  import_gltf(box_path, scene, {});  // now "Texture" is taken: the file's stem makes it unique
  ASSERT_EQ(scene.materials.size(), 2u);
  EXPECT_EQ(scene.materials[1].name, "BoxTextured:Texture");
  EXPECT_EQ(scene.objects[1].material, 1);
}

TEST_F(GltfLoaderTest, NormalTangentMirrorTest) {
  scene_data scene;
  import_gltf(mirror_path, scene, {});
  ASSERT_EQ(scene.meshes.size(), 1u);
  ASSERT_EQ(scene.objects.size(), 1u);
  const polygon_mesh& mesh = scene.meshes[0];
  EXPECT_EQ(mesh.positions.size(), 2770u);
  EXPECT_EQ(mesh.face_sizes.size(), 5240u);
  EXPECT_EQ(mesh.uvs.size(), 2770u);
  EXPECT_EQ(mesh.normals.size(), 2770u);
  ASSERT_EQ(mesh.tangents.size(), 2770u);
  size_t mirrored = std::count_if(mesh.tangents.begin(), mesh.tangents.end(),
                                  [](vec4 t) { return t.w == -1; });
  size_t regular = std::count_if(mesh.tangents.begin(), mesh.tangents.end(),
                                 [](vec4 t) { return t.w == 1; });
  EXPECT_GT(mirrored, 0u);
  EXPECT_GT(regular, 0u);
  EXPECT_EQ(mirrored + regular, 2770u);
  for (vec2 uv : mesh.uvs) {  // the file's v lies in [0.038, 0.988]
    EXPECT_GE(uv.y, 1 - 0.9878f);
    EXPECT_LE(uv.y, 1 - 0.0381f);
  }

  ASSERT_EQ(scene.materials.size(), 1u);
  const material_data& material = scene.materials[0];
  ASSERT_GE(material.normal_map.texture, 0);
  EXPECT_EQ(material.detail, detail_mode::normal);
  EXPECT_EQ(material.normal_map.convention, normal_map_convention::opengl);
  EXPECT_FLOAT_EQ(material.normal_map.strength.factor, 1);
  const texture_data& normal = scene.textures[size_t(material.normal_map.texture)];
  EXPECT_EQ(normal.colorspace, texture_colorspace::linear);
  EXPECT_EQ(normal.file, mirror_path + "#image1");
  ASSERT_TRUE(normal.image);
  EXPECT_EQ(normal.image->width, 2048);
  EXPECT_EQ(normal.image->height, 2048);

  ASSERT_GE(material.base_color.texture, 0);
  EXPECT_EQ(scene.textures[size_t(material.base_color.texture)].colorspace, texture_colorspace::srgb);
  ASSERT_GE(material.metallic.texture, 0);
  EXPECT_EQ(material.metallic.texture, material.roughness.texture);
  EXPECT_EQ(material.metallic.channel, 2);
  EXPECT_EQ(material.roughness.channel, 1);
  EXPECT_FLOAT_EQ(material.metallic.factor, 1);  // glTF defaults
  EXPECT_FLOAT_EQ(material.roughness.factor, 1);
  EXPECT_EQ(scene.textures[size_t(material.metallic.texture)].colorspace, texture_colorspace::linear);
  EXPECT_EQ(scene.textures.size(), 3u);  // occlusion shares image 0 and is not imported
}

TEST_F(GltfLoaderTest, InstancesCameraLightsAndStrips) {
  quad_buffer buffer;
  std::string mesh = R"({"name": "quad", "primitives": [
      {"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "mode": 5},
      {"attributes": {"POSITION": 0}, "mode": 1}]})";
  std::string extra = R"(
  "extensionsUsed": ["KHR_lights_punctual"],
  "extensions": {"KHR_lights_punctual": {"lights": [
      {"type": "point", "color": [1, 0.5, 0.25], "intensity": 683},
      {"type": "directional", "intensity": 1366},
      {"type": "spot", "spot": {}}]}},
  "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}],
  "scene": 0,
  "scenes": [{"nodes": [0, 1, 3, 4, 5]}],
  "nodes": [
    {"name": "a", "mesh": 0, "translation": [1, 2, 3]},
    {"name": "b", "mesh": 0, "rotation": [0, 0.70710678, 0, 0.70710678], "scale": [2, 2, 2], "children": [2]},
    {"camera": 0, "translation": [0, 0, 5]},
    {"translation": [0, 4, 0], "extensions": {"KHR_lights_punctual": {"light": 0}}},
    {"rotation": [-0.70710678, 0, 0, 0.70710678], "extensions": {"KHR_lights_punctual": {"light": 1}}},
    {"extensions": {"KHR_lights_punctual": {"light": 2}}}])";
  std::string path = write("scene.gltf", quad_gltf(buffer, 4, mesh, extra));
  scene_data scene;
  import_gltf(path, scene, {});

  // One mesh shared by both nodes; the line primitive is skipped with a warning.
  ASSERT_EQ(scene.meshes.size(), 1u);
  ASSERT_EQ(scene.objects.size(), 2u);
  EXPECT_TRUE(any_warning_contains("LINES primitives are skipped"));
  EXPECT_EQ(scene.objects[0].mesh, 0);
  EXPECT_EQ(scene.objects[1].mesh, 0);
  EXPECT_EQ(scene.objects[0].name, "a.0");
  EXPECT_EQ(scene.objects[1].name, "b.0");
  // The strip 0 1 2 3 is the triangles (0 1 2) and (1 3 2).
  EXPECT_EQ(scene.meshes[0].face_vertices, (std::vector<int>{0, 1, 2, 1, 3, 2}));
  EXPECT_FLOAT_EQ(scene.meshes[0].uvs[2].y, 0.25f);
  EXPECT_TRUE(scene.meshes[0].normals.empty());

  expect_near(vec3(scene.objects[0].world_from_object * vec4(1, 1, 0, 1)), {2, 3, 3});
  // Node b: scale 2, then 90 degrees about +Y (x -> -z).
  expect_near(vec3(scene.objects[1].world_from_object * vec4(1, 0, 0, 1)), {0, 0, -2});

  // No material: glTF's default material, white, metallic 1, roughness 1.
  ASSERT_EQ(scene.materials.size(), 1u);
  EXPECT_EQ(scene.objects[0].material, 0);
  EXPECT_EQ(scene.objects[1].material, 0);
  expect_near(scene.materials[0].base_color.factor, {1, 1, 1});
  EXPECT_FLOAT_EQ(scene.materials[0].metallic.factor, 1);
  EXPECT_FLOAT_EQ(scene.materials[0].roughness.factor, 1);

  // The camera is a child of b: at b's (0, 0, 5) -> world (10, 0, 0), looking down world -X.
  ASSERT_TRUE(scene.camera.has_value());
  expect_near(scene.camera->from, {10, 0, 0});
  expect_near(scene.camera->to, {9, 0, 0});
  expect_near(scene.camera->up, {0, 1, 0});
  EXPECT_NEAR(scene.camera->yfov, 0.8 * 180 / M_PI, 1e-4);

  ASSERT_EQ(scene.lights.size(), 3u);
  EXPECT_EQ(scene.lights[0].type, light_type::point);
  expect_near(scene.lights[0].position, {0, 4, 0});
  expect_near(scene.lights[0].intensity, {1, 0.5f, 0.25f});
  EXPECT_EQ(scene.lights[1].type, light_type::directional);
  expect_near(scene.lights[1].direction, {0, -1, 0});
  expect_near(scene.lights[1].irradiance, {2, 2, 2});
  EXPECT_EQ(scene.lights[2].type, light_type::spot);
  EXPECT_NEAR(scene.lights[2].outer_angle, 45, 1e-4);  // glTF's default outer cone, pi/4
  EXPECT_NEAR(scene.lights[2].inner_angle, 0, 1e-6);
  expect_near(scene.lights[2].intensity, vec3(1 / 683.0f));


  // An existing camera is kept; lights can be left out.
  scene_data again;
  again.camera = camera_data();
  gltf_import_options options;
  options.import_lights = false;
  import_gltf(path, again, options);
  expect_near(again.camera->from, camera_data().from);
  EXPECT_TRUE(again.lights.empty());
}

TEST_F(GltfLoaderTest, TextureTransformMatchesGltf) {
  fs::copy_file(assets + "BoxTextured/CesiumLogoFlat.png", dir_ / "logo.png");
  quad_buffer buffer;
  const float ox = 0.1f, oy = 0.2f, r = 0.3f, sx = 2, sy = 3;
  std::string extra = R"(
  "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "texCoord": 1,
      "extensions": {"KHR_texture_transform": {"offset": [0.1, 0.2], "rotation": 0.3, "scale": [2, 3]}}}},
      "emissiveFactor": [1, 1, 1], "emissiveTexture": {"index": 0},
      "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4}}}],
  "textures": [{"source": 0, "sampler": 0}],
  "samplers": [{"wrapS": 33071, "wrapT": 33071}],
  "images": [{"uri": "logo.png"}],
  "nodes": [{"mesh": 0}])";
  std::string mesh =
      R"({"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "mode": 5, "material": 0}]})";
  std::string path = write("transform.gltf", quad_gltf(buffer, 4, mesh, extra));
  scene_data scene;
  import_gltf(path, scene, {});  // no default scene: the root nodes are imported
  ASSERT_EQ(scene.objects.size(), 1u);
  EXPECT_TRUE(any_warning_contains("TEXCOORD_0"));

  const material_data& material = scene.materials.at(0);
  expect_near(material.emission.factor, {4, 4, 4});
  ASSERT_GE(material.base_color.texture, 0);
  ASSERT_GE(material.emission.texture, 0);
  EXPECT_NE(material.base_color.texture, material.emission.texture);  // different transforms
  EXPECT_EQ(scene.textures.size(), 2u);
  const texture_data& texture = scene.textures[size_t(material.base_color.texture)];
  EXPECT_EQ(texture.wrap_u, texture_wrap::clamp);
  EXPECT_EQ(texture.wrap_v, texture_wrap::clamp);
  EXPECT_EQ(fs::path(texture.file), dir_ / "logo.png");
  EXPECT_TRUE(scene.textures[size_t(material.emission.texture)].transform.is_identity());

  // glTF looks up O + R S x on its own UV x (R as in Blender, Babylon.js and the sample model);
  // Relief applies its transform to the flipped UV: both must find the same image point.
  for (vec2 x : {vec2(0, 0), vec2(1, 0), vec2(0.3f, 0.8f), vec2(-0.5f, 2)}) {
    vec2 s(sx * x.x, sy * x.y);
    vec2 gltf(ox + std::cos(r) * s.x + std::sin(r) * s.y, oy - std::sin(r) * s.x + std::cos(r) * s.y);
    vec2 relief = apply_uv_transform(texture.transform, vec2(x.x, 1 - x.y));
    EXPECT_NEAR(relief.x, gltf.x, 1e-5) << x.x << ", " << x.y;
    EXPECT_NEAR(1 - relief.y, gltf.y, 1e-5) << x.x << ", " << x.y;
  }
}

// ---- errors ----

TEST_F(GltfLoaderTest, MissingFile) {
  std::string message = import_error((dir_ / "missing.gltf").string());
  EXPECT_NE(message.find("not found"), std::string::npos) << message;
}

// A folder read as a stream threw "basic_filebuf::underflow error reading the file", naming no file.
TEST_F(GltfLoaderTest, FolderIsNotAFile) {
  for (const char* name : {"model.gltf", "model.glb"}) {
    fs::create_directories(dir_ / name);
    std::string message = import_error((dir_ / name).string());
    EXPECT_NE(message.find(std::string(name) + ": is a folder, not a file"), std::string::npos) << message;
  }
}

TEST_F(GltfLoaderTest, TruncatedGlb) {
  std::ifstream in(mirror_path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 1000u);
  import_error(write("half.glb", bytes.substr(0, bytes.size() / 2)));
  import_error(write("header_only.glb", bytes.substr(0, 12)));
}

TEST_F(GltfLoaderTest, GlbThatIsText) {
  std::string message = import_error(write("text.glb", R"({"asset": {"version": "2.0"}})"));
  EXPECT_NE(message.find("not a binary glTF"), std::string::npos) << message;
}

TEST_F(GltfLoaderTest, BrokenJson) {
  std::string message = import_error(write("broken.gltf", R"({"asset": {"version": "2.0"}, "nodes": [)"));
  // nlohmann::json's "[json.exception.parse_error.101] " is dropped: the reader's own words stay.
  EXPECT_EQ(message.find("json.exception"), std::string::npos) << message;
  EXPECT_NE(message.find("cannot read glTF: parse error at line 1"), std::string::npos) << message;
}

TEST_F(GltfLoaderTest, AccessorPastItsBuffer) {
  quad_buffer buffer;
  // 100 positions of 12 bytes in a 48-byte buffer view.
  std::string path = write("bad_accessor.gltf", quad_gltf(buffer, 100, strip_mesh, R"("nodes": [{"mesh": 0}])"));
  std::string message = import_error(path);
  EXPECT_NE(message.find("meshes[0].primitives[0].attributes.POSITION"), std::string::npos) << message;
  EXPECT_NE(message.find("past the end"), std::string::npos) << message;
}

TEST_F(GltfLoaderTest, BufferViewPastItsBuffer) {
  quad_buffer buffer;
  std::string gltf = quad_gltf(buffer, 4, strip_mesh, R"("nodes": [{"mesh": 0}])");
  std::string from = R"("byteOffset": 48, "byteLength": 32})";
  gltf.replace(gltf.find(from), from.size(), R"("byteOffset": 48, "byteLength": 320})");
  std::string message = import_error(write("bad_view.gltf", gltf));
  EXPECT_NE(message.find("meshes[0].primitives[0].attributes.TEXCOORD_0"), std::string::npos) << message;
}

TEST_F(GltfLoaderTest, IndexOutOfRange) {
  quad_buffer buffer;
  buffer.indices = {0, 1, 2, 7};
  std::string message = import_error(
      write("bad_index.gltf", quad_gltf(buffer, 4, strip_mesh, R"("nodes": [{"mesh": 0}])")));
  EXPECT_NE(message.find("meshes[0].primitives[0].indices"), std::string::npos) << message;
}

TEST_F(GltfLoaderTest, NanPosition) {
  quad_buffer buffer;
  buffer.positions[4] = std::nanf("");
  std::string message = import_error(
      write("nan.gltf", quad_gltf(buffer, 4, strip_mesh, R"("nodes": [{"mesh": 0}])")));
  EXPECT_NE(message.find("NaN"), std::string::npos) << message;
}

TEST_F(GltfLoaderTest, FactorsPastAFloatsRange) {
  // JSON numbers are doubles: past a float's range a factor would turn infinite and every sample NaN.
  quad_buffer buffer;
  const std::string mesh = R"({"primitives": [{"attributes": {"POSITION": 0}, "indices": 2, "mode": 5, "material": 0}]})";
  auto with_material = [&](const std::string& name, const std::string& material) {
    return import_error(write(name, quad_gltf(buffer, 4, mesh, R"("nodes": [{"mesh": 0}], "materials": [)" + material + "]")));
  };
  std::string message = with_material("emissive.gltf", R"({"emissiveFactor": [1e39, 0, 0]})");
  EXPECT_NE(message.find("materials[0].emissiveFactor[0]: value 1e+39 is outside [0, 1]"), std::string::npos) << message;
  message = with_material("strength.gltf", R"({"emissiveFactor": [1, 1, 1],
      "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 1e39}}})");
  EXPECT_NE(message.find("KHR_materials_emissive_strength (times emissiveFactor): value 1e+39"), std::string::npos) << message;
  message = with_material("rough.gltf", R"({"pbrMetallicRoughness": {"roughnessFactor": -1e39}})");
  EXPECT_NE(message.find("pbrMetallicRoughness.roughnessFactor: value -1e+39"), std::string::npos) << message;
  // The spec's ranges: these rendered negative light or a roughness of -3 without a word.
  message = with_material("negative.gltf", R"({"pbrMetallicRoughness": {"baseColorFactor": [-1, 2, 0, 1]}})");
  EXPECT_NE(message.find("pbrMetallicRoughness.baseColorFactor[0]: value -1 is outside [0, 1]"), std::string::npos) << message;
  message = with_material("rough3.gltf", R"({"pbrMetallicRoughness": {"roughnessFactor": -3}})");
  EXPECT_NE(message.find("roughnessFactor: value -3 is outside [0, 1]"), std::string::npos) << message;
  message = with_material("glow.gltf", R"({"emissiveFactor": [0, -0.5, 0]})");
  EXPECT_NE(message.find("emissiveFactor[1]: value -0.5 is outside [0, 1]"), std::string::npos) << message;
  message = with_material("foo.gltf", R"({"alphaMode": "FOO"})");
  EXPECT_NE(message.find("materials[0].alphaMode: \"FOO\" is not OPAQUE, MASK or BLEND"), std::string::npos) << message;
}

TEST_F(GltfLoaderTest, DeeplyNestedJson) {
  // tinygltf converts extras by recursion: 50,000 levels overflowed the stack (a segfault).
  const std::string deep = R"({"asset": {"version": "2.0"}, "extras": )" + std::string(50000, '[') + std::string(50000, ']') + "}";
  std::string message = import_error(write("deep.gltf", deep));
  EXPECT_NE(message.find("its JSON nests deeper than 1000 levels"), std::string::npos) << message;
  // The same JSON as a .glb's first chunk.
  std::string json = deep + std::string((4 - deep.size() % 4) % 4, ' ');
  auto u32 = [](uint32_t v) { return std::string{char(v), char(v >> 8), char(v >> 16), char(v >> 24)}; };
  std::string glb = "glTF" + u32(2) + u32(uint32_t(12 + 8 + json.size())) + u32(uint32_t(json.size())) + "JSON" + json;
  message = import_error(write("deep.glb", glb));
  EXPECT_NE(message.find("its JSON nests deeper than 1000 levels"), std::string::npos) << message;
  // Strings do not count, escaped quotes included.
  quad_buffer buffer;
  const std::string nested_strings = R"("extras": {"a": "\"[[[[{{{{", "b": [[[[1]]]]})";
  scene_data scene;
  import_gltf(write("strings.gltf", quad_gltf(buffer, 4, strip_mesh, R"("nodes": [{"mesh": 0}], )" + nested_strings)), scene, {});
  EXPECT_EQ(scene.objects.size(), 1u);
}

TEST_F(GltfLoaderTest, NodeCycle) {
  quad_buffer buffer;
  std::string message = import_error(write(
      "cycle.gltf", quad_gltf(buffer, 4, strip_mesh,
                              R"("scene": 0, "scenes": [{"nodes": [0]}],
                                 "nodes": [{"mesh": 0, "children": [1]}, {"children": [0]}])")));
  EXPECT_NE(message.find("ancestor"), std::string::npos) << message;
}

TEST_F(GltfLoaderTest, UnsupportedRequiredExtension) {
  quad_buffer buffer;
  std::string message = import_error(write(
      "draco.gltf", quad_gltf(buffer, 4, strip_mesh,
                              R"("extensionsUsed": ["KHR_draco_mesh_compression"],
                                 "extensionsRequired": ["KHR_draco_mesh_compression"],
                                 "nodes": [{"mesh": 0}])")));
  EXPECT_NE(message.find("KHR_draco_mesh_compression"), std::string::npos) << message;
}

TEST_F(GltfLoaderTest, MissingImage) {
  quad_buffer buffer;
  std::string mesh =
      R"({"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "mode": 5, "material": 0}]})";
  std::string message = import_error(write(
      "no_image.gltf", quad_gltf(buffer, 4, mesh,
                                 R"("materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
                                    "textures": [{"source": 0}], "images": [{"uri": "nowhere.png"}],
                                    "nodes": [{"mesh": 0}])")));
  EXPECT_NE(message.find("images[0].uri: image file not found"), std::string::npos) << message;
}

// `text` with its first `from` replaced by `to`; the test fails if `from` is not there.
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

// tinygltf quotes a buffer it cannot decode whole: a 40 kB data URI made a 40 kB message.
TEST_F(GltfLoaderTest, MessagesQuotingDataUrisAreShortened) {
  quad_buffer buffer;
  buffer.positions.resize(30000, 0.0f);  // 120000 bytes of positions in the URI
  std::string file = quad_gltf(buffer, 4, strip_mesh, R"("nodes": [{"mesh": 0}])");
  file = replaced(file, R"("byteLength": 88)", R"("byteLength": 120040)");  // as long as the URI holds
  file = replaced(file, "base64,AAAA", "base64,AA*A");  // but not base64: tinygltf cannot decode it
  std::string message = import_error(write("long_uri.gltf", file));
  EXPECT_NE(message.find("cannot read glTF: Failed to decode 'uri'"), std::string::npos) << message.substr(0, 400);
  EXPECT_LT(message.size(), 500u);
  EXPECT_NE(message.find("characters in all)"), std::string::npos);
}

// tinygltf reads an optional id or offset that is negative or not an integer as absent: a byteOffset
// of -4 read from byte 0, and a node's mesh 0.5 was dropped. glTF's schema allows neither.
TEST_F(GltfLoaderTest, IdsAndOffsetsMustBeNonNegativeIntegers) {
  quad_buffer buffer;
  std::string file = quad_gltf(buffer, 4, strip_mesh, R"("nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}])");
  std::string message = import_error(write("offset.gltf", replaced(file, R"("byteOffset": 48)", R"("byteOffset": -4)")));
  EXPECT_NE(message.find("bufferViews[1].byteOffset: value -4 is not a non-negative integer"), std::string::npos) << message;
  message = import_error(write("mesh.gltf", replaced(file, R"("mesh": 0)", R"("mesh": 0.5)")));
  EXPECT_NE(message.find("nodes[0].mesh: value 0.5 is not a non-negative integer"), std::string::npos) << message;
  message = import_error(write("root.gltf", replaced(file, R"("nodes": [0])", R"("nodes": [-1])")));
  EXPECT_NE(message.find("scenes[0].nodes[0]: value -1"), std::string::npos) << message;
  message = import_error(write("attribute.gltf", replaced(file, R"("TEXCOORD_0": 1)", R"("TEXCOORD_0": 1.5)")));
  EXPECT_NE(message.find("meshes[0].primitives[0].attributes.TEXCOORD_0: value 1.5"), std::string::npos) << message;
  // The application's extras and extensions Relief does not read are not checked.
  scene_data scene;
  import_gltf(write("extras.gltf", replaced(file, R"("mesh": 0)",
                                            R"("mesh": 0, "extras": {"mesh": -1}, "extensions": {"EXT_other": {"index": -2}})")),
              scene, {});
  EXPECT_EQ(scene.objects.size(), 1u);
}

// A node with a matrix and a translation: tinygltf reads the matrix alone. A NaN UV made NaN tangents
// and the normal map vanished. transmissionFactor 2 was clamped where roughness 2 is refused.
TEST_F(GltfLoaderTest, MatrixWithTrsNanUvsAndTransmissionRefused) {
  quad_buffer buffer;
  std::string message = import_error(write(
      "both.gltf", quad_gltf(buffer, 4, strip_mesh,
                             R"("nodes": [{"mesh": 0, "matrix": [2,0,0,0, 0,2,0,0, 0,0,2,0, 0,0,0,1], "translation": [5, 0, 0]}])")));
  EXPECT_NE(message.find("nodes[0]: a node has either a matrix or translation/rotation/scale, not both"), std::string::npos) << message;
  buffer.uvs[3] = std::nanf("");
  message = import_error(write("nan_uv.gltf", quad_gltf(buffer, 4, strip_mesh, R"("nodes": [{"mesh": 0}])")));
  EXPECT_NE(message.find("attributes.TEXCOORD_0: element 1 has a NaN or infinite value"), std::string::npos) << message;
  buffer = quad_buffer{};
  message = import_error(write("transmission.gltf",
                               quad_gltf(buffer, 4,
                                         R"({"primitives": [{"attributes": {"POSITION": 0}, "indices": 2, "mode": 5, "material": 0}]})",
                                         R"("extensionsUsed": ["KHR_materials_transmission"], "nodes": [{"mesh": 0}],
                                            "materials": [{"extensions": {"KHR_materials_transmission": {"transmissionFactor": 2}}}])")));
  EXPECT_NE(message.find("materials[0].extensions.KHR_materials_transmission.transmissionFactor: value 2 is outside [0, 1]"),
            std::string::npos)
      << message;
}

// A data URI that holds fewer bytes than byteLength: tinygltf's message named neither. (More is
// allowed: BufferLongerThanByteLengthIsRead.)
TEST_F(GltfLoaderTest, DataUriShorterThanByteLengthRefused) {
  quad_buffer buffer;
  std::string file = quad_gltf(buffer, 4, strip_mesh, R"("nodes": [{"mesh": 0}])");
  std::string message = import_error(write("long.gltf", replaced(file, R"("byteLength": 88)", R"("byteLength": 100)")));
  EXPECT_NE(message.find("buffers[0]: its data URI holds 88 bytes, but its byteLength says 100"), std::string::npos) << message;
}

TEST_F(GltfLoaderTest, OnlyGltf2) {
  quad_buffer buffer;
  std::string file = quad_gltf(buffer, 4, strip_mesh, R"("nodes": [{"mesh": 0}])");
  std::string message = import_error(write("v3.gltf", replaced(file, R"("version": "2.0")", R"("version": "3.0")")));
  EXPECT_NE(message.find("asset.version: glTF 3.0 is not supported"), std::string::npos) << message;
  message = import_error(write("v2x.gltf", replaced(file, R"("version": "2.0")", R"("version": "two")")));
  EXPECT_NE(message.find("not a version"), std::string::npos) << message;
  message = import_error(
      write("min.gltf", replaced(file, R"("version": "2.0")", R"("version": "2.1", "minVersion": "2.1")")));
  EXPECT_NE(message.find("asset.minVersion"), std::string::npos) << message;
  scene_data scene;  // a later minor version is read
  import_gltf(write("v21.gltf", replaced(file, R"("version": "2.0")", R"("version": "2.1")")), scene, {});
  EXPECT_EQ(scene.objects.size(), 1u);
}

TEST_F(GltfLoaderTest, ProjectiveMatrixRefused) {
  quad_buffer buffer;
  std::string message = import_error(write(
      "projective.gltf",
      quad_gltf(buffer, 4, strip_mesh, R"("nodes": [{"mesh": 0, "matrix": [1,0,0,0, 0,1,0,0, 0,0,1,-1, 0,0,0,1]}])")));
  EXPECT_NE(message.find("nodes[0].matrix: the last row must be (0, 0, 0, 1)"), std::string::npos) << message;
}

TEST_F(GltfLoaderTest, MeshWithoutPrimitivesWarns) {
  quad_buffer buffer;
  scene_data scene;
  import_gltf(write("empty_mesh.gltf", quad_gltf(buffer, 4, R"({"primitives": []})", R"("nodes": [{"mesh": 0}])")), scene, {});
  EXPECT_TRUE(scene.objects.empty());
  EXPECT_TRUE(any_warning_contains("meshes[0] has no primitives: nodes[0] shows nothing"));
}

TEST_F(GltfLoaderTest, ZeroScaleNodeSkippedWithWarning) {
  quad_buffer buffer;
  scene_data scene;
  import_gltf(write("hidden.gltf", quad_gltf(buffer, 4, strip_mesh,
                                             R"("nodes": [{"mesh": 0, "scale": [1, 0, 1]}, {"name": "shown", "mesh": 0}])")),
              scene, {});
  ASSERT_EQ(scene.objects.size(), 1u);
  EXPECT_EQ(scene.objects[0].name, "shown");
  EXPECT_TRUE(any_warning_contains("nodes[0]: the transform collapses the mesh")) << recorded_warnings().size();
}

TEST_F(GltfLoaderTest, LightValuesOutsideTheSpecRefused) {
  quad_buffer buffer;
  auto light_file = [&](const std::string& light) {
    return quad_gltf(buffer, 4, strip_mesh,
                     R"("extensionsUsed": ["KHR_lights_punctual"],
                        "extensions": {"KHR_lights_punctual": {"lights": [)" + light + R"(]}},
                        "nodes": [{"extensions": {"KHR_lights_punctual": {"light": 0}}}])");
  };
  struct bad_light {
    const char* light;
    const char* message;
  };
  for (const bad_light& bad : {
           bad_light{R"({"type": "spot", "spot": {}, "intensity": -5})", "lights[0].intensity: a light's intensity cannot be negative"},
           bad_light{R"({"type": "point", "color": [1, -1, 1]})", "lights[0].color[1]: a light's colour cannot be negative"},
           bad_light{R"({"type": "spot", "spot": {"innerConeAngle": 0.5, "outerConeAngle": 0.3}})",
                     "lights[0].spot.innerConeAngle: must be at least 0 and at most outerConeAngle"},
           bad_light{R"({"type": "spot", "spot": {"outerConeAngle": 2}})",
                     "lights[0].spot.outerConeAngle: must be above 0 and at most pi/2"}}) {
    std::string message = import_error(write("light.gltf", light_file(bad.light)));
    EXPECT_NE(message.find(bad.message), std::string::npos) << message;
  }
  // pi/2 as exporters write it, a float a little above the double: a hemisphere spot.
  scene_data scene;
  import_gltf(write("wide.gltf", light_file(R"({"type": "spot", "spot": {"outerConeAngle": 1.5707963705062866}})")),
              scene, {});
  ASSERT_EQ(scene.lights.size(), 1u);
  EXPECT_FLOAT_EQ(scene.lights[0].outer_angle, 90);
}

TEST_F(GltfLoaderTest, IntegerPositionsWithoutQuantizationWarn) {
  quad_buffer buffer;
  const std::string float_positions = R"({"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3"})";
  const std::string short_positions = R"({"bufferView": 0, "componentType": 5123, "count": 4, "type": "VEC3"})";
  std::string file = replaced(quad_gltf(buffer, 4, strip_mesh, R"("nodes": [{"mesh": 0}])"), float_positions, short_positions);
  scene_data scene;
  import_gltf(write("quantized.gltf", file), scene, {});
  EXPECT_TRUE(any_warning_contains("KHR_mesh_quantization, which the file does not list"));
  EXPECT_TRUE(any_warning_contains("attributes.POSITION"));
  clear_recorded_warnings();
  scene_data declared;
  import_gltf(write("declared.gltf", replaced(file, R"("nodes")", R"("extensionsUsed": ["KHR_mesh_quantization"], "nodes")")),
              declared, {});
  EXPECT_TRUE(recorded_warnings().empty());
  EXPECT_EQ(declared.meshes[0].positions, scene.meshes[0].positions);
}

// ---- values the spec rules out, which were read as something else ----

const std::string textured_mesh =
    R"({"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "mode": 5, "material": 0}]})";

// An unknown wrap mode was read as REPEAT.
TEST_F(GltfLoaderTest, SamplerWrapModeMustBeGltfs) {
  fs::copy_file(assets + "BoxTextured/CesiumLogoFlat.png", dir_ / "logo.png");
  quad_buffer buffer;
  auto with_sampler = [&](const std::string& name, const std::string& sampler) {
    return write(name, quad_gltf(buffer, 4, textured_mesh,
                                 R"("materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
                                    "textures": [{"source": 0, "sampler": 0}], "images": [{"uri": "logo.png"}],
                                    "samplers": [)" + sampler + R"(], "nodes": [{"mesh": 0}])"));
  };
  std::string message = import_error(with_sampler("wrap_s.gltf", R"({"wrapS": 12345})"));
  EXPECT_NE(message.find("samplers[0].wrapS: value 12345 is not a glTF wrap mode"), std::string::npos) << message;
  message = import_error(with_sampler("wrap_t.gltf", R"({"wrapS": 33071, "wrapT": 0})"));
  EXPECT_NE(message.find("samplers[0].wrapT: value 0 is not a glTF wrap mode"), std::string::npos) << message;
  // Written as a string, tinygltf read it as absent: REPEAT.
  message = import_error(with_sampler("wrap_string.gltf", R"({"wrapS": "33071"})"));
  EXPECT_NE(message.find("samplers[0].wrapS: value \"33071\" is not a non-negative integer"), std::string::npos) << message;
  // A sampler no texture uses is as wrong.
  message = import_error(with_sampler("wrap_unused.gltf", R"({"wrapS": 33071}, {"wrapT": 12345})"));
  EXPECT_NE(message.find("samplers[1].wrapT: value 12345 is not a glTF wrap mode"), std::string::npos) << message;
  scene_data scene;  // the three modes, and glTF's default (repeat)
  import_gltf(with_sampler("wrap_ok.gltf", R"({"wrapS": 10497, "wrapT": 33648})"), scene, {});
  ASSERT_EQ(scene.textures.size(), 1u);
  EXPECT_EQ(scene.textures[0].wrap_u, texture_wrap::repeat);
  EXPECT_EQ(scene.textures[0].wrap_v, texture_wrap::mirror);
}

// A normal map's scale past a float's range is an error; a huge one that fits is legal (the scaled
// normal is normalized) but makes every normal lie in the surface: a warning.
TEST_F(GltfLoaderTest, NormalTextureScale) {
  fs::copy_file(assets + "BoxTextured/CesiumLogoFlat.png", dir_ / "logo.png");
  quad_buffer buffer;
  auto with_scale = [&](const std::string& name, const std::string& scale) {
    return write(name, quad_gltf(buffer, 4, textured_mesh,
                                 R"("materials": [{"normalTexture": {"index": 0, "scale": )" + scale + R"(}}],
                                    "textures": [{"source": 0}], "images": [{"uri": "logo.png"}], "nodes": [{"mesh": 0}])"));
  };
  std::string message = import_error(with_scale("overflow.gltf", "1e39"));
  EXPECT_NE(message.find("materials[0].normalTexture.scale: value 1e+39 does not fit a 32-bit float"), std::string::npos) << message;
  scene_data scene;
  import_gltf(with_scale("huge.gltf", "1e30"), scene, {});
  EXPECT_FLOAT_EQ(scene.materials.at(0).normal_map.strength.factor, 1e30f);  // read as given
  EXPECT_TRUE(any_warning_contains("materials[0].normalTexture.scale: value 1e+30 is outside [-100, 100]"));
  clear_recorded_warnings();
  scene_data usual;
  import_gltf(with_scale("usual.gltf", "-2"), usual, {});
  EXPECT_FLOAT_EQ(usual.materials.at(0).normal_map.strength.factor, -2);
  EXPECT_FALSE(any_warning_contains("normalTexture.scale"));
}

// aspectRatio 0 read as absent, a negative one and a znear of 0 were taken; a yfov of 0 or pi
// skipped the camera with a warning.
TEST_F(GltfLoaderTest, CameraPerspectiveOutsideTheSpecRefused) {
  quad_buffer buffer;
  auto with_camera = [&](const std::string& name, const std::string& perspective) {
    return write(name, quad_gltf(buffer, 4, strip_mesh,
                                 R"("cameras": [{"type": "perspective", "perspective": )" + perspective + R"(}],
                                    "nodes": [{"mesh": 0}, {"camera": 0}])"));
  };
  struct bad_camera {
    const char* perspective;
    const char* message;
  };
  for (const bad_camera& bad : {
           bad_camera{R"({"yfov": 0.8, "znear": 0.1, "aspectRatio": 0})", "cameras[0].perspective.aspectRatio: value 0 is not above 0"},
           bad_camera{R"({"yfov": 0.8, "znear": 0.1, "aspectRatio": -1.5})", "cameras[0].perspective.aspectRatio: value -1.5 is not above 0"},
           bad_camera{R"({"yfov": 0.8, "znear": 0.1, "aspectRatio": "wide"})", "cameras[0].perspective.aspectRatio: value \"wide\" is not above 0"},
           bad_camera{R"({"yfov": 0, "znear": 0.1})", "cameras[0].perspective.yfov: value 0 is not between 0 and pi"},
           bad_camera{R"({"yfov": 3.2, "znear": 0.1})", "cameras[0].perspective.yfov: value 3.2 is not between 0 and pi"},
           bad_camera{R"({"yfov": 0.8, "znear": 0})", "cameras[0].perspective.znear: value 0 is not above 0"},
           bad_camera{R"({"yfov": 0.8, "znear": 0.5, "zfar": 0.2})", "cameras[0].perspective.zfar: value 0.2 is not above znear (0.5)"},
           // tinygltf's own message named an OrthographicCamera.
           bad_camera{R"({"znear": 0.1})", "cameras[0].perspective: missing 'yfov', which a perspective camera requires"},
           bad_camera{R"({"yfov": 0.8})", "cameras[0].perspective: missing 'znear', which a perspective camera requires"}}) {
    std::string message = import_error(with_camera("camera.gltf", bad.perspective));
    EXPECT_NE(message.find(bad.message), std::string::npos) << message;
  }
  scene_data scene;
  import_gltf(with_camera("camera_ok.gltf", R"({"yfov": 0.8, "znear": 0.1, "zfar": 100, "aspectRatio": 1.5})"), scene, {});
  EXPECT_TRUE(scene.camera.has_value());
  // An orthographic camera's perspective block is not read, so not checked.
  const std::string ortho = quad_gltf(buffer, 4, strip_mesh, R"("cameras": [{"type": "orthographic",
      "orthographic": {"xmag": 1, "ymag": 1, "znear": 0.1, "zfar": 10}, "perspective": {"yfov": 0, "znear": 0.1}}],
      "nodes": [{"mesh": 0}, {"camera": 0}])");
  scene_data orthographic;
  EXPECT_NO_THROW(import_gltf(write("ortho.gltf", ortho), orthographic, {}));
}

// Any non-zero quaternion was normalized: [0, 0, 0, 2] or an axis-angle written by mistake turned
// into some rotation without a word. Exporters' rounding is still normalized.
TEST_F(GltfLoaderTest, RotationMustBeAUnitQuaternion) {
  quad_buffer buffer;
  auto with_rotation = [&](const std::string& name, const std::string& rotation) {
    return write(name, quad_gltf(buffer, 4, strip_mesh, R"("nodes": [{"mesh": 0, "rotation": )" + rotation + "}]"));
  };
  std::string message = import_error(with_rotation("double.gltf", "[0, 0, 0, 2]"));
  EXPECT_NE(message.find("nodes[0].rotation: not a unit quaternion (its length is 2)"), std::string::npos) << message;
  message = import_error(with_rotation("axis_angle.gltf", "[0, 1, 0, 1.5707963]"));
  EXPECT_NE(message.find("nodes[0].rotation: not a unit quaternion"), std::string::npos) << message;
  message = import_error(with_rotation("zero.gltf", "[0, 0, 0, 0]"));
  EXPECT_NE(message.find("nodes[0].rotation: not a unit quaternion (its length is 0)"), std::string::npos) << message;
  scene_data scene;  // rounded: 90 degrees about +Y, normalized
  import_gltf(with_rotation("rounded.gltf", "[0, 0.7072, 0, 0.7072]"), scene, {});
  ASSERT_EQ(scene.objects.size(), 1u);
  expect_near(vec3(scene.objects[0].world_from_object * vec4(1, 0, 0, 0)), {0, 0, -1});
}

// glTF's nodes form disjoint trees. A node under two parents was imported twice, a cycle that no
// scene reaches was dropped without a word, and a scene root that is also a child came in twice.
TEST_F(GltfLoaderTest, NodeHierarchyMustBeTrees) {
  quad_buffer buffer;
  auto with_nodes = [&](const std::string& name, const std::string& nodes) {
    return write(name, quad_gltf(buffer, 4, strip_mesh, nodes));
  };
  std::string message = import_error(with_nodes(
      "two_parents.gltf", R"("scene": 0, "scenes": [{"nodes": [0, 1]}],
                             "nodes": [{"children": [2]}, {"children": [2]}, {"mesh": 0}])"));
  EXPECT_NE(message.find("nodes[1].children[0]: nodes[2] appears as a child of nodes[0] and of nodes[1]"), std::string::npos)
      << message;
  message = import_error(with_nodes("twice.gltf", R"("nodes": [{"children": [1, 1]}, {"mesh": 0}])"));
  EXPECT_NE(message.find("nodes[0].children[1]: nodes[1] appears twice in nodes[0].children"), std::string::npos) << message;
  // No default scene: the roots are the nodes nobody lists as a child, and a cycle has none.
  message = import_error(with_nodes("loose_cycle.gltf", R"("nodes": [{"mesh": 0, "children": [1]}, {"children": [0]}])"));
  EXPECT_NE(message.find("is its own ancestor"), std::string::npos) << message;
  message = import_error(with_nodes(
      "unreached_cycle.gltf", R"("scene": 0, "scenes": [{"nodes": [0]}],
                                 "nodes": [{"mesh": 0}, {"children": [2]}, {"children": [3]}, {"children": [1]}])"));
  EXPECT_NE(message.find("is its own ancestor"), std::string::npos) << message;
  message = import_error(with_nodes(
      "child_root.gltf", R"("scene": 0, "scenes": [{"nodes": [0, 1]}], "nodes": [{"children": [1]}, {"mesh": 0}])"));
  EXPECT_NE(message.find("scenes[0].nodes[1]: nodes[1] is a child of nodes[0]"), std::string::npos) << message;
  message = import_error(with_nodes("root_twice.gltf", R"("scene": 0, "scenes": [{"nodes": [0, 0]}], "nodes": [{"mesh": 0}])"));
  EXPECT_NE(message.find("scenes[0].nodes[1]: nodes[0] is listed twice"), std::string::npos) << message;
  // Another scene than the default one is as wrong listing a child (it passed unchecked).
  message = import_error(with_nodes("other_scene.gltf", R"("scene": 0, "scenes": [{"nodes": [0]}, {"nodes": [1]}],
                                                          "nodes": [{"children": [1]}, {"mesh": 0}])"));
  EXPECT_NE(message.find("scenes[1].nodes[0]: nodes[1] is a child of nodes[0]"), std::string::npos) << message;
}

// A hierarchy as deep as its node count: one frame per level overflowed the stack.
TEST_F(GltfLoaderTest, DeepNodeChain) {
  quad_buffer buffer;
  const int depth = 200000;
  std::string nodes = R"("nodes": [)";
  for (int i = 0; i + 1 < depth; ++i) nodes += R"({"children": [)" + std::to_string(i + 1) + "]},";
  nodes += R"({"mesh": 0, "translation": [1, 0, 0]}])";
  scene_data scene;
  import_gltf(write("deep_chain.gltf", quad_gltf(buffer, 4, strip_mesh, nodes)), scene, {});
  ASSERT_EQ(scene.objects.size(), 1u);
  expect_near(vec3(scene.objects[0].world_from_object[3]), {1, 0, 0});
}

// glTF URIs are relative or data: URIs. tinygltf joined an absolute path to the file's folder:
// "could not be decoded" or "file not found" for an image that exists.
TEST_F(GltfLoaderTest, AbsoluteUriRefused) {
  fs::copy_file(assets + "BoxTextured/CesiumLogoFlat.png", dir_ / "logo.png");
  const std::string logo = (dir_ / "logo.png").string();
  quad_buffer buffer;
  auto with_image = [&](const std::string& name, const std::string& uri) {
    return write(name, quad_gltf(buffer, 4, textured_mesh,
                                 R"("materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
                                    "textures": [{"source": 0}], "images": [{"uri": ")" + uri + R"("}], "nodes": [{"mesh": 0}])"));
  };
  std::string encoded = logo;  // percent-encoded slashes, which tinygltf decodes before it reads
  for (size_t at = encoded.find('/'); at != std::string::npos; at = encoded.find('/', at)) encoded.replace(at, 1, "%2F");
  for (const std::string& uri : {logo, "file://" + logo, std::string("C:\\\\models\\\\logo.png"), encoded}) {
    std::string message = import_error(with_image("absolute.gltf", uri));
    EXPECT_NE(message.find("images[0].uri: image URI \""), std::string::npos) << message;
    EXPECT_NE(message.find("\" is an absolute path; glTF URIs are relative to the .gltf or .glb file's folder"), std::string::npos)
        << message;
  }
  scene_data scene;  // the same image, relative
  import_gltf(with_image("relative.gltf", "logo.png"), scene, {});
  EXPECT_EQ(scene.textures.size(), 1u);
  // A buffer's URI likewise (tinygltf: "File not found").
  std::ofstream(dir_ / "quad.bin", std::ios::binary) << "";
  std::string file = quad_gltf(buffer, 4, strip_mesh, R"("nodes": [{"mesh": 0}])");
  std::string message = import_error(write("buffer.gltf", replaced(file, buffer.uri(), (dir_ / "quad.bin").string())));
  EXPECT_NE(message.find("buffers[0].uri: buffer URI \""), std::string::npos) << message;
}


// ---- files the spec allows that were refused or misread ----

// A glTF of one buffer, a data URI of `bytes`; `members` are the rest of its top-level members.
std::string buffer_gltf(const std::vector<unsigned char>& bytes, const std::string& members) {
  return R"({"asset": {"version": "2.0"}, "buffers": [{"byteLength": )" + std::to_string(bytes.size()) +
         R"(, "uri": "data:application/octet-stream;base64,)" + base64(bytes) + "\"}],\n" + members + "}\n";
}

std::string u32(uint32_t v) { return std::string{char(v), char(v >> 8), char(v >> 16), char(v >> 24)}; }

// A .glb of `json` (padded with spaces) and, unless `bin` is empty, a BIN chunk (padded with zeros).
std::string glb(std::string json, std::string bin = "") {
  json.resize((json.size() + 3) / 4 * 4, ' ');
  bin.resize((bin.size() + 3) / 4 * 4, '\0');
  std::string chunks = u32(uint32_t(json.size())) + "JSON" + json;
  if (!bin.empty()) chunks += u32(uint32_t(bin.size())) + std::string("BIN\0", 4) + bin;
  return "glTF" + u32(2) + u32(uint32_t(12 + chunks.size())) + chunks;
}

// With scenes but no `scene`, the union of every scene and of the nodes in none was imported.
// three.js and Blender's importer load scene 0.
TEST_F(GltfLoaderTest, WithoutDefaultSceneSceneZeroIsImported) {
  quad_buffer buffer;
  const std::string nodes = R"("nodes": [{"mesh": 0, "name": "A"}, {"mesh": 0, "name": "B"}, {"mesh": 0, "name": "orphan"}])";
  scene_data scene;
  import_gltf(write("scenes.gltf", quad_gltf(buffer, 4, strip_mesh, nodes + R"(, "scenes": [{"nodes": [0]}, {"nodes": [1]}])")),
              scene, {});
  ASSERT_EQ(scene.objects.size(), 1u);
  EXPECT_EQ(scene.objects[0].name, "A");
  scene_data second;  // a default scene is still the one imported
  import_gltf(write("scene1.gltf", quad_gltf(buffer, 4, strip_mesh, nodes + R"(, "scene": 1, "scenes": [{"nodes": [0]}, {"nodes": [1]}])")),
              second, {});
  ASSERT_EQ(second.objects.size(), 1u);
  EXPECT_EQ(second.objects[0].name, "B");
  scene_data none;  // a file without scenes: every root node
  import_gltf(write("no_scenes.gltf", quad_gltf(buffer, 4, strip_mesh, nodes)), none, {});
  EXPECT_EQ(none.objects.size(), 3u);
}

// A textured material on a primitive without UVs read its texture at UV (0, 0) everywhere, silently.
TEST_F(GltfLoaderTest, TextureWithoutUvsWarns) {
  fs::copy_file(assets + "BoxTextured/CesiumLogoFlat.png", dir_ / "logo.png");
  quad_buffer buffer;
  const std::string textured = R"("materials": [{"name": "paint", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
      "textures": [{"source": 0}], "images": [{"uri": "logo.png"}], "nodes": [{"mesh": 0}, {"mesh": 0}])";
  const std::string no_uvs = R"({"primitives": [{"attributes": {"POSITION": 0}, "indices": 2, "mode": 5, "material": 0}]})";
  scene_data scene;
  import_gltf(write("no_uvs.gltf", quad_gltf(buffer, 4, no_uvs, textured)), scene, {});
  EXPECT_EQ(scene.objects.size(), 2u);
  EXPECT_TRUE(any_warning_contains(
      "no_uvs.gltf: meshes[0].primitives[0] has no TEXCOORD_0, but its material materials[0] (\"paint\") has textures "
      "(materials[0].pbrMetallicRoughness.baseColorTexture)"));
  EXPECT_TRUE(any_warning_contains("every point reads them at UV (0, 0)"));  // not a blurred average: a corner's texels
  EXPECT_EQ(recorded_warnings().size(), 1u);  // once, though two nodes show it
  clear_recorded_warnings();
  scene_data with_uvs;
  import_gltf(write("uvs.gltf", quad_gltf(buffer, 4, textured_mesh, textured)), with_uvs, {});
  EXPECT_TRUE(recorded_warnings().empty());
  clear_recorded_warnings();
  scene_data plain;  // an untextured material needs no UVs
  import_gltf(write("plain.gltf", quad_gltf(buffer, 4, no_uvs, R"("materials": [{}], "nodes": [{"mesh": 0}])")), plain, {});
  EXPECT_TRUE(recorded_warnings().empty());
}

// Morph targets were skipped with a warning: a mesh with default weights showed its base shape.
TEST_F(GltfLoaderTest, MorphTargetsAtDefaultWeights) {
  std::vector<unsigned char> bytes;
  append(bytes, std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0});           // positions, at 0
  append(bytes, std::vector<float>{0, 0, 1, 0, 0, 1, 0, 0, 1});           // normals, at 36
  append(bytes, std::vector<float>{1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1});  // tangents, at 72
  append(bytes, std::vector<float>{0, 1, 0, 0, 1, 0, 0, 1, 0});           // tangent deltas, at 120
  append(bytes, std::vector<float>{1, 0, 0, 1, 0, 0, 1, 0, 0});           // normal deltas, at 156
  const std::string data = R"("bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 36},
      {"buffer": 0, "byteOffset": 72, "byteLength": 48}, {"buffer": 0, "byteOffset": 120, "byteLength": 36},
      {"buffer": 0, "byteOffset": 156, "byteLength": 36}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
                  {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"},
                  {"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC4"},
                  {"bufferView": 3, "componentType": 5126, "count": 3, "type": "VEC3"},
                  {"bufferView": 4, "componentType": 5126, "count": 3, "type": "VEC3"}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TANGENT": 2},
                                "targets": [{"POSITION": 0}, {"NORMAL": 4, "TANGENT": 3}]}], "weights": [1, 0.5]}],)";
  scene_data scene;
  import_gltf(write("morph.gltf", buffer_gltf(bytes, data + R"("nodes": [{"mesh": 0}, {"mesh": 0, "weights": [0.25, 0]},
                                                                          {"mesh": 0, "weights": [0, 0]}])")),
              scene, {});
  EXPECT_TRUE(recorded_warnings().empty());
  ASSERT_EQ(scene.objects.size(), 3u);
  ASSERT_EQ(scene.meshes.size(), 3u);  // one per set of weights
  const polygon_mesh& defaults = scene.meshes[size_t(scene.objects[0].mesh)];
  expect_near(defaults.positions[1], {2, 0, 0});  // base + 1 * (its own positions)
  expect_near(defaults.positions[2], {0, 2, 0});
  ASSERT_EQ(defaults.normals.size(), 3u);
  expect_near(defaults.normals[0], {0.5f, 0, 1});  // base + 0.5 * (1, 0, 0)
  ASSERT_EQ(defaults.tangents.size(), 3u);
  expect_near(vec3(defaults.tangents[0]), {1, 0.5f, 0});
  EXPECT_FLOAT_EQ(defaults.tangents[0].w, 1);  // handedness is not morphed
  const polygon_mesh& node_weights = scene.meshes[size_t(scene.objects[1].mesh)];  // the node's weights win
  expect_near(node_weights.positions[1], {1.25f, 0, 0});
  expect_near(node_weights.normals[0], {0, 0, 1});
  const polygon_mesh& base = scene.meshes[size_t(scene.objects[2].mesh)];
  expect_near(base.positions[1], {1, 0, 0});

  // The spec asks for one weight per target; animated weights are not read, and said so.
  std::string message = import_error(write("weights.gltf", buffer_gltf(bytes, data + R"("nodes": [{"mesh": 0, "weights": [1]}])")));
  EXPECT_NE(message.find("nodes[0].weights: 1 weights, but meshes[0].primitives[0] has 2 morph targets"), std::string::npos)
      << message;
  clear_recorded_warnings();
  scene_data animated;
  import_gltf(write("animated.gltf", buffer_gltf(bytes, data + R"("nodes": [{"mesh": 0}],
      "animations": [{"samplers": [{"input": 0, "output": 0}], "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]}])")),
              animated, {});
  EXPECT_TRUE(any_warning_contains("animated morph weights are not supported; meshes show their default weights (first: animations[0].channels[0])"));
  expect_near(animated.meshes[0].positions[1], {2, 0, 0});
  // A weight that takes a value past a float's range is refused (normals came out NaN).
  std::vector<unsigned char> huge;
  append(huge, std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0});
  append(huge, std::vector<float>{3e38f, 0, 0, 0, 0, 0, 0, 0, 0});
  message = import_error(write("huge.gltf", buffer_gltf(huge, R"("bufferViews": [{"buffer": 0, "byteLength": 36},
      {"buffer": 0, "byteOffset": 36, "byteLength": 36}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
                  {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "targets": [{"POSITION": 1}]}], "weights": [2]}],
    "nodes": [{"mesh": 0}])")));
  EXPECT_NE(message.find("targets[0].POSITION: element 0 times its weight 2.000000 takes the POSITION past a float's range"),
            std::string::npos) << message;
}

// A file of lines or points rendered an empty image; the warning did not say which mode.
TEST_F(GltfLoaderTest, PointsAndLinesSkippedByMode) {
  quad_buffer buffer;
  scene_data scene;
  import_gltf(write("lines.gltf", quad_gltf(buffer, 4, R"({"primitives": [{"attributes": {"POSITION": 0}, "mode": 1},
                                                                         {"attributes": {"POSITION": 0}, "mode": 3},
                                                                         {"attributes": {"POSITION": 0}, "mode": 1},
                                                                         {"attributes": {"POSITION": 0}, "mode": 0}]})",
                                            R"("nodes": [{"mesh": 0}])")),
              scene, {});
  EXPECT_TRUE(scene.objects.empty());
  EXPECT_TRUE(any_warning_contains("lines.gltf: LINES primitives are skipped: Relief renders triangles only (first: meshes[0].primitives[0])"));
  EXPECT_TRUE(any_warning_contains("LINE_STRIP primitives are skipped: Relief renders triangles only (first: meshes[0].primitives[1])"));
  EXPECT_TRUE(any_warning_contains("POINTS primitives are skipped: Relief renders triangles only (first: meshes[0].primitives[3])"));
  EXPECT_EQ(recorded_warnings().size(), 3u);
}

// The spec: a buffer's resource holds at least byteLength bytes (buffer.byteLength). A longer data URI
// or .bin was refused ("its data URI holds 96 bytes", tinygltf's "File size mismatch").
TEST_F(GltfLoaderTest, BufferLongerThanByteLengthIsRead) {
  quad_buffer buffer;
  const std::vector<unsigned char> bytes = buffer.bytes();
  std::vector<unsigned char> longer = bytes;
  longer.resize(bytes.size() + 8, 0xff);
  const std::string file = quad_gltf(buffer, 4, strip_mesh, R"("nodes": [{"mesh": 0}])");
  const std::string long_uri = "data:application/octet-stream;base64," + base64(longer);
  scene_data scene;
  import_gltf(write("long_uri.gltf", replaced(file, buffer.uri(), long_uri)), scene, {});
  ASSERT_EQ(scene.meshes.size(), 1u);
  expect_near(scene.meshes[0].positions[3], {1, 1, 0});
  // The data past byteLength is not the buffer's: a view into it lies outside.
  std::string message = import_error(write("cut.gltf", replaced(replaced(file, buffer.uri(), long_uri), R"("byteLength": 88)", R"("byteLength": 80)")));
  EXPECT_NE(message.find("buffer view 2 (bytes 80 to 88) lies outside buffer 0 (80 bytes)"), std::string::npos) << message;

  std::ofstream(dir_ / "long.bin", std::ios::binary).write(reinterpret_cast<const char*>(longer.data()), std::streamsize(longer.size()));
  scene_data external;
  import_gltf(write("long_bin.gltf", replaced(file, buffer.uri(), "long.bin")), external, {});
  ASSERT_EQ(external.meshes.size(), 1u);
  EXPECT_EQ(external.meshes[0].positions, scene.meshes[0].positions);

  // In a .glb too (its JSON is rewritten for tinygltf), and a BIN chunk longer than the buffer.
  scene_data binary;
  import_gltf(write("long_uri.glb", glb(replaced(file, buffer.uri(), long_uri))), binary, {});
  EXPECT_EQ(binary.meshes.at(0).positions, scene.meshes[0].positions);
  std::string no_uri = replaced(file, R"(, "uri": ")" + buffer.uri() + "\"", "");
  scene_data chunk;
  import_gltf(write("long_chunk.glb", glb(no_uri, std::string(longer.begin(), longer.end()))), chunk, {});
  EXPECT_EQ(chunk.meshes.at(0).positions, scene.meshes[0].positions);

  // Shorter is still refused, naming the buffer and both sizes.
  std::ofstream(dir_ / "short.bin", std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), 40);
  message = import_error(write("short_bin.gltf", replaced(file, buffer.uri(), "short.bin")));
  EXPECT_NE(message.find("buffers[0]: buffer file "), std::string::npos) << message;
  EXPECT_NE(message.find("short.bin holds 40 bytes, but the buffer's byteLength says 88"), std::string::npos) << message;
  message = import_error(write("short_chunk.glb", glb(no_uri, std::string(bytes.begin(), bytes.begin() + 40))));
  EXPECT_NE(message.find("buffers[0]: the .glb's BIN chunk holds 40 bytes, but the buffer's byteLength says 88"), std::string::npos)
      << message;
  // An empty BIN chunk, which the spec asks to leave out (tinygltf refused the file), holds nothing.
  auto with_empty_chunk = [](const std::string& json) {
    std::string out = glb(json) + u32(0) + std::string("BIN\0", 4);
    return out.replace(8, 4, u32(uint32_t(out.size())));
  };
  message = import_error(write("empty_chunk.glb", with_empty_chunk(no_uri)));
  EXPECT_NE(message.find("buffers[0]: the .glb's BIN chunk holds 0 bytes, but the buffer's byteLength says 88"), std::string::npos)
      << message;
  scene_data empty_chunk;
  import_gltf(write("empty_chunk_uri.glb", with_empty_chunk(file)), empty_chunk, {});
  EXPECT_EQ(empty_chunk.objects.size(), 1u);
  message = import_error(write("no_chunk.glb", glb(no_uri)));
  EXPECT_NE(message.find("buffers[0]: the buffer has no uri, and the .glb has no BIN chunk to hold it"), std::string::npos) << message;
  message = import_error(write("no_uri.gltf", no_uri));
  EXPECT_NE(message.find("buffers[0]: the buffer has no uri; only the first buffer of a .glb may leave it out"), std::string::npos)
      << message;
}

// Accessors without a buffer view (zeros, spec: accessor.bufferView) and sparse accessors (3.6.2.3)
// were refused.
TEST_F(GltfLoaderTest, SparseAndZeroAccessors) {
  quad_buffer buffer;
  std::vector<unsigned char> bytes = buffer.bytes();               // positions at 0, UVs at 48, indices at 80
  append(bytes, std::vector<uint16_t>{1, 3});                      // sparse indices, at 88
  append(bytes, std::vector<float>{5, 0, 0, 7, 7, 0});             // sparse values, at 92
  const std::string views = R"("bufferViews": [{"buffer": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 32},
      {"buffer": 0, "byteOffset": 80, "byteLength": 8}, {"buffer": 0, "byteOffset": 88, "byteLength": 4},
      {"buffer": 0, "byteOffset": 92, "byteLength": 24}],)";
  const std::string sparse = R"("sparse": {"count": 2, "indices": {"bufferView": 3, "componentType": 5123}, "values": {"bufferView": 4}})";
  auto with_positions = [&](const std::string& name, const std::string& positions, const std::string& uvs) {
    return write(name, buffer_gltf(bytes, views + R"("accessors": [)" + positions + ", " + uvs +
                                              R"(, {"bufferView": 2, "componentType": 5123, "count": 4, "type": "SCALAR"}],
        "meshes": [)" + strip_mesh + R"(], "nodes": [{"mesh": 0}])"));
  };
  const std::string dense_uvs = R"({"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"})";
  scene_data scene;
  import_gltf(with_positions("sparse.gltf", R"({"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", )" + sparse + "}",
                             R"({"componentType": 5126, "count": 4, "type": "VEC2"})"),
              scene, {});
  ASSERT_EQ(scene.meshes.size(), 1u);
  const polygon_mesh& mesh = scene.meshes[0];
  expect_near(mesh.positions[0], {0, 0, 0});  // from the buffer view
  expect_near(mesh.positions[1], {5, 0, 0});  // sparse
  expect_near(mesh.positions[2], {0, 1, 0});
  expect_near(mesh.positions[3], {7, 7, 0});
  ASSERT_EQ(mesh.uvs.size(), 4u);
  for (const vec2& uv : mesh.uvs) EXPECT_EQ(uv, vec2(0, 1));  // zeros, v flipped

  scene_data zeros;  // sparse over zeros
  import_gltf(with_positions("sparse_zeros.gltf", R"({"componentType": 5126, "count": 4, "type": "VEC3", )" + sparse + "}", dense_uvs),
              zeros, {});
  expect_near(zeros.meshes.at(0).positions[0], {0, 0, 0});
  expect_near(zeros.meshes.at(0).positions[1], {5, 0, 0});
  expect_near(zeros.meshes.at(0).positions[2], {0, 0, 0});

  struct bad_sparse {
    const char* sparse;
    const char* message;
  };
  for (const bad_sparse& bad : {
           bad_sparse{R"({"count": 2, "indices": {"bufferView": 3, "componentType": 5126}, "values": {"bufferView": 4}})",
                      "accessor 0 has sparse.indices.componentType 5126; glTF requires 5121, 5123 or 5125"},
           bad_sparse{R"({"count": 2, "indices": {"bufferView": 3, "componentType": 5121}, "values": {"bufferView": 4}})",
                      "accessor 0's sparse index 1 (0) is not above the one before it"},  // bytes 1, 0
           bad_sparse{R"({"count": 3, "indices": {"bufferView": 3, "componentType": 5121}, "values": {"bufferView": 4}})",
                      "accessor 0's sparse.values (byteOffset 0, 3 elements of 12 bytes) reads past the end of buffer view 4 (24 bytes)"},
           bad_sparse{R"({"count": 2, "indices": {"bufferView": 3, "componentType": 5125}, "values": {"bufferView": 4}})",
                      "accessor 0's sparse.indices (byteOffset 0, 2 elements of 4 bytes) reads past the end of buffer view 3 (4 bytes)"},
           bad_sparse{R"({"count": 1, "indices": {"bufferView": 3, "componentType": 5125}, "values": {"bufferView": 4}})",
                      "accessor 0's sparse index 0 is 196609, but the accessor has only 4 elements"},
           bad_sparse{R"({"count": 5, "indices": {"bufferView": 3, "componentType": 5121}, "values": {"bufferView": 4}})",
                      "accessor 0 has sparse.count 5; glTF requires 1 to the accessor's count (4)"},
           bad_sparse{R"({"count": 1, "indices": {"bufferView": 9, "componentType": 5121}, "values": {"bufferView": 4}})",
                      "accessor 0's sparse.indices refers to buffer view 9, which does not exist"}}) {
    std::string message = import_error(with_positions(
        "bad_sparse.gltf", std::string(R"({"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "sparse": )") + bad.sparse + "}",
        dense_uvs));
    EXPECT_NE(message.find(std::string("meshes[0].primitives[0].attributes.POSITION: ") + bad.message), std::string::npos) << message;
  }
  // Nothing bounds the count of zeros but the count itself.
  std::string message = import_error(with_positions("huge.gltf", R"({"componentType": 5126, "count": 4294967296, "type": "VEC3"})", dense_uvs));
  EXPECT_NE(message.find("accessor 0 has no bufferView and a count of 4294967296"), std::string::npos) << message;
}

// GLB container errors passed tinygltf's words on ("Invalid glTF binary."), and version 1 loaded.
TEST_F(GltfLoaderTest, GlbContainerChecked) {
  quad_buffer buffer;
  const std::vector<unsigned char> bytes = buffer.bytes();
  const std::string json = replaced(quad_gltf(buffer, 4, strip_mesh, R"("nodes": [{"mesh": 0}])"), R"(, "uri": ")" + buffer.uri() + "\"", "");
  const std::string good = glb(json, std::string(bytes.begin(), bytes.end()));
  scene_data scene;
  import_gltf(write("good.glb", good), scene, {});
  EXPECT_EQ(scene.objects.size(), 1u);
  const size_t json_length = (json.size() + 3) / 4 * 4, bin = 20 + json_length;
  auto with = [&](size_t at, const std::string& bytes_there) { return std::string(good).replace(at, bytes_there.size(), bytes_there); };
  struct bad_glb {
    std::string bytes;
    std::string message;
  };
  for (const bad_glb& bad : {
           bad_glb{with(4, u32(1)), "the .glb header gives container version 1; Relief reads version 2 (glTF 2.0)"},
           bad_glb{with(8, u32(uint32_t(good.size() - 8))), "the .glb header says " + std::to_string(good.size() - 8) +
                                                                " bytes, but the file has " + std::to_string(good.size()) + "; they must be equal"},
           bad_glb{with(16, "JSOX"), "the first chunk has type \"JSOX\", not \"JSON\": a .glb starts with its JSON chunk"},
           bad_glb{with(12, u32(100000)), "the JSON chunk's length (100000 bytes) runs past the end of the file"},
           bad_glb{with(12, u32(uint32_t(json_length - 2))), "the JSON chunk's length (" + std::to_string(json_length - 2) +
                                                                 " bytes) is not a multiple of 4"},
           bad_glb{with(bin + 4, std::string("XYZ\1", 4)), "the chunk after the JSON chunk (at byte " + std::to_string(bin) +
                                                               ") has type (bytes) 58 59 5A 01, not \"BIN\""},
           bad_glb{with(bin, u32(500)), "the BIN chunk's length (500 bytes) runs past the end of the file"},
           bad_glb{with(bin, u32(86)), "the BIN chunk's length (86 bytes) is not a multiple of 4"},
           bad_glb{good + "abcd", "the .glb header says " + std::to_string(good.size()) + " bytes, but the file has " +
                                      std::to_string(good.size() + 4)},
           bad_glb{good.substr(0, 16), "truncated .glb file: its header says"}}) {
    std::string message = import_error(write("bad.glb", bad.bytes));
    EXPECT_NE(message.find("bad.glb: " + bad.message), std::string::npos) << message;
  }
}

// A corrupt image aborted the load without naming its file, even when nothing used it; a missing
// image printed tinygltf's raw warnings before Relief's own message.
TEST_F(GltfLoaderTest, ImageErrorsNameTheFileAndOnlyUsedImagesAreRefused) {
  std::ofstream(dir_ / "notpng.png") << "this is not a PNG\n";
  quad_buffer buffer;
  auto with_image = [&](const std::string& name, const std::string& uri, bool used) {
    return write(name, quad_gltf(buffer, 4, textured_mesh,
                                 std::string(R"("materials": [{"pbrMetallicRoughness": )") +
                                     (used ? R"({"baseColorTexture": {"index": 0}})" : "{}") +
                                     R"(}], "textures": [{"source": 0}], "images": [{"uri": ")" + uri + R"("}], "nodes": [{"mesh": 0}])"));
  };
  std::string message = import_error(with_image("corrupt.gltf", "notpng.png", true));
  EXPECT_NE(message.find("corrupt.gltf: images[0].uri: image file " + (dir_ / "notpng.png").string() +
                         " could not be decoded (an unsupported or corrupt image format)"),
            std::string::npos)
      << message;
  clear_recorded_warnings();
  scene_data unused;
  import_gltf(with_image("unused.gltf", "notpng.png", false), unused, {});
  EXPECT_EQ(unused.objects.size(), 1u);
  EXPECT_TRUE(any_warning_contains("unused.gltf: images[0].uri: image file " + (dir_ / "notpng.png").string() +
                                   " could not be decoded (an unsupported or corrupt image format); skipped, as nothing imported uses it"));
  EXPECT_EQ(recorded_warnings().size(), 1u);

  clear_recorded_warnings();
  message = import_error(with_image("missing.gltf", "nope.png", true));
  EXPECT_NE(message.find("missing.gltf: images[0].uri: image file not found: " + (dir_ / "nope.png").string()), std::string::npos) << message;
  EXPECT_TRUE(recorded_warnings().empty());  // not tinygltf's "File not found : nope.png" first
  scene_data missing_unused;
  import_gltf(with_image("missing_unused.gltf", "nope.png", false), missing_unused, {});
  EXPECT_TRUE(any_warning_contains("missing_unused.gltf: images[0].uri: image file not found: " + (dir_ / "nope.png").string() +
                                   "; skipped, as nothing imported uses it"));
  EXPECT_EQ(recorded_warnings().size(), 1u);
}

// ---- subdivision cages ----

// glTF splits vertices at UV and normal seams (BoxTextured: 24 for a cube). Taken as a Catmull-Clark
// cage unwelded, it was six separate quads with 24 boundary edges, and the surface fell apart at the
// box's edges. A cage is welded by position; the UVs and normals keep their corners.
TEST_F(GltfLoaderTest, SubdivisionCageIsWeldedByPosition) {
  scene_data plain;
  import_gltf(box_path, plain, {});
  gltf_import_options options;
  options.subdivision.scheme = subdivision_scheme::catmull_clark;
  scene_data subdivided;
  import_gltf(box_path, subdivided, options);
  EXPECT_TRUE(recorded_warnings().empty());
  ASSERT_EQ(plain.meshes.size(), 1u);
  ASSERT_EQ(subdivided.meshes.size(), 1u);
  const polygon_mesh& split = plain.meshes[0];
  const polygon_mesh& cage = subdivided.meshes[0];

  EXPECT_EQ(split.positions.size(), 24u);  // a plain mesh stays as the file has it
  EXPECT_EQ(compute_cage_stats(split, {}).boundary_edges, 24u);
  EXPECT_EQ(cage.positions.size(), 8u);
  const cage_stats stats = compute_cage_stats(cage, options.subdivision);
  EXPECT_EQ(stats.boundary_edges, 0u);
  EXPECT_EQ(stats.edges, 18u);  // a cube's 12 and one diagonal on each face
  EXPECT_EQ(cage.face_sizes, split.face_sizes);
  // Every corner keeps its position, UV, normal and tangent; only the position's index changed.
  EXPECT_EQ(cage.uvs, split.uvs);
  EXPECT_EQ(cage.face_uvs, split.face_vertices);
  EXPECT_EQ(cage.normals, split.normals);
  EXPECT_EQ(cage.face_normals, split.face_vertices);
  ASSERT_EQ(cage.face_vertices.size(), split.face_vertices.size());
  for (size_t c = 0; c < cage.face_vertices.size(); ++c)
    EXPECT_EQ(cage.positions[size_t(cage.face_vertices[c])], split.positions[size_t(split.face_vertices[c])]) << c;
}

// A triangle with two corners (or their morphed positions) at one point: POSITION (9 vertices, at 0),
// a morph target moving vertex 3 onto vertex 1 (at 108), TEXCOORD_0 (at 216), COLOR_0 (at 288) and
// indices 0 1 2, 3 4 5, 0 1 6 (at 432); vertex 5 repeats vertex 2 and vertex 6 vertex 0.
std::string seam_gltf(const std::string& nodes) {
  std::vector<unsigned char> bytes;
  append(bytes, std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 0, -1, 1, 1, 0, 0, 1, 0, 0, 0, 0, 5, 5, 5, 6, 6, 6});
  append(bytes, std::vector<float>{0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0});
  std::vector<float> uvs, colors;
  for (int i = 0; i < 9; ++i) uvs.insert(uvs.end(), {0.1f * float(i), 0}), colors.insert(colors.end(), {float(i), 0, 0, 1});
  append(bytes, uvs);
  append(bytes, colors);
  append(bytes, std::vector<uint16_t>{0, 1, 2, 3, 4, 5, 0, 1, 6});
  return buffer_gltf(bytes, R"("bufferViews": [{"buffer": 0, "byteLength": 108}, {"buffer": 0, "byteOffset": 108, "byteLength": 108},
      {"buffer": 0, "byteOffset": 216, "byteLength": 72}, {"buffer": 0, "byteOffset": 288, "byteLength": 144},
      {"buffer": 0, "byteOffset": 432, "byteLength": 18}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 9, "type": "VEC3"},
                  {"bufferView": 1, "componentType": 5126, "count": 9, "type": "VEC3"},
                  {"bufferView": 2, "componentType": 5126, "count": 9, "type": "VEC2"},
                  {"bufferView": 3, "componentType": 5126, "count": 9, "type": "VEC4"},
                  {"bufferView": 4, "componentType": 5123, "count": 9, "type": "SCALAR"},
                  {"bufferView": 4, "byteOffset": 12, "componentType": 5123, "count": 3, "type": "SCALAR"}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 2, "COLOR_0": 3}, "indices": 4,
                                "targets": [{"POSITION": 1}]}], "weights": [1]},
               {"primitives": [{"attributes": {"POSITION": 0}, "indices": 5}]}],
    )" + nodes);
}

// Welding follows the morph, colours stay indexed like positions, and a triangle that the weld
// collapses is removed with a warning naming the primitive (OpenSubdiv takes no repeated vertex).
TEST_F(GltfLoaderTest, WeldedCageMorphsFirstAndDropsCollapsedTriangles) {
  const std::string path = write("seam.gltf", seam_gltf(R"("nodes": [{"mesh": 0}, {"mesh": 0, "weights": [0]}])"));
  scene_data plain;
  import_gltf(path, plain, {});
  EXPECT_TRUE(recorded_warnings().empty());
  ASSERT_EQ(plain.meshes.size(), 2u);
  EXPECT_EQ(plain.meshes[0].positions.size(), 9u);
  EXPECT_EQ(plain.meshes[0].face_sizes.size(), 3u);

  gltf_import_options options;
  options.subdivision.scheme = subdivision_scheme::catmull_clark;
  scene_data scene;
  import_gltf(path, scene, options);
  ASSERT_EQ(scene.objects.size(), 2u);
  const polygon_mesh& morphed = scene.meshes[size_t(scene.objects[0].mesh)];
  // Vertices 1 and 3 (moved onto it), 2 and 5, 0 and 6 meet; 7 and 8 are used by no face, but kept.
  EXPECT_EQ(morphed.positions.size(), 6u);
  EXPECT_EQ(morphed.face_sizes, (std::vector<int>{3, 3}));
  EXPECT_EQ(morphed.face_vertices, (std::vector<int>{0, 1, 2, 1, 3, 2}));
  EXPECT_EQ(morphed.face_uvs, (std::vector<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(morphed.uvs.size(), 9u);
  EXPECT_EQ(morphed.removed_faces, (std::vector<int>{2}));
  ASSERT_EQ(morphed.colors.size(), morphed.positions.size());
  EXPECT_EQ(morphed.colors[1], vec4(1, 0, 0, 1));  // vertex 1's, the first of the two
  EXPECT_EQ(morphed.colors[3], vec4(4, 0, 0, 1));
  const polygon_mesh& unmorphed = scene.meshes[size_t(scene.objects[1].mesh)];
  EXPECT_EQ(unmorphed.positions.size(), 7u);  // vertex 3 stays apart from vertex 1
  EXPECT_EQ(unmorphed.face_vertices, (std::vector<int>{0, 1, 2, 3, 4, 2}));
  EXPECT_TRUE(any_warning_contains("seam.gltf: meshes[0].primitives[0] (welded by position as a subdivision cage): "
                                   "1 face(s) repeat a vertex: the repeats are dropped, and 1 face(s) left with fewer "
                                   "than 3 vertices are removed"));

  // A primitive of collapsed triangles only is skipped as one without triangles is.
  clear_recorded_warnings();
  scene_data collapsed;
  import_gltf(write("collapsed.gltf", seam_gltf(R"("nodes": [{"mesh": 1}])")), collapsed, options);
  EXPECT_TRUE(collapsed.objects.empty());
  EXPECT_TRUE(any_warning_contains("collapsed.gltf: meshes[1].primitives[0]: every triangle collapses when its vertices "
                                   "are welded by position; skipped"));
}

// ---- extension textureInfos, unsupported extensions, camera aspect, huge transforms, skins ----

// KHR_materials_transmission's transmissionTexture was imported without its KHR_texture_transform
// and texCoord: an offset of [0.5, 0] left the transmitting and opaque halves where they were.
TEST_F(GltfLoaderTest, TransmissionTextureKeepsItsTransformAndTexCoord) {
  fs::copy_file(assets + "BoxTextured/CesiumLogoFlat.png", dir_ / "logo.png");
  quad_buffer buffer;
  const std::string transmitting = R"({"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "mode": 5, "material": 0}]},
      {"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "mode": 5, "material": 1}]})";
  const std::string extra = R"("extensionsUsed": ["KHR_materials_transmission", "KHR_texture_transform"],
  "materials": [{"extensions": {"KHR_materials_transmission": {"transmissionFactor": 1, "transmissionTexture": {"index": 0,
                     "texCoord": 1, "extensions": {"KHR_texture_transform": {"offset": [0.5, 0]}}}}}},
                {"extensions": {"KHR_materials_transmission": {"transmissionFactor": 1, "transmissionTexture": {"index": 0}}}}],
  "textures": [{"source": 0}], "images": [{"uri": "logo.png"}], "nodes": [{"mesh": 0}, {"mesh": 1}])";
  scene_data scene;
  import_gltf(write("transmission_offset.gltf", quad_gltf(buffer, 4, transmitting, extra)), scene, {});
  ASSERT_EQ(scene.materials.size(), 2u);
  const float_param shifted = scene.materials[0].transmission, plain = scene.materials[1].transmission;
  EXPECT_FLOAT_EQ(shifted.factor, 1);
  ASSERT_GE(shifted.texture, 0);
  ASSERT_GE(plain.texture, 0);
  EXPECT_NE(shifted.texture, plain.texture);  // different transforms, different textures
  const uv_transform expected = khr_texture_transform({0.5, 0}, 0, {1, 1});
  const uv_transform& transform = scene.textures[size_t(shifted.texture)].transform;
  EXPECT_FLOAT_EQ(transform.offset.x, expected.offset.x);
  EXPECT_FLOAT_EQ(transform.offset.y, expected.offset.y);
  EXPECT_FLOAT_EQ(transform.rotation, 0);
  EXPECT_TRUE(scene.textures[size_t(plain.texture)].transform.is_identity());
  // The texture reads TEXCOORD_1 (its texCoord), which the primitive lacks.
  EXPECT_TRUE(any_warning_contains(
      "meshes[0].primitives[0] has no TEXCOORD_1, but its material materials[0] has textures "
      "(materials[0].extensions.KHR_materials_transmission.transmissionTexture)"));
}

// Extensions the file uses but does not require were ignored silently: KHR_materials_unlit rendered lit.
TEST_F(GltfLoaderTest, UnsupportedUsedExtensionsWarnOnce) {
  quad_buffer buffer;
  scene_data scene;
  import_gltf(write("unlit.gltf", quad_gltf(buffer, 4, strip_mesh,
                                            R"("extensionsUsed": ["KHR_materials_unlit", "KHR_lights_punctual", "EXT_made_up",
                                                                  "KHR_materials_unlit"],
                                               "materials": [{"extensions": {"KHR_materials_unlit": {}}}],
                                               "nodes": [{"mesh": 0}])")),
              scene, {});
  ASSERT_EQ(recorded_warnings().size(), 1u);
  EXPECT_TRUE(any_warning_contains("unlit.gltf: extensionsUsed lists glTF extensions that Relief does not support: "
                                   "KHR_materials_unlit, EXT_made_up; ignored"))
      << recorded_warnings()[0];
  clear_recorded_warnings();
  scene_data supported;  // the supported ones are not named
  import_gltf(write("supported.gltf", quad_gltf(buffer, 4, strip_mesh,
                                                R"("extensionsUsed": ["KHR_lights_punctual", "KHR_texture_transform",
                                                                      "KHR_materials_transmission", "KHR_materials_ior",
                                                                      "KHR_materials_emissive_strength", "KHR_mesh_quantization"],
                                                   "nodes": [{"mesh": 0}])")),
              supported, {});
  EXPECT_TRUE(recorded_warnings().empty());
}

// camera.perspective.aspectRatio was ignored: a square camera rendered directly gave a 640x480 film.
TEST_F(GltfLoaderTest, CameraAspectRatioShapesTheDefaultFilm) {
  quad_buffer buffer;
  auto camera_file = [&](const std::string& name, const std::string& perspective) {
    return write(name, quad_gltf(buffer, 4, strip_mesh,
                                 R"("cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1)" + perspective +
                                     R"(}}], "nodes": [{"mesh": 0}, {"camera": 0, "translation": [0, 0, 3]}])"));
  };
  scene_data square;
  import_gltf(camera_file("square.gltf", R"(, "aspectRatio": 1.0)"), square, {});
  ASSERT_TRUE(square.camera.has_value());
  EXPECT_EQ(square.film.width, 480);
  EXPECT_EQ(square.film.height, 480);
  scene_data wide;
  import_gltf(camera_file("wide.gltf", R"(, "aspectRatio": 1.7777778)"), wide, {});
  EXPECT_EQ(wide.film.width, 853);
  EXPECT_EQ(wide.film.height, 480);
  scene_data none;  // no aspectRatio: the viewport's, the default film
  import_gltf(camera_file("none.gltf", ""), none, {});
  EXPECT_EQ(none.film.width, 640);
  EXPECT_EQ(none.film.height, 480);
  scene_data sized;  // a film already sized is kept
  sized.film.width = 200;
  sized.film.height = 100;
  import_gltf(camera_file("sized.gltf", R"(, "aspectRatio": 1.0)"), sized, {});
  EXPECT_EQ(sized.film.width, 200);
  EXPECT_EQ(sized.film.height, 100);
  scene_data no_camera;  // nor is the film touched when the camera is not imported
  gltf_import_options options;
  options.import_camera = false;
  import_gltf(camera_file("no_camera.gltf", R"(, "aspectRatio": 1.0)"), no_camera, options);
  EXPECT_EQ(no_camera.film.width, 640);
  scene_data tall;  // past 2^15 pixels a side the ratio is kept within it
  import_gltf(camera_file("tall.gltf", R"(, "aspectRatio": 0.001)"), tall, {});
  EXPECT_EQ(tall.film.width, 1);
  EXPECT_EQ(tall.film.height, 1000);
}

// A huge but legal KHR_texture_transform gave NaN samples: a rotation of 1e38 radians overflowed in
// degrees, and a scale or offset of 1e38 (or 1e30) overflowed the lookup's footprint.
TEST_F(GltfLoaderTest, HugeTextureTransformsAreReducedOrRefused) {
  fs::copy_file(assets + "BoxTextured/CesiumLogoFlat.png", dir_ / "logo.png");
  quad_buffer buffer;
  auto transformed = [&](const std::string& name, const std::string& transform) {
    return write(name, quad_gltf(buffer, 4, textured_mesh,
                                 R"("materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0,
                                        "extensions": {"KHR_texture_transform": )" + transform + R"(}}}}],
                                    "textures": [{"source": 0}], "images": [{"uri": "logo.png"}], "nodes": [{"mesh": 0}])"));
  };
  scene_data scene;  // any number of turns is one turn
  import_gltf(transformed("rotation.gltf", R"({"rotation": 1e38})"), scene, {});
  ASSERT_EQ(scene.textures.size(), 1u);
  const uv_transform& transform = scene.textures[0].transform;
  EXPECT_TRUE(std::isfinite(transform.rotation) && std::abs(transform.rotation) < 360) << transform.rotation;
  EXPECT_NEAR(transform.rotation, glm::degrees(std::fmod(1e38, 2 * M_PI)), 1e-3);
  for (float v : {transform.offset.x, transform.offset.y, transform.scale.x, transform.scale.y}) EXPECT_TRUE(std::isfinite(v));
  std::string message = import_error(transformed("scale.gltf", R"({"scale": [2, 1e38]})"));
  EXPECT_NE(message.find("baseColorTexture.extensions.KHR_texture_transform.scale[1]: value 1e+38 is outside [-2^24, 2^24]"),
            std::string::npos)
      << message;
  message = import_error(transformed("offset.gltf", R"({"offset": [-1e30, 0]})"));
  EXPECT_NE(message.find("KHR_texture_transform.offset[0]: value -1e+30 is outside"), std::string::npos) << message;
  scene_data tiled;  // 2^24 itself is taken
  import_gltf(transformed("tiled.gltf", R"({"scale": [16777216, 1], "offset": [-16777216, 0]})"), tiled, {});
  EXPECT_FLOAT_EQ(tiled.textures.at(0).transform.scale.x, 16777216);
}

// A skinned mesh was placed by its own node's transform, which the spec has ignored, and its skin
// ignored: it is posed by its joints, each vertex by its JOINTS_0 / WEIGHTS_0 blend of them.
std::vector<unsigned char> skin_bytes() {
  std::vector<unsigned char> bytes;
  append(bytes, std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0});                            // positions, at 0
  append(bytes, std::vector<float>{0.70710678f, 0.70710678f, 0, 0, 0, 1, 0, 0, 1});        // normals, at 36
  append(bytes, std::vector<float>{1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1});                   // tangents, at 72
  append(bytes, std::vector<uint8_t>{2, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0});                 // joints, at 120
  append(bytes, std::vector<float>{1, 0, 0, 0, 1, 0, 0, 0, 0.5f, 0.5f, 0, 0});             // weights, at 132
  append(bytes, std::vector<float>{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -2, 0, 1,        // inverse binds, at 180
                                   1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1,
                                   1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1});
  append(bytes, std::vector<float>{1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0});                   // all on joint 0, at 372
  return bytes;
}

std::string skin_gltf(const std::string& skins = R"([{"joints": [0, 1, 3], "inverseBindMatrices": 5}, {"joints": [4]}])",
                      const std::string& attributes = R"("JOINTS_0": 3, "WEIGHTS_0": 4)", const std::string& skin = "0") {
  return buffer_gltf(skin_bytes(), R"("bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 36},
      {"buffer": 0, "byteOffset": 72, "byteLength": 48}, {"buffer": 0, "byteOffset": 120, "byteLength": 12},
      {"buffer": 0, "byteOffset": 132, "byteLength": 48}, {"buffer": 0, "byteOffset": 180, "byteLength": 192},
      {"buffer": 0, "byteOffset": 372, "byteLength": 48}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
                  {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"},
                  {"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC4"},
                  {"bufferView": 3, "componentType": 5121, "count": 3, "type": "VEC4"},
                  {"bufferView": 4, "componentType": 5126, "count": 3, "type": "VEC4"},
                  {"bufferView": 5, "componentType": 5126, "count": 3, "type": "MAT4"},
                  {"componentType": 5121, "count": 3, "type": "VEC4"},
                  {"bufferView": 6, "componentType": 5126, "count": 3, "type": "VEC4"},
                  {"componentType": 5126, "count": 3, "type": "VEC4"}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TANGENT": 2, )" + attributes + R"(}}]},
               {"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TANGENT": 2, "JOINTS_0": 6, "WEIGHTS_0": 7}}]}],
    "nodes": [{"name": "hip", "translation": [0, 2, 0], "children": [1]},
              {"name": "arm", "translation": [1, 0, 0], "rotation": [0, 0, 0.70710678, 0.70710678]},
              {"name": "skinned", "mesh": 0, "skin": )" + skin + R"(, "translation": [5, 0, 0]},
              {"name": "squash", "scale": [1, 3, 1]},
              {"name": "mirror", "scale": [-1, 1, 1]},
              {"name": "mirrored", "mesh": 1, "skin": 1, "translation": [0, 7, 0]}],
    "scenes": [{"nodes": [0, 2, 3, 4, 5]}],
    "skins": )" + skins);
}

TEST_F(GltfLoaderTest, SkinnedMeshesArePosedByTheirJoints) {
  gltf_import_options options;
  options.parent = glm::translate(mat4(1), vec3(0, 0, 10));
  scene_data scene;
  import_gltf(write("skin.gltf", skin_gltf()), scene, options);
  EXPECT_TRUE(recorded_warnings().empty()) << recorded_warnings().at(0);
  ASSERT_EQ(scene.objects.size(), 2u);
  EXPECT_EQ(scene.objects[0].name, "skinned");
  for (const object_data& object : scene.objects)  // the skinned nodes' own transforms are ignored
    EXPECT_EQ(object.world_from_object, options.parent) << object.name;
  const polygon_mesh& posed = scene.meshes[size_t(scene.objects[0].mesh)];
  // Vertex 0 on "squash" (scale y by 3), 1 on "arm" (hip + arm: (1, 2, 0), turned 90 degrees about z),
  // 2 half on "hip" (its inverse bind matrix undoes its translation) and half on "arm".
  expect_near(posed.positions[0], {0, 0, 0});
  expect_near(posed.positions[1], {1, 3, 0});
  expect_near(posed.positions[2], {0, 1.5f, 0});
  ASSERT_EQ(posed.normals.size(), 3u);
  expect_near(posed.normals[0], glm::normalize(vec3(3, 1, 0)));  // the inverse transpose of the squash
  expect_near(posed.normals[1], {0, 0, 1});
  expect_near(posed.normals[2], {0, 0, 1});
  ASSERT_EQ(posed.tangents.size(), 3u);
  expect_near(vec3(posed.tangents[0]), {1, 0, 0});
  expect_near(vec3(posed.tangents[1]), {0, 1, 0});
  expect_near(vec3(posed.tangents[2]), glm::normalize(vec3(1, 1, 0)));
  EXPECT_EQ(posed.tangents[1].w, 1);
  EXPECT_EQ(posed.face_vertices, (std::vector<int>{0, 1, 2}));
  // A mirroring joint: positions and tangents mirrored, the bitangent sign and the winding reversed.
  const polygon_mesh& mirrored = scene.meshes[size_t(scene.objects[1].mesh)];
  expect_near(mirrored.positions[1], {-1, 0, 0});
  expect_near(mirrored.normals[0], glm::normalize(vec3(-1, 1, 0)));
  expect_near(vec3(mirrored.tangents[0]), {-1, 0, 0});
  EXPECT_EQ(mirrored.tangents[0].w, -1);
  EXPECT_EQ(mirrored.face_vertices, (std::vector<int>{0, 2, 1}));
  EXPECT_EQ(mirrored.face_normals, mirrored.face_vertices);

  struct bad_skin {
    std::string file, message;
  };
  for (const bad_skin& bad : {
           bad_skin{skin_gltf(R"([{"joints": [0, 1], "inverseBindMatrices": 5}, {"joints": [4]}])"),
                    "meshes[0].primitives[0].attributes.JOINTS_0: element 0 names joint 2, but skins[0] has 2 joints"},
           bad_skin{skin_gltf(R"([{"joints": [0, 1, 3, 4], "inverseBindMatrices": 5}, {"joints": [4]}])"),
                    "skins[0].inverseBindMatrices: accessor 5 has 3 matrices, but the skin has 4 joints"},
           bad_skin{skin_gltf(R"([{"joints": [0, 1, 0]}, {"joints": [4]}])"),
                    "skins[0].joints[2]: nodes[0] is listed twice"},
           bad_skin{skin_gltf(R"([{"joints": [0, 1, 9]}, {"joints": [4]}])"), "skins[0].joints[2]: node 9 does not exist"},
           bad_skin{skin_gltf(R"([{"joints": [0, 1, 3], "inverseBindMatrices": 4}, {"joints": [4]}])"),
                    "skins[0].inverseBindMatrices: accessor 4 has type VEC4, expected MAT4"},
           bad_skin{skin_gltf(R"([{"joints": [0, 1, 3]}])", R"("JOINTS_0": 3, "WEIGHTS_0": 4)", "7"),
                    "nodes[2].skin: skin 7 does not exist"},
           bad_skin{skin_gltf(R"([{"joints": [0, 1, 3]}, {"joints": [4]}])", R"("JOINTS_0": 3)"),
                    "meshes[0].primitives[0].attributes: the primitive has JOINTS_0 but no WEIGHTS_0"},
           bad_skin{skin_gltf(R"([{"joints": [0, 1, 3]}, {"joints": [4]}])", R"("TEXCOORD_1": 3)"),
                    "the node has a skin (skins[0]), but the primitive has no JOINTS_0 and WEIGHTS_0"},
           bad_skin{skin_gltf(R"([{"joints": [0, 1, 3]}, {"joints": [4]}])", R"("JOINTS_0": 4, "WEIGHTS_0": 4)"),
                    "attributes.JOINTS_0: joint indices must be unsigned bytes or shorts"},
           bad_skin{skin_gltf(R"([{"joints": [0, 1, 3]}, {"joints": [4]}])", R"("JOINTS_0": 3, "WEIGHTS_0": 3)"),
                    "attributes.WEIGHTS_0: weights must be floats or normalized unsigned bytes or shorts"},
           bad_skin{skin_gltf(R"([{"joints": [0, 1, 3]}, {"joints": [4]}])", R"("JOINTS_0": 3, "WEIGHTS_0": 8)"),
                    "attributes.WEIGHTS_0: vertex 0 has no weight above 0"}}) {
    std::string message = import_error(write("bad_skin.gltf", bad.file));
    EXPECT_NE(message.find(bad.message), std::string::npos) << message;
  }
}

// ---- samplers' filters, camera znear and aspect, UV sets, orthographic cameras ----

// A 4 x 4 black and white checkerboard PNG (texel (x, y), row 0 at the top, white when x + y is odd).
void write_checks_png(const fs::path& path) {
  OIIO::ImageBuf image(OIIO::ImageSpec(4, 4, 3, OIIO::TypeDesc::UINT8));
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) {
      const float v = (x + y) % 2 ? 1.0f : 0.0f, rgb[3] = {v, v, v};
      image.setpixel(x, y, rgb);
    }
  ASSERT_TRUE(image.write(path.string())) << image.geterror();
}

// The quad, its base colour the checkerboard through sampler 0 (`sampler`, a JSON object).
std::string checks_gltf(const std::string& sampler) {
  quad_buffer buffer;
  return quad_gltf(buffer, 4, textured_mesh,
                   R"("materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
                      "textures": [{"source": 0, "sampler": 0}], "images": [{"uri": "checks.png"}],
                      "samplers": [)" + sampler + R"(], "nodes": [{"mesh": 0}])");
}

// Samplers' magFilter and minFilter were ignored: a pixel-art texture that Blender's importer shows
// with Closest interpolation (magFilter NEAREST) rendered blurred. Now a NEAREST magFilter, or a
// NEAREST minFilter without a magFilter, reads the nearest texel up close; far away the footprint still
// picks a MIP level, so the checks average to grey instead of aliasing.
TEST_F(GltfLoaderTest, NearestSamplerReadsTheNearestTexel) {
  write_checks_png(dir_ / "checks.png");
  // uv 0.2 of a texel from texel (1, 2)'s left edge and 0.3 from its top, in Relief's v-up UVs: the
  // texel is white, a bilinear lookup a blend with its black neighbours.
  const glm::vec2 uv = {1.2f / 4, 1 - 2.3f / 4};
  texture_footprint up_close;  // a hundredth of a texel
  up_close.duv_dx = {0.0025f, 0};
  up_close.duv_dy = {0, 0.0025f};
  texture_footprint far_away;  // the whole image
  far_away.duv_dx = {1, 0};
  far_away.duv_dy = {0, 1};
  auto lookups = [&](const std::string& name, const std::string& sampler) {
    const std::string path = write(name, checks_gltf(sampler));
    scene_data scene = load_scene(path);
    auto rs = prepare_render_scene(scene, 16, 16);
    const texture_binding& texture = rs->textures.at(size_t(scene.materials.at(0).base_color.texture));
    return std::array<float, 3>{lookup_texture(texture, uv).x, lookup_texture(texture, uv, up_close).x,
                                lookup_texture(texture, uv, far_away).x};
  };
  for (const char* sampler : {R"({"magFilter": 9728, "minFilter": 9984})", R"({"magFilter": 9728, "minFilter": 9986})",
                              R"({"magFilter": 9728, "minFilter": 9987})", R"({"magFilter": 9728})",
                              R"({"minFilter": 9728})", R"({"minFilter": 9984})"}) {
    const auto [unfiltered, close, far] = lookups("nearest.gltf", sampler);
    EXPECT_EQ(unfiltered, 1) << sampler;
    EXPECT_EQ(close, 1) << sampler;
    EXPECT_NEAR(far, 0.5f, 0.05f) << sampler << ": a far lookup is filtered";
  }
  for (const char* sampler : {R"({"magFilter": 9729, "minFilter": 9728})", R"({"magFilter": 9729, "minFilter": 9987})",
                              R"({"minFilter": 9987})", R"({})"}) {
    const auto [unfiltered, close, far] = lookups("linear.gltf", sampler);
    EXPECT_GT(unfiltered, 0.2f) << sampler;
    EXPECT_LT(unfiltered, 0.8f) << sampler << ": bilinear";
    EXPECT_NEAR(close, unfiltered, 1e-3f) << sampler;
    EXPECT_NEAR(far, 0.5f, 0.05f) << sampler;
  }
}

// Two samplers on one image that differ only in their filters are two textures.
TEST_F(GltfLoaderTest, SamplerFiltersSetTheTexturesInterpolation) {
  write_checks_png(dir_ / "checks.png");
  quad_buffer buffer;
  const std::string meshes = R"({"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "mode": 5, "material": 0}]},
      {"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "mode": 5, "material": 1}]})";
  scene_data scene;
  import_gltf(write("two_samplers.gltf",
                    quad_gltf(buffer, 4, meshes,
                              R"("materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}},
                                               {"pbrMetallicRoughness": {"baseColorTexture": {"index": 1}}}],
                                 "textures": [{"source": 0, "sampler": 0}, {"source": 0, "sampler": 1}],
                                 "images": [{"uri": "checks.png"}],
                                 "samplers": [{"magFilter": 9728, "minFilter": 9986}, {"magFilter": 9729}],
                                 "nodes": [{"mesh": 0}, {"mesh": 1}])")),
              scene, {});
  ASSERT_EQ(scene.textures.size(), 2u);
  EXPECT_EQ(scene.textures[size_t(scene.materials[0].base_color.texture)].interpolation, texture_interpolation::closest);
  EXPECT_EQ(scene.textures[size_t(scene.materials[1].base_color.texture)].interpolation, texture_interpolation::linear);
}

// A camera's znear was ignored: camera rays started at the camera and saw a quad 2 units away through a
// clip start of 2.5. Now they start on the near plane, znear along the view direction, at every pixel.
TEST_F(GltfLoaderTest, CameraRaysStartAtZnear) {
  quad_buffer buffer;
  const std::string path = write("znear.gltf", quad_gltf(buffer, 4, strip_mesh, R"(
      "cameras": [{"type": "perspective", "perspective": {"yfov": 0.3, "znear": 2.5, "aspectRatio": 1}}],
      "nodes": [{"mesh": 0, "translation": [0, 0, 1]}, {"mesh": 0}, {"camera": 0, "translation": [0.5, 0.5, 3]}])"));
  scene_data scene = load_scene(path);
  auto rs = prepare_render_scene(scene, 16, 16);
  const camera_model& camera = rs->camera;
  for (glm::vec2 film : {glm::vec2(8, 8), glm::vec2(0.5f, 0.5f), glm::vec2(15.5f, 3.5f)}) {
    const ray_data ray = generate_camera_ray(camera, film, {0.5f, 0.5f});
    EXPECT_NEAR(glm::dot(ray.origin - camera.position, camera.forward), 2.5f, 1e-5f);
    const ray_hit hit = rs->embree->intersect(ray.origin, ray.direction, 0, std::numeric_limits<float>::infinity());
    ASSERT_GE(hit.object, 0);
    EXPECT_NEAR((ray.origin + hit.t * ray.direction).z, 0, 1e-4f) << "the quad at z = 1 is nearer than znear";
  }
}

// A camera's zfar was checked (above znear) but never applied: a quad 2 in front of a camera with zfar
// 1.5 was rendered. Now it is the far clip, as Blender's importer makes it the clip end: past it camera
// rays miss and show the sky, exactly; without zfar (perspective's is optional) nothing is clipped.
TEST_F(GltfLoaderTest, CameraZfarIsTheFarClip) {
  quad_buffer buffer;
  auto camera_file = [&](const std::string& name, const std::string& camera) {
    return write(name, quad_gltf(buffer, 4, strip_mesh, R"("cameras": [)" + camera + R"(],
        "nodes": [{"mesh": 0, "translation": [0, 0, 1]}, {"camera": 0, "translation": [0.5, 0.5, 3]}])"));
  };
  auto render = [&](const std::string& path) {
    scene_data scene = load_scene(path);
    auto rs = prepare_render_scene(scene, 8, 8);
    render_options options;
    options.spp = 2;
    options.quiet = true;
    render_stats stats;
    return std::pair<scene_data, film>(scene, render_image(*rs, options, stats));
  };
  const std::string perspective = R"({"type": "perspective", "perspective": {"yfov": 0.3, "znear": 0.1)";
  for (const std::string& camera : {perspective + R"(, "zfar": 1.5}})",
                                    std::string(R"({"type": "orthographic", "orthographic": {"xmag": 0.4, "ymag": 0.4, "znear": 0.1, "zfar": 1.5}})")}) {
    const auto [scene, clipped] = render(camera_file("near_far.gltf", camera));
    EXPECT_FLOAT_EQ(scene.camera->far_clip, 1.5f) << camera;
    EXPECT_FLOAT_EQ(scene.camera->near_clip, 0.1f) << camera;
    for (size_t i = 0; i < clipped.color.size(); ++i) {
      ASSERT_EQ(clipped.color[i], scene.environment.color) << camera << ": pixel " << i << " is not the sky";
      ASSERT_EQ(clipped.depth[i], background_depth) << camera;
    }
  }
  for (const std::string& camera : {perspective + R"(, "zfar": 2.5}})", perspective + "}}"}) {
    const auto [scene, seen] = render(camera_file("far.gltf", camera));
    EXPECT_NEAR(seen.depth[4 * 8 + 4], 2, 1e-4f) << camera << ": the quad is nearer than zfar";
    EXPECT_NE(seen.color[4 * 8 + 4], scene.environment.color) << camera;
  }
  const auto [unclipped, ignored] = render(camera_file("no_zfar.gltf", perspective + "}}"));
  EXPECT_EQ(unclipped.camera->far_clip, 0) << "no zfar: no far clip";

  // znear is a near_clip: past camera.near_clip's largest, 1e9, it is refused as the scene file refuses
  // it (a znear of 1e12 was taken); a zfar that is not above znear as a float is refused too.
  std::string message = import_error(camera_file("far_znear.gltf", R"({"type": "perspective", "perspective": {"yfov": 0.3, "znear": 1e12}})"));
  EXPECT_NE(message.find("cameras[0].perspective.znear: value 1e+12 is above 1e+09, the farthest near clip Relief takes"),
            std::string::npos) << message;
  message = import_error(camera_file("far_znear_ortho.gltf",
                                     R"({"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 1, "znear": 2e9, "zfar": 3e9}})"));
  EXPECT_NE(message.find("cameras[0].orthographic.znear: value 2e+09 is above 1e+09"), std::string::npos) << message;
  message = import_error(camera_file("close_zfar.gltf", perspective + R"(, "zfar": 0.100000001}})"));
  EXPECT_NE(message.find("cameras[0].perspective.zfar: value 0.1 is not above znear (0.1) as a 32-bit float"), std::string::npos)
      << message;
}

// A tiny aspectRatio with --width 100 gave a 100x32768 film without a word, and the warning said at
// import ("the film is 1x32768") was wrong once --width or --height was given. Now the warning is said
// where the size is final, naming the camera's key, what was asked and the size used.
TEST_F(GltfLoaderTest, FilmSizeClampsAreWarnedOfWithTheFinalSize) {
  quad_buffer buffer;
  const std::string path = write("thin_camera.gltf", quad_gltf(buffer, 4, strip_mesh, R"(
      "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1, "aspectRatio": 1e-5}}],
      "nodes": [{"mesh": 0}, {"camera": 0, "translation": [0, 0, 3]}])"));
  const scene_data scene = load_scene(path);
  EXPECT_EQ(scene.film.width, 1);
  EXPECT_EQ(scene.film.height, 32768);
  EXPECT_TRUE(recorded_warnings().empty()) << "said at import: " << recorded_warnings()[0];

  film_size size = requested_film_size(scene, 100, 0);
  EXPECT_EQ(size.width, 100);
  EXPECT_EQ(size.height, 32768);
  EXPECT_TRUE(size.clamped);
  EXPECT_TRUE(any_warning_contains("thin_camera.gltf: cameras[0].perspective.aspectRatio 1e-05 with --width 100 asks for a height "
                                   "of 1e+07 pixels, outside [1, 32768]; the film is 100x32768, not the camera's shape"))
      << (recorded_warnings().empty() ? "no warning" : recorded_warnings()[0]);
  clear_recorded_warnings();
  size = requested_film_size(scene, 0, 0);  // neither asked for: the shaped film, and why it is not the shape
  EXPECT_EQ(size.width, 1);
  EXPECT_EQ(size.height, 32768);
  EXPECT_TRUE(any_warning_contains("thin_camera.gltf: cameras[0].perspective.aspectRatio 1e-05 cannot be met within 32768 "
                                   "pixels a side; the film is 1x32768"))
      << (recorded_warnings().empty() ? "no warning" : recorded_warnings()[0]);
  clear_recorded_warnings();
  size = requested_film_size(scene, 100, 100);  // both asked for: no shape to keep, nothing to say
  EXPECT_FALSE(size.clamped);
  EXPECT_TRUE(recorded_warnings().empty()) << recorded_warnings()[0];
  size = requested_film_size(scene, 0, 1);  // a width of 1e-5 pixels: held at 1
  EXPECT_EQ(size.width, 1);
  EXPECT_TRUE(any_warning_contains("with --height 1 asks for a width of 1e-05 pixels, outside [1, 32768]; the film is 1x1"))
      << (recorded_warnings().empty() ? "no warning" : recorded_warnings()[0]);
  clear_recorded_warnings();
  scene_data wide = scene;  // an over-size request of an ordinary shape: clamped, and said
  wide.camera->aspect_ratio = 2;
  wide.camera->aspect_ratio_source = "cameras[0].orthographic xmag / ymag";
  size = requested_film_size(wide, 0, 20000);
  EXPECT_EQ(size.width, 32768);
  EXPECT_TRUE(any_warning_contains("cameras[0].orthographic xmag / ymag 2 with --height 20000 asks for a width of 40000 pixels"))
      << (recorded_warnings().empty() ? "no warning" : recorded_warnings()[0]);
}

// With --width or --height alone, the other side came from the default film (640 x 480), not from the
// camera's aspectRatio: --width 960 of a 16:9 camera gave 960 x 480.
TEST_F(GltfLoaderTest, OneFilmSideKeepsTheCamerasAspectRatio) {
  quad_buffer buffer;
  scene_data scene;
  import_gltf(write("wide_camera.gltf", quad_gltf(buffer, 4, strip_mesh, R"(
      "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1, "aspectRatio": 1.7777778}}],
      "nodes": [{"mesh": 0}, {"camera": 0, "translation": [0, 0, 3]}])")),
              scene, {});
  auto expect_size = [&](int width, int height, int expected_width, int expected_height) {
    const film_size size = requested_film_size(scene, width, height);
    EXPECT_EQ(size.width, expected_width) << width << " x " << height;
    EXPECT_EQ(size.height, expected_height) << width << " x " << height;
  };
  expect_size(0, 0, 853, 480);
  expect_size(960, 0, 960, 540);
  expect_size(0, 1080, 1920, 1080);
  expect_size(100, 100, 100, 100);  // both given: as given
  expect_size(32768, 0, 32768, 18432);
  expect_size(0, 32768, 32768, 32768);  // the other side within 2^15
  scene_data json_like = scene;  // a camera without a shape (a scene file's) leaves the film's other side
  json_like.camera->aspect_ratio = 0;
  const film_size size = requested_film_size(json_like, 960, 0);
  EXPECT_EQ(size.width, 960);
  EXPECT_EQ(size.height, 480);
}

// A buffer for the quad with a second UV set: positions at 0, TEXCOORD_0 at 48, indices at 80,
// TEXCOORD_1 at 88 (each UV of set 1 is set 0's plus (0.5, 0)).
std::string two_uv_sets_gltf(const std::string& materials, const std::string& attributes) {
  quad_buffer buffer;
  std::vector<unsigned char> bytes = buffer.bytes();
  std::vector<float> second = buffer.uvs;
  for (size_t i = 0; i < second.size(); i += 2) second[i] += 0.5f;
  append(bytes, second);
  return R"({ "asset": {"version": "2.0"},
  "buffers": [{"byteLength": )" + std::to_string(bytes.size()) + R"(, "uri": "data:application/octet-stream;base64,)" +
         base64(bytes) + R"("}],
  "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 32},
                  {"buffer": 0, "byteOffset": 80, "byteLength": 8}, {"buffer": 0, "byteOffset": 88, "byteLength": 32}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3"},
                {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
                {"bufferView": 2, "componentType": 5123, "count": 4, "type": "SCALAR"},
                {"bufferView": 3, "componentType": 5126, "count": 4, "type": "VEC2"}],
  "meshes": [{"primitives": [{"attributes": )" + attributes + R"(, "indices": 2, "mode": 5, "material": 0}]}],
  "materials": [)" + materials + R"(],
  "textures": [{"source": 0}], "images": [{"uri": "logo.png"}], "nodes": [{"mesh": 0}] })";
}

// texCoord was read as "0 or not": a material whose textures all map TEXCOORD_1 read TEXCOORD_0, with
// a warning that named no material. Relief meshes carry one UV set: now the one the material's
// textures read; where they disagree, the base colour's, and a warning names the file, the material
// and each texture's set.
TEST_F(GltfLoaderTest, TexturesOnTexcoord1ReadTexcoord1) {
  fs::copy_file(assets + "BoxTextured/CesiumLogoFlat.png", dir_ / "logo.png");
  const std::string both = R"({"POSITION": 0, "TEXCOORD_0": 1, "TEXCOORD_1": 3})";
  auto first_u = [](const scene_data& scene) { return scene.meshes.at(0).uvs.at(1).x; };  // vertex 1: u 1, or 1.5 in set 1
  scene_data second;
  import_gltf(write("set1.gltf", two_uv_sets_gltf(R"({"name": "lightmapped", "pbrMetallicRoughness": {"baseColorTexture":
                {"index": 0, "texCoord": 1}}, "normalTexture": {"index": 0, "texCoord": 1},
                "emissiveTexture": {"index": 0, "extensions": {"KHR_texture_transform": {"texCoord": 1}}}})", both)),
              second, {});
  EXPECT_FLOAT_EQ(first_u(second), 1.5f);
  EXPECT_TRUE(recorded_warnings().empty()) << recorded_warnings()[0];
  scene_data first;  // texCoord 0 (or none) reads TEXCOORD_0, as before
  import_gltf(write("set0.gltf", two_uv_sets_gltf(R"({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}})", both)),
              first, {});
  EXPECT_FLOAT_EQ(first_u(first), 1.0f);
  scene_data untextured;
  import_gltf(write("plain.gltf", two_uv_sets_gltf("{}", both)), untextured, {});
  EXPECT_FLOAT_EQ(first_u(untextured), 1.0f);
  EXPECT_TRUE(recorded_warnings().empty());
  scene_data mixed;
  import_gltf(write("mixed.gltf", two_uv_sets_gltf(R"({"name": "mixed", "pbrMetallicRoughness": {"baseColorTexture":
                {"index": 0, "texCoord": 1}}, "normalTexture": {"index": 0}})", both)),
              mixed, {});
  EXPECT_FLOAT_EQ(first_u(mixed), 1.5f);  // the base colour's set
  EXPECT_TRUE(any_warning_contains("mixed.gltf: materials[0] (\"mixed\"): its textures read different UV sets "
                                   "(pbrMetallicRoughness.baseColorTexture TEXCOORD_1, normalTexture TEXCOORD_0); "
                                   "Relief meshes carry one, so all read TEXCOORD_1"))
      << (recorded_warnings().empty() ? "" : recorded_warnings()[0]);
  clear_recorded_warnings();
  scene_data missing;  // set 1 on a primitive without it: no UVs, and the warning names the set
  import_gltf(write("missing.gltf", two_uv_sets_gltf(R"({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "texCoord": 1}}})",
                                                    R"({"POSITION": 0, "TEXCOORD_0": 1})")),
              missing, {});
  EXPECT_TRUE(missing.meshes.at(0).uvs.empty());
  EXPECT_TRUE(any_warning_contains("missing.gltf: meshes[0].primitives[0] has no TEXCOORD_1, but its material materials[0] has "
                                   "textures (materials[0].pbrMetallicRoughness.baseColorTexture)"));
}

// "texCoord": 1.0 was refused ("not a non-negative integer") where a scene file takes 64.0 as 64; and
// tinygltf alone would read it as absent, set 0. Now a whole float is the integer, in a core textureInfo
// and in KHR_texture_transform; 1.5 and negative numbers are still refused, naming the key.
TEST_F(GltfLoaderTest, WholeFloatTexCoordIsAnInteger) {
  fs::copy_file(assets + "BoxTextured/CesiumLogoFlat.png", dir_ / "logo.png");
  const std::string both = R"({"POSITION": 0, "TEXCOORD_0": 1, "TEXCOORD_1": 3})";
  for (const char* material : {R"({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "texCoord": 1.0}}})",
                               R"({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "texCoord": 1e0}}, "normalTexture": {"index": 0, "texCoord": 1}})",
                               R"({"emissiveTexture": {"index": 0, "extensions": {"KHR_texture_transform": {"texCoord": 1.0}}}})"}) {
    scene_data scene;
    import_gltf(write("whole.gltf", two_uv_sets_gltf(material, both)), scene, {});
    EXPECT_FLOAT_EQ(scene.meshes.at(0).uvs.at(1).x, 1.5f) << material << ": TEXCOORD_1 is read";
    EXPECT_TRUE(recorded_warnings().empty()) << recorded_warnings()[0];
  }
  scene_data zero;
  import_gltf(write("zero.gltf", two_uv_sets_gltf(R"({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "texCoord": 0.0}}})", both)),
              zero, {});
  EXPECT_FLOAT_EQ(zero.meshes.at(0).uvs.at(1).x, 1.0f);
  struct bad_set {
    const char* material;
    const char* message;
  };
  for (const bad_set& bad :
       {bad_set{R"({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "texCoord": 1.5}}})",
                "materials[0].pbrMetallicRoughness.baseColorTexture.texCoord: value 1.5 is not a non-negative integer"},
        bad_set{R"({"normalTexture": {"index": 0, "texCoord": -1.0}})", "materials[0].normalTexture.texCoord: value -1.0 is not a non-negative integer"},
        bad_set{R"({"normalTexture": {"index": 0, "texCoord": -1}})", "materials[0].normalTexture.texCoord: value -1 is not a non-negative integer"},
        bad_set{R"({"emissiveTexture": {"index": 0, "extensions": {"KHR_texture_transform": {"texCoord": 0.5}}}})",
                "materials[0].emissiveTexture.extensions.KHR_texture_transform.texCoord: value 0.5 is not a non-negative integer"}}) {
    const std::string message = import_error(write("bad_set.gltf", two_uv_sets_gltf(bad.material, both)));
    EXPECT_NE(message.find(bad.message), std::string::npos) << message;
  }
}

// Relief's camera is perspective only (its dicing and ray cones assume one): an orthographic camera is
// skipped with a warning that says what is used instead, and a perspective camera after it is used.
// Orthographic cameras were skipped for a later perspective one (Relief's camera was perspective only).
// Now they are imported: ymag (a half extent) gives ortho_height 2 ymag, znear the near clip, and
// xmag / ymag the shape of a default film, as a perspective camera's aspectRatio does.
TEST_F(GltfLoaderTest, OrthographicCamerasAreImported) {
  quad_buffer buffer;
  const std::string cameras = R"("cameras": [{"type": "orthographic", "orthographic": {"xmag": 2, "ymag": 1, "znear": 0.5, "zfar": 10}},
                                            {"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}],)";
  const std::string path = write("ortho_then_perspective.gltf",
                                 quad_gltf(buffer, 4, strip_mesh,
                                           cameras + R"("nodes": [{"mesh": 0}, {"camera": 0, "translation": [0.5, 0.5, 3]},
                                                                  {"camera": 1, "translation": [0, 0, 7]}])"));
  scene_data scene;
  import_gltf(path, scene, {});
  ASSERT_TRUE(scene.camera.has_value());
  expect_near(scene.camera->from, {0.5f, 0.5f, 3});
  EXPECT_EQ(scene.camera->projection, camera_projection::orthographic);
  EXPECT_FLOAT_EQ(scene.camera->ortho_height, 2);
  EXPECT_FLOAT_EQ(scene.camera->near_clip, 0.5f);
  EXPECT_FLOAT_EQ(scene.camera->aspect_ratio, 2);
  EXPECT_EQ(scene.film.width, 960);
  EXPECT_EQ(scene.film.height, 480);
  EXPECT_FALSE(any_warning_contains("orthographic"));
  const film_size size = requested_film_size(scene, 0, 100);
  EXPECT_EQ(size.width, 200);

  // Its rays: parallel, along the camera's -Z, from the near plane, spanning 2 xmag by 2 ymag.
  scene_data loaded = load_scene(path);
  auto rs = prepare_render_scene(loaded, 32, 16);
  const camera_model& camera = rs->camera;
  const ray_data corner = generate_camera_ray(camera, {0, 0}, {0.5f, 0.5f}), centre = generate_camera_ray(camera, {16, 8}, {0.5f, 0.5f});
  expect_near(corner.direction, {0, 0, -1});
  expect_near(centre.direction, {0, 0, -1});
  expect_near(corner.origin, {-1.5f, 1.5f, 2.5f});
  expect_near(centre.origin, {0.5f, 0.5f, 2.5f});
  const ray_hit hit = rs->embree->intersect(centre.origin, centre.direction, 0, std::numeric_limits<float>::infinity());
  ASSERT_GE(hit.object, 0);
  EXPECT_NEAR(hit.t, 2.5f, 1e-5f);

  // The spec's rules: xmag and ymag not 0, znear not negative, zfar above znear, all four given.
  auto with_orthographic = [&](const std::string& name, const std::string& orthographic) {
    return write(name, quad_gltf(buffer, 4, strip_mesh, R"("cameras": [{"type": "orthographic", "orthographic": )" + orthographic +
                                                            R"(}], "nodes": [{"mesh": 0}, {"camera": 0}])"));
  };
  struct bad_camera {
    const char* orthographic;
    const char* message;
  };
  for (const bad_camera& bad :
       {bad_camera{R"({"ymag": 1, "znear": 0.1, "zfar": 10})", "cameras[0].orthographic: missing 'xmag', which an orthographic camera requires"},
        bad_camera{R"({"xmag": 1, "ymag": 1, "znear": 0.1})", "cameras[0].orthographic: missing 'zfar', which an orthographic camera requires"},
        bad_camera{R"({"xmag": 0, "ymag": 1, "znear": 0.1, "zfar": 10})",
                   "cameras[0].orthographic.xmag: value 0 is not a finite number other than 0, as glTF requires"},
        bad_camera{R"({"xmag": 1, "ymag": "tall", "znear": 0.1, "zfar": 10})",
                   "cameras[0].orthographic.ymag: value \"tall\" is not a finite number other than 0"},
        bad_camera{R"({"xmag": 1, "ymag": 1, "znear": -1, "zfar": 10})", "cameras[0].orthographic.znear: value -1 is not 0 or above"},
        bad_camera{R"({"xmag": 1, "ymag": 1e-12, "znear": 0, "zfar": 10})", "cameras[0].orthographic.ymag: value 1e-12 is too small"},
        bad_camera{R"({"xmag": 1, "ymag": 1, "znear": 2, "zfar": 1})", "cameras[0].orthographic.zfar: value 1 is not above znear (2)"}}) {
    const std::string message = import_error(with_orthographic("bad_ortho.gltf", bad.orthographic));
    EXPECT_NE(message.find(bad.message), std::string::npos) << message;
  }
  // A negative magnification (which the spec advises against) is taken by its size, and said.
  scene_data negative;
  import_gltf(with_orthographic("negative.gltf", R"({"xmag": -1, "ymag": -0.5, "znear": 0, "zfar": 10})"), negative, {});
  ASSERT_TRUE(negative.camera.has_value());
  EXPECT_FLOAT_EQ(negative.camera->ortho_height, 1);
  EXPECT_FLOAT_EQ(negative.camera->aspect_ratio, 2);
  EXPECT_TRUE(any_warning_contains("negative.gltf: cameras[0].orthographic: a negative xmag or ymag is taken by its size"));
}

}  // namespace
