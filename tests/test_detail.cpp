// Surface detail with known answers: bump and displaced normals against the analytic normal of a
// sine-displaced plane; bump converging to displacement as the amplitude shrinks; normal-map
// conventions; baked normal maps; silhouettes; the shadow-terminator fix.
#include "bump.h"
#include "normal_bake.h"
#include "enum_names.h"
#include "displacement.h"
#include "integrator.h"
#include "log.h"
#include "render_scene.h"
#include "scene_error.h"
#include "scene_loader.h"
#include "tessellation.h"
#include "texture_loader.h"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <filesystem>
#include <fstream>

using namespace relief;

namespace {

const float k = 2;  // periods across the texture

// h(u) = 0.5 + 0.5 sin(2 pi k u), constant in v.
std::shared_ptr<texture_image> sine_height(int width = 2048) {
  auto image = std::make_shared<texture_image>();
  image->width = width;
  image->height = 4;
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < width; ++x) {
      float u = (x + 0.5f) / width;
      float h = 0.5f + 0.5f * std::sin(2 * float(M_PI) * k * u);
      image->texels.push_back(glm::vec4(h, h, h, 1));
    }
  return image;
}

material_data sine_material(int texture, float scale) {
  material_data m;
  m.type = material_type::diffuse;
  m.height = {texture, {scale, -1, 0}, {0.5f, -1, 0}};
  return m;
}

// The normal of y = d(u) = scale/2 sin(2 pi k u) on the plane x = u, z = -v.
vec3 analytic_normal(float u, float scale) {
  float slope = 0.5f * scale * 2 * float(M_PI) * k * std::cos(2 * float(M_PI) * k * u);
  return glm::normalize(vec3(-slope, 1, 0));
}

TEST(Detail, BumpAndDisplacedNormalsMatchTheAnalyticNormal) {
  auto image = sine_height();
  std::vector<texture_binding> textures(1);
  textures[0].image = image.get();
  textures[0].width = image->width;
  textures[0].height = image->height;
  const float scale = 0.05f;
  material_data m = sine_material(0, scale);
  double worst_bump = 0, worst_displaced = 0;
  for (float u = 0.03f; u < 1; u += 0.0371f) {
    vec3 expected = analytic_normal(u, scale);
    bump_input b;
    b.n = {0, 1, 0};
    b.dpdu = {1, 0, 0};
    b.dpdv = {0, 0, -1};
    b.uv = {u, 0.5f};
    worst_bump = std::max(worst_bump, double(glm::length(bump_normal(m, textures, b) - expected)));
    displacement_input d;
    d.p = {u, 0, -0.5f};
    d.n = {0, 1, 0};
    d.dpdu = {1, 0, 0};
    d.dpdv = {0, 0, -1};
    d.uv = {u, 0.5f};
    displacement_output out = displace(m, textures, d);
    vec3 n = glm::normalize(glm::cross(out.dpdu, out.dpdv));
    worst_displaced = std::max(worst_displaced, double(glm::length(n - expected)));
    EXPECT_NEAR(out.p.y, 0.5f * scale * std::sin(2 * float(M_PI) * k * u), 1e-4f);
  }
  std::printf("sine plane: worst normal error, bump %.2e, displaced %.2e\n", worst_bump, worst_displaced);
  EXPECT_LT(worst_bump, 1e-3);
  EXPECT_LT(worst_displaced, 1e-3);
}

TEST(Detail, BumpStepsAreHalfATexelThroughTheUvTransform) {
  // The sine's texture (64 texels, 2 periods) tiled 8 times along u: 16 periods across the plane, 32
  // texels each. Half a texel is 1/1024 of the plane's u; taken in the texture's own UVs it was 4
  // texels, whose central differences flattened the slope by 10%.
  auto image = sine_height(64);
  std::vector<texture_binding> textures(1);
  textures[0].image = image.get();
  textures[0].width = image->width;
  textures[0].height = image->height;
  textures[0].transform.scale = {8, 1};
  const float scale = 0.005f, periods = 8 * k;
  const material_data m = sine_material(0, scale);
  double worst = 0;
  for (float u = 0.003f; u < 1; u += 0.00371f) {
    const float slope = 0.5f * scale * 2 * float(M_PI) * periods * std::cos(2 * float(M_PI) * periods * u);
    bump_input b;
    b.n = {0, 1, 0};
    b.dpdu = {1, 0, 0};
    b.dpdv = {0, 0, -1};
    b.uv = {u, 0.5f};
    const vec3 n = bump_normal(m, textures, b);
    worst = std::max(worst, double(std::abs(-n.x / n.y - slope)) / (0.5f * scale * 2 * float(M_PI) * periods));
  }
  std::printf("tiled sine: worst slope error %.4f of the peak slope\n", worst);
  EXPECT_LT(worst, 0.02);
}

// Magnified (many pixels to a texel), bump shading must stay continuous across texel edges. The
// central differences over half a texel each side vary smoothly there; the bilinear patch's own
// derivative (what one lookup with OpenImageIO's derivatives gives) is constant across a texel and
// jumps at its edges, which shows the texel grid as stair steps. That lookup made bump renders a
// quarter faster and was not adopted; this test is why.
TEST(Detail, MagnifiedBumpShadingShowsNoTexelSteps) {
  texture_image image;
  image.width = image.height = 8;
  for (int i = 0; i < 64; ++i) {
    float h = float((i * 37 + 11) % 17) / 16;  // uneven heights, so the slope changes at every texel edge
    image.texels.push_back(glm::vec4(h, h, h, 1));
  }
  std::vector<texture_binding> textures{bind_texture_file(
      make_mipmap(image, "bump_steps_" + stable_hash(image.texels.data(), image.texels.size() * 16), "test"))};
  textures[0].width = textures[0].height = 8;  // as the renderer binds it: the steps are half a texel
  const material_data m = sine_material(0, 0.05f);
  bump_input in;
  in.n = {0, 1, 0};
  in.dpdu = {1, 0, 0};
  in.dpdv = {0, 0, -1};  // footprint zero: the finest level, bilinear
  const int steps = 400;
  std::vector<double> change;
  vec3 previous(0);
  for (int i = 0; i <= steps; ++i) {  // across texels 2 to 6 at a fixed v
    in.uv = {(2.1f + 3.8f * i / steps) / 8, 3.3f / 8};
    vec3 n = bump_normal(m, textures, in);
    if (i > 0) change.push_back(glm::length(n - previous));
    previous = n;
  }
  double mean = 0, largest = 0;
  for (double c : change) mean += c / change.size(), largest = std::max(largest, c);
  std::printf("magnified bump: largest normal change per step %.2e, mean %.2e\n", largest, mean);
  EXPECT_GT(mean, 0);
  EXPECT_LT(largest, 10 * mean) << "the normal jumps at texel edges";
}

// The same through the whole tessellator: a one-quad plane displaced by the sine.
TEST(Detail, TessellatedDisplacementHasTheAnalyticNormals) {
  auto image = sine_height();
  std::vector<texture_binding> textures(1);
  textures[0].image = image.get();
  textures[0].width = image->width;
  textures[0].height = image->height;
  const float scale = 0.05f;
  material_data m = sine_material(0, scale);
  polygon_mesh plane;
  plane.positions = {{0, 0, 0}, {1, 0, 0}, {1, 0, -1}, {0, 0, -1}};
  plane.face_sizes = {4};
  plane.face_vertices = {0, 1, 2, 3};
  plane.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  plane.face_uvs = {0, 1, 2, 3};
  subdivision_settings s;
  s.scheme = subdivision_scheme::bilinear;
  s.adaptive = false;
  s.level = 7;
  displacement_settings d;
  d.displace = [&](const displacement_input& in) { return displace(m, textures, in); };
  triangle_mesh mesh = tessellate_subdivision(plane, s, dicing_settings{}, {}, "plane", nullptr, d);
  double worst = 0, worst_height = 0;
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    float u = mesh.uvs[v].x;
    worst = std::max(worst, double(glm::length(mesh.normals[v] - analytic_normal(u, scale))));
    worst_height = std::max(worst_height, double(std::abs(mesh.positions[v].y - 0.5f * scale * std::sin(2 * float(M_PI) * k * u))));
  }
  std::printf("tessellated sine plane: worst normal error %.2e, worst height error %.2e\n", worst, worst_height);
  EXPECT_LT(worst, 1e-3);
  EXPECT_LT(worst_height, 1e-4);
  EXPECT_FALSE(mesh.displacement.empty());
}

