// Embree's native subdivision geometry against Relief's OpenSubdiv tessellation: the limit surfaces
// agree point for point on every Catmull-Clark regression shape (where they do not, the test names
// the shape and the size of the difference); renders of creased cubes, an extraordinary-vertex shape and
// a displaced object agree within the seed-to-seed noise, and their depth AOVs within 0.5% on 99% of
// covered pixels; the level buffer holds the OpenSubdiv path's edge rates, equal on both halves of every
// edge; Loop and bilinear objects fall back to OpenSubdiv with a warning naming them; a cage reusing `vt`
// indices at other vertices gets OpenSubdiv's UVs; edge-only boundary corners, which differ, warn;
// displaced UV seams move shared points once, on quads and on the sub-patches of triangles and
// n-gons, and rays from inside such a displaced cage do not escape through its seams.
#include "integrator.h"
#include "log.h"
#include "obj_loader.h"
#include "render_scene.h"
#include "scene_error.h"
#include "scene_loader.h"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

using namespace relief;

namespace {

subdivision_settings catmark_settings(const polygon_mesh& cage) {
  subdivision_settings s = settings_from_tags(cage.tags);
  s.scheme = subdivision_scheme::catmull_clark;
  return s;
}

struct limit_difference {
  double position = 0;  // relative to the bounding-box diagonal
  double uv = 0;        // in UV units
};

// The largest differences between OpenSubdiv's limit points (its tessellation's vertices at patch
// coordinates) and Embree's limit surface at the same (face, u, v): in position, relative to the
// bounding-box diagonal, and in UV. Quads only: Embree encodes other faces' (u, v) by sub-patch.
limit_difference worst_limit_difference(const polygon_mesh& cage, const subdivision_settings& settings) {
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
  double diagonal = glm::length(hi - lo);
  limit_difference worst;
  std::vector<int> face_size(cage.face_sizes.begin(), cage.face_sizes.end());
  for (size_t t = 0; t < osd.triangles.size(); ++t) {
    int face = osd.triangle_faces[t];
    if (face_size[size_t(face)] != 4) continue;
    for (int k = 0; k < 3; ++k) {
      uint32_t v = osd.triangles[t][k];
      subdivision_point q = rs->embree->evaluate_subdivision(0, unsigned(face), osd.patch_coords[v].x, osd.patch_coords[v].y);
      worst.position = std::max(worst.position, double(glm::length(q.p - osd.positions[v])) / diagonal);
      if (q.has_uv && !osd.uvs.empty()) worst.uv = std::max(worst.uv, double(glm::length(q.uv - osd.uvs[v])));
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
      {"catmark_gregory_test6.obj", {1.6e-3, "boundary edge-only at corners of the boundary: Embree's smooth boundary rounds them"}},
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
    double worst = worst_limit_difference(cage, catmark_settings(cage)).position;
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

film render_with(const scene_data& s, subdivision_backend backend, uint32_t seed, int spp, int width, int height,
                 bool terminator_offset = true) {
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
  r.terminator_offset = terminator_offset;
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
  double normal_difference;  // mean |N_osd - N_embree| of the shading-normal AOV over covered pixels
};

double mean_normal_difference(const film& a, const film& b) {
  double sum = 0;
  size_t covered = 0;
  for (size_t i = 0; i < a.depth.size(); ++i) {
    if (a.depth[i] >= background_depth || b.depth[i] >= background_depth) continue;
    sum += glm::length(a.normal[i] - b.normal[i]), ++covered;
  }
  return covered ? sum / covered : 0;
}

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
          covered ? double(close) / covered : 0, mean_normal_difference(osd_b, embree_b)};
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

// `known`: a difference Relief warns of (Embree's own rule), measured with the noise taken out;
// the renders then agree within 1.5x of noise and that together.
agreement expect_agreement(const char* name, const scene_data& s, int width, int height, int spp, double known = 0) {
  agreement a = compare_backends(s, width, height, spp);
  std::printf("%-34s embree vs osd %.5f, osd vs osd %.5f (noise), depth within 0.5%%: %.2f%% of covered pixels, "
              "normals differ by %.4f\n", name, a.difference, a.noise, 100 * a.depth_agreeing, a.normal_difference);
  EXPECT_LT(a.difference, 1.5 * std::hypot(a.noise, known)) << name;
  EXPECT_GE(a.depth_agreeing, 0.99) << name;
  return a;
}

}  // namespace

TEST(EmbreeSubdivision, RendersAgreeWithOpenSubdiv) {
  expect_agreement("smooth cube", shape_scene("cube.obj"), 128, 128, 16);
  expect_agreement("extraordinary vertices (xord_interior)", shape_scene("../assets/subdiv/opensubdiv/catmark_xord_interior.obj"), 128, 128, 16);
  // The pawn's rims are semi-sharp creases (sharpness 6), where Embree's rule differs (warned): the
  // normals differ by 0.024 along them, and the images by 0.0030 beyond the noise (Sobol samples,
  // whose noise, 0.0026, no longer hides it).
  expect_agreement("pawn (creases, 3 to 5-sided faces)", shape_scene("../assets/subdiv/opensubdiv/catmark_pawn.obj"), 128, 128, 16,
                   0.0030);
  scene_data creases = load_scene(std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/subdiv_creases.json");
  expect_agreement("cubes creased 0, 1, 2.5, 10", creases, 192, 96, 16);
  // Displacement: Spot with its scratches, displaced by the same shader through Embree's callback,
  // five times deeper than in the default scene so that the depth test sees it (0.06 ~ 1.5% of the
  // distance): with the Embree path's displacement switched off, measured, 24% of the covered pixels
  // move by more than 0.5% and the image difference doubles (0.045 against a noise of 0.023).
  scene_data spot = load_scene(std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/spot_scratches.json");
  for (material_data& m : spot.materials)
    if (m.name == "spot") m.height.scale = {0.06f, -1, 0};
  expect_agreement("displaced Spot (scratches 0.06 deep)", spot, 160, 120, 8);
  // Bump and normal mapping shade from the limit surface's derivatives and UV-aligned tangents. The
  // image noise hides the bumps (bump vs none: 0.004 against a noise of 0.023), and the two back ends'
  // smooth normals differ a little anyway (interpolated over triangles vs exact), so what is compared
  // is what the detail does to the shading-normal AOV, which has almost no noise: per pixel,
  // N(detail) - N(none) from Embree against the same from OpenSubdiv, same seed.
  // Finer dicing than elsewhere: the OpenSubdiv path interpolates UVs and tangents linearly over its
  // triangles, and a 1-pixel triangle shifts a 1K map's texels enough to decorrelate the detail
  // (measured, normal mode: 31% at 1 px, 4% at 0.3 px, 1% at 0.1 px of the detail's effect).
  spot.render.dicing_rate = 0.3f;
  for (detail_mode mode : {detail_mode::bump, detail_mode::normal}) {
    spot.render.detail = mode;
    expect_agreement(mode == detail_mode::bump ? "bump-mapped Spot" : "normal-mapped Spot (baked map)", spot, 160, 120, 8);
    film with[2], without[2];
    for (int b = 0; b < 2; ++b) {
      subdivision_backend backend = b ? subdivision_backend::embree : subdivision_backend::osd;
      spot.render.detail = mode;
      with[b] = render_with(spot, backend, 2, 8, 160, 120);
      spot.render.detail = detail_mode::none;
      without[b] = render_with(spot, backend, 2, 8, 160, 120);
    }
    double effect = 0, mismatch = 0;
    for (size_t i = 0; i < with[0].normal.size(); ++i) {
      if (with[0].depth[i] >= background_depth || with[1].depth[i] >= background_depth) continue;
      vec3 osd = with[0].normal[i] - without[0].normal[i], embree = with[1].normal[i] - without[1].normal[i];
      effect += glm::length(osd), mismatch += glm::length(embree - osd);
    }
    std::printf("    what the detail does to the normals: Embree differs from OpenSubdiv by %.0f%% of it\n", 100 * mismatch / effect);
    EXPECT_LT(mismatch, 0.3 * effect);
  }
}

TEST(EmbreeSubdivision, LevelBufferHoldsTheSharedEdgeRates) {
  scene_data s = load_scene(std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/spot_scratches.json");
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

TEST(EmbreeSubdivision, HitAttributesMatchOpenSubdivs) {
  // The same camera rays through both back ends, finely diced (0.1 px) so that the OpenSubdiv
  // triangles are close to the limit surface Embree evaluates exactly: normal, UV, derivatives and
  // the bumped normal at each hit agree. (At 1 px the worst normal differs by 0.07, the UV by 0.0045.)
  scene_data s = load_scene(std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/spot_scratches.json");
  s.render.detail = detail_mode::bump;
  s.render.dicing_rate = 0.1f;
  prepare_options options;
  options.dicing = scene_dicing_settings(s);
  options.detail = s.render.detail;
  auto osd = prepare_render_scene(s, 160, 120, options);
  options.backend = subdivision_backend::embree;
  auto embree = prepare_render_scene(s, 160, 120, options);
  double worst_n = 0, worst_uv = 0, sum_dpdu = 0, sum_dndu = 0, sum_bump = 0, sum_bump_effect = 0, sum_fp = 0;
  int n = 0;
  for (int y = 10; y < 120; y += 7)
    for (int x = 10; x < 160; x += 7) {
      ray_data ray = generate_camera_ray(osd->camera, {x + 0.5f, y + 0.5f}, {0.5f, 0.5f});
      ray_hit a = osd->embree->intersect(ray.origin, ray.direction, 0, 1e30f);
      ray_hit b = embree->embree->intersect(ray.origin, ray.direction, 0, 1e30f);
      if (a.object != 0 || b.object != 0) continue;
      surface_point pa = make_surface_point(*osd, a, ray.origin, ray.direction);
      surface_point pb = make_surface_point(*embree, b, ray.origin, ray.direction);
      float width = 0.01f * a.t;
      shading_uv ua{pa.uv, footprint_at(pa, ray.direction, width), pa.color}, ub{pb.uv, footprint_at(pb, ray.direction, width), pb.color};
      vec3 na = detailed_shading_normal(*osd, pa, ua), nb = detailed_shading_normal(*embree, pb, ub);
      worst_n = std::max(worst_n, double(glm::length(pa.shading_normal - pb.shading_normal)));
      worst_uv = std::max(worst_uv, double(glm::length(pa.uv - pb.uv)));
      sum_dpdu += glm::length(pa.dp_du - pb.dp_du) / glm::length(pa.dp_du);
      sum_dndu += glm::length(pa.dn_du - pb.dn_du) / std::max(glm::length(pa.dn_du), 1e-3f);
      sum_fp += glm::length(ua.footprint.duv_dx - ub.footprint.duv_dx) / glm::length(ua.footprint.duv_dx);
      sum_bump += glm::length(na - nb);
      sum_bump_effect += glm::length(na - pa.shading_normal);
      ++n;
    }
  std::printf("%d hits: worst normal %.4f, worst uv %.5f; mean relative dP/du %.4f, dN/du %.4f, footprint %.4f; bump normals differ %.4f (bump effect %.4f)\n",
              n, worst_n, worst_uv, sum_dpdu / n, sum_dndu / n, sum_fp / n, sum_bump / n, sum_bump_effect / n);
  EXPECT_GT(n, 40);
  EXPECT_LT(worst_n, 0.005);
  EXPECT_LT(worst_uv, 0.001);
  EXPECT_LT(sum_dpdu / n, 0.02);
  EXPECT_LT(sum_dndu / n, 0.05);
  EXPECT_LT(sum_bump, 0.3 * sum_bump_effect);
}

TEST(EmbreeSubdivision, UvsFollowTheVertexTopologyWhereVtIndicesAreShared) {
  // cube.obj's six faces reuse vt 1..4: OpenSubdiv's face-varying topology is relative to the
  // vertices, so each face is its own UV chart; Embree's is read from the UV indices alone, and given
  // them verbatim it glued faces that are not neighbours (measured: UVs off by up to 0.33).
  polygon_mesh cage = load_obj(std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/cube.obj");
  limit_difference d = worst_limit_difference(cage, catmark_settings(cage));
  std::printf("  cube.obj (vt shared across faces): worst position %.2e, worst uv %.2e\n", d.position, d.uv);
  EXPECT_LT(d.position, 1e-5);
  EXPECT_LT(d.uv, 1e-5);
}

namespace {

// An n x n grid of unit quads in z = 0, with a bump so that its limit surface is not a plane.
polygon_mesh bumpy_grid(int n) {
  polygon_mesh cage;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) cage.positions.push_back({float(i), float(j), 0.3f * float((i * 7 + j * 3) % 5) / 4});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      int v = j * (n + 1) + i;
      cage.face_sizes.push_back(4);
      for (int k : {v, v + 1, v + n + 2, v + n + 1}) cage.face_vertices.push_back(k);
    }
  return cage;
}

// The limit difference and the warnings that preparing the cage for Embree gave.
std::pair<limit_difference, std::vector<std::string>> embree_on(const polygon_mesh& cage, const subdivision_settings& s) {
  clear_recorded_warnings();
  limit_difference d = worst_limit_difference(cage, s);
  return {d, recorded_warnings()};
}

}  // namespace

TEST(EmbreeSubdivision, WarnsWhereEdgeOnlyCornersDiffer) {
  // Measured with bare Embree against OpenSubdiv's exact limit: under edge-only, Embree's
  // SMOOTH_BOUNDARY (the closest of its modes) rounds a corner of the boundary by a rule of its own;
  // an infinitely sharp corner pins it, and both agree again.
  polygon_mesh grid = bumpy_grid(4);
  subdivision_settings s;
  s.scheme = subdivision_scheme::catmull_clark;
  s.boundary = boundary_interpolation::edge_only;
  auto [rounded, warned] = embree_on(grid, s);
  std::printf("  4x4 grid, edge-only: worst %.2e\n", rounded.position);
  EXPECT_GT(rounded.position, 3e-4);
  EXPECT_LT(rounded.position, 3e-3);
  ASSERT_EQ(warned.size(), 1u);
  EXPECT_NE(warned[0].find("differs from OpenSubdiv's here: boundary edge-only at corners of the boundary"), std::string::npos) << warned[0];

  for (int corner : {0, 4, 20, 24}) s.corners.push_back({corner, 10});
  auto [pinned, quiet] = embree_on(grid, s);
  std::printf("  4x4 grid, edge-only, corners pinned: worst %.2e\n", pinned.position);
  EXPECT_LT(pinned.position, 1e-5);
  EXPECT_TRUE(quiet.empty()) << quiet[0];

  // Edge-and-corner, with infinitely sharp corners inside and on the boundary: Embree takes
  // sharpness infinity exactly (a large finite weight such as 1e30 would be off by about 1e-4).
  s.boundary = boundary_interpolation::edge_and_corner;
  s.corners = {{12, 10}, {2, 10}};
  auto [sharp, none] = embree_on(grid, s);
  std::printf("  4x4 grid, infinitely sharp corners: worst %.2e\n", sharp.position);
  EXPECT_LT(sharp.position, 1e-5);
  EXPECT_TRUE(none.empty()) << none[0];
}

namespace {

// A closed cage whose every face is its own UV chart, so that every edge is a UV seam.
struct seam_cage {
  const char* name;
  std::vector<vec3> positions;
  std::vector<std::vector<int>> faces;
};

std::vector<seam_cage> seam_cages() {
  std::vector<seam_cage> cages;
  cages.push_back({"tetrahedron", {{1, 1, 1}, {-1, -1, 1}, {-1, 1, -1}, {1, -1, -1}}, {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}}});
  seam_cage prism{"pentagonal prism", {}, {}};
  for (int i = 0; i < 5; ++i) {
    float a = 6.2831853f * float(i) / 5;
    prism.positions.push_back({1.2f * std::cos(a), -0.9f, 1.2f * std::sin(a)});
  }
  for (int i = 0; i < 5; ++i) prism.positions.push_back(prism.positions[size_t(i)] + vec3(0, 1.8f, 0));
  prism.faces.push_back({4, 3, 2, 1, 0});
  prism.faces.push_back({5, 6, 7, 8, 9});
  for (int i = 0; i < 5; ++i) prism.faces.push_back({i, (i + 1) % 5, 5 + (i + 1) % 5, 5 + i});
  cages.push_back(prism);
  cages.push_back({"square pyramid", {{-1, -0.7f, -1}, {1, -0.7f, -1}, {1, -0.7f, 1}, {-1, -0.7f, 1}, {0, 1.2f, 0}},
                   {{3, 2, 1, 0}, {0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}}});
  return cages;
}

// Writes the cage as an OBJ (each face its own `vt` chart) and a scene displacing it through the
// Embree back end; returns the prepared render scene.
std::unique_ptr<render_scene> displaced_seam_scene(const seam_cage& c, const std::filesystem::path& dir, scene_data& s) {
  std::filesystem::create_directories(dir);
  std::FILE* obj = std::fopen((dir / "cage.obj").string().c_str(), "w");
  for (const vec3& p : c.positions) std::fprintf(obj, "v %.7f %.7f %.7f\n", p.x, p.y, p.z);
  for (size_t f = 0; f < c.faces.size(); ++f)
    for (size_t k = 0; k < c.faces[f].size(); ++k) {
      float a = 6.2831853f * float(k) / float(c.faces[f].size()) + float(f);
      std::fprintf(obj, "vt %.7f %.7f\n", (float(f % 3) + 0.5f) / 3 + 0.12f * std::cos(a), (float(f / 3) + 0.5f) / 3 + 0.12f * std::sin(a));
    }
  int vt = 1;
  for (const auto& face : c.faces) {
    std::fprintf(obj, "f");
    for (int v : face) std::fprintf(obj, " %d/%d", v + 1, vt++);
    std::fprintf(obj, "\n");
  }
  std::fclose(obj);
  std::FILE* json = std::fopen((dir / "scene.json").string().c_str(), "w");
  std::fprintf(json, R"({ "relief": 1,
  "camera": { "from": [2.3, 1.9, 3.0], "to": [0, 0, 0], "yfov": 40 },
  "render": { "spp": 1, "dicing_rate": 1 },
  "textures": { "h": { "file": "%s/scenes/assets/textures/cgbookcase_scratched_gold_01/Scratched_gold_01_1K_Height.png",
                       "colorspace": "linear" } },
  "materials": { "m": { "type": "diffuse", "height": { "texture": "h", "scale": 0.15, "midlevel": 0.5 }, "detail": "displacement" } },
  "objects": [ { "mesh": "cage.obj", "material": "m", "subdivision": { "scheme": "catmull-clark" } } ] })",
               RELIEF_SOURCE_DIR);
  std::fclose(json);
  s = load_scene((dir / "scene.json").string());
  prepare_options options;
  options.dicing = scene_dicing_settings(s);
  options.detail = s.render.detail;
  options.backend = subdivision_backend::embree;
  return prepare_render_scene(s, 200, 200, options);
}

// Embree's (u, v) on a face of n vertices at parameter t along its edge k (corner k to k + 1). A
// face of n != 4 vertices is n quads around its centre, sub-patch i encoded in (u, v) as Embree's
// documentation gives (u = 2 (i % 4) + 0.5 + local u, v = 2 (i / 4) + 0.5 + local v); its corner 0
// is vertex i, local u runs towards the midpoint of edge i, local v towards that of edge i - 1.
vec2 sub_patch_uv(int i, float s, float r) { return {2.0f * float(i % 4) + 0.5f + s, 2.0f * float(i / 4) + 0.5f + r}; }
vec2 face_edge_uv(int n, int k, float t) {
  if (n == 4) {
    switch (k) {
      case 0: return {t, 0};
      case 1: return {1, t};
      case 2: return {1 - t, 1};
      default: return {0, 1 - t};
    }
  }
  return t <= 0.5f ? sub_patch_uv(k, 2 * t, 0) : sub_patch_uv((k + 1) % n, 0, 2 * (1 - t));
}

}  // namespace

TEST(EmbreeSubdivision, DisplacedSeamsOfTrianglesAndNgonsMoveSharedPointsOnce) {
  // Embree splits triangles and n-gons into quads around their centre; a point of a cage edge or
  // vertex must still be displaced once (from one owner face), or the two faces of a UV seam put it
  // in different places and the surface cracks (measured before the fix: 1-7 through-hole pixels at
  // 600x600, and here 95-169 rays of each cage escaped; the OpenSubdiv back end and quad-only cages
  // had no holes).
  // Checked two ways: every face's evaluation of every shared point is the same, bit for bit; and rays
  // from inside the closed surface, aimed through the seams at the heights the faces' edges may lie
  // at, all hit it.
  int cage_index = 0;
  for (const seam_cage& c : seam_cages()) {
    SCOPED_TRACE(c.name);
    scene_data s;
    auto rs = displaced_seam_scene(c, std::filesystem::temp_directory_path() /
                                          ("relief_embree_ngon_seams_" + std::to_string(cage_index++)), s);
    ASSERT_TRUE(rs->objects[0].embree_subdivision);
    const embree_scene& embree = *rs->embree;
    ASSERT_EQ(s.meshes[0].face_sizes.size(), c.faces.size());  // faces kept in order: face f is Embree's primitive f
    vec3 centroid(0);
    for (const vec3& p : c.positions) centroid += p / float(c.positions.size());

    std::map<std::pair<int, int>, std::vector<std::pair<int, int>>> edge_sides;  // edge -> (face, local edge)
    for (int f = 0; f < int(c.faces.size()); ++f)
      for (int k = 0; k < int(c.faces[size_t(f)].size()); ++k) {
        int a = c.faces[size_t(f)][size_t(k)], b = c.faces[size_t(f)][(size_t(k) + 1) % c.faces[size_t(f)].size()];
        edge_sides[{std::min(a, b), std::max(a, b)}].push_back({f, k});
      }
    size_t compared = 0, rays = 0, escaped = 0;
    double moved = 0, limit_gap = 0;
    for (const auto& [edge, sides] : edge_sides) {
      ASSERT_EQ(sides.size(), 2u);
      auto [f, k] = sides[0];
      auto [g, j] = sides[1];
      int nf = int(c.faces[size_t(f)].size()), ng = int(c.faces[size_t(g)].size());
      bool reversed = c.faces[size_t(g)][size_t(j)] != c.faces[size_t(f)][size_t(k)];
      for (int step = 0; step <= 32; ++step) {
        float t = float(step) / 32;
        vec2 a = face_edge_uv(nf, k, t), b = face_edge_uv(ng, j, reversed ? 1 - t : t);
        subdivision_point q = embree.evaluate_subdivision(0, unsigned(f), a.x, a.y);
        // The parametrization above is Embree's: both faces' limit points agree before displacement.
        limit_gap = std::max(limit_gap, double(glm::length(q.p - embree.evaluate_subdivision(0, unsigned(g), b.x, b.y).p)));
        vec3 pa = embree.displaced_point(0, unsigned(f), a.x, a.y);
        vec3 pb = embree.displaced_point(0, unsigned(g), b.x, b.y);
        EXPECT_EQ(pa, pb) << "edge " << edge.first << "-" << edge.second << " t " << t;
        moved = std::max(moved, double(glm::length(pa - q.p)));
        ++compared;
        if (step < 3 || step > 29) continue;  // rays away from the cage's vertices, where the surface is a tip
        vec3 n = glm::normalize(glm::cross(q.dpdu, q.dpdv));
        if (glm::dot(n, q.p - centroid) < 0) n = -n;
        for (int side : {f, g}) {
          // From under one face, 0.3 inside, through the seam at heights -0.1..0.1 along the normal.
          vec3 face_centre(0);
          for (int v : c.faces[size_t(side)]) face_centre += c.positions[size_t(v)] / float(c.faces[size_t(side)].size());
          vec3 across = face_centre - q.p;
          across = glm::normalize(across - glm::dot(across, n) * n);
          vec3 origin = q.p - 0.3f * n + 0.3f * across;
          // Slightly off the plane of (n, across): at t = 0.5 that plane holds the edge between two of
          // a triangle's sub-patches (a tetrahedron's plane of symmetry), and Embree's grid intersector
          // lets about 1 in 100 rays lying exactly in a shared grid edge through (the vertices there
          // are bit-identical; 1e-6 off, none pass). Rays through a crack from a seam pass anyway.
          vec3 along = glm::normalize(glm::cross(n, across));
          for (int h = -20; h <= 20; ++h) {
            vec3 target = q.p + 0.005f * float(h) * n + 1e-3f * along;
            ray_hit hit = embree.intersect(origin, glm::normalize(target - origin), 0, 1e30f);
            ++rays;
            escaped += hit.object < 0;
          }
        }
      }
    }
    // Where two sub-patches of one face meet, and at its centre, one evaluation too.
    for (int f = 0; f < int(c.faces.size()); ++f) {
      int n = int(c.faces[size_t(f)].size());
      if (n == 4) continue;
      for (int i = 0; i < n; ++i) {
        for (float r : {0.25f, 0.5f, 0.75f}) {
          vec2 a = sub_patch_uv(i, 1, r), b = sub_patch_uv((i + 1) % n, r, 1);
          EXPECT_EQ(embree.displaced_point(0, unsigned(f), a.x, a.y), embree.displaced_point(0, unsigned(f), b.x, b.y))
              << "face " << f << " sub-patches " << i << "-" << (i + 1) % n << " at " << r;
        }
        vec2 centre = sub_patch_uv(i, 1, 1), first = sub_patch_uv(0, 1, 1);
        EXPECT_EQ(embree.displaced_point(0, unsigned(f), centre.x, centre.y), embree.displaced_point(0, unsigned(f), first.x, first.y));
      }
    }
    std::printf("  %s: %zu shared points, limit gap %.1e, displaced up to %.3f; %zu of %zu rays through the seams escaped\n",
                c.name, compared, limit_gap, moved, escaped, rays);
    EXPECT_LT(limit_gap, 1e-5);
    EXPECT_GT(moved, 0.01);  // the points really are displaced
    EXPECT_EQ(escaped, 0u);
  }
}

// Embree asserts on rays it cannot trace (Debian's build aborts the process): a NaN direction from a
// poisoned shading frame, or an origin past 1e18, reached rtcIntersect1 from a displacement of 1e15.
// The queries answer them as a miss (intersect) and as blocked (occluded) instead.
TEST(EmbreeSubdivision, UntraceableRaysMissInsteadOfAborting) {
  scene_data s = load_scene(std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/displaced_seams.json");
  prepare_options options;
  options.backend = subdivision_backend::embree;
  auto rs = prepare_render_scene(s, 16, 16, options);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const vec3 inside(0), towards(0, 0, 1);
  ASSERT_GE(rs->embree->intersect(inside, towards, 0, inf).object, 0) << "an ordinary ray from inside hits the surface";
  for (const auto& [origin, direction] : {std::pair<vec3, vec3>{inside, vec3(nan, 0, 1)}, {vec3(0, 0, inf), towards},
                                          {vec3(2e18f, 0, 0), towards}, {inside, vec3(0, 0, 3e18f)}}) {
    EXPECT_LT(rs->embree->intersect(origin, direction, 0, inf).object, 0);
    EXPECT_TRUE(rs->embree->occluded(origin, direction, 0, inf));
    vec3 origins[4] = {origin, inside, origin, inside}, directions[4] = {direction, towards, direction, towards};
    ray_hit hits[4];
    rs->embree->intersect8(4, origins, directions, inf, hits);
    EXPECT_LT(hits[0].object, 0);
    EXPECT_GE(hits[1].object, 0) << "the packet's other rays are traced";
  }
}

// Embree applies displacement at commit: one that takes the surface past 1e18 (or a float's range)
// made Embree drop the object without a word, or rays from it abort. It fails as the tessellated
// objects' vertices do, naming the object.
TEST(EmbreeSubdivision, DisplacementPastEmbreesRangeFailsNamingTheObject) {
  scene_data s = load_scene(std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/displaced_seams.json");
  for (material_data& m : s.materials)
    if (m.height.texture >= 0) m.height.scale.factor = 1e30f;
  prepare_options options;
  options.backend = subdivision_backend::embree;
  try {
    prepare_render_scene(s, 16, 16, options);
    ADD_FAILURE() << "no error";
  } catch (const scene_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("object '" + s.objects[0].name + "'"), std::string::npos) << what;
    EXPECT_NE(what.find("its displacement takes vertices more than 1e18 from the origin"), std::string::npos) << what;
  }
}

// corners-plus1 sharpens UVs where three or more charts meet; Embree's PIN_CORNERS, as corners-only,
// pins only a chart's corners with one face: a triangulated box's corners (each chart two
// triangles) move the texture (0.014 in the mean albedo) and say so; a quad cube's agree and do not.
TEST(EmbreeSubdivision, UvJunctionsUnderCornersPlus1AreWarnedOf) {
  auto warnings_for = [](const std::string& mesh, const std::string& uv_rule) {
    scene_data s = parse_scene_json(R"({ "relief": 1, "objects": [ { "name": "box", "mesh": ")" + mesh +
                                        R"(", "subdivision": { "scheme": "catmull-clark", "uv_interpolation": ")" + uv_rule + R"(" } } ] })",
                                    std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/uv_rule.json");
    s.camera = default_camera_for(s);
    clear_recorded_warnings();
    prepare_options options;
    options.backend = subdivision_backend::embree;
    prepare_render_scene(s, 16, 16, options);
    std::string all;
    for (const std::string& w : recorded_warnings()) all += w + "\n";
    return all;
  };
  const std::string box = "../assets/gltf/BoxTextured/BoxTextured.gltf";
  EXPECT_NE(warnings_for(box, "corners-plus1").find("uv_interpolation corners-plus1 at 8 of 8 vertices"), std::string::npos)
      << warnings_for(box, "corners-plus1");
  EXPECT_EQ(warnings_for(box, "corners-only").find("uv_interpolation"), std::string::npos);
  EXPECT_EQ(warnings_for("cube.obj", "corners-plus1").find("uv_interpolation"), std::string::npos);
  // Spot's 12 junctions of 2930 vertices (0.4%) move its albedo by 2.5e-6: not said.
  EXPECT_EQ(warnings_for("../assets/subdiv/keenan_spot/spot_quadrangulated.obj", "corners-plus1").find("uv_interpolation"),
            std::string::npos);
}

