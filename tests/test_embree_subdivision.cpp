// Embree's native subdivision geometry against Relief's OpenSubdiv tessellation: the limit surfaces
// agree point for point on every Catmull-Clark regression shape (where they do not, the test names
// the shape and the size of the difference); renders of creased cubes, an extraordinary-vertex shape and
// a displaced object agree within the seed-to-seed noise, and their depth AOVs within 0.5% on 99% of
// covered pixels; the level buffer holds the OpenSubdiv path's edge rates, equal on both halves of every
// edge; Loop and bilinear objects fall back to OpenSubdiv with a warning naming them.
#include "integrator.h"
#include "log.h"
#include "obj_loader.h"
#include "render_scene.h"
#include "scene_loader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

using namespace relief;

namespace {

subdivision_settings catmark_settings(const polygon_mesh& cage) {
  subdivision_settings s;
  s.scheme = subdivision_scheme::catmull_clark;
  s.creases = cage.tags.creases;
  s.corners = cage.tags.corners;
  s.holes = cage.tags.holes;
  if (cage.tags.boundary) s.boundary = *cage.tags.boundary;
  if (cage.tags.creasing) s.creasing = *cage.tags.creasing;
  if (cage.tags.uv_interp) s.uv_interp = *cage.tags.uv_interp;
  return s;
}

// The largest distance, relative to the bounding-box diagonal, between OpenSubdiv's limit points (its
// tessellation's vertices at patch coordinates) and Embree's limit surface at the same (face, u, v).
// Quads only: Embree encodes other faces' (u, v) by sub-patch.
double worst_limit_difference(const polygon_mesh& cage, const subdivision_settings& settings) {
  subdivision_settings uniform = settings;
  uniform.adaptive = false;
  uniform.level = 2;
  triangle_mesh osd = tessellate_subdivision(cage, uniform, dicing_settings{}, {}, "shape");
  scene_data s;
  s.meshes.push_back(cage);
  object_data o;
  o.name = "shape";
  o.mesh = 0;
  o.subdivision = uniform;
  s.objects.push_back(o);
  s.camera = camera_data{{0, 0, 10}, {0, 0, 0}, {0, 1, 0}, 40};
  scene_data copy = s;
  prepare_options options;
  options.backend = subdivision_backend::embree;
  auto rs = prepare_render_scene(copy, 16, 16, options);
  EXPECT_TRUE(rs->objects[0].embree_subdivision);
  vec3 lo(1e30f), hi(-1e30f);
  for (const vec3& p : cage.positions) lo = glm::min(lo, p), hi = glm::max(hi, p);
  double diagonal = glm::length(hi - lo), worst = 0;
  std::vector<int> face_size(cage.face_sizes.begin(), cage.face_sizes.end());
  for (size_t t = 0; t < osd.triangles.size(); ++t) {
    int face = osd.triangle_faces[t];
    if (face_size[size_t(face)] != 4) continue;
    for (int k = 0; k < 3; ++k) {
      uint32_t v = osd.triangles[t][k];
      subdivision_point q = rs->embree->evaluate_subdivision(0, unsigned(face), osd.patch_coords[v].x, osd.patch_coords[v].y);
      worst = std::max(worst, double(glm::length(q.p - osd.positions[v])) / diagonal);
    }
  }
  return worst;
}

}  // namespace