// A plane with the sine height under a grazing sun, seen from above.
scene_data sine_scene(float scale, detail_mode mode) {
  scene_data s;
  texture_data t;
  t.image = sine_height(1024);
  s.textures.push_back(t);
  material_data m = sine_material(0, scale);
  m.detail = mode;
  s.materials.push_back(m);
  polygon_mesh plane;
  plane.positions = {{-1, 0, 1}, {1, 0, 1}, {1, 0, -1}, {-1, 0, -1}};
  plane.face_sizes = {4};
  plane.face_vertices = {0, 1, 2, 3};
  plane.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  plane.face_uvs = {0, 1, 2, 3};
  s.meshes.push_back(plane);
  object_data o;
  o.mesh = 0;
  o.material = 0;
  o.subdivision.scheme = subdivision_scheme::none;
  s.objects.push_back(o);
  light_data sun;
  sun.type = light_type::directional;
  sun.direction = glm::normalize(vec3(-1, -0.25f, 0));  // 14 degrees above the horizon, across the ridges
  sun.irradiance = vec3(4);
  s.lights.push_back(sun);
  s.camera = camera_data{{0, 3, 0.01f}, {0, 0, 0}, {0, 0, -1}, 30};
  return s;
}

// Direct light only, quietly.
film render_direct(const render_scene& rs, int spp) {
  render_options options;
  options.spp = spp;
  options.max_bounces = 0;
  options.quiet = true;
  render_stats stats;
  return render_image(rs, options, stats);
}

film render_small(const scene_data& s, int spp = 8) { return render_direct(*prepare_render_scene(s, 64, 64), spp); }

double rmse(const film& a, const film& b) {
  double sum = 0;
  for (size_t i = 0; i < a.color.size(); ++i) {
    vec3 d = a.color[i] - b.color[i];
    sum += glm::dot(d, d) / 3;
  }
  return std::sqrt(sum / a.color.size());
}

TEST(Detail, BumpConvergesToDisplacementAsTheAmplitudeShrinks) {
  double previous = 1e30;
  for (float scale : {0.04f, 0.02f, 0.01f, 0.005f}) {
    film bump = render_small(sine_scene(scale, detail_mode::bump));
    film displaced = render_small(sine_scene(scale, detail_mode::displacement));
    double difference = rmse(bump, displaced);
    std::printf("amplitude %.3f: RMSE bump vs displacement %.5f\n", scale / 2, difference);
    EXPECT_LT(difference, previous);
    previous = difference;
  }
  // And bump really does something at the largest amplitude.
  EXPECT_GT(rmse(render_small(sine_scene(0.04f, detail_mode::bump)), render_small(sine_scene(0.04f, detail_mode::none))), 0.05);
}

TEST(Detail, BakedNormalMapMatchesBump) {
  // `normal` mode without a normal map bakes one from the height for the plane's UV metric (2).
  film bump = render_small(sine_scene(0.02f, detail_mode::bump), 16);
  film baked = render_small(sine_scene(0.02f, detail_mode::normal), 16);
  film none = render_small(sine_scene(0.02f, detail_mode::none), 16);
  double d = rmse(bump, baked), reference = rmse(bump, none);
  std::printf("baked normal map vs bump: RMSE %.5f (bump vs none %.5f)\n", d, reference);
  EXPECT_LT(d, 0.05 * reference);
}

TEST(Detail, BakeWarnsWhereUvChartsOverlap) {
  // A texel holds one normal: where UV charts overlap (here the plane's UVs run to 2, so each texel
  // lies under four places on it; cube.obj's six faces share one square), the bake can only average
  // their normals, and says so. (It did silently: normal differed from bump by 45% of the detail.)
  for (float reach : {1.0f, 2.0f}) {
    scene_data s = sine_scene(0.02f, detail_mode::normal);
    for (vec2& uv : s.meshes[0].uvs) uv *= reach;
    for (int run = 0; run < 2; ++run) {  // the first bakes, the second finds the bake cached
      clear_recorded_warnings();
      prepare_render_scene(s, 64, 64);
      bool warned = false;
      for (const std::string& w : recorded_warnings()) warned = warned || w.find("lies under more than one face") != std::string::npos;
      EXPECT_EQ(warned, reach > 1) << "UVs up to " << reach << ", run " << run;
    }
  }
}

TEST(Detail, BakedNormalMapMatchesBumpOnASubdivisionSurface) {
  // Spot (Catmull-Clark, a UV atlas with seams) with a low-frequency sine height: `normal` mode with no
  // normal map bakes the displaced limit surface's normals into Spot's own UV layout, and must render
  // as bump does, within noise, away from silhouettes. Seeds differ, so "within noise" is measured:
  // bump against bump with another seed.
  scene_data s = load_scene(std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/spot_scratches.json");
  texture_data sine;
  sine.name = "sine";
  sine.image = sine_height(256);
  sine.width = sine.height = 256;
  s.textures.push_back(sine);
  for (material_data& m : s.materials)
    if (m.name == "spot") m.height = {int(s.textures.size()) - 1, {0.03f, -1, 0}, {0.5f, -1, 0}};
  auto render = [&](detail_mode mode, uint32_t seed) {
    prepare_options options;
    options.dicing = scene_dicing_settings(s);
    options.detail = mode;
    auto rs = prepare_render_scene(s, 160, 120, options);
    render_options r;
    r.spp = 16;
    r.seed = seed;
    r.max_bounces = 2;
    r.quiet = true;
    render_stats stats;
    return render_image(*rs, r, stats);
  };
  film bump1 = render(detail_mode::bump, 1), bump2 = render(detail_mode::bump, 2);
  film normal2 = render(detail_mode::normal, 2);
  // Spot's pixels whose 5x5 neighbourhood is all Spot (whiter than the ground): away from silhouettes.
  std::vector<char> inside(size_t(160) * 120, 0);
  for (int y = 2; y < 118; ++y)
    for (int x = 2; x < 158; ++x) {
      bool all = true;
      for (int dy = -2; dy <= 2 && all; ++dy)
        for (int dx = -2; dx <= 2 && all; ++dx) all = bump1.albedo[size_t(y + dy) * 160 + x + dx].x > 0.5f;
      inside[size_t(y) * 160 + x] = all;
    }
  // The image, over 4x4 blocks of interior pixels; and the shading-normal AOV, which has almost no noise.
  auto block_rmse = [&](const film& a, const film& b) {
    double sum = 0;
    size_t count = 0;
    for (int by = 0; by + 4 <= 120; by += 4)
      for (int bx = 0; bx + 4 <= 160; bx += 4) {
        vec3 d(0);
        bool all = true;
        for (int y = by; y < by + 4; ++y)
          for (int x = bx; x < bx + 4; ++x) all = all && inside[size_t(y) * 160 + x], d += a.color[size_t(y) * 160 + x] - b.color[size_t(y) * 160 + x];
        if (!all) continue;
        d /= 16.0f;
        sum += glm::dot(d, d) / 3, ++count;
      }
    return std::sqrt(sum / std::max<size_t>(count, 1));
  };
  auto normal_difference = [&](const film& a, const film& b) {
    double sum = 0;
    size_t count = 0;
    for (size_t i = 0; i < inside.size(); ++i)
      if (inside[i]) sum += glm::length(a.normal[i] - b.normal[i]), ++count;
    return sum / std::max<size_t>(count, 1);
  };
  double baked = block_rmse(normal2, bump1), noise = block_rmse(bump2, bump1);
  film normal1 = render(detail_mode::normal, 1), none1 = render(detail_mode::none, 1);
  double normals_baked = normal_difference(normal1, bump1), normals_detail = normal_difference(none1, bump1);
  std::printf("Spot, away from silhouettes: image (4x4 blocks) baked normal map vs bump %.4f, bump vs bump with another seed %.4f; "
              "shading normals baked vs bump %.4f, none vs bump %.4f\n", baked, noise, normals_baked, normals_detail);
  EXPECT_LT(baked, 1.2 * noise);
  EXPECT_LT(normals_baked, 0.15 * normals_detail);
}

TEST(Detail, TriangleBudgetCoarsensACameraPressedAgainstADisplacedWall) {
  // The camera 1 mm from a displaced plane: at 1 px the adaptive rates would ask for far more
  // triangles than the budget; Relief coarsens the dicing, says so, and stays within it.
  scene_data s = sine_scene(0.02f, detail_mode::displacement);
  // A 32 x 32 grid of quads, so that the edges near the camera are long on screen.
  polygon_mesh grid;
  const int n = 32;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      grid.positions.push_back({-1 + 2.0f * i / n, 0, 1 - 2.0f * j / n});
      grid.uvs.push_back({float(i) / n, float(j) / n});
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      int v = j * (n + 1) + i;
      grid.face_sizes.push_back(4);
      for (int k : {v, v + 1, v + n + 2, v + n + 1}) grid.face_vertices.push_back(k), grid.face_uvs.push_back(k);
    }
  s.meshes[0] = grid;
  s.objects[0].name = "wall";
  // A second, small object far off: it is under its share of the budget and keeps its dicing.
  polygon_mesh box;
  box.positions = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1}, {-1, -1, 1}, {1, -1, 1}, {1, 1, 1}, {-1, 1, 1}};
  box.face_sizes = {4, 4, 4, 4, 4, 4};
  box.face_vertices = {0, 3, 2, 1, 4, 5, 6, 7, 0, 1, 5, 4, 2, 3, 7, 6, 1, 2, 6, 5, 0, 4, 7, 3};
  s.meshes.push_back(box);
  object_data far_box;
  far_box.name = "far box";
  far_box.mesh = 1;
  far_box.subdivision.scheme = subdivision_scheme::catmull_clark;
  far_box.world_from_object = glm::mat4(glm::mat3(0.1f));
  far_box.world_from_object[3] = glm::vec4(1.5f, 0.2f, -2.0f, 1);
  s.objects.push_back(far_box);
  s.camera = camera_data{{0.3f, 0.011f, 0.2f}, {0.5f, 0.0f, -0.3f}, {0, 1, 0}, 60};
  size_t far_box_alone = [&] {
    scene_data unlimited = s;
    unlimited.render.max_triangles = 4'000'000'000ULL;
    prepare_options o;
    o.dicing = scene_dicing_settings(unlimited);
    o.detail = detail_mode::displacement;
    return prepare_render_scene(unlimited, 256, 256, o)->objects[1].mesh.triangles.size();
  }();
  s.render.max_triangles = 200000;
  s.objects[0].subdivision.max_level = 12;  // up to 4096 segments per edge: 33 M triangles on this quad
  clear_recorded_warnings();
  prepare_options options;
  options.dicing = scene_dicing_settings(s);
  options.detail = detail_mode::displacement;
  auto rs = prepare_render_scene(s, 256, 256, options);
  std::vector<std::string> warnings = recorded_warnings();
  std::printf("triangles within the budget of %llu: %zu (%zu warnings)\n", (unsigned long long)s.render.max_triangles,
              rs->triangle_count, warnings.size());
  EXPECT_LE(rs->triangle_count, s.render.max_triangles);
  EXPECT_GT(rs->triangle_count, s.render.max_triangles / 4);  // coarsened, not flattened
  ASSERT_FALSE(warnings.empty());
  EXPECT_NE(warnings[0].find("over the budget of 200000"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("object 'wall'"), std::string::npos) << warnings[0];  // names the object it coarsens
  EXPECT_EQ(warnings.size(), 1u);
  EXPECT_EQ(rs->objects[1].mesh.triangles.size(), far_box_alone);  // the light object keeps its dicing
}

