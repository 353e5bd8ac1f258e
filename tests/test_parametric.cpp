// The lecture's other smooth shapes: parametric surfaces with exact derivatives, bicubic Bezier
// patches diced by the subdivision surfaces' edge-rate code (watertight where patches share edges),
// Catmull-Clark on a regular grid equal to its B-spline/Bezier patches, and the B-spline curve
// subdivision rule converging to Embree's round curve.
#include "bump.h"
#include "camera.h"
#include "displacement.h"
#include "embree_scene.h"
#include "log.h"
#include "parametric.h"
#include "render_scene.h"
#include "scene_error.h"
#include "scene_loader.h"
#include "tessellation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

using namespace relief;

namespace {

const std::string teapot_file = std::string(RELIEF_SOURCE_DIR) + "/scenes/assets/bezier/teapot.bpt";

camera_model camera_at(vec3 from, vec3 to, int size, float yfov = 30) {
  camera_data c;
  c.from = from;
  c.to = to;
  c.yfov = yfov;
  return make_camera_model(c, size, size);
}

// Central differences of the position (and of the first derivatives) against the analytic ones.
void expect_derivatives(const std::function<void(float, float, patch_sample&)>& f, float u, float v, const char* what) {
  const float h = 1e-3f;
  patch_sample s, up, um, vp, vm;
  f(u, v, s), f(u + h, v, up), f(u - h, v, um), f(u, v + h, vp), f(u, v - h, vm);
  float scale = glm::length(s.dpdu) + glm::length(s.dpdv) + 1e-3f;
  EXPECT_LT(glm::length((up.p - um.p) / (2 * h) - s.dpdu), 2e-3f * scale) << what << " dP/du at " << u << "," << v;
  EXPECT_LT(glm::length((vp.p - vm.p) / (2 * h) - s.dpdv), 2e-3f * scale) << what << " dP/dv";
  float second = glm::length(s.dpduu) + glm::length(s.dpdvv) + glm::length(s.dpduv) + 1e-3f;
  EXPECT_LT(glm::length((up.dpdu - um.dpdu) / (2 * h) - s.dpduu), 3e-3f * second) << what << " d2P/du2";
  EXPECT_LT(glm::length((vp.dpdu - vm.dpdu) / (2 * h) - s.dpduv), 3e-3f * second) << what << " d2P/dudv";
  EXPECT_LT(glm::length((vp.dpdv - vm.dpdv) / (2 * h) - s.dpdvv), 3e-3f * second) << what << " d2P/dv2";
  vec3 n = glm::cross(s.dpdu, s.dpdv);
  if (glm::length(n) > 1e-4f) {
    EXPECT_GT(glm::dot(glm::normalize(n), s.n), 0.99999f) << what << ": n is t_u x t_v";
  }
}

}  // namespace

TEST(Parametric, ExactDerivativesAndOutwardNormals) {
  parametric_shape shape;
  shape.radius = 1.3f, shape.minor_radius = 0.4f, shape.height = 1.7f;
  for (shape_type type : {shape_type::sphere, shape_type::torus, shape_type::cylinder})
    for (float u : {0.1f, 0.37f, 0.8f})
      for (float v : {0.2f, 0.5f, 0.9f}) {
        auto f = [&](float a, float b, patch_sample& s) { evaluate_parametric(type, shape, a, b, s); };
        expect_derivatives(f, u, v, enum_to_name(type));
        patch_sample s;
        f(u, v, s);
        // Outward: away from the axis (sphere: from the centre; torus: from the tube's centre line).
        vec3 axis_point = type == shape_type::sphere ? vec3(0) : type == shape_type::cylinder ? vec3(0, s.p.y, 0)
                          : shape.radius * glm::normalize(vec3(s.p.x, 0, s.p.z));
        EXPECT_GT(glm::dot(s.n, s.p - axis_point), 0) << enum_to_name(type);
        if (type == shape_type::sphere) {
          EXPECT_NEAR(glm::length(s.p), shape.radius, 1e-6f);
        }
      }
  bezier_patch_set teapot = load_bpt(teapot_file);
  ASSERT_EQ(teapot.patches.size(), 32u);
  for (const bezier_patch& patch : teapot.patches)
    expect_derivatives([&](float a, float b, patch_sample& s) { evaluate_bezier(patch, a, b, s); }, 0.4f, 0.6f, "bezier");
}

