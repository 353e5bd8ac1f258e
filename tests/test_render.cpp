// Rendering with known answers: camera rays, a white furnace, a diffuse plane under a point light,
// and bit-identical images for any thread count.
#include "bench.h"
#include "camera.h"
#include "film.h"
#include "obj_loader.h"
#include "obj_writer.h"
#include "integrator.h"
#include "log.h"
#include "render_scene.h"
#include "scene_error.h"
#include "sampler.h"
#include "scene_loader.h"
#include "texture_loader.h"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

// Under AddressSanitizer (GCC's macro, or Clang's feature test).
#if defined(__SANITIZE_ADDRESS__)
#define RELIEF_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define RELIEF_ASAN 1
#endif
#endif
#ifndef RELIEF_ASAN
#define RELIEF_ASAN 0
#endif

using namespace relief;

namespace {

polygon_mesh unit_cube() {
  polygon_mesh m;
  m.positions = {{-0.5f, -0.5f, -0.5f}, {0.5f, -0.5f, -0.5f}, {0.5f, 0.5f, -0.5f}, {-0.5f, 0.5f, -0.5f},
                 {-0.5f, -0.5f, 0.5f},  {0.5f, -0.5f, 0.5f},  {0.5f, 0.5f, 0.5f},  {-0.5f, 0.5f, 0.5f}};
  m.face_sizes = {4, 4, 4, 4, 4, 4};
  m.face_vertices = {0, 3, 2, 1, 4, 5, 6, 7, 0, 1, 5, 4, 2, 3, 7, 6, 1, 2, 6, 5, 0, 4, 7, 3};
  return m;
}

polygon_mesh ground_quad(float size) {
  polygon_mesh m;
  m.positions = {{-size, 0, size}, {size, 0, size}, {size, 0, -size}, {-size, 0, -size}};
  m.face_sizes = {4};
  m.face_vertices = {0, 1, 2, 3};
  return m;
}

void expect_near(vec3 a, vec3 b, float tolerance = 1e-5f) {
  EXPECT_LE(glm::length(a - b), tolerance) << "(" << a.x << ", " << a.y << ", " << a.z << ") vs (" << b.x << ", " << b.y << ", " << b.z << ")";
}

material_data diffuse(vec3 color) {
  material_data m;
  m.type = material_type::diffuse;
  m.base_color = {color, -1};
  return m;
}

TEST(Camera, RaysThroughCentreAndCorners) {
  camera_data c;
  c.from = {0, 0, 5};
  c.to = {0, 0, 0};
  c.up = {0, 1, 0};
  c.yfov = 90;
  camera_model m = make_camera_model(c, 200, 100);
  ray_data centre = generate_camera_ray(m, {100, 50}, {0, 0});
  EXPECT_NEAR(centre.direction.z, -1, 1e-6);
  EXPECT_EQ(centre.origin, c.from);
  // Top-left corner: x = -tan(45) * aspect, y = +tan(45).
  ray_data corner = generate_camera_ray(m, {0, 0}, {0, 0});
  vec3 expected = glm::normalize(vec3(-2, 1, -1));
  EXPECT_NEAR(glm::dot(corner.direction, expected), 1, 1e-6);
  // A thin lens keeps rays focused on the focal plane.
  c.aperture = 0.5f;
  c.focus_distance = 5;
  camera_model lens = make_camera_model(c, 200, 100);
  for (glm::vec2 u : {glm::vec2(0.1f, 0.2f), glm::vec2(0.9f, 0.7f)}) {
    ray_data r = generate_camera_ray(lens, {30, 70}, u);
    ray_data pinhole = generate_camera_ray(m, {30, 70}, u);
    vec3 a = r.origin + r.direction * (5 / -r.direction.z);
    vec3 b = pinhole.origin + pinhole.direction * (5 / -pinhole.direction.z);
    EXPECT_NEAR(glm::length(a - b), 0, 1e-4);
  }
}

// The near clip is a plane: every camera ray, pinhole or through a thin lens, starts near_clip along
// the view direction, on the line it would have had. A scene file says it as camera.near_clip.
TEST(Camera, RaysStartOnTheNearClipPlane) {
  camera_data c = parse_scene_json(R"({ "relief": 1, "camera": { "from": [0, 0, 5], "to": [0, 0, 0], "yfov": 90,
                                         "near_clip": 1.5 } })", "near.json").camera.value();
  EXPECT_FLOAT_EQ(c.near_clip, 1.5f);
  for (float aperture : {0.0f, 0.5f}) {
    c.aperture = aperture;
    c.near_clip = 0;
    const camera_model unclipped = make_camera_model(c, 200, 100);
    c.near_clip = 1.5f;
    const camera_model clipped = make_camera_model(c, 200, 100);
    for (glm::vec2 film : {glm::vec2(100, 50), glm::vec2(0, 0), glm::vec2(170, 20)}) {
      const ray_data from = generate_camera_ray(unclipped, film, {0.3f, 0.6f}), r = generate_camera_ray(clipped, film, {0.3f, 0.6f});
      EXPECT_NEAR(5 - r.origin.z, 1.5f, 1e-5f) << "aperture " << aperture;
      EXPECT_NEAR(glm::dot(r.direction, from.direction), 1, 1e-6f);
      EXPECT_NEAR(glm::length(glm::cross(r.origin - from.origin, from.direction)), 0, 1e-5f);  // on the same line
    }
  }
  try {
    parse_scene_json(R"({ "relief": 1, "camera": { "near_clip": -1 } })", "negative_near.json");
    ADD_FAILURE() << "a negative near_clip was taken";
  } catch (const scene_error& e) {
    EXPECT_NE(std::string(e.what()).find("camera.near_clip"), std::string::npos) << e.what();
  }
}

// An orthographic camera's rays are parallel, along the view, and start on the plane through the
// camera's position (then the near clip), spread over ortho_height (and the film's aspect across it);
// the aperture is not used.
TEST(Camera, OrthographicRaysAreParallelAndSpanTheFilm) {
  camera_data c;
  c.from = {0, 0, 5};
  c.to = {0, 0, 0};
  c.projection = camera_projection::orthographic;
  c.ortho_height = 3;
  c.aperture = 0.5f;
  const camera_model m = make_camera_model(c, 200, 100);
  const ray_data centre = generate_camera_ray(m, {100, 50}, {0.3f, 0.7f});
  const ray_data top_left = generate_camera_ray(m, {0, 0}, {0.9f, 0.1f}), bottom_right = generate_camera_ray(m, {200, 100}, {0.5f, 0.5f});
  for (const ray_data& r : {centre, top_left, bottom_right}) EXPECT_EQ(r.direction, vec3(0, 0, -1));
  expect_near(centre.origin, {0, 0, 5});
  expect_near(top_left.origin, {-3, 1.5f, 5});  // half the height 1.5, half the width 2 x 1.5
  expect_near(bottom_right.origin, {3, -1.5f, 5});
  // One pixel is ortho_height / height wide at every distance.
  const ray_data next = generate_camera_ray(m, {101, 50}, {0, 0});
  EXPECT_NEAR(glm::length(next.origin - centre.origin), 3.0f / 100, 1e-6f);
  c.near_clip = 1.5f;
  const ray_data clipped = generate_camera_ray(make_camera_model(c, 200, 100), {0, 0}, {0, 0});
  expect_near(clipped.origin, {-3, 1.5f, 3.5f});
  // The projection the dicer uses agrees with the rays: a point on a ray lands where the ray left the film.
  const glm::vec2 film = film_position(m, camera_space(m, top_left.origin + 40.0f * top_left.direction));
  EXPECT_NEAR(film.x, 0, 1e-4f);
  EXPECT_NEAR(film.y, 0, 1e-4f);
  EXPECT_FLOAT_EQ(pixels_per_unit(m, 1), 100 / 3.0f);
  EXPECT_FLOAT_EQ(pixels_per_unit(m, 1000), 100 / 3.0f);
}

double mean_color(const film& f) {
  double sum = 0;
  for (const vec3& c : f.color) sum += c.x + c.y + c.z;
  return sum / (3.0 * f.color.size());
}

// A unit cube of `material` under a uniform white sky of 1, seen by `camera`.
scene_data cube_in_sky(const material_data& material, const camera_data& camera) {
  scene_data s;
  s.meshes.push_back(unit_cube());
  s.materials.push_back(material);
  object_data o;
  o.mesh = 0;
  o.material = 0;
  s.objects.push_back(o);
  s.environment.color = vec3(1);
  s.camera = camera;
  return s;
}

// The cube in the sky: a white furnace.
film render_furnace(const material_data& material, int size, int spp, int max_bounces, render_stats& stats) {
  scene_data s = cube_in_sky(material, camera_data{{1.5f, 1.2f, 2}, {0, 0, 0}, {0, 1, 0}, 40});
  auto rs = prepare_render_scene(s, size, size);
  render_options options;
  options.spp = spp;
  options.max_bounces = max_bounces;
  options.quiet = true;
  return render_image(*rs, options, stats);
}

TEST(Render, WhiteFurnace) {
  // A white Lambertian convex object under a uniform white sky is invisible: every pixel is 1.
  render_stats stats;
  film f = render_furnace(diffuse(vec3(1)), 48, 16, 8, stats);
  double worst = 0;
  for (const vec3& c : f.color) worst = std::max(worst, double(std::abs(c.x - 1)));
  EXPECT_NEAR(mean_color(f), 1, 0.01);
  EXPECT_LT(worst, 0.01);
  EXPECT_GT(stats.rays, stats.camera_rays);
}

TEST(Render, DiffusePlaneUnderPointLight) {
  // Radiance of a Lambertian plane of albedo rho lit by a point light of intensity I at height h,
  // seen at the foot of the light: L = rho / pi * I / h^2.
  const float rho = 0.5f, intensity = 20, h = 2;
  scene_data s;
  s.meshes.push_back(ground_quad(10));
  s.materials.push_back(diffuse(vec3(rho)));
  object_data o;
  o.mesh = 0;
  o.material = 0;
  s.objects.push_back(o);
  light_data light;
  light.type = light_type::point;
  light.position = {0, h, 0};
  light.intensity = vec3(intensity);
  s.lights.push_back(light);
  s.camera = camera_data{{0, 3, 0}, {0, 0, 0}, {0, 0, -1}, 2};  // a narrow view straight down
  auto rs = prepare_render_scene(s, 8, 8);
  render_options options;
  options.spp = 4;
  options.max_bounces = 0;
  options.quiet = true;
  render_stats stats;
  film f = render_image(*rs, options, stats);
  double expected = rho / M_PI * intensity / (h * h);
  EXPECT_NEAR(mean_color(f), expected, 0.002 * expected);
  EXPECT_NEAR(f.depth[4 * 8 + 4], 3, 1e-3);
  EXPECT_NEAR(f.normal[0].y, 1, 1e-5);
  EXPECT_NEAR(f.albedo[0].x, rho, 1e-6);
}