TEST(Detail, TriangleBudgetBelowTheCagesFloorSaysSo) {
  // Spot's cage has 2928 quads: no dicing rate makes fewer than 5856 triangles. The budget stops
  // coarsening there, warns once, and its error says so (it warned 8 times with the same count and
  // blamed fixed levels that no object had).
  scene_data s = parse_scene_json(R"({ "relief": 1, "render": { "max_triangles": 1000 },
    "objects": [ { "name": "spot", "mesh": "../assets/subdiv/keenan_spot/spot_quadrangulated.obj",
                   "subdivision": { "scheme": "catmull-clark" } } ] })",
                                  std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/x.json");
  s.camera = default_camera_for(s);
  clear_recorded_warnings();
  try {
    prepare_render_scene(s, 64, 64);
    ADD_FAILURE() << "5856 triangles passed a budget of 1000";
  } catch (const scene_error& e) {
    EXPECT_NE(std::string(e.what()).find("down to their cages' own faces"), std::string::npos) << e.what();
  }
  EXPECT_EQ(recorded_warnings().size(), 1u);
}

TEST(Detail, OnlyNormalMappedTessellationsCarryTangents) {
  // Vertex tangents are read by normal maps alone: other tessellations leave them out (16 bytes a
  // vertex, and a cache miss a hit); a normal-mapped one has the limit surface's UV-aligned dP/ds.
  auto tessellated = [](detail_mode mode) {
    scene_data s = sine_scene(0.02f, mode);
    s.objects[0].subdivision.scheme = subdivision_scheme::catmull_clark;
    s.materials[0].normal_map.texture = 0;  // any texture: only its presence matters here
    auto rs = prepare_render_scene(s, 64, 64);
    return rs->objects[0].mesh;
  };
  for (detail_mode mode : {detail_mode::none, detail_mode::bump, detail_mode::displacement})
    EXPECT_TRUE(tessellated(mode).tangents.empty()) << int(mode);
  triangle_mesh mapped = tessellated(detail_mode::normal);
  ASSERT_GT(mapped.positions.size(), 100u);
  ASSERT_EQ(mapped.tangents.size(), mapped.positions.size());
  for (const glm::vec4& t : mapped.tangents) {  // u runs along +x on this plane
    ASSERT_GT(glm::dot(glm::normalize(vec3(t)), vec3(1, 0, 0)), 0.999f);
    ASSERT_EQ(std::abs(t.w), 1.0f);
  }
}

TEST(Detail, MicrofacetNormalsKeepTheFurnaceWhite) {
  // A white plane with steep bumps (slopes up to 62 degrees) under a uniform white sky: the plane
  // should vanish, as it does without bumps. The bare perturbed normal loses the light its facets
  // would get from below the horizon (and the Conty term darkens it further); Schüssler's microsurface
  // keeps it.
  auto furnace = [](bool microfacet, bool shadowing) {
    scene_data s = sine_scene(0.6f, detail_mode::bump);
    s.lights.clear();
    s.environment.color = vec3(1);
    s.materials[0].base_color.factor = vec3(1);
    s.materials[0].microfacet_normals = microfacet;
    auto rs = prepare_render_scene(s, 48, 48);
    render_options options;
    options.spp = 16;
    options.max_bounces = 4;
    options.quiet = true;
    options.bump_shadowing = shadowing;
    render_stats stats;
    film f = render_image(*rs, options, stats);
    // The mean, and the darkest 6x6-pixel block (one bump period is ~20 pixels wide).
    double sum = 0, darkest = 1;
    for (const vec3& c : f.color) sum += c.y;
    for (int by = 0; by < 48; by += 6)
      for (int bx = 0; bx < 48; bx += 6) {
        double block = 0;
        for (int y = by; y < by + 6; ++y)
          for (int x = bx; x < bx + 6; ++x) block += f.color[size_t(y) * 48 + x].y;
        darkest = std::min(darkest, block / 36);
      }
    return std::make_pair(sum / f.color.size(), darkest);
  };
  auto [microfacet, microfacet_darkest] = furnace(true, true);
  auto [plain, plain_darkest] = furnace(false, false);
  auto [conty, conty_darkest] = furnace(false, true);
  std::printf("furnace mean (darkest block): microfacet %.4f (%.3f), perturbed normal %.4f (%.3f), with Conty term %.4f (%.3f)\n",
              microfacet, microfacet_darkest, plain, plain_darkest, conty, conty_darkest);
  EXPECT_NEAR(microfacet, 1, 0.005);
  EXPECT_GT(microfacet_darkest, 0.95);
  EXPECT_LT(plain_darkest, 0.8);
  EXPECT_LT(plain, 0.97);
  EXPECT_LT(conty, plain);
}

TEST(Detail, DirectxConventionWithAFlippedMapMatchesOpengl) {
  auto map = std::make_shared<texture_image>();
  map->width = map->height = 64;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      vec3 n = glm::normalize(vec3(0.4f * std::sin(x * 0.3f), 0.3f * std::cos(y * 0.2f), 1));
      map->texels.push_back(glm::vec4(n * 0.5f + 0.5f, 1));
    }
  auto flipped = std::make_shared<texture_image>(*map);
  for (glm::vec4& t : flipped->texels) t.y = 1 - t.y;
  auto normals = [&](std::shared_ptr<texture_image> image, normal_map_convention convention) {
    scene_data s = sine_scene(0.02f, detail_mode::normal);
    s.textures.push_back(texture_data{});
    s.textures.back().image = image;
    s.materials[0].normal_map = {1, {1, -1, 0}, convention};
    auto rs = prepare_render_scene(s, 32, 32);
    render_options options;
    options.spp = 4;
    options.max_bounces = 0;
    options.quiet = true;
    render_stats stats;
    return render_image(*rs, options, stats).normal;
  };
  auto a = normals(map, normal_map_convention::opengl);
  auto b = normals(flipped, normal_map_convention::directx);
  auto c = normals(map, normal_map_convention::directx);
  double same = 0, different = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    same = std::max(same, double(glm::length(a[i] - b[i])));
    different = std::max(different, double(glm::length(a[i] - c[i])));
  }
  EXPECT_LT(same, 1e-5);
  EXPECT_GT(different, 0.1);
}