TEST(Parametric, SphereHitsAndNormalsMatchTheAnalyticSphere) {
  // A unit sphere filling a 512^2 image: the rays' hits and the shading normals there must be the
  // analytic sphere's within 1e-5. Uniformly at level 8 (256 segments a face edge) everywhere; diced
  // for the view at half a pixel where the surface faces the camera (at grazing angles screen-space
  // dicing is coarser in depth by design: measured 1.9e-5 there).
  for (bool adaptive : {false, true}) {
    scene_data scene;
    object_data sphere;
    sphere.name = "ball";
    sphere.shape = shape_type::sphere;
    sphere.parametric.radius = 1;
    sphere.subdivision.adaptive = adaptive;
    sphere.subdivision.level = 8;
    scene.objects.push_back(sphere);
    camera_data c;
    c.from = {0.3f, 0.8f, 4};
    c.to = {0, 0, 0};
    c.yfov = 32;
    scene.camera = c;
    scene.render.dicing_rate = 0.5f;
    auto rs = prepare_render_scene(scene, 512, 512);
    int hits = 0;
    float worst_position = 0, worst_normal = 0;
    for (int y = 8; y < 512; y += 16)
      for (int x = 8; x < 512; x += 16) {
        ray_data ray = generate_camera_ray(rs->camera, {x + 0.5f, y + 0.5f}, {0.5f, 0.5f});
        ray_hit hit = rs->embree->intersect(ray.origin, ray.direction, 0, 1e30f);
        if (hit.object < 0) continue;
        surface_point sp = make_surface_point(*rs, hit, ray.origin, ray.direction);
        vec3 exact_normal = glm::normalize(sp.position);
        if (adaptive && -glm::dot(ray.direction, exact_normal) < 0.25f) continue;
        ++hits;
        worst_position = std::max(worst_position, std::abs(glm::length(sp.position) - 1));
        worst_normal = std::max(worst_normal, glm::length(sp.shading_normal - exact_normal));
      }
    std::printf("%s: %d hits, |p| - 1 at most %.2g, normal error at most %.2g\n", adaptive ? "adaptive 0.5 px" : "level 8", hits,
                worst_position, worst_normal);
    EXPECT_GT(hits, 500);
    EXPECT_LT(worst_position, 1e-5f);
    EXPECT_LT(worst_normal, 1e-5f);
  }
}

TEST(Parametric, DetailOnTheSphereHasTheAnalyticNormals) {
  // The known answer for detail on a curved surface: a sphere displaced along its normal by
  // d(u) = scale/2 sin(2 pi k u) is P' = P + d N, with N = P / r, so dP'/du = (1 + d/r) dP/du + d' N
  // and dP'/dv = (1 + d/r) dP/dv. The tessellated displaced normals and the bump normals must be
  // its normal, and the displaced points at distance r + d.
  const int width = 2048, k = 3;
  auto image = std::make_shared<texture_image>();
  image->width = width;
  image->height = 4;
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < width; ++x) {
      float h = 0.5f + 0.5f * std::sin(2 * float(M_PI) * k * (x + 0.5f) / width);
      image->texels.push_back(glm::vec4(h, h, h, 1));
    }
  std::vector<texture_binding> textures(1);
  textures[0].image = image.get();
  textures[0].width = width;
  textures[0].height = 4;
  material_data m;
  const float scale = 0.02f, r = 1;
  m.height = {0, {scale, -1, 0}, {0.5f, -1, 0}};
  parametric_shape shape;
  shape.radius = r;
  auto exact_normal = [&](float u, float v) {
    patch_sample s;
    evaluate_parametric(shape_type::sphere, shape, u, v, s);
    float d = 0.5f * scale * std::sin(2 * float(M_PI) * k * u), dd = 0.5f * scale * 2 * float(M_PI) * k * std::cos(2 * float(M_PI) * k * u);
    return glm::normalize(glm::cross((1 + d / r) * s.dpdu + dd * s.n, (1 + d / r) * s.dpdv));
  };
  subdivision_settings settings;
  settings.adaptive = false;
  settings.level = 6;
  displacement_settings displacement;
  displacement.displace = [&](const displacement_input& in) { return displace(m, textures, in); };
  triangle_mesh mesh = dice_patches(parametric_patches(shape_type::sphere, shape, "test", "ball"), settings, dicing_settings{}, {},
                                    nullptr, displacement);
  double worst_normal = 0, worst_radius = 0, worst_bump = 0;
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    float u = mesh.uvs[i].x, v = mesh.uvs[i].y;
    if (v < 0.1f || v > 0.9f) continue;  // near the poles u is degenerate (dP/du -> 0)
    worst_normal = std::max(worst_normal, double(glm::length(mesh.normals[i] - exact_normal(u, v))));
    float d = 0.5f * scale * std::sin(2 * float(M_PI) * k * u);
    worst_radius = std::max(worst_radius, double(std::abs(glm::length(mesh.positions[i]) - (r + d))));
    patch_sample s;
    evaluate_parametric(shape_type::sphere, shape, u, v, s);
    bump_input b;
    b.n = s.n;
    b.dpdu = s.dpdu;
    b.dpdv = s.dpdv;
    b.dndu = s.dpdu / r;  // N = P / r
    b.dndv = s.dpdv / r;
    b.uv = {u, v};
    worst_bump = std::max(worst_bump, double(glm::length(bump_normal(m, textures, b) - exact_normal(u, v))));
  }
  std::printf("sine-displaced sphere: worst normal error, displaced %.2e, bump %.2e; worst radius error %.2e\n", worst_normal,
              worst_bump, worst_radius);
  EXPECT_LT(worst_normal, 1e-4);  // measured 1.1e-5 for both
  EXPECT_LT(worst_bump, 1e-4);
  EXPECT_LT(worst_radius, 1e-5);
}