TEST(Render, NearClipHidesNearGeometryAndKeepsDepthFromTheCamera) {
  // A cover 1 above the floor, under a camera 3 above it: with the near clip past the cover the floor
  // is seen, and its depth (Z) is still measured from the camera, not from the clip plane.
  scene_data s;
  s.meshes.push_back(ground_quad(10));
  polygon_mesh cover = ground_quad(10);
  for (vec3& p : cover.positions) p.y = 2;
  s.meshes.push_back(cover);
  s.materials.push_back(diffuse(vec3(0.5f)));
  for (int mesh : {0, 1}) {
    object_data o;
    o.mesh = mesh;
    o.material = 0;
    s.objects.push_back(o);
  }
  s.camera = camera_data{{0, 3, 0}, {0, 0, 0}, {0, 0, -1}, 2};
  render_options options;
  options.spp = 4;
  options.max_bounces = 0;
  options.quiet = true;
  render_stats stats;
  for (float near_clip : {0.0f, 0.5f, 1.5f}) {
    s.camera->near_clip = near_clip;
    auto rs = prepare_render_scene(s, 8, 8);
    film f = render_image(*rs, options, stats);
    const float expected = near_clip > 1 ? 3 : 1;  // the floor, or the cover
    EXPECT_NEAR(f.depth[4 * 8 + 4], expected, 1e-3) << "near_clip " << near_clip;
  }
}

// camera.far_clip was not in the scene format, and a glTF camera's zfar was checked but never applied.
// Now camera rays see nothing past the far plane, as Cycles' clip end: a floor 5 below the camera,
// with far_clip 4, renders as the sky exactly (a miss: the background, no depth), pinhole, thin lens
// or orthographic; with far_clip 6 it is seen, lit by bounce rays that the far clip does not stop.
TEST(Render, FarClipShowsTheBackgroundPastThePlane) {
  scene_data s;
  s.meshes.push_back(ground_quad(10));
  s.materials.push_back(diffuse(vec3(0.5f)));
  object_data o;
  o.mesh = 0;
  o.material = 0;
  s.objects.push_back(o);
  const vec3 sky(0.25f, 0.5f, 0.75f);
  s.environment.color = sky;
  s.camera = camera_data{{0, 5, 0}, {0, 0, 0}, {0, 0, -1}, 30};
  s.camera->focus_distance = 5;
  render_options options;
  options.spp = 4;
  options.max_bounces = 2;
  options.quiet = true;
  render_stats stats;
  struct lens_case {
    camera_projection projection;
    float aperture;
  };
  for (const lens_case& lens : {lens_case{camera_projection::perspective, 0}, lens_case{camera_projection::perspective, 0.5f},
                                lens_case{camera_projection::orthographic, 0}}) {
    s.camera->projection = lens.projection;
    s.camera->aperture = lens.aperture;
    s.camera->near_clip = 1;  // rays start 1 along the view: the far plane is still 4 (or 6) from the camera
    const std::string name = std::string(enum_to_name(lens.projection)) + " aperture " + std::to_string(lens.aperture);
    s.camera->far_clip = 4;
    auto clipped = prepare_render_scene(s, 8, 8);
    film f = render_image(*clipped, options, stats);
    for (size_t i = 0; i < f.color.size(); ++i) {
      ASSERT_EQ(f.color[i], sky) << name << ", pixel " << i;
      ASSERT_EQ(f.depth[i], background_depth) << name << ", pixel " << i;
    }
    s.camera->far_clip = 6;
    auto seen = prepare_render_scene(s, 8, 8);
    f = render_image(*seen, options, stats);
    EXPECT_NEAR(f.depth[4 * 8 + 4], 5, 1e-3) << name;
    EXPECT_NE(f.color[4 * 8 + 4], sky) << name;
    EXPECT_GT(mean_color(f), 0.05) << name << ": the floor is lit by the sky through bounce rays";
  }
  // A far clip past everything renders what no far clip renders, bit for bit.
  s.camera = camera_data{{0, 5, 0}, {0, 0, 0}, {0, 0, -1}, 30};
  const film none = render_image(*prepare_render_scene(s, 8, 8), options, stats);
  s.camera->far_clip = 1e30f;
  const film far = render_image(*prepare_render_scene(s, 8, 8), options, stats);
  EXPECT_EQ(std::memcmp(none.color.data(), far.color.data(), none.color.size() * sizeof(vec3)), 0);
  EXPECT_EQ(std::memcmp(none.depth.data(), far.depth.data(), none.depth.size() * sizeof(float)), 0);
}

// A scene file's camera.far_clip: a finite number above near_clip (absent: no far clip); anything else
// fails naming the key.
TEST(Camera, FarClipIsReadAndChecked) {
  const camera_data c = parse_scene_json(R"({ "relief": 1, "camera": { "near_clip": 0.5, "far_clip": 6 } })", "far.json").camera.value();
  EXPECT_FLOAT_EQ(c.far_clip, 6);
  EXPECT_FLOAT_EQ(make_camera_model(c, 4, 4).far_clip, 6);
  EXPECT_EQ(parse_scene_json(R"({ "relief": 1, "camera": { } })", "none.json").camera->far_clip, 0) << "absent: no far clip";
  struct bad_far {
    const char* camera;
    const char* message;
  };
  for (const bad_far& bad : {bad_far{R"("far_clip": "far")", "camera.far_clip: expected a number"},
                             bad_far{R"("far_clip": 0)", "camera.far_clip: value 0 is not above near_clip (0)"},
                             bad_far{R"("far_clip": -3)", "camera.far_clip: value -3 is not above near_clip (0)"},
                             bad_far{R"("near_clip": 2, "far_clip": 2)", "camera.far_clip: value 2 is not above near_clip (2)"},
                             bad_far{R"("near_clip": 2, "far_clip": 1)", "camera.far_clip: value 1 is not above near_clip (2)"},
                             bad_far{R"("far_clip": 1e39)", "camera.far_clip: value 1e+39 does not fit a 32-bit float"}}) {
    try {
      parse_scene_json(std::string(R"({ "relief": 1, "camera": { )") + bad.camera + " } }", "bad_far.json");
      ADD_FAILURE() << bad.camera << " was taken";
    } catch (const scene_error& e) {
      EXPECT_NE(std::string(e.what()).find(bad.message), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad_far.json"), std::string::npos) << e.what();
    }
  }
}

// An orthographic camera sees a plane facing it at one size from any distance: a square of side 1
// under ortho_height 4 on a 64 x 64 film covers 16 x 16 pixels, from 2 or from 200 above it, its depth
// is the camera's height all over, and its texture is filtered over a pixel's width (the camera's ray
// cone does not spread), so a checkerboard of 2-pixel squares is as sharp from 100 times farther
// (a perspective camera's cone, as wide as the square there, blurred it to grey).
TEST(Render, OrthographicCameraSeesAPlaneAtOneSizeFromAnyDistance) {
  auto checker = std::make_shared<texture_image>();
  checker->width = checker->height = 8;
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) checker->texels.push_back(glm::vec4(glm::vec3((x + y) % 2 ? 1.0f : 0.0f), 1));
  const int size = 64;
  auto render = [&](float height, bool textured, float near_clip = 0) {
    scene_data s;
    polygon_mesh square = ground_quad(0.5f);
    square.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    square.face_uvs = {0, 1, 2, 3};
    s.meshes.push_back(square);
    texture_data t;
    t.image = checker;
    t.colorspace = texture_colorspace::linear;
    t.interpolation = texture_interpolation::closest;  // texels of 2 whole pixels: each pixel 0 or 1 where the MIP level is 0
    s.textures.push_back(t);
    material_data m = diffuse(vec3(1));
    if (textured) m.base_color.texture = 0;
    s.materials.push_back(m);
    object_data o;
    o.mesh = 0;
    o.material = 0;
    o.world_from_object = glm::translate(mat4(1), vec3(0.25f, 0, 0.25f));  // off the axis: pixel edges at 28 and 44
    s.objects.push_back(o);
    camera_data c;
    c.from = {0, height, 0};
    c.to = {0, 0, 0};
    c.up = {0, 0, -1};
    c.projection = camera_projection::orthographic;
    c.ortho_height = 4;
    c.near_clip = near_clip;
    s.camera = c;
    prepare_textures(s);  // MIP-mapped, as a loaded scene's: the footprint picks the level
    auto rs = prepare_render_scene(s, size, size);
    render_options options;
    options.spp = 4;
    options.max_bounces = 0;
    options.quiet = true;
    render_stats stats;
    return render_image(*rs, options, stats);
  };
  for (float height : {2.0f, 200.0f}) {
    const film f = render(height, false);
    double coverage = 0;  // the albedo is 1 on the square: its mean over a pixel is the share covered
    for (const vec3& a : f.albedo) coverage += a.x;
    EXPECT_NEAR(coverage, 256, 0.5) << "from " << height;
    int hit = 0;
    for (float z : f.depth)
      if (z < 1e9f) {
        EXPECT_NEAR(z, height, 1e-5f * height);
        ++hit;
      }
    EXPECT_GE(hit, 256);
    EXPECT_LE(hit, 256 + 64);  // pixels on the square's edges, by a sample on the edge
    std::printf("orthographic from %g: the square covers %.2f pixels\n", height, coverage);
  }
  // The near clip cuts what is nearer along the view, and the depth is still from the camera.
  EXPECT_NEAR(render(2, false, 1.5f).depth[size_t(36 * size + 36)], 2, 1e-5f);
  EXPECT_EQ(render(2, false, 2.5f).depth[size_t(36 * size + 36)], background_depth);
  const film near = render(2, true), far = render(200, true);
  double squared = 0, contrast = 0;
  int inside = 0;
  for (int y = 30; y < 42; ++y)
    for (int x = 30; x < 42; ++x) {
      const size_t i = size_t(y * size + x);
      squared += double(near.albedo[i].x - far.albedo[i].x) * (near.albedo[i].x - far.albedo[i].x);
      contrast += std::abs(far.albedo[i].x - 0.5), ++inside;
    }
  const double rmse = std::sqrt(squared / inside), mean_contrast = contrast / inside;
  std::printf("orthographic checkerboard from 2 and from 200: RMSE %.2g, mean |albedo - 0.5| %.3f from 200\n", rmse, mean_contrast);
  EXPECT_LT(rmse, 0.02);
  EXPECT_GT(mean_contrast, 0.45);  // sharp: a footprint as wide as the square would blur it all to 0.5
}