TEST(Detail, ClosestHeightMapsDisplaceIntoStepsWithWalls) {
  // Two texels, 0 and 1, read `closest`: displaced, the plane is a step. Its analytic normals would
  // come from a slope of 0 everywhere (the wall shaded as flat as the treads: all normals straight
  // up); the normals follow the displaced triangles instead, so the walls face sideways.
  scene_data s = sine_scene(0.2f, detail_mode::displacement);
  auto step = std::make_shared<texture_image>();
  step->width = 2;
  step->height = 1;
  step->texels = {glm::vec4(0, 0, 0, 1), glm::vec4(1, 1, 1, 1)};
  s.textures[0].image = step;
  s.textures[0].interpolation = texture_interpolation::closest;
  auto rs = prepare_render_scene(s, 64, 64);
  const triangle_mesh& mesh = rs->objects[0].mesh;
  float sideways = 0, lowest = 1e30f, highest = -1e30f;
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    sideways = std::max(sideways, std::abs(glm::normalize(mesh.normals[v]).x));
    lowest = std::min(lowest, mesh.positions[v].y), highest = std::max(highest, mesh.positions[v].y);
  }
  std::printf("closest step: heights %.3f .. %.3f, the most sideways normal %.3f\n", lowest, highest, sideways);
  EXPECT_NEAR(highest - lowest, 0.2f, 0.01f);
  EXPECT_GT(sideways, 0.5f) << "the step's walls face along the plane (x)";
}

// Bumped, a `closest` height map's steps are lines at the texel edges, as wide as the footprint, and
// its treads are flat: with half-texel steps each side, every point reached an edge and the whole
// texel was sloped (a blurred, bilinear-looking relief).
TEST(Detail, ClosestHeightMapsBumpIntoEdgeLinesAndFlatTreads) {
  texture_image image;
  image.width = 4;
  image.height = 1;
  image.texels = {glm::vec4(0, 0, 0, 1), glm::vec4(1, 1, 1, 1), glm::vec4(0, 0, 0, 1), glm::vec4(1, 1, 1, 1)};
  std::vector<texture_binding> textures(1);
  textures[0].image = &image;
  textures[0].width = 4;
  textures[0].height = 1;
  textures[0].interpolation = texture_interpolation::closest;
  const material_data m = sine_material(0, 0.05f);
  bump_input in;
  in.n = {0, 1, 0};
  in.dpdu = {1, 0, 0};
  in.dpdv = {0, 0, -1};
  const float pixel = 1e-3f;  // a footprint of a thousandth of the plane, 1/250 of a texel
  in.footprint.duv_dx = {pixel, 0};
  in.footprint.duv_dy = {0, pixel};
  int tilted_treads = 0;
  for (float u = 0.01f; u < 1; u += 0.0173f) {
    const float to_edge = std::abs(u * 4 - std::round(u * 4)) / 4;  // in u
    if (to_edge < 4 * pixel) continue;
    in.uv = {u, 0.5f};
    if (bump_normal(m, textures, in) != in.n) ++tilted_treads;
  }
  EXPECT_EQ(tilted_treads, 0) << "points a footprint away from every texel edge stay flat";
  in.uv = {0.25f - 0.2f * pixel, 0.5f};  // on the edge from 0 up to 1, rising along u
  const vec3 edge = bump_normal(m, textures, in);
  EXPECT_LT(edge.x, -0.5f) << "the step's edge tilts the normal against the rise";
}

TEST(Detail, DisplacementChangesTheSilhouetteAndBumpDoesNot) {
  // A Catmull-Clark blob with the sine height, seen against the sky.
  auto coverage = [](detail_mode mode) {
    scene_data s = load_scene(std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/subdiv_creases.json");
    s.objects.resize(1);  // the smooth blob alone, no floor
    s.objects[0].world_from_object = mat4(1);
    texture_data t;
    t.image = sine_height(512);
    s.textures.push_back(t);
    s.materials[s.objects[0].material].height = {int(s.textures.size()) - 1, {0.15f, -1, 0}, {0.5f, -1, 0}};
    s.materials[s.objects[0].material].detail = mode;
    s.camera = camera_data{{0, 0, 3}, {0, 0, 0}, {0, 1, 0}, 30};
    auto rs = prepare_render_scene(s, 64, 64);
    render_options options;
    options.spp = 4;
    options.max_bounces = 0;
    options.quiet = true;
    render_stats stats;
    film f = render_image(*rs, options, stats);
    std::vector<bool> mask;
    for (float d : f.depth) mask.push_back(d < background_depth);
    return mask;
  };
  auto none = coverage(detail_mode::none), bump = coverage(detail_mode::bump), displaced = coverage(detail_mode::displacement);
  size_t bump_changes = 0, displaced_changes = 0;
  for (size_t i = 0; i < none.size(); ++i) bump_changes += none[i] != bump[i], displaced_changes += none[i] != displaced[i];
  std::printf("silhouette pixels changed: bump %zu, displacement %zu\n", bump_changes, displaced_changes);
  EXPECT_EQ(bump_changes, 0u);
  EXPECT_GT(displaced_changes, 20u);
}

TEST(Detail, TerminatorOffsetRemovesTheDarkBand) {
  // A coarse smooth-shaded blob (the lecture's method, one level: big flat facets with smooth
  // normals) under a low sun: without Hanika's offset, shadow rays from the facets hit the
  // neighbouring facets and the lit side shows dark triangles near the terminator.
  scene_data s = parse_scene_json(R"({ "relief": 1,
      "camera": { "from": [0, 0, 3.2], "to": [0, 0, 0], "yfov": 30 },
      "objects": [ { "mesh": "cube.obj", "subdivision": { "scheme": "catmull-clark", "method": "lecture", "level": 1 } } ],
      "lights": [ { "type": "directional", "direction": [-1, -0.1, -0.35], "irradiance": [3, 3, 3] } ] })",
                                  std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/terminator.json");
  auto rs = prepare_render_scene(s, 96, 96);
  auto dark_on_lit_side = [&](bool fix) {
    render_options options;
    options.spp = 16;
    options.max_bounces = 0;
    options.quiet = true;
    options.terminator_offset = fix;
    render_stats stats;
    film f = render_image(*rs, options, stats);
    vec3 to_sun = glm::normalize(vec3(1, 0.1f, 0.35f));
    size_t dark = 0, lit = 0;
    for (size_t i = 0; i < f.color.size(); ++i) {
      float cosine = glm::dot(f.normal[i], to_sun);
      // Where the shading says "lit", whichever way the flat facet faces.
      if (f.depth[i] >= background_depth || cosine < 0.15f) continue;
      ++lit;
      float expected = 0.8f / float(M_PI) * 3 * cosine;
      dark += f.color[i].x < 0.5f * expected;
    }
    return double(dark) / std::max<size_t>(lit, 1);
  };
  double without = dark_on_lit_side(false), with = dark_on_lit_side(true);
  std::printf("dark band: %.1f%% of lit pixels without the offset, %.1f%% with\n", 100 * without, 100 * with);
  EXPECT_GT(without, 0.01);
  EXPECT_LT(with, 0.3 * without);
}

TEST(Detail, TheCgbookcaseNormalMapIsDirectX) {
  // The shipped height and normal maps of one material: which green convention makes the normal
  // map tilt the same way as bump mapping of the height? The covariance of the tilts tells.
  std::string dir = std::string(RELIEF_SOURCE_DIR) + "/scenes/assets/textures/cgbookcase_scratched_gold_01/";
  auto normals = [&](detail_mode mode, normal_map_convention convention) {
    scene_data s = sine_scene(0.02f, mode);
    s.textures.clear();
    for (const char* file : {"Scratched_gold_01_1K_Height.png", "Scratched_gold_01_1K_Normal.png"}) {
      texture_data t;
      t.file = dir + file;
      t.colorspace = texture_colorspace::linear;
      t.image = load_texture_image(t.file, t.colorspace, "test", file);
      s.textures.push_back(t);
    }
    s.materials[0].height = {0, {0.02f, -1, 0}, {0.5f, -1, 0}};
    s.materials[0].normal_map = {1, {1, -1, 0}, convention};
    auto rs = prepare_render_scene(s, 96, 96);
    render_options options;
    options.spp = 4;
    options.max_bounces = 0;
    options.quiet = true;
    render_stats stats;
    return render_image(*rs, options, stats).normal;
  };
  auto bump = normals(detail_mode::bump, normal_map_convention::opengl);
  auto covariance = [&](const std::vector<vec3>& map, int axis) {
    double ab = 0, a = 0, b = 0;
    for (size_t i = 0; i < map.size(); ++i) ab += bump[i][axis] * map[i][axis], a += bump[i][axis], b += map[i][axis];
    double n = double(map.size());
    return ab / n - (a / n) * (b / n);
  };
  auto opengl = normals(detail_mode::normal, normal_map_convention::opengl);
  auto directx = normals(detail_mode::normal, normal_map_convention::directx);
  // On this plane u runs along +x and v along -z.
  double u_gl = covariance(opengl, 0), v_gl = covariance(opengl, 2), u_dx = covariance(directx, 0), v_dx = covariance(directx, 2);
  std::printf("tilt covariance with bump: opengl u %.2e v %.2e, directx u %.2e v %.2e\n", u_gl, v_gl, u_dx, v_dx);
  EXPECT_GT(u_gl, 0);
  EXPECT_GT(u_dx, 0);
  EXPECT_LT(v_gl, 0) << "read as OpenGL, the map tilts against the height's slope along v";
  EXPECT_GT(v_dx, 0) << "read as DirectX (green = -v), it tilts with it";
}