TEST(Parametric, CatmullClarkOnARegularGridIsItsBicubicPatches) {
  // A 7x7 grid cage with bumpy heights: each face whose 1-ring is regular has as its limit surface
  // the uniform bicubic B-spline of the 4x4 points around it, i.e. the Bezier patch M P M^T.
  const int n = 7;
  polygon_mesh cage;
  cage.source = "grid";
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) cage.positions.push_back({float(i), float(j), std::sin(1.7f * i) * std::cos(1.1f * j + 0.3f)});
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      cage.face_sizes.push_back(4);
      for (int k : {j * n + i, j * n + i + 1, (j + 1) * n + i + 1, (j + 1) * n + i}) cage.face_vertices.push_back(k);
    }
  subdivision_settings s;
  s.scheme = subdivision_scheme::catmull_clark;
  s.adaptive = false;
  s.level = 3;
  triangle_mesh m = tessellate_subdivision(cage, s, dicing_settings{}, {}, "grid");
  // B-spline to Bezier, one direction: b = M p.
  const float M[4][4] = {{1 / 6.f, 4 / 6.f, 1 / 6.f, 0}, {0, 4 / 6.f, 2 / 6.f, 0}, {0, 2 / 6.f, 4 / 6.f, 0}, {0, 1 / 6.f, 4 / 6.f, 1 / 6.f}};
  size_t checked = 0;
  float worst = 0;
  for (int fj = 1; fj + 2 < n; ++fj)
    for (int fi = 1; fi + 2 < n; ++fi) {
      const int face = fj * (n - 1) + fi;
      bezier_patch patch;
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) {
          vec3 sum(0);
          for (int a = 0; a < 4; ++a)
            for (int b = 0; b < 4; ++b) sum += M[r][a] * M[c][b] * cage.positions[size_t((fj - 1 + a) * n + (fi - 1 + b))];
          patch.points[size_t(4 * r + c)] = sum;
        }
      std::set<uint32_t> done;
      for (size_t t = 0; t < m.triangles.size(); ++t) {
        if (m.triangle_faces[t] != face) continue;
        for (int k = 0; k < 3; ++k) {
          uint32_t vtx = m.triangles[t][k];
          if (!done.insert(vtx).second) continue;
          patch_sample b;
          evaluate_bezier(patch, m.patch_coords[vtx].x, m.patch_coords[vtx].y, b);
          worst = std::max(worst, glm::length(b.p - m.positions[vtx]));
          EXPECT_GT(glm::dot(b.n, m.normals[vtx]), 1 - 1e-5f);
          ++checked;
        }
      }
    }
  std::printf("%zu limit points on 16 regular faces: largest distance to the Bezier patches %.2g\n", checked, worst);
  EXPECT_EQ(checked, 16u * 81u);  // the 4x4 faces whose 1-ring is inside the grid, 9x9 points each
  EXPECT_LT(worst, 2e-6f);
}