// Embree's subdivision grids take the dicer's edge rates, so under an orthographic camera they do not
// depend on how far along the view the object is, and double when ortho_height halves.
TEST(Render, EmbreeEdgeLevelsUnderAnOrthographicCamera) {
  auto levels = [](float distance, float ortho_height) {
    scene_data s;
    s.meshes.push_back(unit_cube());
    s.materials.push_back(diffuse(vec3(0.5f)));
    object_data o;
    o.mesh = 0;
    o.material = 0;
    o.subdivision.scheme = subdivision_scheme::catmull_clark;
    // Turned to show three faces to a camera on the z axis, whose moves then change no x or y in its frame.
    o.world_from_object = glm::rotate(glm::rotate(mat4(1), 0.5f, vec3(1, 0, 0)), 0.7f, vec3(0, 1, 0));
    s.objects.push_back(o);
    s.render.subdivision = subdivision_backend::embree;
    camera_data c;
    c.from = {0, 0, distance};
    c.to = {0, 0, 0};
    c.projection = camera_projection::orthographic;
    c.ortho_height = ortho_height;
    s.camera = c;
    auto rs = prepare_render_scene(s, 64, 64);
    EXPECT_TRUE(rs->objects[0].embree_subdivision);
    return rs->objects[0].embree_cage.levels;
  };
  const std::vector<float> near = levels(3, 2), far = levels(30, 2), zoomed = levels(3, 1);
  EXPECT_EQ(near, far);
  double sum_near = 0, sum_zoomed = 0;
  for (size_t i = 0; i < near.size(); ++i) sum_near += near[i], sum_zoomed += zoomed[i];
  std::printf("Embree edge levels under orthographic: mean %.2f from 3 and from 30, %.2f at half the ortho_height\n",
              sum_near / near.size(), sum_zoomed / near.size());
  EXPECT_NEAR(sum_zoomed / sum_near, 2, 0.3);
}

// A Lambert plane (albedo rho) seen from straight above through a narrow camera, lit by `light`
// alone, direct light only: the mean radiance of the image.
scene_data lit_scene();

double plane_radiance_under(const std::vector<light_data>& lights, float rho, float camera_height = 3,
                            vec3 sky = vec3(0), int spp = 64) {
  scene_data s;
  s.meshes.push_back(ground_quad(20));
  s.materials.push_back(diffuse(vec3(rho)));
  object_data o;
  o.mesh = 0;
  o.material = 0;
  s.objects.push_back(o);
  s.lights = lights;
  s.environment.color = sky;
  s.camera = camera_data{{0, camera_height, 0}, {0, 0, 0}, {0, 0, -1}, 1};
  auto rs = prepare_render_scene(s, 8, 8);
  render_options options;
  options.spp = spp;
  options.max_bounces = 0;
  options.quiet = true;
  render_stats stats;
  return mean_color(render_image(*rs, options, stats));
}
double plane_radiance_under(const light_data& light, float rho, float camera_height = 3) {
  return plane_radiance_under(std::vector<light_data>{light}, rho, camera_height);
}

TEST(Render, AnalyticIrradianceFromRectSphereAndSpotLights) {
  const float rho = 0.5f, L = 10;
  // A rect of half-sizes a, b at height h, facing down, centred above the point: four quadrants,
  // each a rectangle with a corner above it (the classic form factor, e.g. Howell's catalogue C-11).
  const float a = 0.6f, b = 0.4f, h = 1.5f;
  auto corner_form_factor = [](double x, double y) {
    double A = x, B = y;
    return (A / std::sqrt(1 + A * A) * std::atan(B / std::sqrt(1 + A * A)) +
            B / std::sqrt(1 + B * B) * std::atan(A / std::sqrt(1 + B * B))) / (2 * M_PI);
  };
  light_data rect;
  rect.type = light_type::rect;
  rect.center = {0, h, 0};
  rect.u = {a, 0, 0};
  rect.v = {0, 0, b};  // cross(u, v) points down
  rect.radiance = vec3(L);
  double e_rect = 4 * M_PI * L * corner_form_factor(a / h, b / h);
  double rect_expected = rho / M_PI * e_rect;
  EXPECT_NEAR(plane_radiance_under(rect, rho), rect_expected, 0.01 * rect_expected);

  // A sphere of radius r at distance d above the point: E = pi L (r / d)^2.
  light_data sphere;
  sphere.type = light_type::sphere;
  sphere.center = {0, 2, 0};
  sphere.radius = 0.3f;
  sphere.radiance = vec3(L);
  double sphere_expected = rho / M_PI * M_PI * L * (0.3 * 0.3) / (2.0 * 2.0);
  EXPECT_NEAR(plane_radiance_under(sphere, rho), sphere_expected, 0.01 * sphere_expected);

  // A spot straight down: inside its inner cone it is a point light; turned away, nothing.
  light_data spot;
  spot.type = light_type::spot;
  spot.position = {0, 2, 0};
  spot.direction = {0, -1, 0};
  spot.intensity = vec3(20);
  spot.inner_angle = 10;
  spot.outer_angle = 20;
  double point_expected = rho / M_PI * 20 / 4.0;
  EXPECT_NEAR(plane_radiance_under(spot, rho), point_expected, 0.002 * point_expected);
  spot.direction = glm::normalize(vec3(1, -1, 0));  // 45 degrees off: outside the 20 degree cone
  EXPECT_EQ(plane_radiance_under(spot, rho), 0);
  // Half way between the cones, glTF's smooth falloff: ((cos 15 - cos 20) / (cos 10 - cos 20))^2.
  spot.direction = glm::normalize(vec3(std::sin(glm::radians(15.0f)), -std::cos(glm::radians(15.0f)), 0));
  double t = (std::cos(glm::radians(15.0)) - std::cos(glm::radians(20.0))) / (std::cos(glm::radians(10.0)) - std::cos(glm::radians(20.0)));
  EXPECT_NEAR(plane_radiance_under(spot, rho), point_expected * t * t, 0.01 * point_expected * t * t);
}

TEST(Render, OverlappingLightsAddUp) {
  // Lamps block nothing, not even each other, and each is weighted by MIS against its own light
  // sampling: a BSDF ray that passes through two lamps takes both (it took only the nearer, and the
  // farther one's weights no longer summed to 1: 12% low here).
  const float rho = 0.5f;
  light_data small, large;
  small.type = large.type = light_type::rect;
  small.center = {0, 1.2f, 0}, small.u = {0.4f, 0, 0}, small.v = {0, 0, 0.4f}, small.radiance = vec3(1);
  large.center = {0, 1.6f, 0}, large.u = {1.5f, 0, 0}, large.v = {0, 0, 1.5f}, large.radiance = vec3(1);
  light_data sphere;
  sphere.type = light_type::sphere, sphere.center = {0, 1.0f, 0}, sphere.radius = 0.3f, sphere.radiance = vec3(1);
  auto with = [&](std::vector<light_data> lights) { return plane_radiance_under(lights, rho, 3, vec3(0)); };
  // 1 bounce off the plane would add nothing here: max_bounces 0, and the plane sees only the lamps.
  const double a = with({small}), b = with({large}), c = with({sphere});
  const double ab = with({small, large}), cb = with({sphere, large});
  std::printf("stacked lamps: %.5f + %.5f = %.5f, rendered together %.5f; sphere %.5f + %.5f, together %.5f\n", a, b,
              a + b, ab, c, b, cb);
  EXPECT_NEAR(ab, a + b, 0.01 * (a + b));
  EXPECT_NEAR(cb, c + b, 0.01 * (c + b));
}

TEST(Render, SunDiscAndSkyAddUp) {
  // A sun of angular size in a constant sky: where the disc overlaps the sky, a BSDF ray sees both,
  // each weighted against its own light sampling. Weighting their sum by the sum of their pdfs lost
  // 22% for a 90 degree sun. E = 3 (sun, straight down) + pi (sky) on a plane of albedo rho.
  const float rho = 0.5f;
  for (float angle : {30.0f, 90.0f}) {
    light_data sun;
    sun.type = light_type::directional;
    sun.direction = {0, -1, 0};
    sun.irradiance = vec3(3);
    sun.angle = angle;
    const double expected = rho / M_PI * 3 + rho * 1;
    const double rendered = plane_radiance_under(std::vector<light_data>{sun}, rho, 3, vec3(1), 1024);  // 0.1% noise
    std::printf("sun of %.0f degrees in a sky of 1: %.5f (expected %.5f)\n", angle, rendered, expected);
    EXPECT_NEAR(rendered, expected, 0.005 * expected) << "angle " << angle;
  }
}

TEST(Render, EmissiveCurvesAndTrianglesTogether) {
  // An emissive curve beside an emissive quad: curves are not in the emitter set (their hits have no
  // triangle), so their light comes from BSDF rays alone. Looking up a curve hit as a triangle crashed.
  scene_data s = parse_scene_json(R"({ "relief": 1,
    "camera": { "from": [0, 3, 1], "to": [0, 0, 0], "up": [0, 1, 0], "yfov": 60 },
    "materials": { "plane": { "type": "diffuse", "base_color": [0.5, 0.5, 0.5] },
                   "emit": { "type": "diffuse", "base_color": [0, 0, 0], "emission": [4, 4, 4] } },
    "objects": [
      { "name": "plane", "material": "plane",
        "mesh": { "positions": [[-10, 0, 10], [10, 0, 10], [10, 0, -10], [-10, 0, -10]], "faces": [[0, 1, 2, 3]] } },
      { "name": "lamp", "material": "emit",
        "mesh": { "positions": [[-0.3, 2, -0.3], [0.3, 2, -0.3], [0.3, 2, 0.3], [-0.3, 2, 0.3]], "faces": [[0, 1, 2, 3]] } },
      { "name": "tube", "material": "emit",
        "bspline_curves": { "curves": [ { "points": [[-2, 0.5, 0], [-1, 0.5, 0], [0, 0.5, 0], [1, 0.5, 0], [2, 0.5, 0]], "radius": 0.1 } ] } } ] })",
                                  std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/x.json");
  clear_recorded_warnings();
  auto rs = prepare_render_scene(s, 16, 16);
  bool warned = false;
  for (const std::string& w : recorded_warnings()) warned = warned || w.find("emissive curves are not sampled") != std::string::npos;
  EXPECT_TRUE(warned);
  render_options options;
  options.spp = 16;
  options.max_bounces = 1;
  options.quiet = true;
  render_stats stats;
  film f = render_image(*rs, options, stats);
  EXPECT_GT(mean_color(f), 0);
  EXPECT_EQ(stats.nonfinite_samples, 0u);
}

