// Limit-surface tessellation: watertight meshes under strongly varying rates, screen-space dicing,
// vertices on OpenSubdiv's limit surface, creases, holes, Loop, determinism, and every regression
// shape of OpenSubdiv loads (or fails with a clear message).
#include "camera.h"
#include "lecture_subdivision.h"
#include "log.h"
#include "obj_loader.h"
#include "render_mesh.h"
#include "scene_error.h"
#include "scene_loader.h"
#include "tangents.h"
#include "tessellation.h"

#include <opensubdiv/bfr/refinerSurfaceFactory.h>
#include <opensubdiv/bfr/surface.h>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <tuple>

#include "subdivision.h"

using namespace relief;

namespace {

const std::string shapes = std::string(RELIEF_SOURCE_DIR) + "/scenes/assets/subdiv/opensubdiv/";

subdivision_settings settings_for(const polygon_mesh& cage, subdivision_scheme scheme) {
  subdivision_settings s = settings_from_tags(cage.tags);
  s.scheme = scheme;
  return s;
}

subdivision_scheme scheme_of(const std::string& file) {
  if (file.rfind("loop_", 0) == 0) return subdivision_scheme::loop;
  if (file.rfind("bilinear_", 0) == 0) return subdivision_scheme::bilinear;
  return subdivision_scheme::catmull_clark;
}

// A camera almost touching the limit surface near the cage's first vertex, looking across the
// shape: edges next to it are long on screen, edges on the far side short.
camera_model corner_camera(const polygon_mesh& cage, const subdivision_settings& settings, int size = 256) {
  subdivision_settings uniform = settings;
  uniform.adaptive = false;
  uniform.level = 2;
  triangle_mesh coarse = tessellate_subdivision(cage, uniform, dicing_settings{}, {}, "probe");
  vec3 lo(1e30f), hi(-1e30f), centre(0);
  for (const vec3& p : coarse.positions) lo = glm::min(lo, p), hi = glm::max(hi, p), centre += p;
  centre /= float(coarse.positions.size());
  size_t nearest = 0;
  for (size_t i = 0; i < coarse.positions.size(); ++i)
    if (glm::length(coarse.positions[i] - cage.positions[0]) < glm::length(coarse.positions[nearest] - cage.positions[0]))
      nearest = i;
  camera_data c;
  c.from = coarse.positions[nearest] + coarse.normals[nearest] * (0.03f * glm::length(hi - lo));
  c.to = centre;
  c.up = std::abs(glm::normalize(c.to - c.from).y) > 0.9f ? vec3(1, 0, 0) : vec3(0, 1, 0);
  c.yfov = 90;
  return make_camera_model(c, size, size);
}

struct edge_counts {
  size_t boundary = 0, interior = 0, nonmanifold = 0;
};

// Topology on the shared point ids: how many triangles use each edge.
edge_counts count_edges(const triangle_mesh& m) {
  std::map<std::pair<uint32_t, uint32_t>, int> uses;
  for (const glm::uvec3& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      uint32_t a = m.point_ids[t[k]], b = m.point_ids[t[(k + 1) % 3]];
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  edge_counts c;
  for (const auto& [edge, n] : uses) (n == 1 ? c.boundary : n == 2 ? c.interior : c.nonmanifold)++;
  return c;
}

void expect_watertight(const std::string& file) {
  polygon_mesh cage = load_obj(shapes + file);
  subdivision_settings s = settings_for(cage, scheme_of(file));
  s.max_level = 7;
  camera_model camera = corner_camera(cage, s);
  dicing_settings dicing;
  dicing.dicing_rate = 4;
  dicing.offscreen_scale = 1;  // the near corner is partly behind the camera: keep its rates high
  tessellation_stats stats;
  triangle_mesh m = tessellate_subdivision(cage, s, dicing, {&camera, mat4(1)}, file, &stats);
  ASSERT_GT(m.triangles.size(), 0u) << file;
  EXPECT_LE(stats.min_rate * 2, stats.max_rate) << file << ": the camera should make rates vary strongly";
  std::printf("%s: edge rates %d..%d, %zu triangles\n", file.c_str(), stats.min_rate, stats.max_rate, stats.triangles);
  edge_counts edges = count_edges(m);
  EXPECT_EQ(edges.boundary, 0u) << file << ": a closed cage must tessellate without cracks";
  EXPECT_EQ(edges.nonmanifold, 0u) << file;
  // Every vertex carries its shared point's exact bits, and no two shared points coincide.
  std::map<uint32_t, vec3> point_position;
  for (size_t v = 0; v < m.positions.size(); ++v) {
    auto [it, inserted] = point_position.emplace(m.point_ids[v], m.positions[v]);
    if (!inserted) {
      ASSERT_EQ(std::memcmp(&it->second, &m.positions[v], sizeof(vec3)), 0) << file;
    }
  }
  std::set<std::tuple<float, float, float>> distinct;
  for (const auto& [id, p] : point_position) distinct.insert({p.x, p.y, p.z});
  EXPECT_EQ(distinct.size(), point_position.size()) << file << ": duplicate positions";
}

// Polygons of a cage traced as they are (scheme none): a concave face covers itself, not its hull.
// The fan from the first corner of an L-shaped hexagon starting at its outer corner covered area 4,
// with one triangle wound backwards.
TEST(TriangulatePolygon, ConcaveFacesAreCutEarByEar) {
  auto signed_areas = [](const std::vector<vec3>& points, const std::vector<glm::ivec3>& triangles, vec3 normal) {
    std::vector<float> areas;
    for (const glm::ivec3& t : triangles)
      areas.push_back(0.5f * glm::dot(glm::cross(points[t[1]] - points[t[0]], points[t[2]] - points[t[0]]), normal));
    return areas;
  };
  // The L (area 3) from each of its six corners, and tilted out of the xy plane.
  const std::vector<vec3> l = {{2, 0, 0}, {2, 1, 0}, {1, 1, 0}, {1, 2, 0}, {0, 2, 0}, {0, 0, 0}};
  const glm::mat3 tilt = glm::mat3(glm::rotate(glm::mat4(1), 0.7f, glm::normalize(vec3(1, 2, 3))));
  for (int start = 0; start < 6; ++start)
    for (bool tilted : {false, true}) {
      std::vector<vec3> points;
      for (int k = 0; k < 6; ++k) points.push_back(tilted ? tilt * l[size_t((start + k) % 6)] : l[size_t((start + k) % 6)]);
      std::vector<glm::ivec3> triangles = triangulate_polygon(points.data(), 6);
      ASSERT_EQ(triangles.size(), 4u) << "start " << start;
      float total = 0;
      for (float a : signed_areas(points, triangles, tilted ? tilt * vec3(0, 0, 1) : vec3(0, 0, 1))) {
        EXPECT_GT(a, 0) << "start " << start << (tilted ? ", tilted" : "") << ": a triangle wound against the face or flat";
        total += a;
      }
      EXPECT_NEAR(total, 3, 1e-5) << "start " << start << (tilted ? ", tilted" : "");
    }
  // An arrowhead quad from a convex corner (its fan would cross the notch).
  const std::vector<vec3> arrow = {{0, 0, 0}, {2, 1, 0}, {0, 2, 0}, {0.5f, 1, 0}};
  float arrow_area = 0;
  for (float a : signed_areas(arrow, triangulate_polygon(arrow.data(), 4), vec3(0, 0, 1))) {
    EXPECT_GT(a, 0);
    arrow_area += a;
  }
  EXPECT_NEAR(arrow_area, 1.5f, 1e-6);
  // Small features of a large face: a comb of 400 teeth 0.5 wide on a 400-unit base (a tolerance
  // scaled by the whole face took its corners for straight and fanned it, covering area 40,300 for
  // 500), and an L with one corner given twice (it hid the reflex turn next to it).
  auto covered = [&](const std::vector<vec3>& points, float area, const char* what) {
    float total = 0;
    size_t backwards = 0;
    for (float a : signed_areas(points, triangulate_polygon(points.data(), int(points.size())), vec3(0, 0, 1)))
      total += a, backwards += a < -1e-6f;
    EXPECT_EQ(backwards, 0u) << what;
    EXPECT_NEAR(total, area, 1e-4f * area) << what;
  };
  std::vector<vec3> comb = {{0, 0, 0}, {400, 0, 0}, {400, 1, 0}};
  for (int i = 399; i >= 0; --i)
    for (vec3 p : {vec3(i + 0.5f, 1, 0), vec3(i + 0.5f, 1.5f, 0), vec3(i, 1.5f, 0), vec3(i, 1, 0)}) comb.push_back(p);
  covered(comb, 400 + 400 * 0.25f, "comb");
  covered({{2, 0, 0}, {2, 1, 0}, {1, 1, 0}, {1, 1, 0}, {1, 2, 0}, {0, 2, 0}, {0, 0, 0}}, 3, "L with a corner twice");
  covered({{0, 0, 0}, {100, 0, 0}, {100, 100, 0}, {50.1f, 100, 0}, {50, 99.8f, 0}, {49.9f, 100, 0}, {0, 100, 0}},
          10000 - 0.1f * 0.2f, "a 0.2 notch in a 100-unit square");
  // Convex faces keep the fan they always had, so meshes of them trace the same triangles.
  const std::vector<vec3> square = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  EXPECT_EQ(triangulate_polygon(square.data(), 4), (std::vector<glm::ivec3>{{0, 1, 2}, {0, 2, 3}}));
  // A bowtie has no ear: still two triangles, both hit (the fan).
  const std::vector<vec3> bowtie = {{0, 0, 0}, {1, 1, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_EQ(triangulate_polygon(bowtie.data(), 4).size(), 2u);
}

TEST(Tessellation, ClosedCagesAreWatertightUnderVaryingRates) {
  for (const char* file : {"catmark_cube.obj", "catmark_cube_creases1.obj", "catmark_cube_corner4.obj", "catmark_torus.obj",
                           "catmark_toroidal_tet.obj", "catmark_gregory_test8.obj", "catmark_pyramid.obj",
                           "catmark_smoothtris0.obj", "catmark_righthanded.obj", "catmark_cubes_semisharp.obj",
                           "loop_cube.obj", "loop_icosahedron.obj", "loop_cubes_semisharp.obj", "bilinear_cube.obj"})
    expect_watertight(file);
}

// The triangle budget counts an object at several dicing rates from one measurement of its edges;
// the count must be what dicing makes, and dicing from that measurement must give the bits a fresh
// measurement at the same rate gives.
TEST(Tessellation, OneMeasurementCountsAndDicesAtAnyRate) {
  polygon_mesh cage = load_obj(std::string(RELIEF_SOURCE_DIR) + "/scenes/assets/subdiv/keenan_spot/spot_control_mesh.obj");
  subdivision_settings s;
  s.scheme = subdivision_scheme::catmull_clark;
  camera_model camera = corner_camera(cage, s);
  const dicing_view view{&camera, mat4(1)};
  measured_surface measured = measure_subdivision(cage, s, dicing_settings{}, view, "spot");
  size_t previous = 0;
  for (float rate : {8.0f, 2.0f, 0.5f}) {
    dicing_settings d;
    d.dicing_rate = rate;
    triangle_mesh reused = dice(measured, d);
    EXPECT_EQ(count_triangles(measured, d), reused.triangles.size()) << rate;
    EXPECT_GT(reused.triangles.size(), previous) << rate;  // the rates follow the dicing rate
    previous = reused.triangles.size();
    triangle_mesh fresh = tessellate_subdivision(cage, s, d, view, "spot");
    ASSERT_EQ(fresh.positions.size(), reused.positions.size()) << rate;
    EXPECT_EQ(std::memcmp(fresh.positions.data(), reused.positions.data(), fresh.positions.size() * sizeof(vec3)), 0) << rate;
    EXPECT_EQ(std::memcmp(fresh.triangles.data(), reused.triangles.data(), fresh.triangles.size() * sizeof(glm::uvec3)), 0) << rate;
  }
}

TEST(Tessellation, SpotIsWatertight) {
  polygon_mesh cage = load_obj(std::string(RELIEF_SOURCE_DIR) + "/scenes/assets/subdiv/keenan_spot/spot_control_mesh.obj");
  subdivision_settings s;
  s.scheme = subdivision_scheme::catmull_clark;
  camera_model camera = corner_camera(cage, s);
  triangle_mesh m = tessellate_subdivision(cage, s, dicing_settings{}, {&camera, mat4(1)}, "spot");
  edge_counts edges = count_edges(m);
  EXPECT_EQ(edges.boundary, 0u);
  EXPECT_EQ(edges.nonmanifold, 0u);
  EXPECT_EQ(m.uvs.size(), m.positions.size()) << "face-varying UVs are evaluated";
}

// The twelve edges of scenes/tests/cube.obj, creased.
void crease_every_cube_edge(subdivision_settings& s, float sharpness) {
  const int edges[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6}, {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  for (auto& e : edges) s.creases.push_back({e[0], e[1], sharpness});
}

// Rendering's dicing (no patch data) and the tools' (every face evaluates all its vertices).
std::pair<triangle_mesh, triangle_mesh> dice_shared_and_own(const polygon_mesh& cage, const subdivision_settings& s,
                                                           tessellation_stats& shared_stats, tessellation_stats& own_stats) {
  camera_model camera = corner_camera(cage, s);
  dicing_settings render;
  render.patch_data = false;
  triangle_mesh shared = tessellate_subdivision(cage, s, render, {&camera, mat4(1)}, "shared", &shared_stats);
  triangle_mesh own = tessellate_subdivision(cage, s, dicing_settings{}, {&camera, mat4(1)}, "own", &own_stats);
  EXPECT_EQ(own_stats.evaluated, own_stats.vertices);
  EXPECT_EQ(shared.positions.size(), own.positions.size());
  EXPECT_EQ(std::memcmp(shared.positions.data(), own.positions.data(), own.positions.size() * sizeof(vec3)), 0)
      << "the positions are the owners' either way";
  EXPECT_EQ(shared.point_ids, own.point_ids);
  return {std::move(shared), std::move(own)};
}

template <class V>
float max_difference(const std::vector<V>& a, const std::vector<V>& b) {
  float d = 0;
  for (size_t i = 0; i < a.size(); ++i) d = std::max(d, glm::length(a[i] - b[i]));
  return d;
}

// The cage face each tessellated vertex belongs to, for checking vertices against Bfr face by face.
std::vector<int> vertex_faces(const triangle_mesh& m) {
  std::vector<int> face_of(m.positions.size(), -1);
  for (size_t t = 0; t < m.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) face_of[m.triangles[t][k]] = m.triangle_faces[t];
  return face_of;
}

// The cage's points as Bfr reads them: x, y, z after one another.
std::vector<float> flat_points(const polygon_mesh& cage) {
  std::vector<float> out;
  for (const vec3& p : cage.positions) out.insert(out.end(), {p.x, p.y, p.z});
  return out;
}

TEST(Tessellation, SmoothSharedPointsAreEvaluatedOnce) {
  // A closed smooth cage (extraordinary vertices, no creases), its UVs dropped: every point is
  // smooth, so each is evaluated exactly once, and every vertex of a point carries the same normal.
  // The faces' own evaluations agree with it to rounding.
  polygon_mesh tet = load_obj(shapes + "catmark_toroidal_tet.obj");
  tet.uvs.clear();
  tet.face_uvs.clear();
  tessellation_stats shared_stats, own_stats;
  auto [shared, own] = dice_shared_and_own(tet, settings_for(tet, subdivision_scheme::catmull_clark), shared_stats, own_stats);
  EXPECT_EQ(shared_stats.evaluated, shared_stats.points);
  EXPECT_LT(shared_stats.evaluated, shared_stats.vertices);
  std::map<uint32_t, vec3> point_normal;
  for (size_t v = 0; v < shared.normals.size(); ++v) {
    auto [it, inserted] = point_normal.emplace(shared.point_ids[v], shared.normals[v]);
    if (!inserted) {
      ASSERT_EQ(std::memcmp(&it->second, &shared.normals[v], sizeof(vec3)), 0) << v;
    }
  }
  EXPECT_LT(max_difference(shared.normals, own.normals), 1e-4f);
  std::printf("toroidal tet: %zu of %zu vertices evaluated; normals within %g of each face's own\n", shared_stats.evaluated,
              shared_stats.vertices, max_difference(shared.normals, own.normals));

  // Spot has UV seams: a seam's vertices are each evaluated by their own face and keep their own
  // UVs (as they did), the rest take their owner's; UVs agree with each face's own to rounding.
  polygon_mesh spot = load_obj(std::string(RELIEF_SOURCE_DIR) + "/scenes/assets/subdiv/keenan_spot/spot_control_mesh.obj");
  subdivision_settings s;
  s.scheme = subdivision_scheme::catmull_clark;
  auto [spot_shared, spot_own] = dice_shared_and_own(spot, s, shared_stats, own_stats);
  EXPECT_GT(shared_stats.evaluated, shared_stats.points) << "seam copies are evaluated";
  EXPECT_LT(shared_stats.evaluated, shared_stats.vertices);
  std::map<uint32_t, std::set<std::pair<float, float>>> point_uvs;
  for (size_t v = 0; v < spot_shared.uvs.size(); ++v)
    point_uvs[spot_shared.point_ids[v]].insert({spot_shared.uvs[v].x, spot_shared.uvs[v].y});
  size_t seam_points = 0;
  for (const auto& [point, uvs] : point_uvs) seam_points += uvs.size() > 1;
  EXPECT_GT(seam_points, 0u);
  EXPECT_LT(max_difference(spot_shared.uvs, spot_own.uvs), 1e-5f);
  // Measured 8e-4, at cage vertices: there each face's approximated patch (Bfr) has its own normal,
  // which sharing makes one; 1.3e-4 elsewhere.
  EXPECT_LT(max_difference(spot_shared.normals, spot_own.normals), 2e-3f);
  // Infinitely sharp creases everywhere: no point is smooth, so every vertex is evaluated by its own
  // face and keeps its face's normal.
  polygon_mesh cube = load_obj(std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/cube.obj");
  subdivision_settings creased;
  creased.scheme = subdivision_scheme::catmull_clark;
  crease_every_cube_edge(creased, 10);
  auto [cube_shared, cube_own] = dice_shared_and_own(cube, creased, shared_stats, own_stats);
  EXPECT_EQ(shared_stats.evaluated, shared_stats.vertices);
  EXPECT_EQ(std::memcmp(cube_shared.normals.data(), cube_own.normals.data(), cube_own.normals.size() * sizeof(vec3)), 0);
}

// The cube cage seen face-on, filling most of the view.
struct dicing_case {
  polygon_mesh cage = load_obj(shapes + "catmark_cube.obj");
  subdivision_settings settings = settings_for(cage, subdivision_scheme::catmull_clark);
  camera_model camera_at(float distance) const {
    camera_data c;
    c.from = {0, 0, distance};
    c.to = {0, 0, 0};
    c.yfov = 40;
    return make_camera_model(c, 320, 240);
  }
  triangle_mesh dice(float distance, float rate) {
    camera_model camera = camera_at(distance);
    dicing_settings d;
    d.dicing_rate = rate;
    settings.max_level = 10;
    return tessellate_subdivision(cage, settings, d, {&camera, mat4(1)}, "cube");
  }
};

std::vector<float> on_screen_edge_lengths(const triangle_mesh& m, const camera_model& camera) {
  std::vector<float> lengths;
  for (const glm::uvec3& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      vec3 edge[2] = {m.positions[t[k]], m.positions[t[(k + 1) % 3]]};
      vec3 d = edge[0] - camera.position;
      if (glm::dot(glm::cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]), d) >= 0)
        continue;  // back-facing: seen edge-on at the silhouette, shorter than its true size
      lengths.push_back(projected_length_px(camera, edge, 2, 1));
    }
  return lengths;
}

float median(std::vector<float> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

TEST(Tessellation, ScreenSpaceDicing) {
  dicing_case c;
  for (float rate : {1.0f, 2.0f, 4.0f}) {
    triangle_mesh m = c.dice(7, rate);
    float med = median(on_screen_edge_lengths(m, c.camera_at(7)));
    EXPECT_GE(med, 0.5f * rate) << "dicing rate " << rate;
    EXPECT_LE(med, 1.5f * rate) << "dicing rate " << rate;
    std::printf("dicing rate %.0f px: median projected edge %.2f px, %zu triangles\n", rate, med, m.triangles.size());
  }
  double halving = double(c.dice(7, 1).triangles.size()) / c.dice(7, 2).triangles.size();
  double farther = double(c.dice(14, 1).triangles.size()) / c.dice(7, 1).triangles.size();
  std::printf("halving the dicing rate: x%.2f triangles; twice as far: x%.3f\n", halving, farther);
  EXPECT_NEAR(halving, 4, 0.6);
  EXPECT_NEAR(farther, 0.25, 0.05);
}

// Under an orthographic camera a length's size on screen does not depend on its distance: the cube
// moved along the view is diced into the same triangles, at the requested edge length on screen;
// halving ortho_height doubles every rate (4x the triangles).
TEST(Tessellation, OrthographicDicingFollowsOrthoHeightNotDistance) {
  dicing_case c;
  c.settings.max_level = 10;
  auto ortho_at = [](float distance, float ortho_height) {
    camera_data d;
    d.from = {0, 0, distance};
    d.to = {0, 0, 0};
    d.projection = camera_projection::orthographic;
    d.ortho_height = ortho_height;
    return make_camera_model(d, 320, 240);
  };
  auto dice = [&](const camera_model& camera, tessellation_stats& stats) {
    dicing_settings d;
    d.dicing_rate = 1;
    return tessellate_subdivision(c.cage, c.settings, d, {&camera, mat4(1)}, "cube", &stats);
  };
  const camera_model near = ortho_at(3.5f, 4), far = ortho_at(70, 4), zoomed = ortho_at(3.5f, 2);
  tessellation_stats near_stats, far_stats, zoomed_stats;
  const triangle_mesh near_mesh = dice(near, near_stats), far_mesh = dice(far, far_stats), zoomed_mesh = dice(zoomed, zoomed_stats);
  const float med = median(on_screen_edge_lengths(near_mesh, near));
  std::printf("orthographic: %zu triangles from 3.5, %zu from 70 (rates %d..%d), %zu at half the ortho_height; median edge %.2f px\n",
              near_mesh.triangles.size(), far_mesh.triangles.size(), far_stats.min_rate, far_stats.max_rate,
              zoomed_mesh.triangles.size(), med);
  EXPECT_EQ(near_mesh.triangles.size(), far_mesh.triangles.size());
  EXPECT_EQ(near_stats.min_rate, far_stats.min_rate);
  EXPECT_EQ(near_stats.max_rate, far_stats.max_rate);
  EXPECT_GE(med, 0.5f);
  EXPECT_LE(med, 1.5f);
  EXPECT_NEAR(double(zoomed_mesh.triangles.size()) / near_mesh.triangles.size(), 4, 0.6);
  // Projected lengths: a unit facing the camera is height / ortho_height pixels at any distance, and
  // off screen (at a point beyond the frame) the same, coarsened.
  const vec3 unit[2] = {{0, 0, 0}, {1, 0, 0}}, beyond[2] = {{50, 0, 0}, {51, 0, 0}};
  EXPECT_NEAR(projected_length_px(near, unit, 2, 4), 60, 1e-3f);
  EXPECT_NEAR(projected_length_px(far, unit, 2, 4), 60, 1e-3f);
  bool on_screen = true;
  EXPECT_NEAR(projected_length_px(far, beyond, 2, 4, &on_screen), 15, 1e-3f);
  EXPECT_FALSE(on_screen);
}

TEST(Tessellation, DisplacementLookupsAreFilteredOverTheirOwnMicroQuad) {
  // A 16 x 1 quad seen face-on is diced into about square micro-quads: many columns along u, few rows
  // along v. The height lookup's footprint is one micro-quad: as long on the surface as it is wide.
  // (With the face's mean rate for both sides it was 16 times longer along u than along v.)
  polygon_mesh strip;
  strip.source = "strip";
  strip.positions = {{-8, -0.5f, 0}, {8, -0.5f, 0}, {8, 0.5f, 0}, {-8, 0.5f, 0}};
  strip.face_sizes = {4};
  strip.face_vertices = {0, 1, 2, 3};
  strip.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  strip.face_uvs = {0, 1, 2, 3};
  subdivision_settings s;
  s.scheme = subdivision_scheme::bilinear;
  s.max_level = 10;
  camera_data c;
  c.from = {0, 0, 20};  // the whole strip on screen: off-screen edges are diced coarser
  c.to = {0, 0, 0};
  c.yfov = 40;
  camera_model camera = make_camera_model(c, 320, 240);
  std::mutex mutex;
  std::vector<texture_footprint> footprints;
  displacement_settings record;
  record.displace = [&](const displacement_input& in) {
    std::lock_guard<std::mutex> lock(mutex);
    footprints.push_back(in.footprint);
    return displacement_output{in.p, in.dpdu, in.dpdv, 0};
  };
  dicing_settings d;
  d.dicing_rate = 2;
  measured_surface measured = measure_subdivision(strip, s, d, {&camera, mat4(1)}, "strip", record);
  footprints.clear();  // the measuring pass's lookups: coarse, on purpose
  tessellation_stats stats;
  dice(measured, d, &stats);
  ASSERT_FALSE(footprints.empty());
  double worst = 1;
  for (const texture_footprint& f : footprints) {
    // The UVs span the quad: a unit of u is 16 long on the surface, a unit of v 1 long.
    double along_u = 16.0 * glm::length(f.duv_dx), along_v = 1.0 * glm::length(f.duv_dy);
    worst = std::max({worst, along_u / along_v, along_v / along_u});
  }
  std::printf("strip: rates %d-%d, %zu lookups, footprint's sides on the surface differ by at most x%.3f\n",
              stats.min_rate, stats.max_rate, footprints.size(), worst);
  EXPECT_GT(stats.max_rate, 8 * stats.min_rate);
  EXPECT_LT(worst, 1.25);

  // Embree's grid takes the larger rate of each pair of opposite edges; other faces the mean rate.
  const int quad[4] = {3, 5, 7, 4}, triangle[3] = {2, 4, 6};
  EXPECT_EQ(micro_quad_size(quad, 4), vec2(1.0f / 5, 1.0f / 4));
  EXPECT_EQ(micro_quad_size(quad, 4, true), vec2(1.0f / 7, 1.0f / 5));
  EXPECT_EQ(micro_quad_size(triangle, 3), vec2(1.0f / 4));
}

TEST(Tessellation, OffscreenGeometryIsCoarserButNotDropped) {
  dicing_case c;
  camera_data away;
  away.from = {0, 0, 7};
  away.to = {0, 0, 14};  // looking away: the cube is behind the camera
  camera_model camera = make_camera_model(away, 320, 240);
  dicing_settings d;
  tessellation_stats behind, in_view;
  tessellate_subdivision(c.cage, c.settings, d, {&camera, mat4(1)}, "cube", &behind);
  camera_model facing = c.camera_at(7);
  tessellate_subdivision(c.cage, c.settings, d, {&facing, mat4(1)}, "cube", &in_view);
  EXPECT_GT(behind.triangles, 0u);
  EXPECT_GT(behind.min_rate, 0);
  // Four times coarser per edge than on screen at the same distance (Cycles' off-screen scale).
  std::printf("behind the camera: %zu triangles, rates %d..%d; in view: %zu, rates %d..%d\n", behind.triangles,
              behind.min_rate, behind.max_rate, in_view.triangles, in_view.min_rate, in_view.max_rate);
  EXPECT_LT(behind.triangles * 4, in_view.triangles);
  EXPECT_LT(behind.max_rate * 3, in_view.max_rate);
}

// A face larger than the view, whose edges all lie off screen or behind the camera, is diced as its
// interior is seen: a 40 x 40 ground quad under a camera 3 above it, at 160x120, had micro-edges of
// 18-28 px near the camera (its edges' coarsened lengths set the rates); now at most what max_level
// allows there (2 px: the near ground needs about 2000 segments across the quad, 1024 at most).
TEST(Tessellation, AFaceLargerThanTheViewIsDicedAsItsInteriorIsSeen) {
  // A quad, and the same ground as a triangle and a pentagon (Bfr dices those as quad sub-faces).
  polygon_mesh quad, triangle, pentagon;
  quad.positions = {{-20, 0, 20}, {20, 0, 20}, {20, 0, -20}, {-20, 0, -20}};
  quad.face_sizes = {4};
  quad.face_vertices = {0, 1, 2, 3};
  triangle.positions = {{-40, 0, 20}, {40, 0, 20}, {0, 0, -40}};
  triangle.face_sizes = {3};
  triangle.face_vertices = {0, 1, 2};
  pentagon.positions = {{-20, 0, 20}, {20, 0, 20}, {25, 0, -5}, {0, 0, -25}, {-25, 0, -5}};
  pentagon.face_sizes = {5};
  pentagon.face_vertices = {0, 1, 2, 3, 4};
  for (const polygon_mesh* shape : {&quad, &triangle, &pentagon}) {
  const polygon_mesh& cage = *shape;
  subdivision_settings settings = settings_for(cage, subdivision_scheme::bilinear);
  settings.adaptive = true;
  settings.max_level = 10;
  camera_data c;
  c.from = {0, 3, 5}, c.to = {0, 0, 0}, c.yfov = 40;
  const camera_model camera = make_camera_model(c, 160, 120);
  triangle_mesh m = tessellate_subdivision(cage, settings, dicing_settings{}, {&camera, mat4(1)}, "ground");
  auto raster = [&](vec3 p, glm::vec2& at) {
    vec3 d = p - camera.position;
    float z = glm::dot(d, camera.forward);
    if (z <= 0) return false;
    at = {glm::dot(d, camera.right) / (z * camera.tan_half_yfov * camera.aspect), glm::dot(d, camera.up) / (z * camera.tan_half_yfov)};
    at = {(at.x + 1) * 0.5f * camera.width, (1 - at.y) * 0.5f * camera.height};
    return at.x >= 0 && at.y >= 0 && at.x <= camera.width && at.y <= camera.height;
  };
  float longest = 0;
  size_t seen = 0;
  for (const glm::uvec3& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      glm::vec2 a, b;
      if (!raster(m.positions[t[k]], a) || !raster(m.positions[t[(k + 1) % 3]], b)) continue;
      longest = std::max(longest, glm::length(b - a)), ++seen;
    }
  ASSERT_GT(seen, 1000u);
  EXPECT_LT(longest, 3.5f) << cage.face_sizes[0] << " corners: the longest micro-edge in view, in pixels (a micro-quad's "
                              "diagonal is ~1.4x its side)";
  }
}

// Exact limit positions (and, when asked, normals) of the uniformly refined vertices, from Far
// (stencils, no patches).
std::vector<vec3> far_limit_points(const polygon_mesh& cage, const subdivision_settings& s, int level,
                                   std::vector<vec3>* normals = nullptr) {
  using namespace OpenSubdiv;
  auto refiner = build_topology_refiner(cage, s, "cube");
  Far::TopologyRefiner::UniformOptions options(level);
  options.fullTopologyInLastLevel = true;  // Limit() needs it
  refiner->RefineUniform(options);
  struct point {
    vec3 p{0};
    void Clear() { p = vec3(0); }
    void AddWithWeight(const point& o, float w) { p += o.p * w; }
  };
  std::vector<point> buffer(refiner->GetNumVerticesTotal());
  for (size_t i = 0; i < cage.positions.size(); ++i) buffer[i].p = cage.positions[i];
  Far::PrimvarRefiner primvar(*refiner);
  point* src = buffer.data();
  for (int l = 1; l <= level; ++l) {
    point* dst = src + refiner->GetLevel(l - 1).GetNumVertices();
    primvar.Interpolate(l, src, dst);
    src = dst;
  }
  const size_t count = size_t(refiner->GetLevel(level).GetNumVertices());
  std::vector<point> limit(count), du(count), dv(count);
  point* limit_out = limit.data();
  if (normals) {
    point *du_out = du.data(), *dv_out = dv.data();
    primvar.Limit(src, limit_out, du_out, dv_out);
    normals->clear();
    for (size_t i = 0; i < count; ++i) normals->push_back(glm::normalize(glm::cross(du[i].p, dv[i].p)));
  } else {
    primvar.Limit(src, limit_out);
  }
  std::vector<vec3> out;
  for (const point& p : limit) out.push_back(p.p);
  return out;
}

TEST(Tessellation, VerticesLieOnTheLimitSurface) {
  polygon_mesh cage = load_obj(shapes + "catmark_cube.obj");
  subdivision_settings s = settings_for(cage, subdivision_scheme::catmull_clark);
  s.adaptive = false;
  s.level = 3;
  triangle_mesh m = tessellate_subdivision(cage, s, dicing_settings{}, {}, "cube");
  std::vector<vec3> exact = far_limit_points(cage, s, 3);
  // The uniform rate-8 tessellation samples the same parameter points as three levels of
  // refinement: each of Far's limit points has a tessellated point on top of it.
  double worst = 0, worst_regular = 0;
  for (const vec3& q : exact) {
    float best = 1e30f;
    for (const vec3& p : m.positions) best = std::min(best, glm::length(p - q));
    worst = std::max(worst, double(best));
    bool near_corner = false;  // Bfr approximates the patches next to the valence-3 corners (Gregory)
    for (const vec3& corner : cage.positions) near_corner = near_corner || glm::length(q - corner) < 1.2f;
    if (!near_corner) worst_regular = std::max(worst_regular, double(best));
  }
  std::printf("limit points: max distance %.3g (cube size 2.8), away from extraordinary corners %.3g\n", worst,
              worst_regular);
  EXPECT_LT(worst, 1e-5);
  EXPECT_LT(worst_regular, 1e-5);
  EXPECT_EQ(m.triangles.size(), 6u * 8 * 8 * 2);
}

TEST(Tessellation, RegularFacesMatchBfrsOwnEvaluation) {
  // On regular faces the dicer combines Bfr's stencil weights itself. The torus's faces are all
  // regular. Displaced by a constant h along the normal, a vertex's dP/du is dP/du + h dN/du, and
  // dN/du comes from the second derivatives (Weingarten): checked here against Bfr's Evaluate.
  using namespace OpenSubdiv;
  polygon_mesh cage = load_obj(shapes + "catmark_torus.obj");
  subdivision_settings s = settings_for(cage, subdivision_scheme::catmull_clark);
  s.adaptive = false;
  s.level = 3;
  const float h = 0.05f;
  displacement_settings offset;
  offset.displace = [h](const displacement_input& in) {
    return displacement_output{in.p + h * in.n, in.dpdu + h * in.dndu, in.dpdv + h * in.dndv, h};
  };
  triangle_mesh plain = tessellate_subdivision(cage, s, dicing_settings{}, {}, "torus");
  triangle_mesh displaced = tessellate_subdivision(cage, s, dicing_settings{}, {}, "torus", nullptr, offset);

  auto refiner = build_topology_refiner(cage, s, "torus");
  Bfr::RefinerSurfaceFactory<> factory(*refiner);
  const std::vector<float> cage_points = flat_points(cage);
  const std::vector<int> face_of = vertex_faces(plain);
  Bfr::Surface<float> surface;
  std::vector<float> patch_points;
  int current = -1, regular_faces = 0;
  double worst_p = 0, worst_d = 0, worst_displaced = 0;
  auto v3 = [](const float* f) { return vec3(f[0], f[1], f[2]); };
  for (size_t v = 0; v < plain.positions.size(); ++v) {
    if (face_of[v] != current) {
      current = face_of[v];
      ASSERT_TRUE(factory.InitVertexSurface(current, &surface));
      regular_faces += surface.IsRegular();
      patch_points.resize(size_t(surface.GetNumPatchPoints()) * 3);
      surface.PreparePatchPoints(cage_points.data(), 3, patch_points.data(), 3);
    }
    const float uv[2] = {plain.patch_coords[v].x, plain.patch_coords[v].y};
    float p[3], du[3], dv[3], duu[3], duv[3], dvv[3];
    surface.Evaluate(uv, patch_points.data(), 3, p, du, dv, duu, duv, dvv);
    vec3 Du = v3(du), Dv = v3(dv), cross = glm::cross(Du, Dv), n = glm::normalize(cross);
    auto normal_derivative = [&](vec3 d_cross) { return (d_cross - n * glm::dot(n, d_cross)) / glm::length(cross); };
    vec3 dndu = normal_derivative(glm::cross(v3(duu), Dv) + glm::cross(Du, v3(duv)));
    worst_p = std::max(worst_p, double(glm::length(plain.positions[v] - v3(p))));
    worst_d = std::max({worst_d, double(glm::length(plain.dpdu[v] - Du) / glm::length(Du)),
                        double(glm::length(plain.dpdv[v] - Dv) / glm::length(Dv))});
    worst_displaced = std::max(worst_displaced, double(glm::length(displaced.dpdu[v] - (Du + h * dndu)) / glm::length(Du)));
  }
  std::printf("torus: %d regular faces of %d; positions within %.2g, dP/du, dP/dv within %.2g, displaced dP/du within %.2g\n",
              regular_faces, int(cage.face_sizes.size()), worst_p, worst_d, worst_displaced);
  EXPECT_EQ(regular_faces, int(cage.face_sizes.size()));
  EXPECT_LT(worst_p, 1e-5);
  EXPECT_LT(worst_d, 1e-5);
  EXPECT_LT(worst_displaced, 1e-4);
}

TEST(Tessellation, UVsMatchBfrsOwnEvaluation) {
  // Where a regular face's UVs have the same patch as its positions (no seam, crease or boundary at
  // its corners), the dicer weighs the UVs' points with the positions' stencil. Every diced UV and
  // UV tangent is checked here against Bfr's own face-varying evaluation, on cages with seams,
  // boundaries, creases and holes, under each UV interpolation rule.
  using namespace OpenSubdiv;
  const std::vector<std::string> files = {std::string(RELIEF_SOURCE_DIR) + "/scenes/assets/subdiv/keenan_spot/spot_control_mesh.obj",
                                          shapes + "catmark_fvar_bound0.obj", shapes + "catmark_fvar_bound1.obj",
                                          shapes + "catmark_edgecorner.obj", shapes + "catmark_cube_creases1.obj",
                                          shapes + "catmark_hole_test2.obj", shapes + "catmark_pawn.obj"};
  const uv_interpolation rules[] = {uv_interpolation::none, uv_interpolation::corners_plus1, uv_interpolation::boundaries,
                                    uv_interpolation::all};
  int same_patch_faces = 0, faces = 0;
  float worst_uv = 0, worst_tangent = 0;
  for (const std::string& file : files) {
    polygon_mesh cage = load_obj(file);
    ASSERT_FALSE(cage.uvs.empty()) << file;
    for (uv_interpolation rule : rules) {
      subdivision_settings s = settings_for(cage, subdivision_scheme::catmull_clark);
      s.adaptive = false;
      s.level = 2;
      s.uv_interp = rule;
      triangle_mesh m = tessellate_subdivision(cage, s, dicing_settings{}, {}, file);
      ASSERT_EQ(m.tangents.size(), m.uvs.size());
      auto refiner = build_topology_refiner(cage, s, file);
      Bfr::RefinerSurfaceFactory<>::Options options;
      options.SetDefaultFVarID(0);
      options.SetApproxLevelSmooth(bfr_smooth_level);  // the dicer's (its irregular faces are Bfr's own evaluation)
      options.SetApproxLevelSharp(bfr_sharp_level);
      Bfr::RefinerSurfaceFactory<> factory(*refiner, options);
      std::vector<float> cage_uvs;
      for (const vec2& t : cage.uvs) cage_uvs.insert(cage_uvs.end(), {t.x, t.y});
      const std::vector<float> cage_points = flat_points(cage);
      const std::vector<int> face_of = vertex_faces(m);
      Bfr::Surface<float> uv_surface, position_surface;
      std::vector<float> uv_points, points;
      int current = -1;
      for (size_t v = 0; v < m.positions.size(); ++v) {
        if (face_of[v] != current) {
          current = face_of[v];
          ASSERT_TRUE(factory.InitFaceVaryingSurface(current, &uv_surface)) << file;
          ASSERT_TRUE(factory.InitVertexSurface(current, &position_surface)) << file;
          uv_points.resize(size_t(uv_surface.GetNumPatchPoints()) * 2);
          uv_surface.PreparePatchPoints(cage_uvs.data(), 2, uv_points.data(), 2);
          points.resize(size_t(position_surface.GetNumPatchPoints()) * 3);
          position_surface.PreparePatchPoints(cage_points.data(), 3, points.data(), 3);
          ++faces;
          same_patch_faces += position_surface.IsRegular() && uv_surface.IsRegular() && !uv_surface.IsLinear() &&
                              uv_surface.GetNumControlPoints() == position_surface.GetNumControlPoints();
        }
        const float coord[2] = {m.patch_coords[v].x, m.patch_coords[v].y};
        float st[2], sdu[2], sdv[2], p[3], du[3], dv[3];
        uv_surface.Evaluate(coord, uv_points.data(), 2, st, sdu, sdv);
        position_surface.Evaluate(coord, points.data(), 3, p, du, dv);
        float uv_error = glm::length(m.uvs[v] - vec2(st[0], st[1]));
        worst_uv = std::max(worst_uv, uv_error);
        ASSERT_LT(uv_error, 1e-5f) << file << " rule " << int(rule) << " vertex " << v;
        glm::vec4 t = uv_aligned_tangent(m.normals[v], m.dpdu[v], m.dpdv[v], {sdu[0], sdu[1]}, {sdv[0], sdv[1]});
        float tangent_error = glm::length(glm::vec4(m.tangents[v]) - t);
        worst_tangent = std::max(worst_tangent, tangent_error);
        ASSERT_LT(tangent_error, 1e-3f) << file << " rule " << int(rule) << " vertex " << v;
      }
    }
  }
  std::printf("%d faces, %d of them regular in both positions and UVs; UVs within %g, UV tangents within %g of Bfr's\n",
              faces, same_patch_faces, worst_uv, worst_tangent);
  // Measured: 834 of 3384 faces; where the dicer shared weights wrongly (without the corner
  // condition), UVs were 8.5e-3 off.
  EXPECT_GT(same_patch_faces, 500);
}

TEST(Tessellation, InfinitelyCreasedCubeIsTheCube) {
  polygon_mesh cage = load_obj(std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/cube.obj");
  subdivision_settings s;
  s.scheme = subdivision_scheme::catmull_clark;
  s.adaptive = false;
  s.level = 4;
  crease_every_cube_edge(s, 10);
  triangle_mesh m = tessellate_subdivision(cage, s, dicing_settings{}, {}, "cube");
  for (size_t v = 0; v < m.positions.size(); ++v) {
    vec3 p = glm::abs(m.positions[v]);
    EXPECT_NEAR(std::max({p.x, p.y, p.z}), 0.5f, 1e-5f) << "every point on a face of the cube";
    // Flat faces: the normal is the face's axis.
    vec3 n = glm::abs(m.normals[v]);
    EXPECT_NEAR(std::max({n.x, n.y, n.z}), 1, 1e-4f);
  }
  // Semi-sharp creases sit between: sharpness 1 is rounder than 10 and less round than 0.
  auto max_radius = [&](float sharpness) {
    subdivision_settings t = s;
    for (auto& c : t.creases) c.sharpness = sharpness;
    triangle_mesh n = tessellate_subdivision(cage, t, dicing_settings{}, {}, "cube");
    float r = 0;
    for (const vec3& p : n.positions) r = std::max(r, glm::length(p));
    return r;
  };
  float smooth = max_radius(0), semi = max_radius(1), sharper = max_radius(2.5f), sharp = max_radius(10);
  EXPECT_LT(smooth, semi);
  EXPECT_LT(semi, sharper);
  EXPECT_LT(sharper, sharp);
  EXPECT_NEAR(sharp, std::sqrt(3.0f) * 0.5f, 1e-5f);
}

TEST(Tessellation, HolesMakeBoundaries) {
  polygon_mesh cage = load_obj(shapes + "catmark_hole_test1.obj");
  ASSERT_EQ(cage.tags.holes, std::vector<int>{1});
  subdivision_settings s = settings_for(cage, subdivision_scheme::catmull_clark);
  s.adaptive = false;
  s.level = 3;
  tessellation_stats stats;
  triangle_mesh m = tessellate_subdivision(cage, s, dicing_settings{}, {}, "hole", &stats);
  EXPECT_EQ(stats.faces_without_surface, 1u);
  EXPECT_EQ(std::count(m.triangle_faces.begin(), m.triangle_faces.end(), 1), 0);
  EXPECT_EQ(count_edges(m).boundary, 4u * 8) << "the hole's rim: four edges at rate 8";
  s.holes.clear();
  EXPECT_EQ(count_edges(tessellate_subdivision(cage, s, dicing_settings{}, {}, "no hole")).boundary, 0u);
}

// Each vertex and edge midpoint is evaluated once, by its first face; one whose lowest-numbered face
// is a hole is evaluated later by the face that owns it (skipping that for vertices fails here). The
// lengths must not depend on where the hole is numbered.
TEST(Tessellation, EdgesAroundAHoleAreMeasuredByTheirOwner) {
  polygon_mesh cage = load_obj(shapes + "catmark_hole_test1.obj");
  ASSERT_EQ(cage.tags.holes, std::vector<int>{1});  // first around three of its four edges
  // The same cube with the hole numbered last: every edge's lowest-numbered face has a surface.
  polygon_mesh last = cage;
  last.face_vertices.clear(), last.face_uvs.clear(), last.face_normals.clear(), last.face_sizes.clear();
  const int faces = int(cage.face_sizes.size());
  std::vector<int> first(faces + 1, 0);
  for (int f = 0; f < faces; ++f) first[f + 1] = first[f] + cage.face_sizes[f];
  for (int k = 0; k < faces; ++k) {
    int f = k < 1 ? k : k == faces - 1 ? 1 : k + 1;
    last.face_sizes.push_back(cage.face_sizes[f]);
    for (int c = first[f]; c < first[f + 1]; ++c) {
      last.face_vertices.push_back(cage.face_vertices[c]);
      if (!cage.face_uvs.empty()) last.face_uvs.push_back(cage.face_uvs[c]);
      if (!cage.face_normals.empty()) last.face_normals.push_back(cage.face_normals[c]);
    }
  }
  last.tags.holes = {faces - 1};

  subdivision_settings s = settings_for(cage, subdivision_scheme::catmull_clark);
  camera_model camera = corner_camera(cage, s);
  dicing_settings dicing;
  dicing.offscreen_scale = 1;
  auto lengths = [&](const polygon_mesh& m) {
    measured_surface measured = measure_subdivision(m, settings_for(m, subdivision_scheme::catmull_clark), dicing,
                                                    {&camera, mat4(1)}, "hole");
    const patch_surface& p = measured.patches;
    std::map<std::pair<int, int>, float> px;  // by the edge's two cage vertices
    for (int f = 0; f < p.face_count(); ++f) {
      if (!measured.measure.has_surface[f]) continue;
      const int n = p.face_offset[f + 1] - p.face_offset[f];
      for (int i = 0; i < n; ++i) {
        int a = p.corner_vertex[p.face_offset[f] + i], b = p.corner_vertex[p.face_offset[f] + (i + 1) % n];
        px[{std::min(a, b), std::max(a, b)}] = measured.measure.edge_px[p.corner_edge[p.face_offset[f] + i]];
      }
    }
    return px;
  };
  std::map<std::pair<int, int>, float> numbered_first = lengths(cage), numbered_last = lengths(last);
  ASSERT_EQ(numbered_first.size(), 12u);  // the cube's edges: the hole's rim too
  ASSERT_EQ(numbered_last.size(), 12u);
  for (const auto& [edge, px] : numbered_first) {
    EXPECT_GT(px, 1) << edge.first << "-" << edge.second;
    EXPECT_NEAR(px, numbered_last[edge], 1e-4f * px) << edge.first << "-" << edge.second;
  }
}

TEST(Tessellation, LoopNeedsTriangles) {
  polygon_mesh cage = load_obj(shapes + "catmark_cube.obj");
  subdivision_settings s = settings_for(cage, subdivision_scheme::loop);
  try {
    tessellate_subdivision(cage, s, dicing_settings{}, {}, "cube");
    FAIL() << "expected an error";
  } catch (const scene_error& e) {
    EXPECT_NE(std::string(e.what()).find("Loop subdivision needs a triangle cage; face 0 has 4 vertices"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("catmark_cube.obj"), std::string::npos);
  }
}

// A face given twice shares every edge with its repeat, running the same way, as a reversed face
// does with its neighbours: it was named as "wound against each other (face 0 ... is reversed)".
TEST(Tessellation, ARepeatedFaceIsNamedAsARepeat) {
  polygon_mesh quads;
  quads.source = "dup.json";
  quads.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  quads.face_sizes = {4, 4};
  quads.face_vertices = {0, 1, 2, 3, 2, 3, 0, 1};  // the second starts at another corner: the same face
  subdivision_settings s = settings_for(quads, subdivision_scheme::catmull_clark);
  clear_recorded_warnings();
  build_topology_refiner(quads, s, "o");
  std::vector<std::string> warnings = recorded_warnings();
  std::string said;
  for (const std::string& w : warnings) said += w + "\n";
  ASSERT_EQ(warnings.size(), 1u) << said;
  EXPECT_EQ(warnings[0], "dup.json: object 'o': 1 face(s) repeat another face, with the same vertices in the same order (face 1 "
                         "repeats face 0): OpenSubdiv subdivides their edges as creases; remove the repeats");
  // Wound the other way, the second face is reversed, not a repeat: said as before.
  polygon_mesh cube = load_obj(shapes + "catmark_cube.obj");
  std::reverse(cube.face_vertices.begin(), cube.face_vertices.begin() + cube.face_sizes[0]);
  clear_recorded_warnings();
  build_topology_refiner(cube, settings_for(cube, subdivision_scheme::catmull_clark), "cube");
  warnings = recorded_warnings();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("4 edge(s) between faces wound against each other (face 0, most likely, is reversed)"), std::string::npos)
      << warnings[0];
  clear_recorded_warnings();
}

TEST(Tessellation, SameBitsForAnyThreadCount) {
  polygon_mesh cage = load_obj(shapes + "catmark_pawn.obj");
  subdivision_settings s = settings_for(cage, subdivision_scheme::catmull_clark);
  camera_model camera = corner_camera(cage, s);
  auto run = [&](int threads) {
    tbb::task_arena arena(threads);
    triangle_mesh m;
    arena.execute([&] { m = tessellate_subdivision(cage, s, dicing_settings{}, {&camera, mat4(1)}, "pawn"); });
    return m;
  };
  triangle_mesh one = run(1), two = run(2);
  ASSERT_EQ(one.positions.size(), two.positions.size());
  ASSERT_EQ(one.triangles.size(), two.triangles.size());
  EXPECT_EQ(std::memcmp(one.positions.data(), two.positions.data(), one.positions.size() * sizeof(vec3)), 0);
  EXPECT_EQ(std::memcmp(one.normals.data(), two.normals.data(), one.normals.size() * sizeof(vec3)), 0);
  EXPECT_EQ(std::memcmp(one.triangles.data(), two.triangles.data(), one.triangles.size() * sizeof(glm::uvec3)), 0);
}

TEST(Tessellation, BigFacesAreSharedOutWithTheSameBits) {
  // Six faces diced 128 x 128: each face has more vertices than the dicer gives one thread, so the
  // threads evaluate parts of one face, each setting up its own evaluator (7 threads on this
  // machine's 2 cores: a thread waiting for its face's parts starts another face meanwhile).
  polygon_mesh cage = load_obj(shapes + "catmark_cube.obj");
  subdivision_settings s = settings_for(cage, subdivision_scheme::catmull_clark);
  s.adaptive = false;
  s.level = s.max_level = 7;
  auto run = [&](int threads) {
    tbb::task_arena arena(threads);
    triangle_mesh m;
    arena.execute([&] { m = tessellate_subdivision(cage, s, dicing_settings{}, {}, "cube"); });
    return m;
  };
  triangle_mesh one = run(1);
  ASSERT_EQ(one.triangles.size(), 6u * 128 * 128 * 2);
  edge_counts edges = count_edges(one);
  EXPECT_EQ(edges.boundary, 0u);
  EXPECT_EQ(edges.nonmanifold, 0u);
  for (int threads : {2, 7}) {
    triangle_mesh many = run(threads);
    ASSERT_EQ(one.positions.size(), many.positions.size());
    EXPECT_EQ(std::memcmp(one.positions.data(), many.positions.data(), one.positions.size() * sizeof(vec3)), 0) << threads;
    EXPECT_EQ(std::memcmp(one.normals.data(), many.normals.data(), one.normals.size() * sizeof(vec3)), 0) << threads;
    EXPECT_EQ(std::memcmp(one.uvs.data(), many.uvs.data(), one.uvs.size() * sizeof(vec2)), 0) << threads;
    EXPECT_EQ(std::memcmp(one.triangles.data(), many.triangles.data(), one.triangles.size() * sizeof(glm::uvec3)), 0)
        << threads;
  }
}

namespace {
// "... the surface there lies up to D (P% of the cage's bounding-box diagonal) ...": D and P, or -1s.
std::pair<double, double> fallback_change(const std::string& warning) {
  double distance = -1, percent = -1;
  const size_t at = warning.find("lies up to ");
  if (at == std::string::npos || std::sscanf(warning.c_str() + at, "lies up to %lf (%lf%%", &distance, &percent) != 2) return {-1, -1};
  return {distance, percent};
}
}  // namespace

TEST(Tessellation, ValenceTwoInteriorVerticesDoNotCrash) {
  // OpenSubdiv 3.5.0's Bfr crashed here about every other run (a valence-2 interior vertex next to
  // a boundary and semi-sharp creases); those faces are tessellated bilinearly instead.
  polygon_mesh cage = load_obj(shapes + "catmark_val2_interior.obj");
  subdivision_settings s = settings_for(cage, subdivision_scheme::catmull_clark);
  s.adaptive = false;
  s.level = 3;
  clear_recorded_warnings();
  for (int run = 0; run < 10; ++run) {
    triangle_mesh m = tessellate_subdivision(cage, s, dicing_settings{}, {}, "val2");
    EXPECT_EQ(count_edges(m).nonmanifold, 0u);
  }
  auto warnings = recorded_warnings();
  ASSERT_FALSE(warnings.empty());
  EXPECT_NE(warnings[0].find("19 faces around valence-2 interior vertices are tessellated bilinearly"), std::string::npos);
  // Embree's smooth limit differs from this tessellation by up to 8.4% of the shape's size
  // (test_embree_subdivision): the warning's own figure is of that order.
  const double percent = fallback_change(warnings[0]).second;
  EXPECT_GT(percent, 1) << warnings[0];
  EXPECT_LT(percent, 30) << warnings[0];
}

// The valence-2 fallback's warning says how much it changes the surface, measured on the faces it
// changes. On a cube with one face split in two through a valence-2 vertex m, the bilinear faces
// pass through m, so the change is at least m's distance from its smooth limit point, found here by
// the lecture's own Catmull-Clark (not OpenSubdiv) refined 7 times.
TEST(Tessellation, ValenceTwoFallbackSaysHowMuchTheSurfaceChanges) {
  polygon_mesh cube;
  cube.source = "split_cube";
  cube.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}, {0.5f, 0.5f, 1.2f}};
  cube.face_sizes = {4, 4, 4, 4, 4, 4, 4};
  cube.face_vertices = {0, 3, 2, 1,  0, 1, 5, 4,  1, 2, 6, 5,  2, 3, 7, 6,  3, 0, 4, 7,
                        4, 5, 6, 8,  6, 7, 4, 8};  // the top face, split through m = 8
  subdivision_settings s;
  s.scheme = subdivision_scheme::catmull_clark;
  s.adaptive = false;
  s.level = 2;
  auto change_of = [&](const polygon_mesh& cage) {
    clear_recorded_warnings();
    tessellate_subdivision(cage, s, dicing_settings{}, {}, "split");
    auto warnings = recorded_warnings();
    EXPECT_EQ(warnings.size(), 1u);
    if (warnings.empty()) return std::pair<double, double>(-1, -1);
    EXPECT_NE(warnings[0].find("2 faces around valence-2 interior vertices are tessellated bilinearly"), std::string::npos) << warnings[0];
    EXPECT_NE(warnings[0].find("% of the cage's bounding-box diagonal) from the smooth limit surface"), std::string::npos) << warnings[0];
    return fallback_change(warnings[0]);
  };
  const auto [distance, percent] = change_of(cube);
  const double diagonal = std::sqrt(1 + 1 + 1.2 * 1.2);
  EXPECT_NEAR(percent, 100 * distance / diagonal, 0.05 * percent);  // both said to 2 digits

  std::vector<glm::ivec4> quads;
  for (size_t f = 0; f < cube.face_sizes.size(); ++f)
    quads.push_back({cube.face_vertices[4 * f], cube.face_vertices[4 * f + 1], cube.face_vertices[4 * f + 2], cube.face_vertices[4 * f + 3]});
  const auto refined = subdivide_catmullclark(quads, cube.positions, 7, false);
  const double at_m = glm::length(refined.second[8] - cube.positions[8]);
  std::printf("valence-2 fallback: up to %g (%g%%); m alone moves %g\n", distance, percent, at_m);
  EXPECT_GT(at_m, 0.02);
  EXPECT_GE(distance, 0.95 * at_m);
  EXPECT_LT(distance, 0.25 * diagonal);  // a change of the surface, not of its size

  // The figure scales with the cage; its share of the cage's size does not.
  polygon_mesh bigger = cube;
  for (vec3& p : bigger.positions) p *= 7.0f;
  const auto [big_distance, big_percent] = change_of(bigger);
  EXPECT_NEAR(big_distance, 7 * distance, 0.05 * 7 * distance);
  EXPECT_NEAR(big_percent, percent, 0.05 * percent);
  clear_recorded_warnings();
}

TEST(Tessellation, HugeValencesAndFacesAreBilinear) {
  // Bfr's irregular patches cost about the cube of the valence: a fan of 500 triangles took 4 s to
  // tessellate, of 2000 minutes, one 2000-gon 81 s and 1 GB. Past 255 such faces are bilinear.
  const int n = 300;
  polygon_mesh fan;
  fan.positions.push_back({0, 0, 0});
  for (int i = 0; i < n; ++i) {
    float a = 2 * float(M_PI) * i / n;
    fan.positions.push_back({std::cos(a), 0.1f * std::sin(7 * a), std::sin(a)});
  }
  for (int i = 0; i < n; ++i) {
    fan.face_sizes.push_back(3);
    for (int v : {0, 1 + (i + 1) % n, 1 + i}) fan.face_vertices.push_back(v);
  }
  polygon_mesh gon;
  gon.positions.assign(fan.positions.begin() + 1, fan.positions.end());
  gon.face_sizes.push_back(n);
  for (int i = 0; i < n; ++i) gon.face_vertices.push_back(i);
  for (const polygon_mesh* cage : {&fan, &gon}) {
    subdivision_settings s = settings_for(*cage, subdivision_scheme::catmull_clark);
    s.adaptive = false;
    s.level = 1;
    clear_recorded_warnings();
    triangle_mesh m = tessellate_subdivision(*cage, s, dicing_settings{}, {}, "huge");
    EXPECT_EQ(count_edges(m).nonmanifold, 0u);
    auto warnings = recorded_warnings();
    ASSERT_EQ(warnings.size(), 1u);
    const std::string count = cage == &fan ? "300 faces" : "1 faces";
    EXPECT_NE(warnings[0].find(count + " of more than 255 vertices, or around a vertex of more than 255 edges, are "
                                       "tessellated bilinearly"),
              std::string::npos)
        << warnings[0];
  }
}

TEST(Tessellation, EveryOpenSubdivRegressionShape) {
  size_t tessellated = 0, rejected = 0, evaluated = 0, vertices = 0;
  float worst_normal = 0, worst_uv = 0;
  for (const auto& entry : std::filesystem::directory_iterator(shapes)) {
    std::string file = entry.path().filename().string();
    if (entry.path().extension() != ".obj") continue;
    polygon_mesh cage = load_obj(entry.path().string());
    subdivision_settings s = settings_for(cage, scheme_of(file));
    s.adaptive = false;
    s.level = 2;
    try {
      triangle_mesh m = tessellate_subdivision(cage, s, dicing_settings{}, {}, file);
      EXPECT_GT(m.triangles.size(), 0u) << file;
      for (const vec3& p : m.positions) ASSERT_TRUE(std::isfinite(p.x + p.y + p.z)) << file;
      // Rendering's dicing shares smooth points' normals and UVs: wherever it shared wrongly (a
      // crease, a corner, a UV seam, a hole's rim), they would differ from each face's own by far
      // more than the faces' own patches disagree.
      dicing_settings render;
      render.patch_data = false;
      tessellation_stats stats;
      triangle_mesh shared = tessellate_subdivision(cage, s, render, {}, file, &stats);
      ASSERT_EQ(shared.positions.size(), m.positions.size()) << file;
      EXPECT_EQ(std::memcmp(shared.positions.data(), m.positions.data(), m.positions.size() * sizeof(vec3)), 0) << file;
      float normal_error = max_difference(shared.normals, m.normals), uv_error = max_difference(shared.uvs, m.uvs);
      worst_normal = std::max(worst_normal, normal_error), worst_uv = std::max(worst_uv, uv_error);
      // Measured: up to 2.8e-3 at high-valence poles (pole64, pole360, righthanded), where each face's
      // approximated patch has a normal of its own; across a crease the faces' normals differ by ~1.
      EXPECT_LT(normal_error, 1e-2f) << file;
      EXPECT_LT(uv_error, 1e-4f) << file;
      evaluated += stats.evaluated, vertices += stats.vertices;
      ++tessellated;
    } catch (const scene_error& e) {
      // Only a clear message is acceptable, naming the file.
      EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
      std::printf("%s: %s\n", file.c_str(), e.what());
      ++rejected;
    }
  }
  std::printf("%zu shapes tessellated, %zu rejected with a message; shared: %zu of %zu vertices evaluated, normals within "
              "%g, UVs within %g of each face's own\n", tessellated, rejected, evaluated, vertices, worst_normal, worst_uv);
  EXPECT_EQ(tessellated + rejected, 59u);
  EXPECT_GE(tessellated, 55u);
}

TEST(Tessellation, ReviewRegressions) {
  // Loop on a two-triangle pillow: its faces fall back to bilinear surfaces (valence-2 vertices),
  // and must be sized with the bilinear parameterization (this corrupted the heap once).
  polygon_mesh pillow;
  pillow.source = "pillow";
  pillow.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  pillow.face_sizes = {3, 3};
  pillow.face_vertices = {0, 1, 2, 0, 2, 1};
  subdivision_settings loop;
  loop.scheme = subdivision_scheme::loop;
  loop.adaptive = false;
  loop.level = 2;
  triangle_mesh m = tessellate_subdivision(pillow, loop, dicing_settings{}, {}, "pillow");
  EXPECT_GT(m.triangles.size(), 0u);
  for (const glm::uvec3& t : m.triangles)
    for (int k = 0; k < 3; ++k) ASSERT_LT(t[k], m.positions.size());

  // A tessellation past 32-bit indices is an error, before any memory is taken.
  polygon_mesh grid;
  grid.source = "grid";
  const int n = 16;
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) grid.positions.push_back({float(x), 0, float(y)});
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      int a = y * (n + 1) + x;
      grid.face_sizes.push_back(4);
      grid.face_vertices.insert(grid.face_vertices.end(), {a, a + 1, a + n + 2, a + n + 1});
    }
  subdivision_settings huge;
  huge.scheme = subdivision_scheme::catmull_clark;
  huge.adaptive = false;
  huge.level = 12;
  huge.max_level = 12;
  try {
    tessellate_subdivision(grid, huge, dicing_settings{}, {}, "grid");
    FAIL() << "expected an error";
  } catch (const scene_error& e) {
    EXPECT_NE(std::string(e.what()).find("would exceed 4 billion"), std::string::npos) << e.what();
  }
}

TEST(Tessellation, TangentsAlignWithTheUvGradient) {
  // A subdivided plane with u = +x, v = -z: tangent +x, bitangent N x T = -z = dP/dv (w = +1);
  // with the UVs mirrored (u = -x), tangent -x and w = -1.
  for (float mirror : {1.0f, -1.0f}) {
    polygon_mesh plane;
    plane.source = "plane";
    plane.positions = {{-1, 0, 1}, {1, 0, 1}, {1, 0, -1}, {-1, 0, -1}};
    plane.face_sizes = {4};
    plane.face_vertices = {0, 1, 2, 3};
    plane.uvs = mirror > 0 ? std::vector<vec2>{{0, 0}, {1, 0}, {1, 1}, {0, 1}} : std::vector<vec2>{{1, 0}, {0, 0}, {0, 1}, {1, 1}};
    plane.face_uvs = {0, 1, 2, 3};
    subdivision_settings s;
    s.scheme = subdivision_scheme::catmull_clark;
    s.adaptive = false;
    s.level = 3;
    triangle_mesh m = tessellate_subdivision(plane, s, dicing_settings{}, {}, "plane");
    ASSERT_EQ(m.tangents.size(), m.positions.size());
    for (size_t v = 0; v < m.tangents.size(); ++v) {
      EXPECT_NEAR(glm::dot(vec3(m.tangents[v]), vec3(mirror, 0, 0)), 1, 1e-4) << v;
      EXPECT_EQ(m.tangents[v].w, mirror) << v;
    }
  }
}

TEST(Tessellation, RefinedCageHasTheSameLimitSurface) {
  // refine_cage (the bench's finer cage) must keep the limit surface and the UVs' limit: Spot's quads
  // at a uniform level 3 and the once-refined cage at level 2 sample the same points, so the enclosed
  // volume, the area and the UV area agree to float round-off (measured: 7 digits, 5e-7 of the area).
  // Refining the cage linearly instead (bilinear rules) moves them by 0.7%, 0.8% and 0.2%.
  const polygon_mesh cage = load_obj(std::string(RELIEF_SOURCE_DIR) + "/scenes/assets/subdiv/keenan_spot/spot_quadrangulated.obj");
  subdivision_settings s = settings_for(cage, subdivision_scheme::catmull_clark);
  s.adaptive = false;
  const polygon_mesh refined = refine_cage(cage, s, 1, "spot");
  ASSERT_EQ(refined.face_sizes.size(), 4 * cage.face_sizes.size());
  ASSERT_EQ(refined.face_uvs.size(), refined.face_vertices.size());
  auto measures = [&](const polygon_mesh& c, int level) {
    subdivision_settings at = s;
    at.level = level;
    triangle_mesh m = tessellate_subdivision(c, at, dicing_settings{}, {}, "spot");
    double volume = 0, area = 0, uv_area = 0;
    for (const glm::uvec3& t : m.triangles) {
      const glm::dvec3 a = m.positions[t[0]], b = m.positions[t[1]], c3 = m.positions[t[2]];
      volume += glm::dot(a, glm::cross(b, c3)) / 6;
      area += glm::length(glm::cross(b - a, c3 - a)) / 2;
      const glm::dvec2 p = m.uvs[t[0]], q = m.uvs[t[1]], r = m.uvs[t[2]];
      uv_area += std::abs((q.x - p.x) * (r.y - p.y) - (q.y - p.y) * (r.x - p.x)) / 2;
    }
    return std::tuple<size_t, double, double, double>{m.triangles.size(), volume, area, uv_area};
  };
  const auto [triangles, volume, area, uv_area] = measures(cage, 3);
  const auto [refined_triangles, refined_volume, refined_area, refined_uv_area] = measures(refined, 2);
  std::printf("%zu vs %zu triangles; volume %.7f vs %.7f, area %.7f vs %.7f, UV area %.7f vs %.7f\n", triangles,
              refined_triangles, volume, refined_volume, area, refined_area, uv_area, refined_uv_area);
  EXPECT_EQ(refined_triangles, triangles);
  EXPECT_NEAR(refined_volume, volume, 1e-5 * std::abs(volume));
  EXPECT_NEAR(refined_area, area, 1e-5 * area);
  EXPECT_NEAR(refined_uv_area, uv_area, 1e-5 * uv_area);
}

}  // namespace

TEST(Tessellation, FlatCagesHaveTheirPlanesNormalEverywhere) {
  // A flat 3 x 3 grid of quads: its limit surface is the plane under every boundary rule, so every
  // normal is the plane's. Edge-only boundaries make the corners smooth, where Bfr's derivatives are
  // parallel but for rounding: their cross product flipped the corners' normals.
  polygon_mesh grid;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) grid.positions.push_back(vec3(i / 3.0f - 0.5f, 0, 0.5f - j / 3.0f));
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) {
      grid.face_sizes.push_back(4);
      for (int k : {j * 4 + i, j * 4 + i + 1, (j + 1) * 4 + i + 1, (j + 1) * 4 + i}) grid.face_vertices.push_back(k);
    }
  for (boundary_interpolation boundary :
       {boundary_interpolation::edge_only, boundary_interpolation::edge_and_corner, boundary_interpolation::none})
    for (bool displaced : {false, true}) {
      subdivision_settings s = settings_for(grid, subdivision_scheme::catmull_clark);
      s.boundary = boundary;
      s.adaptive = false;
      s.level = 4;
      displacement_settings flat;  // a displacement of zero: the displaced derivatives' own normal
      if (displaced)
        flat.displace = [](const displacement_input& in) { return displacement_output{in.p, in.dpdu, in.dpdv, 0}; };
      triangle_mesh m = tessellate_subdivision(grid, s, dicing_settings{}, {}, "grid", nullptr, flat);
      ASSERT_FALSE(m.normals.empty());
      size_t off = 0;
      for (const vec3& n : m.normals) off += std::abs(glm::dot(glm::normalize(n), vec3(0, 1, 0)) - 1) > 1e-4f;
      EXPECT_EQ(off, 0u) << "boundary " << int(boundary) << (displaced ? ", displaced" : "") << ": " << off << " of "
                         << m.normals.size() << " normals off the plane's (0, 1, 0)";
    }
}