TEST(Parametric, TeapotPatchesMeetVertexForVertex) {
  bezier_patch_set teapot = load_bpt(teapot_file);
  patch_surface patches = bezier_patches(teapot, "teapot");
  // Which patches share each edge: the teapot's C0 joins make edges of two patches.
  std::map<int, std::vector<std::pair<int, int>>> edge_faces;  // edge -> (face, side)
  for (int f = 0; f < patches.face_count(); ++f)
    for (int k = 0; k < 4; ++k) edge_faces[patches.corner_edge[size_t(4 * f + k)]].push_back({f, k});
  size_t shared = 0;
  for (const auto& [edge, faces] : edge_faces) shared += faces.size() == 2;
  EXPECT_GE(shared, 40u);  // body, lid, spout, handle and bottom rings

  // Dice from a camera close to the spout, so rates vary strongly from patch to patch.
  camera_model camera = camera_at({3.4f, -1.2f, 2.2f}, {0, 0, 1.5f}, 400, 50);
  subdivision_settings s;
  s.max_level = 7;
  dicing_settings dicing;
  dicing.dicing_rate = 2;
  tessellation_stats stats;
  triangle_mesh m = dice_patches(patches, s, dicing, {&camera, mat4(1)}, &stats);
  EXPECT_LE(stats.min_rate * 4, stats.max_rate);
  // The positions each patch has on each of its sides.
  auto side_of = [](vec2 uv, int k) {
    return k == 0 ? uv.y == 0 : k == 1 ? uv.x == 1 : k == 2 ? uv.y == 1 : uv.x == 0;
  };
  std::map<std::pair<int, int>, std::set<std::tuple<float, float, float>>> side_points;
  for (size_t t = 0; t < m.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c) {
      uint32_t v = m.triangles[t][c];
      for (int k = 0; k < 4; ++k)
        if (side_of(m.patch_coords[v], k)) side_points[{m.triangle_faces[t], k}].insert({m.positions[v].x, m.positions[v].y, m.positions[v].z});
    }
  size_t compared = 0;
  for (const auto& [edge, faces] : edge_faces) {
    if (faces.size() != 2) continue;
    EXPECT_EQ(side_points[faces[0]], side_points[faces[1]]) << "patches " << faces[0].first << " and " << faces[1].first;
    compared += side_points[faces[0]].size();
  }
  // Every triangle edge used once lies on a side no other patch shares (or on a collapsed side).
  std::map<std::pair<uint32_t, uint32_t>, std::vector<size_t>> uses;
  for (size_t t = 0; t < m.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      uint32_t a = m.point_ids[m.triangles[t][k]], b = m.point_ids[m.triangles[t][(k + 1) % 3]];
      uses[{std::min(a, b), std::max(a, b)}].push_back(t * 3 + size_t(k));
    }
  size_t open = 0, cracks = 0;
  for (const auto& [pair, list] : uses) {
    if (list.size() != 1) continue;
    ++open;
    size_t t = list[0] / 3;
    int k = int(list[0] % 3), f = m.triangle_faces[t];
    vec2 a = m.patch_coords[m.triangles[t][k]], b = m.patch_coords[m.triangles[t][(k + 1) % 3]];
    bool on_open_side = false;
    for (int side = 0; side < 4; ++side)
      if (side_of(a, side) && side_of(b, side)) on_open_side |= edge_faces[patches.corner_edge[size_t(4 * f + side)]].size() == 1;
    cracks += !on_open_side;
  }
  std::printf("%zu triangles, rates %d..%d, %zu shared edges with %zu points compared, %zu open edges, %zu cracks\n",
              m.triangles.size(), stats.min_rate, stats.max_rate, shared, compared, open, cracks);
  EXPECT_EQ(cracks, 0u);
  EXPECT_GT(compared, 1000u);
}