// A sky map's negative texels emit nothing: they rendered negative pixels (-100 where the map said so).
// lit_scene lit by `image` alone, as its environment map.
scene_data sky_lit_scene(const std::shared_ptr<texture_image>& image) {
  scene_data s = lit_scene();
  s.lights.clear();
  texture_data sky;
  sky.name = "sky";
  sky.image = image;
  s.textures.push_back(sky);
  s.environment.texture = 0;
  return s;
}

TEST(Render, NegativeSkyTexelsEmitNothing) {
  auto image = std::make_shared<texture_image>();
  image->width = 16;
  image->height = 8;
  for (int i = 0; i < 16 * 8; ++i) image->texels.push_back(i % 16 < 8 ? glm::vec4(-100, -100, -100, 1) : glm::vec4(1, 1, 1, 1));
  image->negative_texels = 64;  // as the loader counts them
  scene_data s = sky_lit_scene(image);
  auto rs = prepare_render_scene(s, 32, 24);
  render_options options;
  options.quiet = true;
  options.spp = 8;
  render_stats stats;
  film f = render_image(*rs, options, stats);
  float lowest = 0, highest = 0;
  for (const vec3& c : f.color) lowest = std::min({lowest, c.x, c.y, c.z}), highest = std::max({highest, c.x, c.y, c.z});
  EXPECT_GE(lowest, 0);
  EXPECT_GT(highest, 0);
  EXPECT_EQ(image->texels[0].r, -100) << "the scene's own image is left as it is";
}

// environment.rotation turns the sky as transform.rotate's Y turns an object: +90 takes the map's
// centre (seen towards -Z) to -X. It went to +X, against the objects, pbrt and Mitsuba.
TEST(Render, EnvironmentRotationTurnsTheSkyAsObjectsTurn) {
  auto image = std::make_shared<texture_image>();
  image->width = 16;
  image->height = 8;
  for (int i = 0; i < 16 * 8; ++i) image->texels.push_back(i % 16 == 7 || i % 16 == 8 ? glm::vec4(1) : glm::vec4(0, 0, 0, 1));
  scene_data s = sky_lit_scene(image);
  s.environment.rotation = 90;
  auto rs = prepare_render_scene(s, 32, 24);
  const mat4 turn = glm::rotate(mat4(1), glm::radians(90.0f), vec3(0, 1, 0));  // as transform.rotate [0, 90, 0]
  const vec3 centre = vec3(turn * glm::vec4(0, 0, -1, 0));
  EXPECT_NEAR(centre.x, -1, 1e-6f);
  const float no_mis = std::numeric_limits<float>::infinity();  // a BSDF pdf that gives every light weight 1
  EXPECT_EQ(escaped_light(*rs, vec3(0, 1, 0), centre, no_mis), vec3(1));
  EXPECT_EQ(escaped_light(*rs, vec3(0, 1, 0), -centre, no_mis), vec3(0));
  EXPECT_EQ(escaped_light(*rs, vec3(0, 1, 0), vec3(0, 0, -1), no_mis), vec3(0));
}

TEST(Render, EnvironmentImportanceSamplingConvergesFasterToTheSameImage) {
  // A dim sky with a small, bright sun 50 degrees up: where importance sampling matters.
  auto image = std::make_shared<texture_image>();
  image->width = 256;
  image->height = 128;
  image->texels.assign(size_t(256) * 128, glm::vec4(0.3f, 0.4f, 0.6f, 1));
  for (int y = 0; y < 128; ++y)
    for (int x = 0; x < 256; ++x) {
      float dx = x + 0.5f - 96, dy = y + 0.5f - (0.5f - 50.0f / 180) * 128;
      if (dx * dx + dy * dy < 4) image->texels[size_t(y) * 256 + x] = glm::vec4(3000, 2800, 2500, 1);
    }
  scene_data s = sky_lit_scene(image);
  s.environment.color = vec3(1);
  auto rs = prepare_render_scene(s, 48, 36);
  render_options options;
  options.quiet = true;
  options.max_bounces = 1;
  render_stats stats;
  options.spp = 1024;
  options.seed = 100;
  film reference = render_image(*rs, options, stats);
  options.spp = 16;
  options.seed = 1;
  film importance = render_image(*rs, options, stats);
  rs->lights = build_light_table(*rs, light_options{false});
  film cosine = render_image(*rs, options, stats);
  auto rmse = [&](const film& f) {
    double sum = 0;
    for (size_t i = 0; i < f.color.size(); ++i) {
      vec3 d = f.color[i] - reference.color[i];
      sum += glm::dot(d, d) / 3;
    }
    return std::sqrt(sum / f.color.size());
  };
  double ratio = rmse(cosine) / rmse(importance);
  std::printf("environment map, 16 spp: RMSE %.4f importance-sampled, %.4f cosine-sampled (x%.1f); means %.4f %.4f %.4f\n",
              rmse(importance), rmse(cosine), ratio, mean_color(reference), mean_color(importance), mean_color(cosine));
  EXPECT_GT(ratio, 3.0);
  // Both on the reference's mean, within three standard errors of a mean over the pixels (the
  // cosine-sampled one hits the sun rarely: its mean is the noisier by far).
  const double pixels = double(reference.color.size());
  EXPECT_NEAR(mean_color(importance), mean_color(reference), 3 * rmse(importance) / std::sqrt(pixels));
  EXPECT_NEAR(mean_color(cosine), mean_color(reference), 3 * rmse(cosine) / std::sqrt(pixels));
}

scene_data lit_scene() {
  scene_data s;
  s.meshes.push_back(unit_cube());
  s.meshes.push_back(ground_quad(3));
  s.materials.push_back(diffuse({0.8f, 0.3f, 0.2f}));
  material_data metal;
  metal.base_color = {{0.9f, 0.9f, 0.9f}, -1};
  metal.metallic = {1, -1, 0};
  metal.roughness = {0.3f, -1, 0};
  s.materials.push_back(metal);
  object_data cube;
  cube.mesh = 0;
  cube.material = 1;
  cube.world_from_object = glm::translate(mat4(1), vec3(0, 0.5f, 0));
  s.objects.push_back(cube);
  object_data ground;
  ground.mesh = 1;
  ground.material = 0;
  s.objects.push_back(ground);
  light_data rect;
  rect.type = light_type::rect;
  rect.center = {-1, 3, 1};
  rect.u = {0.3f, 0, 0};
  rect.v = {0, 0, 0.3f};  // cross(u, v) points down
  rect.radiance = vec3(20);
  s.lights.push_back(rect);
  s.environment.color = vec3(0.1f);
  s.camera = camera_data{{2, 2, 3}, {0, 0.4f, 0}, {0, 1, 0}, 40};
  return s;
}

TEST(Render, BitIdenticalForAnyThreadCount) {
  scene_data s = lit_scene();
  auto rs = prepare_render_scene(s, 40, 30);
  render_options options;
  options.spp = 4;
  options.quiet = true;
  render_stats stats;
  options.threads = 1;
  film one = render_image(*rs, options, stats);
  options.threads = 2;
  film two = render_image(*rs, options, stats);
  options.threads = 7;
  film seven = render_image(*rs, options, stats);
  ASSERT_EQ(one.color.size(), two.color.size());
  EXPECT_EQ(std::memcmp(one.color.data(), two.color.data(), one.color.size() * sizeof(vec3)), 0);
  EXPECT_EQ(std::memcmp(one.color.data(), seven.color.data(), one.color.size() * sizeof(vec3)), 0);
  EXPECT_EQ(std::memcmp(one.normal.data(), two.normal.data(), one.normal.size() * sizeof(vec3)), 0);
  EXPECT_GT(mean_color(one), 0.01) << "the scene is lit";
  // A different seed gives a different image.
  options.seed = 2;
  film other = render_image(*rs, options, stats);
  EXPECT_NE(std::memcmp(one.color.data(), other.color.data(), one.color.size() * sizeof(vec3)), 0);
}

TEST(Render, SobolSamplesLowerTheNoiseAndKeepTheMean) {
  // Direct light on a diffuse ground and a glossy cube from a rect light and a sky: at 16 spp the
  // scrambled Sobol points land nearer the converged image than white noise does, on the same mean
  // (measured x2.3-2.8 over seeds; paths with bounces gain less, x1.2 on this scene, x2 on the
  // default one).
  scene_data s = lit_scene();
  auto rs = prepare_render_scene(s, 48, 36);
  render_options options;
  options.quiet = true;
  options.max_bounces = 0;
  render_stats stats;
  options.spp = 1024;
  options.seed = 100;
  options.sampler = sample_pattern::independent;
  const film reference = render_image(*rs, options, stats);
  auto rmse = [&](const film& f) {
    double sum = 0;
    for (size_t i = 0; i < f.color.size(); ++i) {
      const vec3 d = f.color[i] - reference.color[i];
      sum += glm::dot(d, d) / 3;
    }
    return std::sqrt(sum / double(f.color.size()));
  };
  options.spp = 16;
  double error[2] = {0, 0}, mean[2] = {0, 0};
  const sample_pattern patterns[2] = {sample_pattern::sobol, sample_pattern::independent};
  for (int p = 0; p < 2; ++p)
    for (uint32_t seed = 1; seed <= 4; ++seed) {
      options.seed = seed;
      options.sampler = patterns[p];
      const film f = render_image(*rs, options, stats);
      error[p] += rmse(f) / 4, mean[p] += mean_color(f) / 4;
    }
  std::printf("16 spp: RMSE %.4f with Sobol points, %.4f with white noise (x%.2f); means %.4f %.4f, converged %.4f\n",
              error[0], error[1], error[1] / error[0], mean[0], mean[1], mean_color(reference));
  EXPECT_GT(error[1] / error[0], 1.8);
  EXPECT_NEAR(mean[0], mean_color(reference), 0.01 * mean_color(reference));
  EXPECT_NEAR(mean[1], mean_color(reference), 0.01 * mean_color(reference));
}