// The terminator offset (Hanika 2021) on Embree's grids: rays leave from the limit surface itself, and
// light below the micro-triangle's plane but above the shading normal is traced, as on OpenSubdiv's
// triangles. It was never applied there: a bump-mapped Spot's lit side was 5.5% darker through Embree
// (0.6225 against 0.6589 in the default scene), and --no-terminator-offset changed no bit.
TEST(EmbreeSubdivision, TheTerminatorOffsetAppliesToEmbreesGrids) {
  const int width = 128, height = 80;
  auto lit_side = [&](const film& f) {  // the cow's flank in the sun, 32x40 pixels from (52, 14)
    double sum = 0;
    for (int y = 14; y < 54; ++y)
      for (int x = 52; x < 84; ++x) sum += f.color[size_t(y) * width + x].x;
    return sum / (32 * 40);
  };
  scene_data s = load_scene(std::string(RELIEF_SOURCE_DIR) + "/scenes/default.json");
  s.render.detail = detail_mode::bump;
  auto mean_with = [&](subdivision_backend backend, bool offset) {
    return lit_side(render_with(s, backend, 1, 16, width, height, offset));
  };
  const double osd = mean_with(subdivision_backend::osd, true), osd_off = mean_with(subdivision_backend::osd, false);
  const double embree = mean_with(subdivision_backend::embree, true), embree_off = mean_with(subdivision_backend::embree, false);
  std::printf("bump-mapped cow, its lit flank: osd %.5f (without the offset %.5f), embree %.5f (without %.5f)\n", osd, osd_off, embree,
              embree_off);
  ASSERT_GT(osd - osd_off, 0.02 * osd) << "the offset brightens the bumps' grazing side";
  EXPECT_GT(embree - embree_off, 0.5 * (osd - osd_off)) << "and does on Embree's grids";
  EXPECT_LT(std::abs(embree - osd), 0.25 * (osd - osd_off));
}

