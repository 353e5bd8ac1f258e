#include "parametric.h"

#include "log.h"
#include "read_file.h"
#include "scene_error.h"

#include <glm/gtc/constants.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

namespace relief {

namespace {

constexpr float two_pi = 2 * glm::pi<float>();
constexpr float pi = glm::pi<float>();

// How finely each shape's domain is split into faces: enough that every face is nearly flat, so
// its edges' projected lengths set good rates; the dicer refines each face from there.
struct domain_grid {
  int nu, nv;
  bool wrap_u, wrap_v, poles;  // poles: the v = 0 and v = 1 rows are single points (a sphere)
};

domain_grid grid_for(shape_type type) {
  switch (type) {
    case shape_type::sphere: return {16, 8, true, false, true};
    case shape_type::torus: return {16, 8, true, true, false};
    default: return {16, 2, true, false, false};  // cylinder
  }
}

}  // namespace

void evaluate_parametric(shape_type type, const parametric_shape& shape, float u, float v, patch_sample& out) {
  const float phi = two_pi * u, cp = std::cos(phi), sp = std::sin(phi);
  out.has_uv = true;
  out.uv = {u, v};
  out.duv_du = {1, 0};
  out.duv_dv = {0, 1};
  if (type == shape_type::sphere) {
    // p = r (sin(theta) cos(phi), -cos(theta), -sin(theta) sin(phi)), theta = pi v: dP/du x dP/dv points out.
    const float r = shape.radius, theta = pi * v, ct = std::cos(theta), st = std::sin(theta);
    out.p = r * vec3(st * cp, -ct, -st * sp);
    out.dpdu = two_pi * r * st * vec3(-sp, 0, -cp);
    out.dpdv = pi * r * vec3(ct * cp, st, -ct * sp);
    out.dpduu = two_pi * two_pi * r * st * vec3(-cp, 0, sp);
    out.dpduv = two_pi * pi * r * ct * vec3(-sp, 0, -cp);
    out.dpdvv = pi * pi * r * vec3(-st * cp, ct, st * sp);
    out.n = vec3(st * cp, -ct, -st * sp);  // exact at the poles too, where dP/du vanishes
  } else if (type == shape_type::torus) {
    const float R = shape.radius, r = shape.minor_radius, theta = two_pi * v, ct = std::cos(theta), st = std::sin(theta);
    const float ring = R + r * ct;
    out.p = vec3(ring * cp, r * st, -ring * sp);
    out.dpdu = two_pi * ring * vec3(-sp, 0, -cp);
    out.dpdv = two_pi * r * vec3(-st * cp, ct, st * sp);
    out.dpduu = two_pi * two_pi * ring * vec3(-cp, 0, sp);
    out.dpduv = two_pi * two_pi * r * st * vec3(sp, 0, cp);
    out.dpdvv = two_pi * two_pi * r * vec3(-ct * cp, -st, ct * sp);
    out.n = vec3(ct * cp, st, -ct * sp);
  } else {
    const float r = shape.radius, h = shape.height;
    out.p = vec3(r * cp, h * (v - 0.5f), -r * sp);
    out.dpdu = two_pi * r * vec3(-sp, 0, -cp);
    out.dpdv = vec3(0, h, 0);
    out.dpduu = two_pi * two_pi * r * vec3(-cp, 0, sp);
    out.dpduv = vec3(0);
    out.dpdvv = vec3(0);
    out.n = vec3(cp, 0, -sp);
  }
}

namespace {

// Cubic Bernstein polynomials and their first two derivatives at t.
void bernstein(float t, float b[4], float db[4], float ddb[4]) {
  const float s = 1 - t;
  b[0] = s * s * s, b[1] = 3 * t * s * s, b[2] = 3 * t * t * s, b[3] = t * t * t;
  db[0] = -3 * s * s, db[1] = 3 * s * s - 6 * t * s, db[2] = 6 * t * s - 3 * t * t, db[3] = 3 * t * t;
  ddb[0] = 6 * s, ddb[1] = 18 * t - 12, ddb[2] = 6 - 18 * t, ddb[3] = 6 * t;
}

void bezier_derivatives(const bezier_patch& patch, float u, float v, patch_sample& out) {
  float bu[4], dbu[4], ddbu[4], bv[4], dbv[4], ddbv[4];
  bernstein(u, bu, dbu, ddbu);
  bernstein(v, bv, dbv, ddbv);
  out.p = out.dpdu = out.dpdv = out.dpduu = out.dpduv = out.dpdvv = vec3(0);
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 4; ++col) {
      const vec3& c = patch.points[4 * row + col];
      out.p += bu[col] * bv[row] * c;
      out.dpdu += dbu[col] * bv[row] * c;
      out.dpdv += bu[col] * dbv[row] * c;
      out.dpduu += ddbu[col] * bv[row] * c;
      out.dpduv += dbu[col] * dbv[row] * c;
      out.dpdvv += bu[col] * ddbv[row] * c;
    }
}

}  // namespace