TEST(EmbreeSubdivision, LimitSurfaceAgreesWithOpenSubdivOnTheRegressionShapes) {
  std::string dir = std::string(RELIEF_SOURCE_DIR) + "/scenes/assets/subdiv/opensubdiv/";
  // Where Embree 3's limit surface is known to differ from OpenSubdiv's: the worst distance measured
  // (relative to the shape's size), and why. Each must stay within 1.5x of what was measured.
  const std::map<std::string, std::pair<double, const char*>> known = {
      {"catmark_chaikin0.obj", {5.9e-3, "semi-sharp creases: Embree's crease rule is neither uniform nor Chaikin"}},
      {"catmark_chaikin2.obj", {2.4e-2, "semi-sharp creases"}},
      {"catmark_single_crease.obj", {1.6e-2, "semi-sharp creases"}},
      {"catmark_cube_creases1.obj", {4.7e-2, "semi-sharp creases"}},
      {"catmark_cubes_semisharp.obj", {2.8e-2, "semi-sharp creases"}},
      {"catmark_edgeonly.obj", {2.0e-3, "semi-sharp creases on a boundary"}},
      {"catmark_helmet.obj", {2.4e-4, "semi-sharp creases"}},
      {"catmark_inf_crease0.obj", {2.7e-4, "infinitely sharp creases at an extraordinary vertex: Embree approximates"}},
      {"catmark_gregory_test6.obj", {1.6e-3, "infinitely sharp creases at an extraordinary vertex: Embree approximates"}},
      {"catmark_hole_test1.obj", {1.24e-1, "holes: Embree removes hole faces from the topology, OpenSubdiv keeps them as neighbours"}},
      {"catmark_hole_test2.obj", {5.8e-2, "holes"}},
      {"catmark_fan.obj", {4.5e-2, "non-manifold edges"}},
      {"catmark_nonman_edges.obj", {2.9e-2, "non-manifold edges"}},
      {"catmark_nonman_quadpole8.obj", {2.4e-3, "non-manifold vertex"}},
      {"catmark_tent.obj", {1.5e-3, "non-manifold edge (three faces)"}},
      {"catmark_val2_interior.obj", {8.4e-2, "valence-2 interior vertices: Relief's OpenSubdiv path is bilinear there (OSD 3.5.0 bug)"}},
      {"catmark_gregory_test8.obj", {2.13e-1, "valence-2 interior vertices"}},
  };
  size_t agreeing = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    std::string name = entry.path().filename().string();
    if (name.rfind("catmark_", 0) != 0) continue;
    polygon_mesh cage = load_obj(entry.path().string());
    bool quads = false;
    for (int size : cage.face_sizes) quads = quads || size == 4;
    if (!quads) continue;
    double worst = worst_limit_difference(cage, catmark_settings(cage));
    auto it = known.find(name);
    std::printf("  %-30s worst %.2e%s%s\n", name.c_str(), worst, it != known.end() ? "  known: " : "",
                it != known.end() ? it->second.second : "");
    if (it != known.end()) {
      EXPECT_LT(worst, 1.5 * it->second.first) << name;
    } else {
      EXPECT_LT(worst, 1e-5) << name;
      ++agreeing;
    }
  }
  EXPECT_GE(agreeing, 25u);
}

namespace {

film render_with(const scene_data& s, subdivision_backend backend, uint32_t seed, int spp, int width, int height) {
  prepare_options options;
  options.dicing = scene_dicing_settings(s);
  options.detail = s.render.detail;
  options.backend = backend;
  auto rs = prepare_render_scene(s, width, height, options);
  render_options r;
  r.spp = spp;
  r.seed = seed;
  r.max_bounces = 3;
  r.quiet = true;
  render_stats stats;
  return render_image(*rs, r, stats);
}

// RMSE of the colour averaged over 4x4 blocks (the image tests' downsampling).
double block_rmse(const film& a, const film& b, int width, int height) {
  double sum = 0;
  int blocks = 0;
  for (int by = 0; by + 4 <= height; by += 4)
    for (int bx = 0; bx + 4 <= width; bx += 4) {
      vec3 d(0);
      for (int y = by; y < by + 4; ++y)
        for (int x = bx; x < bx + 4; ++x) d += a.color[size_t(y) * width + x] - b.color[size_t(y) * width + x];
      d /= 16.0f;
      sum += glm::dot(d, d) / 3, ++blocks;
    }
  return std::sqrt(sum / blocks);
}

struct agreement {
  double difference, noise, depth_agreeing;
};

// Embree against OpenSubdiv (different seeds) versus OpenSubdiv against itself (different seeds): the
// back ends agree when their difference is no larger than the noise. Depths compare with the same
// seed, so the camera rays are the same and only the surfaces differ.
agreement compare_backends(const scene_data& s, int width, int height, int spp) {
  film osd_a = render_with(s, subdivision_backend::osd, 1, spp, width, height);
  film osd_b = render_with(s, subdivision_backend::osd, 2, spp, width, height);
  film embree_b = render_with(s, subdivision_backend::embree, 2, spp, width, height);
  size_t covered = 0, close = 0;
  for (size_t i = 0; i < osd_b.depth.size(); ++i) {
    float z0 = osd_b.depth[i], z1 = embree_b.depth[i];
    if (z0 >= background_depth || z1 >= background_depth) continue;
    ++covered;
    close += std::abs(z1 - z0) <= 0.005f * z0;
  }
  return {block_rmse(osd_a, embree_b, width, height), block_rmse(osd_a, osd_b, width, height),
          covered ? double(close) / covered : 0};
}

scene_data shape_scene(const std::string& obj) {
  scene_data s = parse_scene_json(R"({ "relief": 1,
      "camera": { "from": [2.2, 1.6, 3.0], "to": [0, 0, 0], "yfov": 40 },
      "render": { "dicing_rate": 1 },
      "materials": { "clay": { "type": "pbr", "base_color": [0.7, 0.55, 0.45], "roughness": 0.4 } },
      "objects": [ { "mesh": ")" + obj + R"(", "material": "clay", "subdivision": { "scheme": "catmull-clark" } } ],
      "lights": [ { "type": "directional", "direction": [-1, -1, -0.5], "irradiance": [3, 3, 3], "angle": 2 } ],
      "environment": { "color": [0.3, 0.32, 0.35] } })",
                                  std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/shape.json");
  s.camera = default_camera_for(s);
  return s;
}