TEST(Render, CameraRayPacketsHitWhatSingleRaysHit) {
  // The renderer traces each pixel's camera rays eight at a time (rtcIntersect8): the hits must be
  // intersect()'s, but for which of two triangles a ray exactly through their shared edge finds.
  scene_data s = load_scene(std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/subdiv_creases.json");
  const int width = 96, height = 64;
  auto rs = prepare_render_scene(s, width, height);
  size_t rays = 0, same = 0, edge_ties = 0, hits = 0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      vec3 origins[8], directions[8];
      ray_hit packet[8];
      for (int k = 0; k < 8; ++k) {
        ray_data r = generate_camera_ray(rs->camera, {x + (k + 0.5f) / 8, y + ((k * 5) % 8 + 0.5f) / 8}, {0.5f, 0.5f});
        origins[k] = r.origin, directions[k] = r.direction;
      }
      const int count = 3 + (x + y) % 6;  // partly filled packets too
      rs->embree->intersect8(count, origins, directions, std::numeric_limits<float>::infinity(), packet);
      for (int k = 0; k < count; ++k, ++rays) {
        ray_hit single = rs->embree->intersect(origins[k], directions[k], 0, std::numeric_limits<float>::infinity());
        hits += single.object >= 0;
        if (std::memcmp(&single, &packet[k], sizeof single) == 0) {
          ++same;
        } else if (single.object == packet[k].object && std::abs(single.t - packet[k].t) <= 1e-5f * single.t &&
                   std::min({single.b1, single.b2, 1 - single.b1 - single.b2}) < 1e-3f) {
          ++edge_ties;  // the same point, on the edge both triangles share
        }
      }
    }
  std::printf("%zu camera rays (%zu hits): %zu hit the same, %zu tie on an edge\n", rays, hits, same, edge_ties);
  EXPECT_GT(hits, rays / 4) << "the rays see the object";
  EXPECT_EQ(same + edge_ties, rays);
  EXPECT_LE(edge_ties, rays / 10000 + 2);
}

TEST(Render, TexturedAndDisplacedBitIdenticalForAnyThreadCount) {
  // Every thread looks textures up in a TextureSystem of its own (texture.cpp): the filtered
  // lookups, the displaced tessellation and the image must not depend on which thread did what.
  // The cow's colour map is also looked up stochastically (one MIP level at random per sample).
  for (const char* scene : {"/scenes/tests/shapes.json", "/scenes/default.json"}) {
    SCOPED_TRACE(scene);
    scene_data s = load_scene(std::string(RELIEF_SOURCE_DIR) + scene);
    auto render_with = [&](int threads) {
      tbb::task_arena arena(threads);
      std::unique_ptr<render_scene> rs;
      arena.execute([&] { rs = prepare_render_scene(s, 64, 48); });
      render_options options;
      options.spp = 8;
      options.quiet = true;
      options.threads = threads;
      render_stats stats;
      return render_image(*rs, options, stats);
    };
    film one = render_with(1), three = render_with(3);
    ASSERT_EQ(one.color.size(), three.color.size());
    EXPECT_EQ(std::memcmp(one.color.data(), three.color.data(), one.color.size() * sizeof(vec3)), 0);
    EXPECT_EQ(std::memcmp(one.normal.data(), three.normal.data(), one.normal.size() * sizeof(vec3)), 0);
    EXPECT_EQ(std::memcmp(one.displacement.data(), three.displacement.data(), one.displacement.size() * sizeof(float)), 0);
    EXPECT_GT(mean_color(one), 0.01) << "the scene is lit";
  }
}

TEST(Render, StochasticTexturesChangeOnlyTheNoise) {
  // One MIP level per lookup at random instead of both blended: the texture noise is new, the image
  // on average the same, and every random number but the textures' is as it was.
  scene_data s = load_scene(std::string(RELIEF_SOURCE_DIR) + "/scenes/default.json");  // the cow's colour map
  auto rs = prepare_render_scene(s, 64, 48);
  auto render_with = [&](bool stochastic) {
    render_options options;
    options.spp = 32;
    options.quiet = true;
    options.stochastic_textures = stochastic;
    render_stats stats;
    return render_image(*rs, options, stats);
  };
  film blended = render_with(false), stochastic = render_with(true);
  size_t differ = 0;
  for (size_t i = 0; i < blended.color.size(); ++i) differ += blended.color[i] != stochastic.color[i];
  std::printf("%zu of %zu pixels differ; mean %.5f blended, %.5f stochastic\n", differ, blended.color.size(),
              mean_color(blended), mean_color(stochastic));
  EXPECT_GT(differ, blended.color.size() / 10) << "the textured pixels take other samples";
  EXPECT_LT(differ, blended.color.size()) << "the sky and untextured pixels keep their bits";
  EXPECT_NEAR(mean_color(stochastic), mean_color(blended), 5e-4 * mean_color(blended));  // measured 3e-5
}

TEST(Bench, EachSceneReportsItsOwnPeakMemoryAndDisplacementTime) {
  // The tessellated cow at 4 and at 16 spp, then 50 plain triangles. Each figure is the render's own:
  // read before the bench records the rays for its replay (32 bytes a ray), and from that scene alone
  // (Linux's high-water mark is reset before each scene).
  const std::string dir = std::string(RELIEF_SOURCE_DIR) + "/scenes/";
  bench_result cow = run_bench(dir + "default.json", 2, 4, 1, 0);
#if !RELIEF_ASAN  // AddressSanitizer quarantines freed memory: the resident size does not fall between scenes
  bench_result cow16 = run_bench(dir + "default.json", 2, 16, 1, 0);
#endif
  bench_result plain = run_bench(dir + "tests/materials.json", 2, 1, 1, 0);
#if !RELIEF_ASAN
  auto rays_mib = [](const bench_result& b) {
    return double(b.camera_rays + b.bounce_rays + b.shadow_rays) * sizeof(recorded_ray) / (1 << 20);
  };
  std::printf("peak memory: cow at 4 spp %.0f MiB, at 16 spp %.0f MiB (which records %.0f MiB of rays after), then the "
              "plain scene %.0f MiB\n",
              cow.peak_mib, cow16.peak_mib, rays_mib(cow16), plain.peak_mib);
  // Four times the samples record four times the rays, 171 MiB more: when the figure included them,
  // it grew from 249 to 684 MiB (the recording's vectors grow by doubling). The render itself grows a
  // little: with more samples its texture footprints narrow, and each thread's cache reads finer MIP
  // levels (measured 12-24 MiB more).
  const double more_rays = rays_mib(cow16) - rays_mib(cow);
  EXPECT_GT(more_rays, 100);
  EXPECT_LT(std::abs(cow16.peak_mib - cow.peak_mib), more_rays / 3);
  // The process reached the cow's peak and its recorded rays; the plain scene's figure has neither.
  EXPECT_LT(plain.peak_mib, cow16.peak_mib + rays_mib(cow16) / 2);
#endif
  const std::string table = bench_table({cow, plain});
  EXPECT_NE(table.find("tessellation 0."), std::string::npos) << table;
  EXPECT_NE(table.find("50 triangles"), std::string::npos) << table;
  EXPECT_NE(table.find("nothing to tessellate"), std::string::npos) << "no rate or scaling for plain meshes\n" << table;
  EXPECT_EQ(table.find("x0.00"), std::string::npos) << table;
  // Rays per second by kind, then how many of each.
  EXPECT_NE(table.find(" M rays/s: camera "), std::string::npos) << table;
  EXPECT_NE(table.find(" M/s, shadow "), std::string::npos) << table;
  EXPECT_NE(table.find(" M rays)\n"), std::string::npos) << table;
  // The render's scaling beside the bare replay's, the machine's own for the same rays, in one run.
  EXPECT_NE(table.find("(the bare replay, whose chunks share nothing, x"), std::string::npos) << table;
  EXPECT_GT(cow.replay_one_thread_seconds, 0);  // no bound on the ratio: tests share the machine's cores

  // Displacement's part of the tessellation: one shader call for each vertex the dicer evaluates, and
  // a few more for measuring the edges, timed alone; none in a scene that does not displace.
  scene_data s = load_scene(dir + "default.json");
  auto rs = prepare_render_scene(s, s.film.width, s.film.height);
  size_t vertices = 0;  // evaluated: a smooth shared point's other vertices copy its owner's
  for (const render_object& o : rs->objects)
    if (o.displace) vertices += o.tessellation.evaluated;
  std::printf("displacement %.4f s of the tessellation's %.4f s: %zu calls for %zu evaluated vertices\n", cow.displacement_seconds,
              cow.tessellation_seconds, cow.displacement_calls, vertices);
  EXPECT_GE(cow.displacement_calls, vertices);
  EXPECT_LE(cow.displacement_calls, vertices * 3 / 2);
  EXPECT_GT(cow.displacement_seconds, 0);
  EXPECT_LT(cow.displacement_seconds, 2 * cow.tessellation_seconds);
  EXPECT_NE(table.find("displacement "), std::string::npos) << table;
  EXPECT_EQ(plain.displacement_calls, 0u);
  EXPECT_EQ(plain.displacement_seconds, 0);

  // --json: one object per scene with the table's figures, so runs can be compared by a script.
  nlohmann::json json = nlohmann::json::parse(bench_json({cow, plain}));
  ASSERT_EQ(json.size(), 2u);
  EXPECT_EQ(json[0]["scene"], dir + "default.json");
  EXPECT_EQ(json[0]["triangles"], cow.triangles);
  EXPECT_EQ(json[1]["triangles"], 50u);
  EXPECT_EQ(json[0]["camera_rays"], cow.camera_rays);
  EXPECT_EQ(json[0]["camera_rays"], 480u * 360u * 4u);
  EXPECT_GT(json[0]["bounce_rays"].get<double>(), 0);
  EXPECT_GT(json[0]["shadow_rays"].get<double>(), 0);
  EXPECT_DOUBLE_EQ(json[0]["ratio_to_bare_embree"].get<double>(), cow.replay_seconds / cow.render_seconds);
  EXPECT_DOUBLE_EQ(json[0]["replay_one_thread_seconds"].get<double>(), cow.replay_one_thread_seconds);
  EXPECT_DOUBLE_EQ(json[1]["peak_mib"].get<double>(), plain.peak_mib);
  EXPECT_EQ(json[1]["displacement_calls"], 0u);
}