void evaluate_bezier(const bezier_patch& patch, float u, float v, patch_sample& out) {
  bezier_derivatives(patch, u, v, out);
  out.has_uv = true;
  out.uv = {u, v};
  out.duv_du = {1, 0};
  out.duv_dv = {0, 1};
  vec3 n = glm::cross(out.dpdu, out.dpdv);
  float scale = glm::length(out.dpdu) * glm::length(out.dpdv);
  if (glm::length(n) > 1e-7f * scale && glm::length(n) > 0) {
    out.n = glm::normalize(n);
    return;
  }
  // A collapsed edge (the teapot's lid and bottom): the normal of a point a little inside.
  out.n = vec3(0, 0, 1);
  for (float step : {1e-4f, 1e-3f, 1e-2f}) {
    patch_sample inside;
    bezier_derivatives(patch, u + step * (0.5f - u), v + step * (0.5f - v), inside);
    vec3 m = glm::cross(inside.dpdu, inside.dpdv);
    if (glm::length(m) > 0) {
      out.n = glm::normalize(m);
      return;
    }
  }
}

namespace {

class parametric_evaluator : public patch_evaluator {
 public:
  parametric_evaluator(shape_type type, const parametric_shape& shape, domain_grid grid) : type_(type), shape_(shape), grid_(grid) {}
  bool begin_face(int f, bool) override {
    i_ = f % grid_.nu, j_ = f / grid_.nu;
    return true;
  }
  OpenSubdiv::Bfr::Parameterization parameterization() const override {
    return OpenSubdiv::Bfr::Parameterization(OpenSubdiv::Sdc::SCHEME_CATMARK, 4);
  }
  vec3 position(const float coord[2]) override {
    patch_sample s;
    evaluate(coord, false, s);
    return s.p;
  }
  void evaluate(const float coord[2], bool, patch_sample& out) override {
    // The face's (s, t) in [0, 1]^2 to the shape's (u, v): derivatives scale by the face's size.
    const float du = 1.0f / float(grid_.nu), dv = 1.0f / float(grid_.nv);
    evaluate_parametric(type_, shape_, (float(i_) + coord[0]) * du, (float(j_) + coord[1]) * dv, out);
    out.dpdu *= du, out.dpdv *= dv;
    out.dpduu *= du * du, out.dpduv *= du * dv, out.dpdvv *= dv * dv;
    out.duv_du = {du, 0}, out.duv_dv = {0, dv};
  }

 private:
  shape_type type_;
  parametric_shape shape_;
  domain_grid grid_;
  int i_ = 0, j_ = 0;
};

class bezier_evaluator : public patch_evaluator {
 public:
  explicit bezier_evaluator(const bezier_patch_set& set) : set_(set) {}
  bool begin_face(int f, bool) override {
    patch_ = &set_.patches[size_t(f)];
    return true;
  }
  OpenSubdiv::Bfr::Parameterization parameterization() const override {
    return OpenSubdiv::Bfr::Parameterization(OpenSubdiv::Sdc::SCHEME_CATMARK, 4);
  }
  vec3 position(const float coord[2]) override {
    patch_sample s;
    bezier_derivatives(*patch_, coord[0], coord[1], s);
    return s.p;
  }
  void evaluate(const float coord[2], bool, patch_sample& out) override { evaluate_bezier(*patch_, coord[0], coord[1], out); }

 private:
  const bezier_patch_set& set_;
  const bezier_patch* patch_ = nullptr;
};

auto quad_parameterization = [](int, int) { return OpenSubdiv::Bfr::Parameterization(OpenSubdiv::Sdc::SCHEME_CATMARK, 4); };

}  // namespace