// How far a uniform tessellation's points and normals are from Far's limit after `far_level` uniform
// steps (exact once every crease's sharpness has run out): the largest distance relative to the
// bounding box's diagonal, and the largest angle in degrees. Each point is matched to the nearest of
// Far's, found in a grid of cells as big as the tolerance, so a point farther than that reads as 1.
std::pair<double, double> distance_from_far_limit(const polygon_mesh& cage, const subdivision_settings& s, int far_level) {
  triangle_mesh m = tessellate_subdivision(cage, s, dicing_settings{}, {}, "semisharp");
  std::vector<vec3> exact_normals;
  std::vector<vec3> exact = far_limit_points(cage, s, far_level, &exact_normals);
  vec3 lo(1e30f), hi(-1e30f);
  for (const vec3& p : exact) lo = glm::min(lo, p), hi = glm::max(hi, p);
  const float diagonal = glm::length(hi - lo), cell = 1e-3f * diagonal;
  auto key = [&](glm::ivec3 c) { return std::tuple<int, int, int>(c.x, c.y, c.z); };
  auto cell_of = [&](vec3 p) { return glm::ivec3(glm::floor((p - lo) / cell)); };
  std::map<std::tuple<int, int, int>, std::vector<size_t>> grid;
  for (size_t i = 0; i < exact.size(); ++i) grid[key(cell_of(exact[i]))].push_back(i);
  double worst = 0, worst_degrees = 0;
  for (size_t v = 0; v < m.positions.size(); ++v) {
    float nearest_distance = cell;
    size_t nearest = exact.size();
    const glm::ivec3 c = cell_of(m.positions[v]);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto found = grid.find(key(c + glm::ivec3(dx, dy, dz)));
          if (found == grid.end()) continue;
          for (size_t i : found->second) {
            float d = glm::length(m.positions[v] - exact[i]);
            if (d < nearest_distance) nearest = i, nearest_distance = d;
          }
        }
    if (nearest == exact.size()) return {1.0, 180.0};
    worst = std::max(worst, double(nearest_distance / diagonal));
    float cosine = std::abs(glm::dot(glm::normalize(m.normals[v]), exact_normals[nearest]));  // Far's may face inward
    worst_degrees = std::max(worst_degrees, glm::degrees(std::acos(std::min(1.0, double(cosine)))));
  }
  return {worst, worst_degrees};
}