// Khronos' NormalTangentMirrorTest: cells of real bumps beside cells of the same bumps normal-mapped
// on flat quads, with mirrored UVs on some. Seen from the front, the shading normals of the two
// halves must agree; reading the map with the wrong green convention, or with tangents of the wrong
// handedness, breaks the agreement.
double mirror_test_mismatch(bool strip_tangents, normal_map_convention convention) {
  scene_data s = load_scene(std::string(RELIEF_SOURCE_DIR) + "/scenes/assets/gltf/NormalTangentMirrorTest/NormalTangentMirrorTest.glb");
  for (polygon_mesh& m : s.meshes)
    if (strip_tangents) m.tangents.clear();
  for (material_data& m : s.materials) m.normal_map.convention = convention;
  s.camera = camera_data{{0, 0, 3.2f}, {0, 0, 0}, {0, 1, 0}, 40};
  s.environment.color = vec3(1);
  const int size = 256;
  auto rs = prepare_render_scene(s, size, size);
  render_options options;
  options.spp = 4;
  options.max_bounces = 0;
  options.quiet = true;
  render_stats stats;
  film f = render_image(*rs, options, stats);
  // The best horizontal shift of the left half onto the right half: the RMSE of the normals there.
  double best = 1e30;
  for (int shift = 125; shift <= 150; ++shift) {
    double sum = 0;
    int n = 0;
    for (int y = 0; y < size; ++y)
      for (int x = 0; x + shift < size && x < size / 2; ++x) {
        vec3 a = f.normal[size_t(y) * size + x], b = f.normal[size_t(y) * size + x + shift];
        if (a == vec3(0) || b == vec3(0)) continue;
        sum += glm::dot(a - b, a - b), ++n;
      }
    best = std::min(best, std::sqrt(sum / std::max(n, 1)));
  }
  return best;
}

TEST(Detail, NormalTangentMirrorTestCellsAgree) {
  double with_tangents = mirror_test_mismatch(false, normal_map_convention::opengl);
  double generated = mirror_test_mismatch(true, normal_map_convention::opengl);
  double wrong_green = mirror_test_mismatch(false, normal_map_convention::directx);
  std::printf("NormalTangentMirrorTest, RMSE of the normals between the halves: glTF tangents %.4f, generated %.4f, "
              "wrong green %.4f\n", with_tangents, generated, wrong_green);
  EXPECT_LT(with_tangents, 0.5 * wrong_green);
  EXPECT_LT(generated, 0.5 * wrong_green);
}

TEST(Detail, VectorDisplacementAndSmoothNormals) {
  // Object space: a constant vector moves the point by scale times the vector.
  auto constant = std::make_shared<texture_image>();
  constant->width = constant->height = 2;
  constant->texels.assign(4, glm::vec4(0.1f, 0.3f, -0.2f, 1));
  std::vector<texture_binding> textures(1);
  textures[0].image = constant.get();
  material_data m;
  m.vector_displacement = {0, vector_space::object, {2, -1, 0}};
  displacement_input in;
  in.p = {1, 2, 3};
  in.n = {0, 1, 0};
  in.dpdu = {1, 0, 0};
  in.dpdv = {0, 0, -1};
  in.uv = {0.5f, 0.5f};
  displacement_output out = displace(m, textures, in);
  EXPECT_NEAR(glm::length(out.p - vec3(1.2f, 2.6f, 2.6f)), 0, 1e-6f);
  EXPECT_NEAR(out.amount, 0.6f, 1e-6f);
  // Tangent space: x along dP/du, y along dP/dv's side (here -z), z along the normal.
  m.vector_displacement.space = vector_space::tangent;
  out = displace(m, textures, in);
  EXPECT_NEAR(glm::length(out.p - vec3(1.2f, 2 - 0.4f, 3 - 0.6f)), 0, 1e-6f);

  // `smooth` displaced normals (from the displaced triangles) approach the analytic ones too.
  auto image = sine_height();
  textures[0].image = image.get();
  textures[0].width = image->width;
  textures[0].height = image->height;
  material_data sine = sine_material(0, 0.05f);
  polygon_mesh plane;
  plane.positions = {{0, 0, 0}, {1, 0, 0}, {1, 0, -1}, {0, 0, -1}};
  plane.face_sizes = {4};
  plane.face_vertices = {0, 1, 2, 3};
  plane.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  plane.face_uvs = {0, 1, 2, 3};
  subdivision_settings s;
  s.scheme = subdivision_scheme::bilinear;
  s.adaptive = false;
  s.level = 7;
  displacement_settings d;
  d.displace = [&](const displacement_input& x) { return displace(sine, textures, x); };
  d.normals = displaced_normals::smooth;
  triangle_mesh mesh = tessellate_subdivision(plane, s, dicing_settings{}, {}, "plane", nullptr, d);
  double worst = 0;
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    float u = mesh.uvs[v].x;
    if (u < 0.01f || u > 0.99f) continue;  // the plane's edge has one-sided neighbourhoods
    worst = std::max(worst, double(glm::length(mesh.normals[v] - analytic_normal(u, 0.05f))));
  }
  std::printf("smooth displaced normals: worst error %.2e\n", worst);
  EXPECT_LT(worst, 1e-2);  // measured 5.2e-3 at rate 128: the triangles' own slope error
  EXPECT_NEAR(displacement_bound(sine), 0.025f, 1e-6f);
}

}  // namespace

// The contract: any material parameter that takes a number also takes a texture. ior, alpha_cutoff,
// a normal map's strength and the displacements' scale and midlevel were numbers only ("expected a number").
TEST(Detail, IorCutoffAndStrengthTakeTextures) {
  auto image = std::make_shared<texture_image>();
  image->width = 2, image->height = 1;
  image->texels = {glm::vec4(1.2f, 0.3f, 0, 1), glm::vec4(1.8f, 0.7f, 0, 1)};  // u < 0.5 | u > 0.5
  std::vector<texture_binding> textures(1);
  textures[0].image = image.get();
  textures[0].width = 2, textures[0].height = 1;
  textures[0].wrap_u = textures[0].wrap_v = texture_wrap::clamp;
  material_data m;
  m.ior = {1, 0, 0};
  m.alpha = alpha_mode::mask;
  m.alpha_cutoff = {1, 0, 1};
  m.opacity = {0.5f, -1, 0};
  shading_uv left, right;
  left.uv = {0.1f, 0.5f}, right.uv = {0.9f, 0.5f};
  EXPECT_NEAR(eval_bsdf_params(m, textures, left).ior, 1.2f, 1e-5f);
  EXPECT_NEAR(eval_bsdf_params(m, textures, right).ior, 1.8f, 1e-5f);
  EXPECT_EQ(eval_opacity(m, textures, left), 1.0f) << "opacity 0.5 over a cutoff of 0.3";
  EXPECT_EQ(eval_opacity(m, textures, right), 0.0f) << "opacity 0.5 under a cutoff of 0.7";
  // The scene format reads all three as texture names.
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "relief_textured_numbers";
  fs::create_directories(dir);
  {
    auto out = OIIO::ImageOutput::create("t.exr");
    OIIO::ImageSpec spec(2, 1, 3, OIIO::TypeDesc::FLOAT);
    const float texels[6] = {1.2f, 0.3f, 0, 1.8f, 0.7f, 0};
    ASSERT_TRUE(out->open((dir / "t.exr").string(), spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, texels));
    out->close();
  }
  std::ofstream(dir / "s.json") << R"({ "relief": 1, "textures": { "t": { "file": "t.exr" } },
    "materials": { "m": { "ior": "t", "alpha_mode": "mask", "alpha_cutoff": "t", "normal_map": { "texture": "t", "strength": "t" },
                          "height": { "texture": "t", "scale": "t", "midlevel": "t" },
                          "vector_displacement": { "texture": "t", "scale": "t" } } } })";
  scene_data s = load_scene((dir / "s.json").string());
  ASSERT_EQ(s.materials.size(), 1u);
  EXPECT_EQ(s.materials[0].ior.texture, 0);
  EXPECT_EQ(s.materials[0].alpha_cutoff.texture, 0);
  EXPECT_EQ(s.materials[0].normal_map.strength.texture, 0);
  EXPECT_EQ(s.materials[0].height.scale.texture, 0);
  EXPECT_EQ(s.materials[0].height.midlevel.texture, 0);
  EXPECT_EQ(s.materials[0].vector_displacement.scale.texture, 0);
  fs::remove_all(dir);
}