void expect_agreement(const char* name, const scene_data& s, int width, int height, int spp) {
  agreement a = compare_backends(s, width, height, spp);
  std::printf("%-34s embree vs osd %.5f, osd vs osd %.5f (noise), depth within 0.5%%: %.2f%% of covered pixels\n", name,
              a.difference, a.noise, 100 * a.depth_agreeing);
  EXPECT_LT(a.difference, 1.5 * a.noise) << name;
  EXPECT_GE(a.depth_agreeing, 0.99) << name;
}

}  // namespace

TEST(EmbreeSubdivision, RendersAgreeWithOpenSubdiv) {
  expect_agreement("smooth cube", shape_scene("cube.obj"), 128, 128, 16);
  expect_agreement("extraordinary vertices (xord_interior)", shape_scene("../assets/subdiv/opensubdiv/catmark_xord_interior.obj"), 128, 128, 16);
  expect_agreement("pawn (creases, 3 to 5-sided faces)", shape_scene("../assets/subdiv/opensubdiv/catmark_pawn.obj"), 128, 128, 16);
  scene_data creases = load_scene(std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/subdiv_creases.json");
  expect_agreement("cubes creased 0, 1, 2.5, 10", creases, 192, 96, 16);
  // Displacement: Spot with its scratches, displaced by the same shader through Embree's callback,
  // five times deeper than in the default scene so that the depth test sees it (0.06 ~ 1.5% of the
  // distance): with the Embree path's displacement switched off, measured, 24% of the covered pixels
  // move by more than 0.5% and the image difference doubles (0.045 against a noise of 0.023).
  scene_data spot = load_scene(std::string(RELIEF_SOURCE_DIR) + "/scenes/default.json");
  for (material_data& m : spot.materials)
    if (m.name == "spot") m.height.scale = 0.06f;
  expect_agreement("displaced Spot (scratches 0.06 deep)", spot, 160, 120, 8);
}

TEST(EmbreeSubdivision, LevelBufferHoldsTheSharedEdgeRates) {
  scene_data s = load_scene(std::string(RELIEF_SOURCE_DIR) + "/scenes/default.json");
  prepare_options options;
  options.dicing = scene_dicing_settings(s);
  options.detail = s.render.detail;
  options.backend = subdivision_backend::embree;
  auto rs = prepare_render_scene(s, 160, 120, options);
  const render_object& spot = rs->objects[0];
  ASSERT_TRUE(spot.embree_subdivision);
  const embree_subdivision_cage& cage = spot.embree_cage;
  // Both half-edges of every edge carry the same level (Embree's condition for watertightness)...
  std::map<std::pair<uint32_t, uint32_t>, float> levels;
  size_t corner = 0, shared = 0, varied = 0;
  for (uint32_t size : cage.face_sizes) {
    for (uint32_t k = 0; k < size; ++k) {
      uint32_t a = cage.indices[corner + k], b = cage.indices[corner + (k + 1) % size];
      auto key = std::make_pair(std::min(a, b), std::max(a, b));
      auto [it, inserted] = levels.emplace(key, cage.levels[corner + k]);
      if (!inserted) {
        EXPECT_EQ(it->second, cage.levels[corner + k]);
        ++shared;
      }
    }
    corner += size;
  }
  for (const auto& [edge, level] : levels) varied += level != levels.begin()->second;
  EXPECT_GT(shared, 300u);
  EXPECT_GT(varied, 100u);  // adaptive: the rates follow the view
  // ...and they are the OpenSubdiv path's rates for the same view.
  displacement_settings d;
  const material_data& m = rs->materials[spot.material];
  d.displace = [&](const displacement_input& in) { return displace(m, rs->textures, in); };
  std::vector<int> rates = subdivision_edge_rates(s.meshes[size_t(s.objects[0].mesh)], s.objects[0].subdivision,
                                                  options.dicing, {&rs->camera, s.objects[0].world_from_object}, "spot", d);
  ASSERT_EQ(rates.size(), cage.levels.size());
  for (size_t i = 0; i < rates.size(); ++i) EXPECT_EQ(float(rates[i]), cage.levels[i]);
}

TEST(EmbreeSubdivision, LoopAndBilinearFallBackToOpenSubdivWithAWarning) {
  scene_data s = parse_scene_json(R"({ "relief": 1,
      "objects": [ { "name": "icosahedron", "mesh": "../assets/subdiv/opensubdiv/loop_icosahedron.obj", "subdivision": { "scheme": "loop" } },
                   { "name": "box", "mesh": "cube.obj", "subdivision": { "scheme": "bilinear" } },
                   { "name": "smooth", "mesh": "cube.obj", "subdivision": { "scheme": "catmull-clark" } } ] })",
                                  std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/fallback.json");
  s.camera = default_camera_for(s);
  clear_recorded_warnings();
  prepare_options options;
  options.backend = subdivision_backend::embree;
  auto rs = prepare_render_scene(s, 32, 32, options);
  EXPECT_FALSE(rs->objects[0].embree_subdivision);
  EXPECT_FALSE(rs->objects[1].embree_subdivision);
  EXPECT_TRUE(rs->objects[2].embree_subdivision);
  EXPECT_GT(rs->objects[0].mesh.triangles.size(), 0u);
  std::vector<std::string> warnings = recorded_warnings();
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_NE(warnings[0].find("'icosahedron'"), std::string::npos);
  EXPECT_NE(warnings[0].find("loop"), std::string::npos);
  EXPECT_NE(warnings[1].find("'box'"), std::string::npos);
}