patch_surface parametric_patches(shape_type type, const parametric_shape& shape, const std::string& source,
                                 const std::string& object_name) {
  const domain_grid g = grid_for(type);
  patch_surface out;
  out.source = source;
  out.object_name = object_name;
  out.has_uv = true;
  // Lattice vertices (i, j) with the wrapped columns and rows folded; a sphere's pole rows are one
  // vertex each. Edges: "along u" from (i, j) to (i+1, j), then "along v" from (i, j) to (i, j+1).
  const int columns = g.wrap_u ? g.nu : g.nu + 1, rows = g.wrap_v ? g.nv : g.nv + 1;
  auto vertex = [&](int i, int j) {
    i = g.wrap_u ? i % g.nu : i;
    j = g.wrap_v ? j % g.nv : j;
    if (g.poles) {
      if (j == 0) return 0;
      if (j == g.nv) return 1;
      return 2 + (j - 1) * columns + i;
    }
    return j * columns + i;
  };
  out.vertex_count = g.poles ? 2 + (g.nv - 1) * columns : rows * columns;
  const int u_edges = g.nu * rows;
  auto edge_u = [&](int i, int j) { return (g.wrap_v ? j % g.nv : j) * g.nu + i; };
  auto edge_v = [&](int i, int j) { return u_edges + j * columns + (g.wrap_u ? i % g.nu : i); };
  out.edge_count = u_edges + g.nv * columns;
  for (int j = 0; j < g.nv; ++j)
    for (int i = 0; i < g.nu; ++i) {
      // Corners (0,0), (1,0), (1,1), (0,1) of the face's quad parameterization; edge k from corner k.
      const int corners[4] = {vertex(i, j), vertex(i + 1, j), vertex(i + 1, j + 1), vertex(i, j + 1)};
      const int edges[4] = {edge_u(i, j), edge_v(i + 1, j), edge_u(i, j + 1), edge_v(i, j)};
      for (int k = 0; k < 4; ++k) out.corner_vertex.push_back(corners[k]), out.corner_edge.push_back(edges[k]);
      out.face_offset.push_back(int(out.corner_vertex.size()));
    }
  out.parameterization = quad_parameterization;
  out.make_evaluator = [type, shape, g]() -> std::unique_ptr<patch_evaluator> {
    return std::make_unique<parametric_evaluator>(type, shape, g);
  };
  return out;
}

patch_surface bezier_patches(const bezier_patch_set& set, const std::string& object_name) {
  patch_surface out;
  out.source = set.source;
  out.object_name = object_name;
  out.has_uv = true;
  // Exact comparisons on purpose: patches joined C0 share their boundary control points bit for bit.
  auto key = [](const vec3& p) { return std::array<float, 3>{p.x, p.y, p.z}; };
  std::map<std::array<float, 3>, int> vertices;
  std::map<std::vector<float>, int> edges;
  auto vertex_id = [&](const vec3& p) { return vertices.emplace(key(p), int(vertices.size())).first->second; };
  auto edge_id = [&](std::array<vec3, 4> curve) {
    std::vector<float> forward, backward;
    for (int k = 0; k < 4; ++k)
      for (int c = 0; c < 3; ++c) forward.push_back(curve[k][c]), backward.push_back(curve[3 - k][c]);
    return edges.emplace(std::min(forward, backward), int(edges.size())).first->second;
  };
  for (const bezier_patch& patch : set.patches) {
    auto at = [&](int row, int col) { return patch.points[4 * row + col]; };
    const int corner_points[4][2] = {{0, 0}, {0, 3}, {3, 3}, {3, 0}};  // (row, col) of (u,v) = (0,0) (1,0) (1,1) (0,1)
    for (int k = 0; k < 4; ++k) {
      const int* a = corner_points[k];
      const int* b = corner_points[(k + 1) % 4];
      std::array<vec3, 4> curve;
      for (int step = 0; step < 4; ++step) {
        // Walk from corner a to corner b along the patch's boundary row or column.
        int row = a[0] + (b[0] - a[0]) * step / 3, col = a[1] + (b[1] - a[1]) * step / 3;
        curve[step] = at(row, col);
      }
      out.corner_vertex.push_back(vertex_id(at(a[0], a[1])));
      out.corner_edge.push_back(edge_id(curve));
    }
    out.face_offset.push_back(int(out.corner_vertex.size()));
  }
  out.vertex_count = int(vertices.size());
  out.edge_count = int(edges.size());
  out.parameterization = quad_parameterization;
  out.make_evaluator = [&set]() -> std::unique_ptr<patch_evaluator> { return std::make_unique<bezier_evaluator>(set); };
  return out;
}

patch_surface object_patches(const scene_data& scene, const object_data& object) {
  if (object.shape == shape_type::bezier_patches) return bezier_patches(scene.patch_sets[size_t(object.patches)], object.name);
  return parametric_patches(object.shape, object.parametric, scene.path, object.name);
}