// A height's scale and midlevel, and a vector displacement's scale, may be textures: d = s(uv) *
// (h(uv) - m(uv)), with its slope by the product rule. A ramp s = u over a constant height of 1 has
// d = u and dd/du = 1; a ramp midlevel under a constant height of 1, d = 1 - u and dd/du = -1.
TEST(Detail, DisplacementScaleAndMidlevelTakeTextures) {
  auto ramp = std::make_shared<texture_image>();   // u across 64 texels (texel centres at (i + 0.5) / 64)
  auto level = std::make_shared<texture_image>();  // 1 in R, 0.5 in G
  ramp->width = 64, ramp->height = 1, level->width = level->height = 1;
  for (int i = 0; i < 64; ++i) ramp->texels.push_back(glm::vec4((i + 0.5f) / 64));
  level->texels = {glm::vec4(1, 0.5f, 0.5f, 1)};
  std::vector<texture_binding> textures(2);
  textures[0].image = ramp.get(), textures[0].width = 64, textures[0].height = 1;
  textures[1].image = level.get(), textures[1].width = textures[1].height = 1;
  for (texture_binding& t : textures) t.wrap_u = t.wrap_v = texture_wrap::clamp;
  auto displaced = [&](const material_data& m, float u) {
    displacement_input in;
    in.p = {u, 0, 0}, in.n = {0, 0, 1}, in.dpdu = {1, 0, 0}, in.dpdv = {0, 1, 0}, in.uv = {u, 0.5f};
    return displace(m, textures, in);
  };
  material_data scaled;
  scaled.height = {1, {1, 0, 0}, {0, -1, 0}};  // h = 1 (R), scale = the ramp
  material_data shifted;
  shifted.height = {1, {1, -1, 0}, {1, 0, 0}};  // h = 1, scale 1, midlevel = the ramp
  for (float u : {0.25f, 0.5f, 0.7f}) {
    displacement_output a = displaced(scaled, u);
    EXPECT_NEAR(a.amount, u, 1e-4f);
    EXPECT_NEAR(a.dpdu.z, 1, 1e-3f) << "the scale's slope";
    // Height 1 (level's R) less a ramp midlevel: d = 1 - u.
    displacement_output b = displaced(shifted, u);
    EXPECT_NEAR(b.amount, 1 - u, 1e-4f);
    EXPECT_NEAR(b.dpdu.z, -1, 1e-3f) << "the midlevel's slope";
    // Bump mapping reads the same function: its normal tilts by the slope.
    bump_input bi;
    bi.n = {0, 0, 1}, bi.dpdu = {1, 0, 0}, bi.dpdv = {0, 1, 0}, bi.uv = {u, 0.5f};
    vec3 n = bump_normal(scaled, textures, bi);
    EXPECT_NEAR(n.x, -1 / std::sqrt(2.0f), 2e-3f);
  }
  material_data vector;
  vector.vector_displacement = {1, vector_space::object, {1, 0, 0}};
  EXPECT_NEAR(displaced(vector, 0.5f).p.z, 0.5f * 0.5f, 1e-4f) << "level's z = 0.5 times the ramp's 0.5";
}

// A tangent-space vector displacement's x runs along increasing texture u and y along v, whatever the
// patch's own (u, v) (the README's frame, as normal maps and Cycles): on a plane with UVs rotated by 90
// degrees (texture u along -z) or mirrored (u along -x), (0.1, 0, 0) moved 0.1 along dP/du, +x, in both;
// and the map's own UV transform turns them on (rotated 180 degrees, (0.1, 0, 0) moved along -x).
TEST(Detail, TangentVectorDisplacementFollowsTheUVs) {
  texture_image constant;
  constant.width = constant.height = 2;
  std::vector<texture_binding> textures(1);
  textures[0].image = &constant, textures[0].width = textures[0].height = 2;
  material_data m;
  m.vector_displacement = {0, vector_space::tangent, {1, -1, 0}};
  struct placement {
    const char* name;
    vec2 duv_du, duv_dv;  // the patch runs along +x (u) and -z (v)
    vec3 along_u, along_v;
  };
  for (placement p : {placement{"plain", {1, 0}, {0, 1}, {1, 0, 0}, {0, 0, -1}},
                      placement{"rotated", {0, -1}, {1, 0}, {0, 0, -1}, {-1, 0, 0}},
                      placement{"mirrored", {-1, 0}, {0, 1}, {-1, 0, 0}, {0, 0, -1}},
                      // The map's own transform turns its axes too: rotated 180 degrees, its s
                      // runs along -u and its t along -v (as the texels it reads there).
                      placement{"map rotated 180", {1, 0}, {0, 1}, {-1, 0, 0}, {0, 0, 1}},
                      placement{"map mirrored in s", {1, 0}, {0, 1}, {-1, 0, 0}, {0, 0, -1}}}) {
    textures[0].transform = {};
    if (std::string(p.name) == "map rotated 180") textures[0].transform.rotation = 180;
    if (std::string(p.name) == "map mirrored in s") textures[0].transform.scale = {-1, 1};
    displacement_input in;
    in.p = {0, 0, 0}, in.n = {0, 1, 0}, in.dpdu = {1, 0, 0}, in.dpdv = {0, 0, -1};
    in.uv = {0.5f, 0.5f}, in.duv_du = p.duv_du, in.duv_dv = p.duv_dv;
    constant.texels.assign(4, glm::vec4(0.1f, 0, 0, 1));
    EXPECT_NEAR(glm::length(displace(m, textures, in).p - 0.1f * p.along_u), 0, 1e-6f) << p.name << ": x along u";
    constant.texels.assign(4, glm::vec4(0, 0.1f, 0, 1));
    EXPECT_NEAR(glm::length(displace(m, textures, in).p - 0.1f * p.along_v), 0, 1e-6f) << p.name << ": y along v";
    constant.texels.assign(4, glm::vec4(0, 0, 0.1f, 1));
    displacement_output up = displace(m, textures, in);
    EXPECT_NEAR(glm::length(up.p - vec3(0, 0.1f, 0)), 0, 1e-6f) << p.name << ": z along N";
    EXPECT_NEAR(up.amount, 0.1f, 1e-6f) << p.name;
  }
}