TEST(Tessellation, SemiSharpCreasesReachTheLimit) {
  // A crease of sharpness s is sharp for s subdivision steps, then smooth: Far's limit after
  // ceil(s) uniform steps is exact. The dicer's patches (Bfr) must match it, on a cube creased at
  // 7.5 and on OpenSubdiv's semi-sharp shapes (sharpness up to 7, Catmull-Clark and Loop).
  polygon_mesh cube = load_obj(std::string(RELIEF_SOURCE_DIR) + "/scenes/tests/cube.obj");
  subdivision_settings s;
  s.scheme = subdivision_scheme::catmull_clark;
  crease_every_cube_edge(s, 7.5f);
  struct shape_case {
    std::string name;
    polygon_mesh cage;
    subdivision_settings settings;
    int far_level;
  };
  std::vector<shape_case> cases = {{"cube creased at 7.5", cube, s, 8}};
  for (const char* file : {"catmark_cubes_semisharp.obj", "loop_cubes_semisharp.obj"}) {
    polygon_mesh cage = load_obj(shapes + file);
    cases.push_back({file, cage, settings_for(cage, scheme_of(file)), 7});
  }
  for (shape_case& c : cases) {
    c.settings.adaptive = false;
    c.settings.level = 3;
    auto [distance, degrees] = distance_from_far_limit(c.cage, c.settings, c.far_level);
    std::printf("%s: tessellated points within %.3g of the diagonal from Far's limit, normals within %.3g degrees\n",
                c.name.c_str(), distance, degrees);
    // Measured: within 1.6e-7, and 0.02 to 0.035 degrees but for 0.35 next to the catmark cubes'
    // valence-3 corners (Bfr's smooth level). At Bfr's default sharp level (6) the cube was 3.8e-3 of
    // its size and 50 degrees off, the Loop cubes 8.5e-4 and 0.79 degrees.
    EXPECT_LT(distance, 1e-5) << c.name;
    EXPECT_LT(degrees, 0.5) << c.name;
  }
}
