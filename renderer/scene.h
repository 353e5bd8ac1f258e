// The scene as authored: camera, film, render settings, textures, materials, cage meshes, objects,
// lights and environment, exactly as the scene file (or an OBJ / glTF) says. Plain structs with
// defaults. Everything derived from it (tessellations, the Embree scene, light tables) lives elsewhere
// and never overwrites it, so the render, `relief info` and the tests all start from the same data.
#pragma once

#include "enum_names.h"
#include "material.h"
#include "sampler.h"
#include "texture.h"

#include <glm/glm.hpp>

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace relief {

using glm::mat4;
using glm::vec2;
using glm::vec3;
using glm::vec4;

// ---- enums with their name tables (the parser, the CLI and --help all use these) ----

enum class subdivision_backend { osd, embree };
enum class subdivision_scheme { catmull_clark, loop, bilinear, none };
enum class subdivision_method { osd, lecture };
enum class boundary_interpolation { none, edge_only, edge_and_corner };
enum class crease_method { uniform, chaikin };
enum class triangle_subdivision { catmark, smooth };
enum class uv_interpolation { none, corners_only, corners_plus1, corners_plus2, boundaries, all };
enum class light_type { point, spot, directional, rect, sphere };
enum class pixel_filter { box };
enum class camera_projection { perspective, orthographic };

template <> struct enum_table<sample_pattern> {
  static constexpr enum_name<sample_pattern> entries[] = {{sample_pattern::sobol, "sobol"},
                                                          {sample_pattern::independent, "independent"}};
};
template <> struct enum_table<subdivision_backend> {
  static constexpr enum_name<subdivision_backend> entries[] = {
      {subdivision_backend::osd, "osd"}, {subdivision_backend::embree, "embree"}};
};
template <> struct enum_table<detail_mode> {
  static constexpr enum_name<detail_mode> entries[] = {{detail_mode::scene, "scene"},
                                                       {detail_mode::none, "none"},
                                                       {detail_mode::bump, "bump"},
                                                       {detail_mode::normal, "normal"},
                                                       {detail_mode::displacement, "displacement"}};
};
template <> struct enum_table<material_type> {
  static constexpr enum_name<material_type> entries[] = {{material_type::pbr, "pbr"},
                                                         {material_type::diffuse, "diffuse"}};
};
template <> struct enum_table<subdivision_scheme> {
  static constexpr enum_name<subdivision_scheme> entries[] = {
      {subdivision_scheme::catmull_clark, "catmull-clark"},
      {subdivision_scheme::loop, "loop"},
      {subdivision_scheme::bilinear, "bilinear"},
      {subdivision_scheme::none, "none"}};
};
template <> struct enum_table<subdivision_method> {
  static constexpr enum_name<subdivision_method> entries[] = {{subdivision_method::osd, "osd"},
                                                              {subdivision_method::lecture, "lecture"}};
};
template <> struct enum_table<boundary_interpolation> {
  static constexpr enum_name<boundary_interpolation> entries[] = {
      {boundary_interpolation::none, "none"},
      {boundary_interpolation::edge_only, "edge-only"},
      {boundary_interpolation::edge_and_corner, "edge-and-corner"}};
};
template <> struct enum_table<crease_method> {
  static constexpr enum_name<crease_method> entries[] = {{crease_method::uniform, "uniform"},
                                                         {crease_method::chaikin, "chaikin"}};
};
template <> struct enum_table<triangle_subdivision> {
  static constexpr enum_name<triangle_subdivision> entries[] = {
      {triangle_subdivision::catmark, "catmark"}, {triangle_subdivision::smooth, "smooth"}};
};
template <> struct enum_table<uv_interpolation> {
  static constexpr enum_name<uv_interpolation> entries[] = {
      {uv_interpolation::none, "none"},
      {uv_interpolation::corners_only, "corners-only"},
      {uv_interpolation::corners_plus1, "corners-plus1"},
      {uv_interpolation::corners_plus2, "corners-plus2"},
      {uv_interpolation::boundaries, "boundaries"},
      {uv_interpolation::all, "all"}};
};
template <> struct enum_table<normal_map_convention> {
  static constexpr enum_name<normal_map_convention> entries[] = {
      {normal_map_convention::opengl, "opengl"}, {normal_map_convention::directx, "directx"}};
};
template <> struct enum_table<alpha_mode> {
  static constexpr enum_name<alpha_mode> entries[] = {
      {alpha_mode::opaque, "opaque"}, {alpha_mode::mask, "mask"}, {alpha_mode::blend, "blend"}};
};
template <> struct enum_table<vector_space> {
  static constexpr enum_name<vector_space> entries[] = {{vector_space::tangent, "tangent"},
                                                        {vector_space::object, "object"}};
};
template <> struct enum_table<light_type> {
  static constexpr enum_name<light_type> entries[] = {{light_type::point, "point"},
                                                      {light_type::spot, "spot"},
                                                      {light_type::directional, "directional"},
                                                      {light_type::rect, "rect"},
                                                      {light_type::sphere, "sphere"}};
};
template <> struct enum_table<camera_projection> {
  static constexpr enum_name<camera_projection> entries[] = {{camera_projection::perspective, "perspective"},
                                                             {camera_projection::orthographic, "orthographic"}};
};
template <> struct enum_table<pixel_filter> {
  static constexpr enum_name<pixel_filter> entries[] = {{pixel_filter::box, "box"}};
};
template <> struct enum_table<texture_colorspace> {
  static constexpr enum_name<texture_colorspace> entries[] = {
      {texture_colorspace::linear, "linear"}, {texture_colorspace::srgb, "srgb"}};
};
template <> struct enum_table<texture_wrap> {
  static constexpr enum_name<texture_wrap> entries[] = {{texture_wrap::repeat, "repeat"},
                                                        {texture_wrap::clamp, "clamp"},
                                                        {texture_wrap::mirror, "mirror"}};
};
template <> struct enum_table<texture_interpolation> {
  static constexpr enum_name<texture_interpolation> entries[] = {{texture_interpolation::linear, "linear"},
                                                                 {texture_interpolation::closest, "closest"}};
};

// ---- camera, film, render settings ----

struct camera_data {
  vec3 from = {0, 1.5f, 4};
  vec3 to = {0, 0.5f, 0};
  vec3 up = {0, 1, 0};
  float yfov = 35;           // degrees, full vertical field of view (perspective)
  float aperture = 0;        // lens diameter; 0 = pinhole (perspective)
  float focus_distance = 0;  // 0 = distance from `from` to `to`
  // Extension: camera rays see nothing nearer than this, measured along the view direction (glTF's
  // znear, Blender's clip start); 0 sees everything.
  float near_clip = 0;
  // The width / height the camera was made for (glTF's aspectRatio, or an orthographic camera's
  // xmag / ymag), which shapes a film given only its width or only its height; 0: none. The film's
  // own size decides the render.
  float aspect_ratio = 0;
  // Orthographic: parallel rays along the view, as Blender's, pbrt's and Mitsuba's orthographic
  // cameras; it uses ortho_height, not yfov, aperture or focus_distance. (Last: tests list the fields
  // above in order.)
  camera_projection projection = camera_projection::perspective;
  float ortho_height = 2;  // the film's full vertical extent in world units (orthographic)
  // Extension: camera rays see nothing farther than this along the view direction, a plane (glTF's
  // zfar, Blender's clip end): what lies past it is a miss, the background. 0: no far clip.
  float far_clip = 0;
  std::string aspect_ratio_source = {};  // where aspect_ratio came from, for messages: "cameras[0].perspective.aspectRatio"
};

// The farthest near clip a camera takes (camera.near_clip, a glTF camera's znear).
constexpr float max_near_clip = 1e9f;

struct film_settings {
  int width = 640;
  int height = 480;
  pixel_filter filter = pixel_filter::box;
};

// The largest film side: a scene file's film, --width and --height, and a side a camera's shape gives.
constexpr int max_film_side = 1 << 15;

struct render_settings {
  int spp = 64;
  int max_bounces = 8;  // indirect bounces, as Cycles counts them: 0 = direct lighting only
  uint32_t seed = 1;
  sample_pattern sampler = sample_pattern::sobol;  // extension: how a pixel's samples are spread (sampler.h)
  subdivision_backend subdivision = subdivision_backend::osd;
  float dicing_rate = 1;  // target tessellated edge length in pixels
  // Extension: the most triangles adaptive tessellation may make in all; past it the dicing rate of
  // the adaptive objects is coarsened (with a warning) instead of exhausting memory.
  uint64_t max_triangles = 40'000'000;
  detail_mode detail = detail_mode::scene;
  bool texture_filter = true;  // extension: false makes every lookup bilinear at full resolution
  // Shading-normal safety, each on by default with a switch for A/B renders (extensions):
  bool bump_shadowing = true;     // Conty Estevez 2019 shadowing on bumped / normal-mapped surfaces
  bool terminator_offset = true;  // Hanika 2021 shadow-ray origins on smooth-shaded triangles
};

// ---- textures and materials ----

// A texture as named in the scene; `image` is loaded with the scene so that a missing file is
// reported by the loader, not in the middle of a render.
struct texture_data {
  std::string name;
  std::string file;  // resolved path, or "<file>#image<i>" for an image embedded in a glTF
  texture_colorspace colorspace = texture_colorspace::srgb;
  texture_wrap wrap_u = texture_wrap::repeat;  // "wrap" in the scene file sets both
  texture_wrap wrap_v = texture_wrap::repeat;
  texture_interpolation interpolation = texture_interpolation::linear;
  uv_transform transform;
  int width = 0, height = 0;
  // Decoded linear RGBA. Kept for the environment map (importance sampling reads its texels);
  // released for other textures once their MIP map is made.
  std::shared_ptr<const texture_image> image;
  std::string mipmap_file;  // MIP-mapped linear copy for the TextureSystem; empty until made
  std::string mipmap_key;   // the copy's cache key when it comes from a file (a hash of the bytes)
  uint64_t negative_texels = 0;  // of the file, decoded or as its cached copy records
};

// ---- geometry ----

struct crease_data {
  int v0 = 0, v1 = 0;
  float sharpness = 0;
};
struct corner_data {
  int vertex = 0;
  float sharpness = 0;
};

// OpenSubdiv shape tags as read from an OBJ's `t` lines; unset options leave the scene's defaults.
struct subdivision_tags {
  std::vector<crease_data> creases;
  std::vector<corner_data> corners;
  std::vector<int> holes;
  std::optional<boundary_interpolation> boundary;
  std::optional<uv_interpolation> uv_interp;
  std::optional<crease_method> creasing;
  std::optional<triangle_subdivision> triangles;
};

// A polygon mesh with faces of any arity, as authored (a subdivision cage or a plain mesh).
// Attributes are face-varying: each has its own index array laid out like `face_vertices`.
struct polygon_mesh {
  std::string source;  // file it came from, for messages
  std::vector<vec3> positions;
  std::vector<int> face_sizes;
  std::vector<int> face_vertices;  // flattened, sum(face_sizes) entries
  std::vector<vec2> uvs;           // OpenGL convention: v = 0 at the bottom of the image
  std::vector<int> face_uvs;       // empty when there are no UVs
  std::vector<vec3> normals;
  std::vector<int> face_normals;   // empty when there are no normals
  std::vector<vec4> tangents;      // glTF TANGENT (xyz, w = handedness), indexed by face_normals
  std::vector<vec4> colors;        // glTF COLOR_0 (linear RGBA), indexed like positions; may be empty
  subdivision_tags tags;
  std::vector<int> removed_faces;  // the file's faces that repair_polygon_faces removed, ascending
};

struct subdivision_settings {
  subdivision_scheme scheme = subdivision_scheme::none;
  // osd: OpenSubdiv's limit surface; lecture: the lecture's factored Catmull-Clark, `level` uniform
  // steps of control-point refinement (no limit, no creases), for experiments.
  subdivision_method method = subdivision_method::osd;
  bool adaptive = true;
  int level = 3;
  int max_level = 8;
  boundary_interpolation boundary = boundary_interpolation::edge_and_corner;
  crease_method creasing = crease_method::uniform;
  triangle_subdivision triangles = triangle_subdivision::catmark;
  uv_interpolation uv_interp = uv_interpolation::corners_plus1;
  std::vector<crease_data> creases;  // tags from the mesh file plus the scene's own
  std::vector<corner_data> corners;
  std::vector<int> holes;
};

// ---- smooth shapes besides cages: parametric surfaces, Bezier patches, B-spline curves ----

enum class shape_type { mesh, sphere, torus, cylinder, bezier_patches, bspline_curves };
template <> struct enum_table<shape_type> {
  static constexpr enum_name<shape_type> entries[] = {
      {shape_type::mesh, "mesh"},         {shape_type::sphere, "sphere"},
      {shape_type::torus, "torus"},       {shape_type::cylinder, "cylinder"},
      {shape_type::bezier_patches, "bezier_patches"}, {shape_type::bspline_curves, "bspline_curves"}};
};

// The lecture's p(u, v) shapes, about the object's origin with +Y as their axis; u, v in [0, 1] are
// also their texture coordinates (u around the axis, v from -Y to +Y; around the tube for a torus).
struct parametric_shape {
  float radius = 1;          // sphere, cylinder; torus: from the axis to the tube's centre
  float minor_radius = 0.25f;  // torus: the tube's radius
  float height = 2;          // cylinder: open, from y = -height/2 to +height/2
};

// A bicubic Bezier patch: 4 rows of 4 control points, points[4 * row + column]; u runs along a row,
// v down the rows; the patch's UVs are (u, v).
struct bezier_patch {
  std::array<vec3, 16> points;
};

struct bezier_patch_set {
  std::string source;  // file or scene the patches came from, for messages
  std::vector<bezier_patch> patches;
};

// A uniform cubic B-spline curve: control points and a radius at each (Embree's round curves).
struct bspline_curve {
  std::vector<vec3> points;
  std::vector<float> radii;
};

struct object_data {
  std::string name;
  shape_type shape = shape_type::mesh;
  parametric_shape parametric;  // sphere, torus, cylinder
  int patches = -1;             // bezier_patches: index into scene_data::patch_sets
  std::vector<bspline_curve> curves;  // bspline_curves
  int mesh = -1;  // the cage (shape mesh only)
  int material = -1;  // -1: the default material
  mat4 world_from_object = mat4(1);
  subdivision_settings subdivision;
};

// ---- lights and environment ----

struct light_data {
  light_type type = light_type::point;
  vec3 position = {0, 0, 0};   // point, spot
  vec3 intensity = {0, 0, 0};  // point, spot: W/sr (on the spot's axis)
  vec3 direction = {0, -1, 0}; // directional, spot: direction the light travels
  float outer_angle = 45;      // spot: half-angle of the cone from its axis, degrees (glTF outerConeAngle)
  float inner_angle = 0;       // spot: half-angle of full intensity; glTF's smooth falloff in between
  vec3 irradiance = {0, 0, 0}; // directional, W/m^2
  float angle = 0;             // directional: apparent diameter in degrees
  vec3 center = {0, 0, 0};     // rect
  vec3 u = {0.5f, 0, 0};       // rect half-edge vectors; emits towards cross(u, v)
  vec3 v = {0, 0, 0.5f};
  vec3 radiance = {0, 0, 0};   // rect, sphere
  float radius = 0.5f;         // sphere, about `center`
};

struct environment_data {
  vec3 color = {0, 0, 0};
  int texture = -1;  // equirectangular map, +Y up
  float intensity = 1;
  float rotation = 0;  // degrees about +Y
};

struct scene_data {
  std::string path;  // the file the scene came from
  std::string file_bytes_hash;  // of a JSON scene file's bytes as read (a piped scene cannot be read again)
  std::optional<camera_data> camera;  // unset: a default camera frames the scene bounds
  film_settings film;
  render_settings render;
  std::vector<texture_data> textures;
  std::vector<material_data> materials;
  std::vector<polygon_mesh> meshes;
  std::vector<bezier_patch_set> patch_sets;
  std::vector<object_data> objects;
  std::vector<light_data> lights;
  environment_data environment;
  std::vector<std::string> other_inputs;  // files read besides meshes and textures: glTF buffers (.bin)
};

}  // namespace relief