TEST(Parametric, BsplineSubdivisionConvergesToEmbreesCurve) {
  std::vector<glm::vec4> control = {{0, 0, 0, 0.1f}, {1, 2, 0, 0.2f}, {2, -1, 1, 0.1f}, {3, 1, 0, 0.3f}, {4, 0, -1, 0.1f}, {5, 2, 0, 0.2f}};
  const int segments = int(control.size()) - 3;
  embree_scene embree;
  std::vector<uint32_t> starts;
  for (int k = 0; k < segments; ++k) starts.push_back(uint32_t(k));
  embree.add_curve_object(control, starts, mat4(1));
  embree.commit();
  auto embree_at = [&](float t) {
    int s = std::min(int(t), segments - 1);
    glm::vec4 p, dp;
    embree.evaluate_curve(0, unsigned(s), t - float(s), p, dp);
    return p;
  };
  // Relief's basis is Embree's.
  for (float t = 0; t <= float(segments); t += 0.125f) EXPECT_LT(glm::length(evaluate_bspline(control, t) - embree_at(t)), 1e-5f);
  // Each refined point j stands for the curve at knot j - 1 of the refined polygon.
  std::vector<glm::vec4> points = control;
  float previous = 0;
  for (int level = 1; level <= 7; ++level) {
    points = subdivide_bspline(points);
    const float knots = float(1 << level);
    ASSERT_EQ(points.size(), size_t(segments) * (1u << level) + 3);
    float worst = 0;
    for (size_t j = 1; j + 1 < points.size(); ++j) worst = std::max(worst, glm::length(points[j] - embree_at(float(j - 1) / knots)));
    // The same curve: evaluating the refined polygon gives the original curve.
    EXPECT_LT(glm::length(evaluate_bspline(points, 0.5f * knots) - embree_at(0.5f)), 1e-5f);
    std::printf("level %d: %zu points, largest distance to Embree's curve %.3g\n", level, points.size(), worst);
    if (level > 1) {
      EXPECT_GT(previous / worst, 3.5f) << "the distance should drop about 4x a step";
    }
    previous = worst;
  }
  EXPECT_LT(previous, 1e-4f);
  // And a ray through the tube hits its surface: at the centre line's distance less the radius.
  // The ray is perpendicular to the curve there; the radius varies, so allow 5% of it.
  glm::vec4 p, dp;
  embree.evaluate_curve(0, 1, 0.5f, p, dp);
  vec3 across = glm::normalize(glm::cross(vec3(dp), vec3(0, 0, 1)));
  ray_hit hit = embree.intersect(vec3(p) + 10.0f * across, -across, 0, 1e30f);
  ASSERT_EQ(hit.object, 0);
  EXPECT_NEAR(hit.t, 10 - p.w, 0.05f * p.w);
}

TEST(Parametric, BptErrorsNameTheFileAndLine) {
  const std::string dir = std::string(RELIEF_SOURCE_DIR) + "/tests/bad_inputs/";
  try {
    load_bpt(dir + "truncated.bpt");
    FAIL() << "no error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("truncated.bpt: line"), std::string::npos) << e.what();
  }
  // Written files: a patch, then what follows it.
  namespace fs = std::filesystem;
  const fs::path written = fs::temp_directory_path() / "relief_bpt_errors.bpt";
  std::string patch = "3 3\n";
  for (int k = 0; k < 16; ++k) patch += std::to_string(k % 4) + " " + std::to_string(k / 4) + " 0\n";
  auto error_of = [&](const std::string& text) {
    std::ofstream(written) << text;
    try {
      load_bpt(written.string());
    } catch (const scene_error& e) {
      return std::string(e.what());
    }
    return std::string("<no error>");
  };
  EXPECT_EQ(error_of("1\n" + patch + "\n  \n"), "<no error>") << "blank lines after the patches are fine";
  std::string lone_crs = "1\n" + patch;
  for (char& c : lone_crs)
    if (c == '\n') c = '\r';
  EXPECT_EQ(error_of(lone_crs), "<no error>") << "lone-CR line ends (classic Mac OS)";
  EXPECT_EQ(error_of("\xEF\xBB\xBF" "1\n" + patch), "<no error>") << "a UTF-8 byte-order mark";
  // Data past the count was dropped without a word (a count of 1 for the 32 teapot patches read 1).
  EXPECT_NE(error_of("1\n" + patch + patch).find("line 19: more data after the 1 patch(es) that the first line counts"),
            std::string::npos);
  EXPECT_NE(error_of("1\n" + patch + "garbage here 123\n").find("line 19: more data after"), std::string::npos);
  // A coordinate past a float's range named no file (the object's "infinite positions" said it).
  std::string far = patch;
  far.replace(far.find("\n") + 1, 1, "1e39");
  EXPECT_NE(error_of("1\n" + far).find("relief_bpt_errors.bpt: line 3: a number is not finite or does not fit a 32-bit float"),
            std::string::npos) << error_of("1\n" + far);
  EXPECT_NE(error_of("").find("relief_bpt_errors.bpt: the file is empty"), std::string::npos);
  // A patch that is a point renders nothing: it warns, naming the first such patch.
  std::string point = "3 3\n";
  for (int k = 0; k < 16; ++k) point += "1 2 3\n";
  clear_recorded_warnings();
  EXPECT_EQ(error_of("2\n" + patch + point), "<no error>");
  ASSERT_EQ(recorded_warnings().size(), 1u);
  EXPECT_NE(recorded_warnings()[0].find("1 patch(es) (the first: patch 1) have all 16 control points at one place"), std::string::npos)
      << recorded_warnings()[0];
  clear_recorded_warnings();
  fs::remove(written);
}