// Embree's grids are never hit on a surface 1e13 from the origin (a unit cube scaled 1e13 vanished
// without a word; at 1e12 it renders as OpenSubdiv's): such objects go to OpenSubdiv, saying why.
TEST(EmbreeSubdivision, SurfacesPastItsReachGoToOpenSubdiv) {
  for (float scale : {1e12f, 1e13f}) {
    scene_data s = shape_scene("cube.obj");
    s.objects[0].world_from_object = glm::scale(mat4(1), vec3(scale));
    s.camera = default_camera_for(s);
    clear_recorded_warnings();
    const film f = render_with(s, subdivision_backend::embree, 1, 2, 32, 32);
    const bool far = scale > 1e12f;
    std::vector<std::string> warnings = recorded_warnings();
    EXPECT_EQ(warnings.size(), far ? 1u : 0u) << scale;
    if (far && !warnings.empty()) {
      EXPECT_NE(warnings[0].find("misses surfaces more than 1e12 from the origin"), std::string::npos) << warnings[0];
    }
    size_t covered = 0;
    for (const vec3& n : f.normal) covered += glm::length(n) > 0.5f;  // depths this far are past background_depth
    EXPECT_GT(covered, f.normal.size() / 8) << "the cube is seen at scale " << scale;
  }
}