// A vector displacement's slope enters the displaced derivatives, so the analytic normal sees it (the
// Embree back end and the normal bake shade with it): V = (0, 0, a u) on a plane is the height ramp
// h = u of scale a, normal (-a, 0, 1) / |.|, in either space. A ramp along x stretches dP/du by 1 + a
// and one along y shears it. Before, dP/du and dP/dv stayed the plane's: the normal (0, 0, 1).
TEST(Detail, VectorDisplacementSlopeEntersTheNormal) {
  // Texture 0, the vector: channel c holds u (texel centres at (i + 0.5) / 64) times `along`'s c.
  // Texture 1, the height: u in every channel.
  texture_image ramp, height_ramp;
  ramp.width = height_ramp.width = 64, ramp.height = height_ramp.height = 1;
  std::vector<texture_binding> textures(2);
  textures[0].image = &ramp, textures[1].image = &height_ramp;
  for (texture_binding& t : textures) t.width = 64, t.height = 1, t.wrap_u = t.wrap_v = texture_wrap::clamp;
  auto fill = [&](vec3 along) {
    ramp.texels.clear();
    for (int i = 0; i < 64; ++i) ramp.texels.push_back(glm::vec4(along * ((i + 0.5f) / 64), 1));
  };
  for (int i = 0; i < 64; ++i) height_ramp.texels.push_back(glm::vec4((i + 0.5f) / 64));
  const float a = 0.5f;
  auto at = [](float u) {
    displacement_input in;
    in.p = {u, 0.5f, 0}, in.n = {0, 0, 1}, in.dpdu = {1, 0, 0}, in.dpdv = {0, 1, 0}, in.uv = {u, 0.5f};
    return in;
  };
  auto normal = [](const displacement_output& out) { return glm::normalize(glm::cross(out.dpdu, out.dpdv)); };
  material_data height;
  height.height = {1, {a, -1, 0}, {0, -1, 0}};
  const vec3 expected = glm::normalize(vec3(-a, 0, 1));
  for (vector_space space : {vector_space::object, vector_space::tangent}) {
    const char* name = enum_to_name(space);
    material_data vd;
    vd.vector_displacement = {0, space, {a, -1, 0}};
    for (float u : {0.25f, 0.5f, 0.7f}) {
      fill({0, 0, 1});
      displacement_output lifted = displace(vd, textures, at(u)), ramped = displace(height, textures, at(u));
      EXPECT_NEAR(glm::length(normal(lifted) - expected), 0, 1e-3f) << name << " at u = " << u;
      EXPECT_NEAR(glm::length(normal(lifted) - normal(ramped)), 0, 1e-4f) << name << " as the height ramp";
      EXPECT_NEAR(lifted.amount, ramped.amount, 1e-5f) << name;
      fill({1, 0, 0});
      EXPECT_NEAR(glm::length(displace(vd, textures, at(u)).dpdu - vec3(1 + a, 0, 0)), 0, 1e-3f) << name << ": stretched";
      fill({0, 1, 0});
      EXPECT_NEAR(glm::length(displace(vd, textures, at(u)).dpdu - vec3(1, a, 0)), 0, 1e-3f) << name << ": sheared";
    }
  }
  // Through rotated UVs (texture u along -z, the patch's v): the surface y = a s = -a z, normal (0, 1, a) / |.|.
  fill({0, 0, 1});
  material_data vd;
  vd.vector_displacement = {0, vector_space::tangent, {a, -1, 0}};
  displacement_input in;
  in.p = {0.5f, 0, -0.4f}, in.n = {0, 1, 0}, in.dpdu = {1, 0, 0}, in.dpdv = {0, 0, -1};
  in.uv = {0.4f, 0.5f}, in.duv_du = {0, -1}, in.duv_dv = {1, 0};
  EXPECT_NEAR(glm::length(normal(displace(vd, textures, in)) - glm::normalize(vec3(0, 1, a))), 0, 1e-3f) << "rotated UVs";
  // On a cylinder of radius 1 (u the angle, v the axis) a constant tangent-space (c, 0, d) moves P to
  // (1 + d) N + c T, whose dP/du is (1 + d) T - c N: the frame turns with the surface.
  ramp.texels.assign(64, glm::vec4(0.1f, 0, 0.2f, 1));
  const float theta = 0.7f;
  const vec3 n(std::cos(theta), std::sin(theta), 0), t(-std::sin(theta), std::cos(theta), 0);
  in.p = n, in.n = n, in.dpdu = t, in.dpdv = {0, 0, 1}, in.dndu = t, in.dndv = {0, 0, 0};
  in.uv = {0.5f, 0.5f}, in.duv_du = {1, 0}, in.duv_dv = {0, 1};
  vd.vector_displacement.scale.factor = 1;
  displacement_output wrapped = displace(vd, textures, in);
  EXPECT_NEAR(glm::length(wrapped.p - (1.2f * n + 0.1f * t)), 0, 1e-6f);
  EXPECT_NEAR(glm::length(wrapped.dpdu - (1.2f * t - 0.1f * n)), 0, 1e-5f) << "the cylinder's dP/du";
  EXPECT_NEAR(glm::length(wrapped.dpdv - vec3(0, 0, 1)), 0, 1e-6f);
}

// Heights are in object units, in every mode, as Cycles' object-space displacement: a plane with a
// height ramp (d = 0.1 u, u across its 2 object units) has the world slope 0.05 sy / sx under a scale
// (sx, sy, sz). Bump used the height in world units (0.025 at scale 2, where displacement gave 0.05),
// and the baked normal map ignored a stretch along u (0.05 at scale (3, 1, 1), for 0.0167).
TEST(Detail, HeightsAreInObjectUnitsInEveryMode) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "relief_height_units";
  fs::create_directories(dir);
  {
    auto out = OIIO::ImageOutput::create("ramp.exr");
    OIIO::ImageSpec spec(256, 1, 1, OIIO::TypeDesc::FLOAT);
    std::vector<float> texels;
    for (int i = 0; i < 256; ++i) texels.push_back((i + 0.5f) / 256);
    ASSERT_TRUE(out->open((dir / "ramp.exr").string(), spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, texels.data()));
    out->close();
  }
  struct placement {
    const char* scale;
    float sx, sy;
  };
  for (placement p : {placement{"[2, 2, 2]", 2, 2}, placement{"[1, 3, 1]", 1, 3}, placement{"[3, 1, 1]", 3, 1}}) {
    std::ofstream(dir / "s.json") << R"({ "relief": 1,
      "camera": { "from": [0, 5, 0], "to": [0, 0, 0], "up": [0, 0, -1], "yfov": 6 },
      "textures": { "h": { "file": "ramp.exr", "colorspace": "linear", "wrap": "clamp" } },
      "materials": { "m": { "type": "diffuse", "height": { "texture": "h", "scale": 0.1, "midlevel": 0 } } },
      "objects": [ { "material": "m", "transform": { "scale": )" << p.scale << R"( },
                     "mesh": { "positions": [[-1, 0, 1], [1, 0, 1], [1, 0, -1], [-1, 0, -1]], "faces": [[0, 1, 2, 3]],
                               "uvs": [[0, 0], [1, 0], [1, 1], [0, 1]] } } ] })";
    scene_data s = load_scene((dir / "s.json").string());
    const float slope = 0.05f * p.sy / p.sx, expected = -slope / std::sqrt(1 + slope * slope);
    for (detail_mode mode : {detail_mode::displacement, detail_mode::bump, detail_mode::normal}) {
      prepare_options prepare = scene_prepare_options(s);
      prepare.detail = mode;
      film f = render_direct(*prepare_render_scene(s, 8, 8, prepare), 2);
      double nx = 0;
      for (vec3 n : f.normal) nx += n.x / f.normal.size();
      EXPECT_NEAR(nx, expected, 0.002) << "scale " << p.scale << ", " << enum_to_name(mode);
      if (mode == detail_mode::displacement) {
        // The AOV gives the world distance: 0.1 u sy at the centre (u = 0.5).
        EXPECT_NEAR(f.displacement[4 * 8 + 4], 0.05f * p.sy, 0.002f * p.sy) << "scale " << p.scale;
      }
    }
  }
  fs::remove_all(dir);
}

// The bake's cache key follows what changes a tangent-space bake: a stretch or a mirror of the
// placement, not a rotation or a uniform scale (a rotated instance re-baked).
TEST(Detail, NormalBakeKeyFollowsTheStretchOnly) {
  polygon_mesh cage;
  cage.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  cage.face_sizes = {4};
  cage.face_vertices = {0, 1, 2, 3};
  material_data m;
  m.height.texture = 0;
  auto key = [&](glm::mat3 placement) {
    normal_bake_settings settings;
    settings.world_from_object = placement;
    return normal_bake_key(cage, subdivision_settings{}, m, {"t"}, settings);
  };
  const glm::mat3 rotated(glm::rotate(glm::mat4(1), 0.8f, glm::normalize(vec3(1, 2, 3))));
  EXPECT_EQ(key(glm::mat3(1)), key(rotated * 2.5f)) << "a rotation and a uniform scale";
  EXPECT_NE(key(glm::mat3(1)), key(glm::mat3(glm::scale(glm::mat4(1), vec3(3, 1, 1))))) << "a stretch";
  EXPECT_NE(key(glm::mat3(1)), key(glm::mat3(glm::scale(glm::mat4(1), vec3(-1, 1, 1))))) << "a mirror";
}

namespace {

// A relief over the texture's own (s, t): h = 0.5 + 0.2 sin(2 pi a s + 0.4) + 0.2 cos(2 pi b t + 0.7)
// with (a, b) = `periods`, whole numbers, so any transform of the UVs reads it seamlessly with the
// repeat wrap.
float relief_height(float s, float t, vec2 periods) {
  const float tau = 2 * float(M_PI);
  return 0.5f + 0.2f * std::sin(tau * periods.x * s + 0.4f) + 0.2f * std::cos(tau * periods.y * t + 0.7f);
}
vec2 relief_gradient(float s, float t, vec2 periods) {
  const float tau = 2 * float(M_PI);
  return {0.2f * tau * periods.x * std::cos(tau * periods.x * s + 0.4f), -0.2f * tau * periods.y * std::sin(tau * periods.y * t + 0.7f)};
}
// The tangent-space normal (x along increasing s, y along t) of the relief displaced by `scale` where
// |dP/ds| = |dP/dt| = metric, for a height gradient g.
vec3 relief_normal(vec2 g, float scale, float metric) { return glm::normalize(vec3(-g * scale / metric, 1)); }
std::shared_ptr<texture_image> relief_image(int size, bool normal_map, float scale, float metric, vec2 periods = {1, 2}) {
  auto image = std::make_shared<texture_image>();
  image->width = image->height = size;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const float s = (x + 0.5f) / size, t = 1 - (y + 0.5f) / size;  // row 0 at the top
      if (!normal_map) {
        const float h = relief_height(s, t, periods);
        image->texels.push_back(glm::vec4(h, h, h, 1));
      } else {
        image->texels.push_back(glm::vec4(relief_normal(relief_gradient(s, t, periods), scale, metric) * 0.5f + 0.5f, 1));
      }
    }
  return image;
}