TEST(Bench, ScalingTablesFollowScreenCoverageNotTheCage) {
  // The figures behind docs/performance.md's tessellation tables. At the same view and dicing rate,
  // Spot's 180-face cage, its 2928-quad cage and that cage refined once give about the same number
  // of triangles (a uniform subdivision level would give 16 and 4 times as many from one to the
  // next); each halving of the dicing rate gives up to 4 times as many, and mesh memory grows with
  // the triangles.
  const std::string root = RELIEF_SOURCE_DIR;
  const std::vector<scaling_row> cages = cage_scaling(2, 1, root);
  ASSERT_EQ(cages.size(), 3u);
  EXPECT_GT(double(cages[1].cage_faces) / cages[0].cage_faces, 15);
  EXPECT_EQ(cages[2].cage_faces, 4 * cages[1].cage_faces);
  for (size_t i = 0; i < cages.size(); ++i) {
    const scaling_row& cage = cages[i];
    std::printf("%s: %zu faces, %zu triangles, %.0f bytes each\n", cage.changed.c_str(), cage.cage_faces, cage.triangles,
                double(cage.mesh_bytes) / cage.triangles);
    EXPECT_GT(cage.mesh_bytes, 0u) << cage.changed;
    EXPECT_LT(double(cage.mesh_bytes) / cage.triangles, 60) << cage.changed;  // measured 34, 39, 45
    if (i == 0) continue;
    const double triangle_ratio = double(cage.triangles) / cages[i - 1].triangles;
    EXPECT_GT(triangle_ratio, 1 / 1.5) << cage.changed;
    EXPECT_LT(triangle_ratio, 1.5) << cage.changed;  // measured 1.298 and 1.208
  }

  const std::vector<scaling_row> rates = dicing_rate_scaling(2, 1, root);
  ASSERT_EQ(rates.size(), 5u);
  for (size_t i = 1; i < rates.size(); ++i) {
    const double growth = double(rates[i].triangles) / rates[i - 1].triangles;
    std::printf("%s -> %s: x%.2f triangles, %.0f bytes each\n", rates[i - 1].changed.c_str(), rates[i].changed.c_str(),
                growth, double(rates[i].mesh_bytes) / rates[i].triangles);
    EXPECT_GT(growth, 2.5) << rates[i].changed;  // measured x2.76 to x3.77
    EXPECT_LT(growth, 4.5) << rates[i].changed;
    EXPECT_LT(double(rates[i].mesh_bytes) / rates[i].triangles, 60) << rates[i].changed;  // measured 34 to 54
    EXPECT_GT(rates[i].tessellation_seconds, 0) << rates[i].changed;
  }
}

TEST(Render, RectLightSeenOnlyFromItsFront) {
  // The rect faces down: a plane below is lit, and flipping the light leaves it dark but for the sky.
  scene_data s = lit_scene();
  s.environment.color = vec3(0);
  auto rs = prepare_render_scene(s, 16, 16);
  render_options options;
  options.spp = 8;
  options.quiet = true;
  render_stats stats;
  double lit = mean_color(render_image(*rs, options, stats));
  std::swap(s.lights[0].u, s.lights[0].v);
  auto flipped = prepare_render_scene(s, 16, 16);
  double dark = mean_color(render_image(*flipped, options, stats));
  EXPECT_GT(lit, 0.01);
  EXPECT_EQ(dark, 0);
}

TEST(Render, InfinitelyCreasedCubeHasTheCubesDepth) {
  // Depth AOV of the limit surface of a cube cage with all edges infinitely sharp = the cube's own.
  scene_data s = cube_in_sky(diffuse(vec3(0.5f)), camera_data{{1.2f, 0.9f, 1.6f}, {0, 0, 0}, {0, 1, 0}, 45});
  render_options options;
  options.spp = 1;
  options.quiet = true;
  render_stats stats;
  auto flat = prepare_render_scene(s, 48, 48);
  film polygons = render_image(*flat, options, stats);

  subdivision_settings& sub = s.objects[0].subdivision;
  sub.scheme = subdivision_scheme::catmull_clark;
  sub.adaptive = true;
  const polygon_mesh& m = s.meshes[0];
  for (size_t f = 0, offset = 0; f < m.face_sizes.size(); offset += m.face_sizes[f++])
    for (int k = 0; k < 4; ++k) sub.creases.push_back({m.face_vertices[offset + k], m.face_vertices[offset + (k + 1) % 4], 10});
  auto creased = prepare_render_scene(s, 48, 48);
  EXPECT_GT(creased->triangle_count, 12u * 16) << "really tessellated";
  film limit = render_image(*creased, options, stats);
  size_t hits = 0;
  for (size_t i = 0; i < polygons.depth.size(); ++i) {
    if (polygons.depth[i] >= background_depth) continue;
    ++hits;
    EXPECT_NEAR(limit.depth[i], polygons.depth[i], 1e-4f) << "pixel " << i;
  }
  EXPECT_GT(hits, 500u);

  sub.creases.clear();  // smooth: the limit surface shrinks inside the cage
  auto smooth = prepare_render_scene(s, 48, 48);
  film blob = render_image(*smooth, options, stats);
  size_t deeper = 0;
  for (size_t i = 0; i < polygons.depth.size(); ++i) deeper += blob.depth[i] > polygons.depth[i] + 1e-3f;
  EXPECT_GT(deeper, hits / 2);
}

TEST(Render, NoRaySlipsThroughAClosedTessellation) {
  // A smooth Catmull-Clark cube, diced watertight (shared vertices bit for bit): every ray from
  // outside must hit its outside. Embree without its robust mode let rays slip between triangles
  // that share an edge, to the inside of the far side.
  scene_data s = cube_in_sky(diffuse(vec3(0.5f)), camera_data{{1.2f, 0.9f, 1.6f}, {0, 0, 0}, {0, 1, 0}, 45});
  s.objects[0].subdivision.scheme = subdivision_scheme::catmull_clark;
  s.objects[0].subdivision.adaptive = true;
  const int size = 768;
  auto rs = prepare_render_scene(s, 256, 256);  // diced for a 256 x 256 view, traced at 768 x 768
  camera_model camera = make_camera_model(*s.camera, size, size);
  const triangle_mesh& mesh = rs->objects[0].mesh;
  size_t hits = 0, inside = 0;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      ray_data ray = generate_camera_ray(camera, {x + 0.5f, y + 0.5f}, {0, 0});
      ray_hit hit = rs->embree->intersect(ray.origin, ray.direction, 0, std::numeric_limits<float>::infinity());
      if (hit.object < 0) continue;
      ++hits;
      const glm::uvec3 t = mesh.triangles[size_t(hit.triangle)];
      const vec3 outward = glm::cross(mesh.positions[t[1]] - mesh.positions[t[0]], mesh.positions[t[2]] - mesh.positions[t[0]]);
      inside += glm::dot(outward, ray.direction) * rs->objects[0].winding > 0;
    }
  std::printf("closed cube: %zu of %zu rays hit the inside\n", inside, hits);
  EXPECT_GT(hits, size_t(size) * size / 8);
  EXPECT_EQ(inside, 0u);
}

// Prepared triangle meshes are moved into world space once (so Embree shares their positions): a
// hit must shade exactly as the object-space mesh under its transform would, mirrors included
// (a mirror reverses the winding and the tangent frame's handedness).
TEST(Render, MeshesMovedToWorldSpaceShadeAsUnderTheirTransform) {
  const std::string gold = std::string(RELIEF_SOURCE_DIR) + "/scenes/assets/textures/cgbookcase_scratched_gold_01/Scratched_gold_01_1K_Normal.png";
  for (const char* scale : {"[1, 1, 1]", "[-1.5, 1, 0.7]"}) {
    scene_data s = parse_scene_json(std::string(R"({ "relief": 1,
        "textures": { "bumps": { "file": ")") + gold + R"(", "colorspace": "linear" } },
        "materials": { "m": { "type": "diffuse", "normal_map": { "texture": "bumps" }, "detail": "normal" } },
        "objects": [ { "name": "tile", "material": "m",
          "mesh": { "positions": [[-1, -1, 0.2], [1, -1, 0], [1, 1, -0.3], [-1, 1, 0]], "faces": [[0, 1, 2, 3]],
                    "uvs": [[0, 0], [1, 0], [1, 1], [0, 1]], "uv_faces": [[0, 1, 2, 3]] },
          "subdivision": { "scheme": "catmull-clark", "level": 2, "adaptive": false },
          "transform": { "translate": [0.2, -0.1, 0.3], "rotate": [20, 35, 10], "scale": )" + scale + R"( } } ] })",
                                    std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/x.json");
    s.camera = default_camera_for(s);
    auto rs = prepare_render_scene(s, 16, 16);
    const render_object& ro = rs->objects[0];
    ASSERT_EQ(ro.world_from_object, mat4(1));
    ASSERT_FALSE(ro.mesh.tangents.empty());
    // The same object prepared without a transform: its object-space mesh.
    scene_data plain = s;
    plain.objects[0].world_from_object = mat4(1);
    auto object_space = prepare_render_scene(plain, 16, 16);
    const triangle_mesh& mesh = object_space->objects[0].mesh;
    const mat4 m = s.objects[0].world_from_object;
    const glm::mat3 normal_matrix = glm::transpose(glm::inverse(glm::mat3(m)));
    const float mirror = glm::determinant(glm::mat3(m)) < 0 ? -1.0f : 1.0f;

    int checked = 0;
    for (int t = 0; t < int(mesh.triangles.size()); ++t) {
      const glm::uvec3 tri = mesh.triangles[size_t(t)];
      const vec3 b(0.2f, 0.3f, 0.5f);
      vec3 p_object = b.x * mesh.positions[tri[0]] + b.y * mesh.positions[tri[1]] + b.z * mesh.positions[tri[2]];
      vec3 target = vec3(m * vec4(p_object, 1));
      vec3 origin = rs->camera.position, direction = glm::normalize(target - origin);
      ray_hit hit = rs->embree->intersect(origin, direction, 0, 1e30f);
      ASSERT_EQ(hit.object, 0);
      if (hit.triangle != t) continue;
      surface_point sp = make_surface_point(*rs, hit, origin, direction);
      float b0 = 1 - hit.b1 - hit.b2;
      vec3 p0 = mesh.positions[tri[0]], p1 = mesh.positions[tri[1]], p2 = mesh.positions[tri[2]];
      vec3 ng = glm::normalize(normal_matrix * glm::cross(p1 - p0, p2 - p0));
      vec3 ns = glm::normalize(normal_matrix * (b0 * mesh.normals[tri[0]] + hit.b1 * mesh.normals[tri[1]] + hit.b2 * mesh.normals[tri[2]]));
      EXPECT_LT(glm::length(sp.position - target), 1e-5f) << scale;
      EXPECT_GT(glm::dot(sp.geometric_normal, ng), 1 - 1e-6f) << scale << ": the winding's side, mirrored or not";
      EXPECT_GT(glm::dot(sp.shading_normal, ns), 1 - 1e-6f) << scale;
      vec3 tangent = glm::mat3(m) * vec3(b0 * mesh.tangents[tri[0]] + hit.b1 * mesh.tangents[tri[1]] + hit.b2 * mesh.tangents[tri[2]]);
      EXPECT_LT(glm::length(vec3(sp.tangent) - tangent), 1e-5f * glm::length(tangent)) << scale;
      EXPECT_EQ(sp.tangent.w, (mesh.tangents[tri[0]].w < 0 ? -1.0f : 1.0f) * mirror) << scale << ": handedness";
      ++checked;
    }
    EXPECT_EQ(checked, int(mesh.triangles.size())) << scale;
  }
}