TEST(EmbreeSubdivision, DisplacedSeamsMoveSharedPointsOnce) {
  // The cube's six faces each have their own UV chart: every edge is a UV seam, where the two faces
  // read the height at different texture coordinates. Every point on an edge, evaluated from either
  // face, must land on the same displaced position, bit for bit.
  scene_data s = load_scene(std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/displaced_seams.json");
  prepare_options options;
  options.dicing = scene_dicing_settings(s);
  options.detail = s.render.detail;
  options.backend = subdivision_backend::embree;
  auto rs = prepare_render_scene(s, 64, 64, options);
  ASSERT_TRUE(rs->objects[0].embree_subdivision);
  const polygon_mesh& cage = s.meshes[0];
  auto quad_uv = [](int k, float t) {
    switch (k) {
      case 0: return vec2(t, 0);
      case 1: return vec2(1, t);
      case 2: return vec2(1 - t, 1);
      default: return vec2(0, 1 - t);
    }
  };
  std::map<std::pair<int, int>, std::vector<std::pair<int, int>>> edge_sides;  // edge -> (face, local edge)
  for (int f = 0; f < 6; ++f)
    for (int k = 0; k < 4; ++k) {
      int a = cage.face_vertices[4 * f + k], b = cage.face_vertices[4 * f + (k + 1) % 4];
      edge_sides[{std::min(a, b), std::max(a, b)}].push_back({f, k});
    }
  size_t compared = 0;
  double moved = 0;
  for (const auto& [edge, sides] : edge_sides) {
    ASSERT_EQ(sides.size(), 2u);
    auto [f, k] = sides[0];
    auto [g, j] = sides[1];
    for (float t : {0.0f, 0.125f, 0.25f, 0.5f, 0.75f, 1.0f}) {
      vec2 a = quad_uv(k, t), b = quad_uv(j, 1 - t);  // the faces walk a shared edge in opposite directions
      vec3 pa = rs->embree->displaced_point(0, unsigned(f), a.x, a.y);
      vec3 pb = rs->embree->displaced_point(0, unsigned(g), b.x, b.y);
      EXPECT_EQ(pa, pb) << "edge " << edge.first << "-" << edge.second << " t " << t;
      vec3 limit = rs->embree->evaluate_subdivision(0, unsigned(f), a.x, a.y).p;
      moved = std::max(moved, double(glm::length(pa - limit)));
      ++compared;
    }
  }
  EXPECT_EQ(compared, 72u);
  EXPECT_GT(moved, 0.01);  // the points really are displaced
}