bezier_patch_set load_bpt(const std::string& path) {
  // A folder or FIFO says so; a byte-order mark or lone-CR line ends said "expected the number of patches".
  std::istringstream file(unix_lines(read_file(path)));
  bezier_patch_set set;
  set.source = path;
  std::string line;
  int line_number = 0;
  // Reads the next non-empty line as exactly `count` numbers.
  auto numbers = [&](int count, const char* what) {
    std::vector<double> values;
    while (std::getline(file, line)) {
      ++line_number;
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      std::istringstream in(line);
      double x;
      while (in >> x) values.push_back(x);
      if (!in.eof() || int(values.size()) != count)
        throw scene_error(path, "line " + std::to_string(line_number), std::string("expected ") + what + " (finite numbers)");
      for (double value : values)
        if (!fits_float(value))
          throw scene_error(path, "line " + std::to_string(line_number), "a number is not finite or does not fit a 32-bit float");
      return values;
    }
    if (line_number == 0) throw scene_error(path, "", "the file is empty: a Bezier patch file starts with its patch count");
    throw scene_error(path, "line " + std::to_string(line_number), std::string("the file ends where it should have ") + what);
  };
  double count = numbers(1, "the number of patches")[0];
  if (count < 1 || count > 1e6 || count != std::floor(count))
    throw scene_error(path, "line " + std::to_string(line_number), "the patch count must be a whole number from 1 to 1000000");
  for (int p = 0; p < int(count); ++p) {
    std::vector<double> degree = numbers(2, "the degrees \"3 3\" of a patch");
    if (degree[0] != 3 || degree[1] != 3)
      throw scene_error(path, "line " + std::to_string(line_number), "only bicubic patches (degrees 3 3) are supported");
    bezier_patch patch;
    for (int k = 0; k < 16; ++k) {
      std::vector<double> xyz = numbers(3, "a control point \"x y z\"");
      patch.points[size_t(k)] = vec3(float(xyz[0]), float(xyz[1]), float(xyz[2]));
    }
    set.patches.push_back(patch);
  }
  // More than the count says was dropped without a word: a count written wrong, or a file cut and
  // pasted together.
  while (std::getline(file, line)) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") != std::string::npos)
      throw scene_error(path, "line " + std::to_string(line_number),
                        "more data after the " + std::to_string(int(count)) + " patch(es) that the first line counts");
  }
  // A patch whose 16 control points coincide is a point: it rendered nothing without a word.
  size_t points = 0, first_point = 0;
  for (size_t p = 0; p < set.patches.size(); ++p) {
    const auto& c = set.patches[p].points;
    if (std::all_of(c.begin(), c.end(), [&](const vec3& q) { return q == c[0]; }) && points++ == 0) first_point = p;
  }
  if (points)
    log_warning(path + ": " + std::to_string(points) + " patch(es) (the first: patch " + std::to_string(first_point) +
                ") have all 16 control points at one place: nothing of them can be seen");
  return set;
}

std::vector<glm::vec4> subdivide_bspline(const std::vector<glm::vec4>& p) {
  std::vector<glm::vec4> out;
  if (p.size() < 2) return p;
  for (size_t i = 0; i + 1 < p.size(); ++i) {
    if (i > 0) out.push_back((p[i - 1] + 6.0f * p[i] + p[i + 1]) / 8.0f);  // even: the old point moved
    out.push_back((p[i] + p[i + 1]) / 2.0f);                               // odd: the segment's midpoint
  }
  return out;
}

glm::vec4 evaluate_bspline(const std::vector<glm::vec4>& p, float t) {
  const int segments = int(p.size()) - 3;
  int s = std::clamp(int(std::floor(t)), 0, segments - 1);
  float u = t - float(s), v = 1 - u;
  float b0 = v * v * v / 6, b1 = (3 * u * u * u - 6 * u * u + 4) / 6, b2 = (-3 * u * u * u + 3 * u * u + 3 * u + 1) / 6,
        b3 = u * u * u / 6;
  return b0 * p[size_t(s)] + b1 * p[size_t(s) + 1] + b2 * p[size_t(s) + 2] + b3 * p[size_t(s) + 3];
}

void shape_bounds(const scene_data& scene, const object_data& object, vec3& lo, vec3& hi) {
  auto add = [&](vec3 p, float pad) {
    for (int dx = -1; dx <= 1; dx += 2)
      for (int dy = -1; dy <= 1; dy += 2)
        for (int dz = -1; dz <= 1; dz += 2) {
          vec3 w = vec3(object.world_from_object * vec4(p + pad * vec3(dx, dy, dz), 1));
          lo = glm::min(lo, w), hi = glm::max(hi, w);
        }
  };
  const parametric_shape& s = object.parametric;
  switch (object.shape) {
    case shape_type::sphere: add(vec3(0), s.radius); break;
    case shape_type::torus: add(vec3(0), s.radius + s.minor_radius); break;
    case shape_type::cylinder: add(vec3(0, -s.height / 2, 0), s.radius), add(vec3(0, s.height / 2, 0), s.radius); break;
    case shape_type::bezier_patches:
      for (const bezier_patch& patch : scene.patch_sets[size_t(object.patches)].patches)
        for (const vec3& p : patch.points) add(p, 0);
      break;
    case shape_type::bspline_curves:
      for (const bspline_curve& c : object.curves)
        for (size_t i = 0; i < c.points.size(); ++i) add(c.points[i], c.radii[i]);
      break;
    default: break;
  }
}

}  // namespace relief