TEST(Render, LectureMethodFromTheScene) {
  std::string cube = R"("mesh": "cube.obj")";
  scene_data s = parse_scene_json(R"({ "relief": 1, "objects": [ { )" + cube +
                                      R"(, "subdivision": { "scheme": "catmull-clark", "method": "lecture", "level": 2 } } ] })",
                                  std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/x.json");
  s.camera = default_camera_for(s);
  auto rs = prepare_render_scene(s, 16, 16);
  EXPECT_EQ(rs->triangle_count, 6u * 16 * 2) << "two levels: 16 quads per face, two triangles each";
  // Control points after two steps: inside the cage, outside the limit surface.
  float r = 0;
  for (const vec3& p : rs->objects[0].mesh.positions) r = std::max(r, glm::length(p));
  EXPECT_LT(r, std::sqrt(3.0f) * 0.5f);
  EXPECT_THROW(parse_scene_json(R"({ "relief": 1, "objects": [ { )" + cube +
                                    R"(, "subdivision": { "scheme": "loop", "method": "lecture" } } ] })",
                                std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/x.json"),
               scene_error);
}

TEST(Render, DicingAovShowsTheRequestedEdgeLength) {
  scene_data s = load_scene(std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/subdiv_creases.json");
  render_options options;
  options.spp = 1;
  options.quiet = true;
  render_stats stats;
  for (float rate : {1.0f, 3.0f}) {
    dicing_settings dicing;
    dicing.dicing_rate = rate;
    auto rs = prepare_render_scene(s, 192, 96, dicing);
    film f = render_image(*rs, options, stats);
    std::vector<float> on_objects;
    for (size_t i = 0; i < f.dicing.size(); ++i)
      if (f.dicing[i] > 0 && f.normal[i].y < 0.99f) on_objects.push_back(f.dicing[i]);  // the cubes' sides, not the floor
    ASSERT_GT(on_objects.size(), 500u);
    std::nth_element(on_objects.begin(), on_objects.begin() + on_objects.size() / 2, on_objects.end());
    float median = on_objects[on_objects.size() / 2];
    std::printf("dicing rate %.0f: median dicing AOV on the cubes %.2f px\n", rate, median);
    EXPECT_GT(median, 0.5f * rate);
    EXPECT_LT(median, 1.5f * rate);
  }
}

// Each pixel's dicing AOV is the mean of the dicing rates of the triangles its samples hit (the
// renderer keeps the last few at hand): traced again here, sample by sample, as the renderer does.
TEST(Render, DicingAovAveragesTheTrianglesEverySampleHit) {
  scene_data s = load_scene(std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/subdiv_creases.json");
  const int width = 64, height = 32;
  render_options options;
  options.spp = 24;  // three packets of 8 camera rays
  options.quiet = true;
  render_stats stats;
  auto rs = prepare_render_scene(s, width, height);
  film f = render_image(*rs, options, stats);
  size_t compared = 0, differ = 0, pixels_with_many = 0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      double sum = 0;
      int hits = 0;
      std::vector<std::pair<int, int>> seen;
      for (int first = 0; first < options.spp; first += 8) {
        vec3 origins[8], directions[8];
        ray_hit packet[8];
        for (int k = 0; k < 8; ++k) {
          pixel_sampler sampler(options.seed, uint32_t(x), uint32_t(y), uint32_t(first + k), options.sampler);
          glm::vec2 film_position = glm::vec2(x, y) + sampler.next_2d();
          ray_data r = generate_camera_ray(rs->camera, film_position, sampler.next_2d());
          origins[k] = r.origin, directions[k] = r.direction;
        }
        rs->embree->intersect8(8, origins, directions, std::numeric_limits<float>::infinity(), packet);
        for (const ray_hit& hit : packet) {
          if (hit.object < 0) continue;
          sum += triangle_dicing_px(*rs, hit.object, hit.triangle), ++hits;
          if (std::find(seen.begin(), seen.end(), std::make_pair(hit.object, hit.triangle)) == seen.end())
            seen.emplace_back(hit.object, hit.triangle);
        }
      }
      const float expected = hits > 0 ? float(sum / hits) : 0;
      const float got = f.dicing[size_t(y) * width + x];
      ++compared;
      pixels_with_many += seen.size() > 8;  // more than the renderer keeps at hand
      if (got != expected && differ++ == 0)
        ADD_FAILURE() << "pixel " << x << ", " << y << ": dicing AOV " << got << ", its samples' mean " << expected;
    }
  EXPECT_EQ(differ, 0u) << "pixels of " << compared << " differ";
  std::printf("%zu pixels, %zu whose samples hit more than 8 triangles\n", compared, pixels_with_many);
}

// A triangle larger than the view, all its corners off screen but in front of the camera, has the
// projected edge lengths of its corners' projections: a 20 x 20 quad 5 units away (yfov 60, 6 px
// high, 1.039 px per unit) has edges of 20.8, 20.8 and 29.4 px, a mean of 23.7 (the dicer's
// off-screen estimate, the length at the nearest corner's distance, gave 7.9).
TEST(Render, DicingAovOfATriangleLargerThanTheView) {
  scene_data s;
  s.path = "big.json";
  polygon_mesh quad;
  quad.positions = {{-10, -10, 0}, {10, -10, 0}, {10, 10, 0}, {-10, 10, 0}};
  quad.face_sizes = {4};
  quad.face_vertices = {0, 1, 2, 3};
  s.meshes.push_back(quad);
  object_data o;
  o.mesh = 0;
  s.objects.push_back(o);
  camera_data c;
  c.from = {0, 0, 5}, c.to = {0, 0, 0}, c.yfov = 60;
  s.camera = c;
  auto rs = prepare_render_scene(s, 8, 6);
  const float px_per_unit = 6 / (2 * 5 * std::tan(glm::radians(30.0f)));
  const float expected = px_per_unit * (20 + 20 + 20 * std::sqrt(2.0f)) / 3;
  for (int t = 0; t < 2; ++t) EXPECT_NEAR(triangle_dicing_px(*rs, 0, t), expected, 1e-3f * expected) << "triangle " << t;
}

TEST(Render, TessellateWritesTheMeshesAsTraced) {
  scene_data s = load_scene(std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/subdiv_schemes.json");
  auto rs = prepare_render_scene(s, 192, 96);
  std::string path = (std::filesystem::temp_directory_path() / "relief_tessellate_test.obj").string();
  write_render_meshes_obj(*rs, path);
  std::ifstream file(path);
  std::string line;
  size_t faces = 0, groups = 0, uvs = 0;
  vec3 first_vertex(0);
  bool seen_vertex = false;
  while (std::getline(file, line)) {
    faces += line.rfind("f ", 0) == 0;
    groups += line.rfind("o ", 0) == 0;
    uvs += line.rfind("vt ", 0) == 0;
    if (!seen_vertex && line.rfind("v ", 0) == 0) {
      std::sscanf(line.c_str(), "v %f %f %f", &first_vertex.x, &first_vertex.y, &first_vertex.z);
      seen_vertex = true;
    }
  }
  EXPECT_EQ(faces, rs->triangle_count);
  EXPECT_EQ(groups, rs->objects.size());
  EXPECT_GT(uvs, 0u);
  // World space: the first vertex written is the first object's first vertex, transformed.
  const render_object& first = rs->objects[0];
  vec3 expected = vec3(first.world_from_object * vec4(first.mesh.positions[0], 1));
  EXPECT_NEAR(glm::length(first_vertex - expected), 0, 1e-5f);
  std::filesystem::remove(path);
}

TEST(Render, EveryOpenSubdivShapeRenders) {
  std::string dir = std::string(RELIEF_SOURCE_DIR) + "/scenes/assets/subdiv/opensubdiv/";
  size_t rendered = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".obj") continue;
    std::string name = entry.path().filename().string();
    scene_data s;
    s.meshes.push_back(load_obj(entry.path().string()));
    object_data o;
    o.name = name;
    o.mesh = 0;
    o.subdivision.scheme = name.rfind("loop_", 0) == 0       ? subdivision_scheme::loop
                           : name.rfind("bilinear_", 0) == 0 ? subdivision_scheme::bilinear
                                                              : subdivision_scheme::catmull_clark;
    o.subdivision.creases = s.meshes[0].tags.creases;
    o.subdivision.corners = s.meshes[0].tags.corners;
    o.subdivision.holes = s.meshes[0].tags.holes;
    s.objects.push_back(o);
    s.environment.color = vec3(1);
    s.camera = default_camera_for(s);
    auto rs = prepare_render_scene(s, 24, 24);
    render_options options;
    options.spp = 1;
    options.quiet = true;
    render_stats stats;
    film f = render_image(*rs, options, stats);
    size_t hits = 0;
    for (float d : f.depth) hits += d < background_depth;
    EXPECT_GT(hits, 10u) << name << ": the default camera sees the shape";
    ++rendered;
  }
  EXPECT_EQ(rendered, 59u);
}

TEST(Render, GlassFurnace) {
  // A white rough glass cube under a uniform white sky: nothing absorbs, so every pixel is 1 (the
  // BSDF's energy scaling keeps rough refraction from losing light). So too for white mixes that
  // transmit in part: seen from inside, their opaque part reflects back in (it absorbed: 0.745).
  struct mix {
    float metallic, transmission, roughness;
  };
  for (mix m : {mix{0, 1, 0.3f}, mix{0, 0.5f, 0.5f}, mix{0.5f, 1, 0.5f}, mix{0, 0.5f, 0}}) {
    material_data glass;
    glass.base_color = {vec3(1), -1};
    glass.metallic = {m.metallic, -1, 0};
    glass.roughness = {m.roughness, -1, 0};
    glass.transmission = {m.transmission, -1, 0};
    glass.ior = {1.5f, -1, 0};
    render_stats stats;
    film f = render_furnace(glass, 32, 64, 64, stats);
    std::printf("furnace, metallic %.1f transmission %.1f roughness %.1f: mean %.4f\n", m.metallic, m.transmission,
                m.roughness, mean_color(f));
    EXPECT_NEAR(mean_color(f), 1, 0.02) << "metallic " << m.metallic << " transmission " << m.transmission;
  }
}

TEST(Render, CutoutsLetLightAndViewThrough) {
  // A cover quad (albedo 1) at height 0.5 over a floor (albedo 0.5): opaque, masked by a checkerboard
  // of holes (half its area), or blended at opacity 0.3.
  auto checker = std::make_shared<texture_image>();
  checker->width = checker->height = 8;
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) checker->texels.push_back(glm::vec4(1, 1, 1, (x + y) % 2 ? 1.0f : 0.0f));
  auto render = [&](alpha_mode mode, float opacity, bool textured, float camera_height) {
    scene_data s;
    s.meshes.push_back(ground_quad(10));
    polygon_mesh quad = ground_quad(3);
    quad.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    quad.face_uvs = {0, 1, 2, 3};
    s.meshes.push_back(quad);
    texture_data t;
    t.image = checker;
    t.transform.scale = {12, 12};
    s.textures.push_back(t);
    s.materials.push_back(diffuse(vec3(0.5f)));
    material_data cover = diffuse(vec3(1));
    cover.alpha = mode;
    cover.opacity = {opacity, textured ? 0 : -1, 3};
    s.materials.push_back(cover);
    object_data floor_object;
    floor_object.mesh = 0;
    floor_object.material = 0;
    s.objects.push_back(floor_object);
    object_data cover_object;
    cover_object.mesh = 1;
    cover_object.material = 1;
    cover_object.world_from_object = glm::translate(mat4(1), vec3(0, 0.5f, 0));
    s.objects.push_back(cover_object);
    light_data sun;
    sun.type = light_type::directional;
    sun.direction = glm::normalize(vec3(0.3f, -1, 0.2f));
    sun.irradiance = vec3(3);
    s.lights.push_back(sun);
    s.camera = camera_data{{0, camera_height, 0.001f}, {0, 0, 0}, {0, 0, -1}, 60};
    auto rs = prepare_render_scene(s, 32, 32);
    render_options options;
    options.spp = 64;
    options.max_bounces = 0;
    options.quiet = true;
    render_stats stats;
    return render_image(*rs, options, stats);
  };
  auto mean_albedo = [](const film& f) {
    double sum = 0;
    for (const vec3& a : f.albedo) sum += a.x;
    return sum / f.albedo.size();
  };
  // Seen from above, the albedo AOV is the fraction of camera samples that stop on the cover.
  EXPECT_NEAR(mean_albedo(render(alpha_mode::opaque, 1, false, 3)), 1.0, 1e-6);
  EXPECT_NEAR(mean_albedo(render(alpha_mode::mask, 1, true, 3)), 0.5 + 0.5 * 0.5, 0.02);
  EXPECT_NEAR(mean_albedo(render(alpha_mode::blend, 0.3f, false, 3)), 0.3 + 0.7 * 0.5, 0.02);
  // Z is the floor's depth from the camera through a cover that lets every ray by (it was measured
  // from the cover: 2.5).
  film through = render(alpha_mode::blend, 0, false, 3);
  EXPECT_NEAR(through.depth[16 * 32 + 16], 3, 1e-3);
  // Seen from under the cover, the floor gets the light the cover lets through.
  double lit = 0.5 / M_PI * 3 * std::abs(glm::normalize(vec3(0.3f, -1, 0.2f)).y);
  double opaque = mean_color(render(alpha_mode::opaque, 1, false, 0.25f));
  double masked = mean_color(render(alpha_mode::mask, 1, true, 0.25f));
  double blended = mean_color(render(alpha_mode::blend, 0.3f, false, 0.25f));
  std::printf("floor under the cover: opaque %.4f, masked %.4f, blended %.4f (unshadowed %.4f)\n", opaque, masked,
              blended, lit);
  EXPECT_EQ(opaque, 0);
  EXPECT_NEAR(masked, 0.5 * lit, 0.08 * lit);
  EXPECT_NEAR(blended, 0.7 * lit, 0.01 * lit);
}

TEST(Render, NoNanOrInfReachesTheFilm) {
  // A material whose colour is NaN (which no scene file can express) poisons every sample that
  // touches it: they are counted and dropped, and the film stays finite.
  scene_data s = lit_scene();
  s.materials[0].base_color.factor = vec3(std::nanf(""));
  auto rs = prepare_render_scene(s, 16, 16);
  render_options options;
  options.spp = 4;
  options.quiet = true;
  render_stats stats;
  film f = render_image(*rs, options, stats);
  EXPECT_GT(stats.nonfinite_samples, 0u);
  for (const vec3& c : f.color) ASSERT_TRUE(std::isfinite(c.x + c.y + c.z));
  // The AOVs too: the albedo is the NaN colour itself, even where the beauty's NaN was dropped.
  for (const std::vector<vec3>* aov : {&f.albedo, &f.normal, &f.geometric_normal})
    for (const vec3& c : *aov) ASSERT_TRUE(std::isfinite(c.x + c.y + c.z));
  for (float v : f.depth) ASSERT_TRUE(std::isfinite(v) || v == background_depth);
  for (float v : f.displacement) ASSERT_TRUE(std::isfinite(v));
}

TEST(Render, EmissiveQuadLightsLikeTheEquivalentRectLight) {
  // A 1 x 1 emissive quad 2 m up lights a floor point 2 m to the side as a rect light of the same
  // radiance does, also through a fully transparent cut-out plane in between (light sampling and
  // BSDF sampling must agree, and an emitter must not shadow its own samples).
  auto render = [](bool geometry, bool cutout) {
    scene_data s;
    s.meshes.push_back(ground_quad(5));
    s.materials.push_back(diffuse(vec3(0.8f)));
    object_data floor_object;
    floor_object.mesh = 0;
    floor_object.material = 0;
    s.objects.push_back(floor_object);
    if (geometry) {
      polygon_mesh lamp;
      lamp.positions = {{-0.5f, 2, -0.5f}, {0.5f, 2, -0.5f}, {0.5f, 2, 0.5f}, {-0.5f, 2, 0.5f}};
      lamp.face_sizes = {4};
      lamp.face_vertices = {0, 1, 2, 3};
      s.meshes.push_back(lamp);
      material_data glow = diffuse(vec3(0));
      glow.emission = {vec3(10), -1};
      s.materials.push_back(glow);
      object_data o;
      o.mesh = 1;
      o.material = 1;
      s.objects.push_back(o);
    } else {
      light_data rect;
      rect.type = light_type::rect;
      rect.center = {0, 2, 0};
      rect.u = {0.5f, 0, 0};
      rect.v = {0, 0, 0.5f};
      rect.radiance = vec3(10);
      s.lights.push_back(rect);
    }
    if (cutout) {
      s.meshes.push_back(ground_quad(5));
      material_data clear = diffuse(vec3(0.5f));
      clear.alpha = alpha_mode::blend;
      clear.opacity = {0, -1, 3};
      s.materials.push_back(clear);
      object_data o;
      o.mesh = int(s.meshes.size()) - 1;
      o.material = int(s.materials.size()) - 1;
      o.world_from_object = glm::translate(mat4(1), vec3(0, 1.9f, 0));
      s.objects.push_back(o);
    }
    s.camera = camera_data{{0, 1, -1.999f}, {0, 0, -2}, {0, 1, 0}, 2};
    auto rs = prepare_render_scene(s, 8, 8);
    render_options options;
    options.spp = 256;
    options.max_bounces = 0;
    options.quiet = true;
    render_stats stats;
    return mean_color(render_image(*rs, options, stats));
  };
  double rect = render(false, false), quad = render(true, false), through = render(true, true);
  std::printf("floor 2 m off the lamp: rect %.4f, emissive quad %.4f, through a cut-out %.4f\n", rect, quad, through);
  EXPECT_NEAR(quad, rect, 0.01 * rect);
  EXPECT_NEAR(through, rect, 0.01 * rect);
}

TEST(Render, OutputPathsAreCheckedBeforeRendering) {
  auto error_of = [](auto check, const std::string& path) {
    try {
      check(path);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("<no error>");
  };
  auto any = [](const std::string& p) { check_output_path(p); };
  auto exr = [](const std::string& p) { check_exr_output_path(p); };
  EXPECT_EQ(error_of(any, ""), "the output path is empty");
  EXPECT_NE(error_of(any, "/nonexistent/x.exr").find("output folder does not exist"), std::string::npos);
  EXPECT_NE(error_of(exr, "x.png").find("x.png: the render's 16 channels (beauty and AOVs) need an .exr file"), std::string::npos);
  EXPECT_EQ(error_of(exr, "x.EXR"), "<no error>");
  EXPECT_EQ(error_of(any, "x.png"), "<no error>");
  EXPECT_NE(error_of([](const std::string& p) { check_output_path(p, {".obj"}, "OBJ only"); }, "x.OBJ.exr").find("x.OBJ.exr: OBJ only"),
            std::string::npos);
}

}  // namespace

// A scene renders the same at any size: a box on a floor under a point light, scaled by 1e11 and by
// 1e-6 (the camera and light with it, the intensity by the square). At 1e11 the floor's normal, the
// cross product of 1e12-long edges, squared past a float's range and came out (0, 0, 0): the floor
// went black (a mean 40% down). At 1e-6 rays left 1e-4 off the surface, 10 times the box's size, so
// the floor lost the box's shadow.
TEST(Render, AScaledSceneRendersTheSame) {
  auto render_at = [](float scale) {
    scene_data s;
    s.meshes.push_back(ground_quad(10));
    polygon_mesh box;
    box.positions = {{-1, 0, -1}, {1, 0, -1}, {1, 0, 1}, {-1, 0, 1}, {-1, 2, -1}, {1, 2, -1}, {1, 2, 1}, {-1, 2, 1}};
    box.face_sizes = {4, 4, 4, 4, 4, 4};
    box.face_vertices = {0, 1, 2, 3, 7, 6, 5, 4, 0, 4, 5, 1, 1, 5, 6, 2, 2, 6, 7, 3, 3, 7, 4, 0};
    s.meshes.push_back(box);
    s.materials.push_back(diffuse(vec3(0.5f)));
    for (int mesh : {0, 1}) {
      object_data o;
      o.mesh = mesh;
      o.material = 0;
      o.world_from_object = glm::scale(mat4(1), vec3(scale));
      s.objects.push_back(o);
    }
    light_data light;
    light.position = vec3(3, 6, 2) * scale;
    light.intensity = vec3(40) * scale * scale;
    s.lights.push_back(light);
    s.camera = camera_data{vec3(0, 6, 12) * scale, {0, 0, 0}, {0, 1, 0}, 40};
    render_options options;
    options.spp = 4;
    options.max_bounces = 1;
    options.quiet = true;
    render_stats stats;
    return render_image(*prepare_render_scene(s, 32, 24), options, stats);
  };
  const film unit = render_at(1);
  const double unit_mean = mean_color(unit);
  ASSERT_GT(unit_mean, 0.05);
  for (float scale : {1e11f, 1e-6f}) {
    const film scaled = render_at(scale);
    double worst = 0;
    for (size_t i = 0; i < unit.color.size(); ++i) worst = std::max(worst, double(glm::length(scaled.color[i] - unit.color[i])));
    std::printf("scale %g: mean %.6f (at 1: %.6f), largest pixel difference %.2e\n", scale, mean_color(scaled), unit_mean, worst);
    EXPECT_NEAR(mean_color(scaled) / unit_mean, 1, 2e-3) << "scale " << scale;
    EXPECT_LT(worst, 0.05) << "scale " << scale;
  }
}