// The sine_scene plane (|dP/du| = |dP/dv| = 2) with the relief as a height (texture 0) and as the
// normal map of the same relief (texture 1), both read through `transform`.
scene_data relief_scene(detail_mode mode, const uv_transform& transform, subdivision_scheme scheme) {
  scene_data s = sine_scene(0.1f, mode);
  s.textures.assign(2, texture_data{});
  s.textures[0].image = relief_image(128, false, 0.1f, 2);
  s.textures[1].image = relief_image(128, true, 0.1f, 2);
  for (texture_data& t : s.textures) t.transform = transform, t.width = t.height = 128;
  s.materials[0].height = {0, {0.1f, -1, 0}, {0.5f, -1, 0}};
  s.materials[0].normal_map = {1, {1, -1, 0}, normal_map_convention::opengl};
  s.objects[0].subdivision.scheme = scheme;
  return s;
}

// The mean length of the difference between two renders' shading normals, over the pixels both hit.
double mean_normal_difference(const film& a, const film& b) {
  double sum = 0;
  size_t count = 0;
  for (size_t i = 0; i < a.normal.size(); ++i)
    if (a.normal[i] != vec3(0) && b.normal[i] != vec3(0)) sum += glm::length(a.normal[i] - b.normal[i]), ++count;
  return count ? sum / count : 1e30;
}

}  // namespace

// A normal map read through a rotated or mirrored UV transform tilts the normal along the texture's
// own s and t, as bump mapping of the same relief through the same transform does: on a plain mesh (the
// triangle's dP/du), a subdivision surface (vertex tangents) and Embree's subdivision (the limit
// surface's UV-aligned tangent). Before, the frame ignored the transform: at 180 degrees the normal
// map tilted against bump (by twice the detail), at 90 it tilted along the wrong axis.
TEST(Detail, NormalMapsFollowTheUvTransform) {
  struct transform_case {
    const char* name;
    float rotation;
    vec2 scale;
  };
  for (subdivision_backend backend : {subdivision_backend::osd, subdivision_backend::embree})
    for (subdivision_scheme scheme : {subdivision_scheme::none, subdivision_scheme::catmull_clark}) {
      if (backend == subdivision_backend::embree && scheme == subdivision_scheme::none) continue;  // a plain mesh
      for (transform_case c : {transform_case{"identity", 0, {1, 1}}, transform_case{"rotated 180", 180, {1, 1}},
                               transform_case{"rotated 90", 90, {1, 1}}, transform_case{"rotated 30", 30, {1, 1}},
                               transform_case{"mirrored in u", 0, {-1, 1}}, transform_case{"mirrored in v, rotated 45", 45, {1, -1}}}) {
        uv_transform transform;
        transform.rotation = c.rotation, transform.scale = c.scale, transform.offset = {0.25f, 0.1f};
        auto render = [&](detail_mode mode) {
          prepare_options options;
          options.detail = mode;
          options.backend = backend;
          return render_direct(*prepare_render_scene(relief_scene(mode, transform, scheme), 48, 48, options), 2);
        };
        const film bump = render(detail_mode::bump), normal = render(detail_mode::normal), none = render(detail_mode::none);
        const double mismatch = mean_normal_difference(normal, bump), detail = mean_normal_difference(none, bump);
        std::printf("%s, %s, %s: shading normals normal map vs bump %.5f (the detail: none vs bump %.5f)\n",
                    enum_to_name(backend), enum_to_name(scheme), c.name, mismatch, detail);
        EXPECT_GT(detail, 0.03) << c.name;
        EXPECT_LT(mismatch, 0.05 * detail) << enum_to_name(backend) << ", " << enum_to_name(scheme) << ", " << c.name;
      }
    }
}

namespace {

// A height image as the renderer reads a file's: MIP-mapped, through OpenImageIO's TextureSystem,
// whose filtered lookups give the bilinear patch's own derivatives.
texture_data mipmapped(std::shared_ptr<texture_image> image, const std::string& name) {
  texture_data t;
  t.name = name;
  t.width = image->width, t.height = image->height;
  t.mipmap_file = make_mipmap(*image, name + "_" + stable_hash(image->texels.data(), image->texels.size() * 16), "test");
  t.image = image;
  return t;
}

}  // namespace

// The bake's height gradient is centred on each texel: central differences of the texels, as bump's
// half-texel steps give, not the one-sided difference of the bilinear cell beyond the texel centre
// (OpenImageIO's derivative there, which displace() returns): that put every baked slope half a texel
// off, and the image shifted by half a texel against bump (0.05 of the detail on this relief).
TEST(Detail, BakedGradientIsCentredOnTheTexel) {
  const int size = 128;
  const float scale = 0.25f;
  const vec2 periods(4, 3);
  auto image = relief_image(size, false, 0, 1, periods);
  texture_data t = mipmapped(image, "bake_centred");
  texture_binding b = bind_texture_file(t.mipmap_file);
  b.width = b.height = size;
  std::vector<texture_binding> textures{b};
  material_data m = sine_material(0, scale);
  scene_data s = sine_scene(scale, detail_mode::normal);  // its plane: |dP/du| = |dP/dv| = 2
  normal_bake_settings settings;
  settings.resolution = size;
  auto baked = bake_normal_map(s.meshes[0], s.objects[0].subdivision, m, textures, settings, "plane");
  ASSERT_EQ(baked->width, size);
  auto h = [&](int x, int y) { return image->texels[size_t((y + size) % size) * size + size_t((x + size) % size)].x; };
  double central = 0, one_sided = 0, analytic = 0, detail = 0;
  for (int y = 1; y + 1 < size; ++y)
    for (int x = 1; x + 1 < size; ++x) {
      const vec3 c = glm::normalize(2.0f * vec3(baked->texels[size_t(y) * size + x]) - 1.0f);
      // Per unit of s and t; t runs up, the rows down.
      const vec2 centred = vec2(h(x + 1, y) - h(x - 1, y), h(x, y - 1) - h(x, y + 1)) * (0.5f * size);
      // OpenImageIO's at a texel centre: the cells to the right and below (its t runs down).
      const vec2 beyond = vec2(h(x + 1, y) - h(x, y), h(x, y) - h(x, y + 1)) * float(size);
      const float u = (x + 0.5f) / size, v = 1 - (y + 0.5f) / size;
      central = std::max(central, double(glm::length(c - relief_normal(centred, scale, 2))));
      one_sided = std::max(one_sided, double(glm::length(c - relief_normal(beyond, scale, 2))));
      analytic = std::max(analytic, double(glm::length(c - relief_normal(relief_gradient(u, v, periods), scale, 2))));
      detail = std::max(detail, double(glm::length(c - vec3(0, 0, 1))));
    }
  std::printf("baked normals, worst difference from: central differences %.2e, the analytic normal %.2e, one-sided "
              "differences %.2e (the detail %.3f)\n", central, analytic, one_sided, detail);
  EXPECT_GT(detail, 0.2);
  EXPECT_LT(central, 1e-4);
  EXPECT_LT(analytic, 0.01 * detail);
  EXPECT_GT(one_sided, 0.02 * detail);  // the two really differ on this relief
}

// And so `normal` mode with the bake renders as bump does, on heights read through the TextureSystem:
// the mean difference of the shading normals, against the detail's own size (none vs bump).
TEST(Detail, NormalModeWithTheBakeMatchesBumpOnAFileTexture) {
  auto render = [](detail_mode mode) {
    scene_data s = sine_scene(0.08f, mode);
    s.textures = {mipmapped(relief_image(256, false, 0, 1, {8, 6}), "bake_vs_bump")};
    s.camera = camera_data{{0, 1.2f, 0.01f}, {0, 0, 0}, {0, 0, -1}, 30};  // a texel over a few pixels
    prepare_options options;
    options.detail = mode;
    return render_direct(*prepare_render_scene(s, 96, 96, options), 4);
  };
  const film bump = render(detail_mode::bump), normal = render(detail_mode::normal), none = render(detail_mode::none);
  const double mismatch = mean_normal_difference(normal, bump), detail = mean_normal_difference(none, bump);
  std::printf("file texture: shading normals with the baked normal map vs bump %.5f (the detail: none vs bump %.5f, ratio %.4f)\n",
              mismatch, detail, mismatch / detail);
  EXPECT_GT(detail, 0.05);
  EXPECT_LT(mismatch, 0.01 * detail);
}
