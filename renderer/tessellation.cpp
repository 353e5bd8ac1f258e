#include "tessellation.h"

#include "lecture_subdivision.h"
#include "log.h"
#include "scene_error.h"
#include "subdivision.h"
#include "tangents.h"

#include <opensubdiv/bfr/refinerSurfaceFactory.h>
#include <opensubdiv/bfr/surface.h>
#include <opensubdiv/bfr/surfaceFactoryCache.h>
#include <opensubdiv/bfr/tessellation.h>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/topologyDescriptor.h>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <optional>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <numeric>
#include <shared_mutex>
#include <sstream>

namespace relief {

using namespace OpenSubdiv;

namespace {

// The default factory cache is not thread-safe; this one takes a shared lock to read.
using threaded_cache = Bfr::SurfaceFactoryCacheThreaded<std::shared_mutex, std::shared_lock<std::shared_mutex>,
                                                        std::unique_lock<std::shared_mutex>>;
using surface_factory = Bfr::RefinerSurfaceFactory<threaded_cache>;
using surface = Bfr::Surface<float>;

constexpr int no_face = std::numeric_limits<int>::max();
constexpr int max_smooth_valence = 255;  // vertices and faces past it are bilinear (make_surface_setup)

// The unit normal du x dv, or nothing where du and dv are too near parallel for its direction to
// mean anything: their angle's sine under 1e-3 (0.06 degrees). Bfr's float derivatives at a smooth
// boundary corner (edge-only boundaries) are parallel but for rounding, a sine of 1e-5: their cross
// product pointed anywhere, and flat grids got normals flipped at their corners.
std::optional<vec3> patch_normal(vec3 du, vec3 dv) {
  const vec3 n = glm::cross(du, dv);
  const float length = glm::length(n), scale = glm::length(du) * glm::length(dv);
  if (!(length > 1e-3f * scale) || !std::isfinite(length)) return std::nullopt;
  return n / length;
}

vec3 limit_normal(const surface& s, const std::vector<float>& patch, const float uv[2], vec3 du, vec3 dv) {
  if (std::optional<vec3> n = patch_normal(du, dv)) return *n;
  // Degenerate derivatives (an infinitely sharp corner, a smooth boundary corner, a collapsed patch
  // edge): step a little towards the face centre, where the surface is regular, and take the normal
  // there.
  float centre[2];
  s.GetParameterization().GetCenterCoord(centre);
  for (float step : {1e-4f, 1e-3f, 1e-2f, 1e-1f}) {
    float inset[2] = {uv[0] + step * (centre[0] - uv[0]), uv[1] + step * (centre[1] - uv[1])};
    float p[3], a[3], b[3];
    s.Evaluate(inset, patch.data(), 3, p, a, b);
    if (std::optional<vec3> m = patch_normal(vec3(a[0], a[1], a[2]), vec3(b[0], b[1], b[2]))) return *m;
  }
  return {0, 0, 1};
}

}  // namespace

float projected_length_px(const camera_model& camera, const vec3* points, int count, float offscreen_scale, bool* on_screen) {
  const float near = 1e-6f;
  bool all_in_front = true, any_on_screen = false;
  float min_distance = std::numeric_limits<float>::max();
  glm::vec2 raster[8];
  count = std::min(count, 8);  // callers pass edge polylines of a few points
  for (int i = 0; i < count; ++i) {
    min_distance = std::min(min_distance, glm::length(points[i] - camera.position));
    const vec3 q = camera_space(camera, points[i]);
    if (q.z <= near) {
      all_in_front = false;
      continue;
    }
    raster[i] = film_position(camera, q);
    const glm::vec2 screen = screen_position(camera, q);
    if (std::abs(screen.x) <= 1.05f && std::abs(screen.y) <= 1.05f) any_on_screen = true;
  }
  if (on_screen) *on_screen = all_in_front && any_on_screen;
  if (all_in_front && any_on_screen) {
    float length = 0;
    for (int i = 1; i < count; ++i) length += glm::length(raster[i] - raster[i - 1]);
    return length;
  }
  // Off screen or behind the camera: the length it would have on screen at its distance, coarsened.
  float world = 0;
  for (int i = 1; i < count; ++i) world += glm::length(points[i] - points[i - 1]);
  return world * pixels_per_unit(camera, std::max(min_distance, near)) / offscreen_scale;
}

namespace {

// How many pixels the segment a-b would take were it all as dense on screen as its densest visible
// point: the segment clipped to the view (1.05x the frame, in front of the camera), and the density of
// its projection at the clipped ends, where it is highest (along a line it grows towards the camera;
// under orthographic it is the same all along).
// A segment out of view takes its length at its distance, coarsened by `offscreen_scale`, as
// projected_length_px's. For the uniform dicing of a face's interior, which must be fine enough where
// it is densest.
float densest_length_px(const camera_model& camera, vec3 a, vec3 b, float offscreen_scale, bool& in_view) {
  const vec3 ca = camera_space(camera, a), cb = camera_space(camera, b);
  // The view's half extents at each end: linear in z, so the planes below stay linear along the segment.
  const glm::vec2 ea = view_half_extent(camera, ca.z, 1.05f), eb = view_half_extent(camera, cb.z, 1.05f);
  // Liang-Barsky against z >= near and |x| <= e.x, |y| <= e.y: each plane as f(p) >= 0, linear in t.
  const float near = 1e-3f * std::max(glm::length(ca), glm::length(cb));
  float t0 = 0, t1 = 1;
  auto clip = [&](float fa, float fb) {
    if (fa < 0 && fb < 0) return false;
    if (fa < 0) t0 = std::max(t0, fa / (fa - fb));
    else if (fb < 0) t1 = std::min(t1, fa / (fa - fb));
    return t0 < t1;
  };
  const bool visible = clip(ca.z - near, cb.z - near) && clip(ea.x - ca.x, eb.x - cb.x) && clip(ea.x + ca.x, eb.x + cb.x) &&
                       clip(ea.y - ca.y, eb.y - cb.y) && clip(ea.y + ca.y, eb.y + cb.y);
  if (!visible || !(t1 - t0 > 1e-6f)) {
    const vec3 segment[2] = {a, b};
    return projected_length_px(camera, segment, 2, offscreen_scale);
  }
  in_view = true;
  // d raster / dt at t, by a step of 1e-3 of the segment towards its inside.
  auto density = [&](float t, float step) {
    const vec3 p = ca + (cb - ca) * t, q = ca + (cb - ca) * (t + step);
    return glm::length(film_position(camera, q) - film_position(camera, p)) / std::abs(step);
  };
  const float step = 1e-3f * (t1 - t0);
  return std::max(density(t0, step), density(t1, -step));
}

// Position, derivatives, normal and UV of the surface at a patch coordinate, optionally displaced:
// one place for the pieces every pass needs, whatever the surface.
struct limit_sample {
  vec3 p, dpdu, dpdv, n;
  vec2 uv = {0, 0};
  vec2 duv_du = {0, 0}, duv_dv = {0, 0};  // the UVs' derivatives; zero without UVs
  float displacement = 0;
  bool has_uv = false;
};

// UV-aligned (dP/ds), w = the sign of the bitangent; 0 without UVs. Only normal maps need it, so
// the dicer makes it only when asked.
glm::vec4 limit_tangent(const limit_sample& s) {
  return s.has_uv ? uv_aligned_tangent(s.n, s.dpdu, s.dpdv, s.duv_du, s.duv_dv) : glm::vec4(0);
}

limit_sample evaluate_limit(patch_evaluator& e, const float coord[2], const displacement_settings& d, vec2 micro_step) {
  patch_sample q;
  e.evaluate(coord, bool(d.displace), q);
  limit_sample out;
  out.p = q.p;
  out.dpdu = q.dpdu;
  out.dpdv = q.dpdv;
  out.n = q.n;
  if (q.has_uv) out.uv = q.uv, out.duv_du = q.duv_du, out.duv_dv = q.duv_dv, out.has_uv = true;
  if (!d.displace) return out;
  displacement_input in = limit_displacement_input(out.p, out.n, out.dpdu, out.dpdv, q.dpduu, q.dpduv, q.dpdvv, out.uv,
                                                   q.has_uv ? q.duv_du : vec2(1, 0), q.has_uv ? q.duv_dv : vec2(0, 1),
                                                   micro_step);  // the micro-triangle filters the height
  displacement_output moved = d.displace(in);
  out.p = moved.p;
  out.displacement = moved.amount;
  // Where the displaced derivatives degenerate (a smooth boundary corner) the limit normal stands.
  if (std::optional<vec3> n = patch_normal(moved.dpdu, moved.dpdv)) out.n = glm::dot(*n, out.n) >= 0 ? *n : -*n;
  out.dpdu = moved.dpdu;
  out.dpdv = moved.dpdv;
  return out;
}

// What every use of an object's limit surface starts from: its refiner, the Bfr factories (with the
// bilinear fallback), and the cage's points and UVs as flat arrays.
struct surface_setup {
  std::unique_ptr<Far::TopologyRefiner> refiner, bilinear_refiner;
  std::unique_ptr<surface_factory> smooth_factory, bilinear_factory;
  std::vector<char> bilinear_face;
  std::vector<char> smooth_edge, smooth_vertex;  // patch_surface's, made here: the evaluator reads them too
  std::vector<float> cage_points, cage_uvs;
  bool has_uv = false;
  const surface_factory& factory_for(int f) const { return bilinear_face[f] ? *bilinear_factory : *smooth_factory; }
  // Every corner of face f smooth: no seam, crease or boundary touches the face's neighbourhood, so
  // its UVs' patch is its positions' patch over other points.
  bool smooth_corners(int f) const {
    if (smooth_vertex.empty()) return false;
    for (Far::Index v : refiner->GetLevel(0).GetFaceVertices(f))
      if (!smooth_vertex[v]) return false;
    return true;
  }
};

// A cage face's limit surface through Bfr, per thread.
class subdivision_evaluator : public patch_evaluator {
 public:
  explicit subdivision_evaluator(const surface_setup& setup) : setup_(setup) {}
  bool begin_face(int f, bool with_uv) override {
    const surface_factory& factory = setup_.factory_for(f);
    if (!factory.InitVertexSurface(f, &position_surface_)) return false;
    patch_points_.resize(size_t(position_surface_.GetNumPatchPoints()) * 3);
    position_surface_.PreparePatchPoints(setup_.cage_points.data(), 3, patch_points_.data(), 3);
    if (regular()) store_by_coordinate(patch_points_, 3, regular_points_);
    uv_ok_ = with_uv && setup_.has_uv && factory.InitFaceVaryingSurface(f, &uv_surface_);
    if (uv_ok_) {
      uv_patch_points_.resize(size_t(uv_surface_.GetNumPatchPoints()) * 2);
      uv_surface_.PreparePatchPoints(setup_.cage_uvs.data(), 2, uv_patch_points_.data(), 2);
    }
    // Where the UVs' patch is the positions' (same regular patch, other points), the positions'
    // weights serve both: Bfr would evaluate the same basis again for the UVs.
    uv_shares_weights_ = uv_ok_ && regular() && uv_surface_.IsRegular() && !uv_surface_.IsLinear() &&
                         uv_surface_.GetNumControlPoints() == position_surface_.GetNumControlPoints() &&
                         setup_.smooth_corners(f);
    if (uv_shares_weights_) store_by_coordinate(uv_patch_points_, 2, regular_uvs_);
    return true;
  }
  Bfr::Parameterization parameterization() const override { return position_surface_.GetParameterization(); }
  vec3 position(const float coord[2]) override {
    float q[3];
    position_surface_.Evaluate(coord, patch_points_.data(), 3, q);
    return {q[0], q[1], q[2]};
  }
  void evaluate(const float coord[2], bool second_derivatives, patch_sample& out) override {
    float p[3], du[3], dv[3], duu[3] = {0, 0, 0}, duv[3] = {0, 0, 0}, dvv[3] = {0, 0, 0};
    float st[2], sdu[2], sdv[2];
    if (regular()) {
      const int outputs = second_derivatives ? 6 : 3;
      alignas(16) float w[6][max_regular_points];
      regular_weights(coord, outputs, w);
      float* results[6] = {p, du, dv, duu, duv, dvv};
      for (int k = 0; k < outputs; ++k) combine(w[k], regular_points_, 3, results[k]);
      if (uv_shares_weights_) {
        float* uv_results[3] = {st, sdu, sdv};
        for (int k = 0; k < 3; ++k) combine(w[k], regular_uvs_, 2, uv_results[k]);
      }
    } else if (second_derivatives) {
      position_surface_.Evaluate(coord, patch_points_.data(), 3, p, du, dv, duu, duv, dvv);
    } else {
      position_surface_.Evaluate(coord, patch_points_.data(), 3, p, du, dv);
    }
    out.p = {p[0], p[1], p[2]};
    out.dpdu = {du[0], du[1], du[2]};
    out.dpdv = {dv[0], dv[1], dv[2]};
    out.dpduu = {duu[0], duu[1], duu[2]};
    out.dpduv = {duv[0], duv[1], duv[2]};
    out.dpdvv = {dvv[0], dvv[1], dvv[2]};
    out.n = limit_normal(position_surface_, patch_points_, coord, out.dpdu, out.dpdv);
    out.has_uv = uv_ok_;
    if (uv_ok_) {
      if (!uv_shares_weights_) uv_surface_.Evaluate(coord, uv_patch_points_.data(), 2, st, sdu, sdv);
      out.uv = {st[0], st[1]};
      out.duv_du = {sdu[0], sdu[1]};
      out.duv_dv = {sdv[0], sdv[1]};
    }
  }

 private:
  // A regular patch's position and derivatives: Bfr's weights on its control points (which are its
  // patch points), combined here as dot products of fixed length over the points stored by
  // coordinate, four lanes at a time. Bfr's own combination is written for any point size and output
  // count; measured, it was a quarter of the dicer's instructions at 0.25 px with displacement.
  static constexpr int max_regular_points = 16;
  bool regular() const {
    return position_surface_.IsRegular() && position_surface_.GetNumControlPoints() <= max_regular_points;
  }
  // `outputs`: 3 (position and first derivatives) or 6 (and the second); padded with zeros to 16.
  void regular_weights(const float coord[2], int outputs, float (&w)[6][max_regular_points]) const {
    const int n = outputs == 6 ? position_surface_.EvaluateStencil(coord, w[0], w[1], w[2], w[3], w[4], w[5])
                               : position_surface_.EvaluateStencil(coord, w[0], w[1], w[2]);
    for (int k = 0; k < outputs; ++k)
      for (int i = n; i < max_regular_points; ++i) w[k][i] = 0;
  }
  // A regular face's points (`dims` floats each), coordinate by coordinate, padded with zeros to 16.
  static void store_by_coordinate(const std::vector<float>& points, int dims, float (*out)[max_regular_points]) {
    const int n = int(points.size()) / dims;
    for (int i = 0; i < max_regular_points; ++i)
      for (int c = 0; c < dims; ++c) out[c][i] = i < n ? points[dims * size_t(i) + c] : 0;
  }
  // out[c] = sum over i of weights[i] * points[c][i], for the first `dims` coordinates.
  static void combine(const float* weights, const float (*points)[max_regular_points], int dims, float* out) {
    for (int c = 0; c < dims; ++c) {
      float4 part = {0, 0, 0, 0};
      for (int i = 0; i < max_regular_points; i += 4) part += load4(&weights[i]) * load4(&points[c][i]);
      out[c] = (part[0] + part[1]) + (part[2] + part[3]);
    }
  }
  typedef float float4 __attribute__((vector_size(16)));  // GCC's and Clang's portable vectors
  static float4 load4(const float* f) {
    float4 v;
    std::memcpy(&v, f, sizeof(v));  // one load; no aliasing questions
    return v;
  }
  alignas(16) float regular_points_[3][max_regular_points] = {};  // x, y, z of a regular face's points
  alignas(16) float regular_uvs_[2][max_regular_points] = {};     // u, v of its UVs' points, when shared

  const surface_setup& setup_;
  surface position_surface_, uv_surface_;
  std::vector<float> patch_points_, uv_patch_points_;
  bool uv_ok_ = false, uv_shares_weights_ = false;
};

// How far the valence-2 fallback moves the surface: the largest distance, over the faces marked in
// `fallback`, between their bilinear surface and the cage's smooth limit at the same (u, v), sampled
// at the vertices of `levels` uniform refinements (81 points of a quad at 3; between samples it can
// be a little more). Far's uniform refinement and limit masks are not Bfr, whose 3.5.0 bug the
// fallback avoids, and they take valence-2 vertices. Only those faces and the faces around their
// vertices, on which alone their limit surface depends, are refined. Negative when OpenSubdiv will
// not take that part of the cage alone.
double valence_2_fallback_distance(const Far::TopologyLevel& base, const polygon_mesh& cage, const subdivision_settings& settings,
                                   const std::vector<char>& fallback, int levels = 3) {
  const int face_count = base.GetNumFaces();
  std::vector<int> ring_face(face_count, -1), ring_vertex(base.GetNumVertices(), -1);
  std::vector<int> faces;  // the part's faces, as cage faces
  for (int f = 0; f < face_count; ++f)
    if (fallback[f])
      for (Far::Index v : base.GetFaceVertices(f))
        for (Far::Index g : base.GetVertexFaces(v))
          if (ring_face[g] < 0) ring_face[g] = int(faces.size()), faces.push_back(g);
  std::sort(faces.begin(), faces.end());  // the cage's order, so the part's face f is faces[f]
  std::vector<vec3> positions;
  std::vector<int> sizes, indices;
  for (size_t i = 0; i < faces.size(); ++i) {
    ring_face[faces[i]] = int(i);
    Far::ConstIndexArray vertices = base.GetFaceVertices(faces[i]);
    sizes.push_back(vertices.size());
    for (Far::Index v : vertices) {
      if (ring_vertex[v] < 0) ring_vertex[v] = int(positions.size()), positions.push_back(cage.positions[size_t(v)]);
      indices.push_back(ring_vertex[v]);
    }
  }
  // The tags on the part: creases on its edges (OpenSubdiv warns of one on no edge), its corners and holes.
  auto part_edge = [&](int v0, int v1) {
    const Far::Index e = base.FindEdge(v0, v1);
    if (e < 0) return false;
    for (Far::Index g : base.GetEdgeFaces(e))
      if (ring_face[g] >= 0) return true;
    return false;
  };
  std::vector<int> crease_pairs, corner_vertices, holes;
  std::vector<float> crease_weights, corner_weights;
  auto in_part = [&](int v) { return v >= 0 && v < int(ring_vertex.size()) && ring_vertex[v] >= 0; };
  for (const crease_data& c : settings.creases)
    if (in_part(c.v0) && in_part(c.v1) && part_edge(c.v0, c.v1))
      crease_pairs.insert(crease_pairs.end(), {ring_vertex[c.v0], ring_vertex[c.v1]}), crease_weights.push_back(c.sharpness);
  for (const corner_data& c : settings.corners)
    if (in_part(c.vertex)) corner_vertices.push_back(ring_vertex[c.vertex]), corner_weights.push_back(c.sharpness);
  for (int h : settings.holes)
    if (h >= 0 && h < face_count && ring_face[h] >= 0) holes.push_back(ring_face[h]);
  Far::TopologyDescriptor desc;
  desc.numVertices = int(positions.size());
  desc.numFaces = int(sizes.size());
  desc.numVertsPerFace = sizes.data();
  desc.vertIndicesPerFace = indices.data();
  desc.numCreases = int(crease_weights.size());
  desc.creaseVertexIndexPairs = crease_pairs.data();
  desc.creaseWeights = crease_weights.data();
  desc.numCorners = int(corner_weights.size());
  desc.cornerVertexIndices = corner_vertices.data();
  desc.cornerWeights = corner_weights.data();
  desc.numHoles = int(holes.size());
  desc.holeIndices = holes.data();
  std::unique_ptr<Far::TopologyRefiner> refiner(Far::TopologyRefinerFactory<Far::TopologyDescriptor>::Create(
      desc, Far::TopologyRefinerFactory<Far::TopologyDescriptor>::Options(sdc_scheme(settings.scheme), make_sdc_options(settings))));
  if (!refiner) return -1;
  Far::TopologyRefiner::UniformOptions uniform(levels);
  uniform.fullTopologyInLastLevel = true;  // Limit needs the last level's edges too
  refiner->RefineUniform(uniform);

  // Smooth: the scheme's rules, then the limit. Bilinear: Far's varying interpolation, which is linear
  // (edge midpoints, face centroids), as the fallback's bilinear surface is.
  struct point {
    vec3 p{0};
    void Clear(void* = nullptr) { p = vec3(0); }
    void AddWithWeight(const point& from, float weight) { p += weight * from.p; }
  };
  std::vector<point> smooth(positions.size()), linear(positions.size()), next;
  for (size_t i = 0; i < positions.size(); ++i) smooth[i].p = linear[i].p = positions[i];
  Far::PrimvarRefiner primvar(*refiner);
  std::vector<int> base_face(faces.size());  // each face's face of the part, level by level
  std::iota(base_face.begin(), base_face.end(), 0);
  for (int level = 1; level <= levels; ++level) {
    const Far::TopologyLevel& refined = refiner->GetLevel(level);
    next.assign(size_t(refined.GetNumVertices()), {});
    point* to = next.data();
    primvar.Interpolate(level, smooth.data(), to);
    std::swap(smooth, next);
    next.assign(size_t(refined.GetNumVertices()), {});
    to = next.data();
    primvar.InterpolateVarying(level, linear.data(), to);
    std::swap(linear, next);
    std::vector<int> child_base(size_t(refined.GetNumFaces()));
    for (int f = 0; f < refined.GetNumFaces(); ++f) child_base[size_t(f)] = base_face[size_t(refined.GetFaceParentFace(f))];
    base_face = std::move(child_base);
  }
  std::vector<point> limit(smooth.size());
  point* to = limit.data();
  primvar.Limit(smooth.data(), to);
  const Far::TopologyLevel& last = refiner->GetLevel(levels);
  double largest = 0;
  for (int f = 0; f < last.GetNumFaces(); ++f) {
    const int cage_face = faces[size_t(base_face[size_t(f)])];
    if (!fallback[cage_face] || base.IsFaceHole(cage_face)) continue;
    for (Far::Index v : last.GetFaceVertices(f)) largest = std::max(largest, double(glm::length(limit[v].p - linear[v].p)));
  }
  return largest;
}

surface_setup make_surface_setup(const polygon_mesh& cage, const subdivision_settings& settings, const std::string& object_name) {
  surface_setup setup;
  setup.refiner = build_topology_refiner(cage, settings, object_name);
  const Far::TopologyLevel& base = setup.refiner->GetLevel(0);
  const int face_count = base.GetNumFaces(), vertex_count = base.GetNumVertices();
  setup.has_uv = setup.refiner->GetNumFVarChannels() > 0;

  surface_factory::Options factory_options;
  factory_options.SetDefaultFVarID(0);
  factory_options.SetApproxLevelSmooth(bfr_smooth_level);
  factory_options.SetApproxLevelSharp(bfr_sharp_level);
  setup.smooth_factory = std::make_unique<surface_factory>(*setup.refiner, factory_options);

  // OpenSubdiv 3.5.0's Bfr can crash, or write out of bounds, building the surface of a face with a
  // valence-2 interior vertex (fixed upstream: PR #1301 in 3.5.1, #1353 later). Such faces get a
  // bilinear surface instead, from a bilinear refiner of the same cage; the mesh stays watertight.
  // Bfr's irregular patches cost about the cube of a vertex's valence or a face's size (a fan of 500
  // triangles took 4 s, of 2000 minutes, a 2000-gon 81 s and 1 GB): past max_smooth_valence such faces
  // are bilinear too, with a warning, rather than a render that seems to hang.
  setup.bilinear_face.assign(face_count, 0);
  size_t valence_2_faces = 0, huge_faces = 0;
  std::vector<char> valence_2_face(face_count, 0);
  auto make_bilinear = [&](int f, size_t& count) { count += !setup.bilinear_face[f], setup.bilinear_face[f] = 1; };
  if (setup.refiner->GetSchemeType() != Sdc::SCHEME_BILINEAR) {
    for (int v = 0; v < vertex_count; ++v) {
      const int valence = base.GetVertexEdges(v).size();
      if (!base.IsVertexBoundary(v) && valence == 2)
        for (Far::Index f : base.GetVertexFaces(v)) make_bilinear(f, valence_2_faces), valence_2_face[f] = 1;
      if (valence > max_smooth_valence)
        for (Far::Index f : base.GetVertexFaces(v)) make_bilinear(f, huge_faces);
    }
    for (int f = 0; f < face_count; ++f)
      if (base.GetFaceVertices(f).size() > max_smooth_valence) make_bilinear(f, huge_faces);
  }
  if (valence_2_faces + huge_faces > 0) {
    subdivision_settings bilinear_settings = settings;
    bilinear_settings.scheme = subdivision_scheme::bilinear;
    setup.bilinear_refiner = build_topology_refiner(cage, bilinear_settings, object_name);
    setup.bilinear_factory = std::make_unique<surface_factory>(*setup.bilinear_refiner, factory_options);
  }
  const std::string where = cage.source + ": object '" + object_name + "': ";
  if (valence_2_faces > 0) {
    // How much the shape changes, against the object's size: a bilinear face can be far from its
    // smooth limit (a coarse cage) or indistinguishable (a dense one).
    std::ostringstream change;
    change.precision(2);
    const double distance = valence_2_fallback_distance(base, cage, settings, valence_2_face);
    vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
    for (const vec3& p : cage.positions) lo = glm::min(lo, p), hi = glm::max(hi, p);
    const double diagonal = cage.positions.empty() ? 0 : double(glm::length(hi - lo));
    if (distance >= 0 && diagonal > 0)
      change << ": the surface there lies up to " << distance << " (" << 100 * distance / diagonal
             << "% of the cage's bounding-box diagonal) from the smooth limit surface";
    log_warning(where + std::to_string(valence_2_faces) +
                " faces around valence-2 interior vertices are tessellated bilinearly (OpenSubdiv 3.5.0 bug)" + change.str());
  }
  if (huge_faces > 0)
    log_warning(where + std::to_string(huge_faces) + " faces of more than " + std::to_string(max_smooth_valence) +
                " vertices, or around a vertex of more than " + std::to_string(max_smooth_valence) +
                " edges, are tessellated bilinearly: OpenSubdiv's patches there would take minutes");

  // Smooth edges and vertices (see patch_surface): a bilinear surface has a crease at every edge, and
  // a bilinear fallback face meets its smooth neighbours at one.
  if (setup.refiner->GetSchemeType() != Sdc::SCHEME_BILINEAR) {
    auto plain_faces = [&](Far::ConstIndexArray faces) {
      for (Far::Index f : faces)
        if (setup.bilinear_face[f]) return false;
      return true;
    };
    const int edge_count = base.GetNumEdges();
    setup.smooth_edge.resize(edge_count);
    for (int e = 0; e < edge_count; ++e)
      setup.smooth_edge[e] = !base.IsEdgeBoundary(e) && !base.IsEdgeNonManifold(e) && base.GetEdgeSharpness(e) == 0 &&
                             (!setup.has_uv || base.DoesEdgeFVarTopologyMatch(e)) && plain_faces(base.GetEdgeFaces(e));
    setup.smooth_vertex.resize(vertex_count);
    for (int v = 0; v < vertex_count; ++v) {
      Far::ConstIndexArray edges = base.GetVertexEdges(v);
      bool smooth = !base.IsVertexBoundary(v) && !base.IsVertexNonManifold(v) && base.GetVertexSharpness(v) == 0 &&
                    (!setup.has_uv || base.DoesVertexFVarTopologyMatch(v)) && plain_faces(base.GetVertexFaces(v));
      for (int i = 0; smooth && i < edges.size(); ++i) smooth = setup.smooth_edge[edges[i]];
      setup.smooth_vertex[v] = smooth;
    }
  }

  setup.cage_points.resize(3 * cage.positions.size());
  for (size_t i = 0; i < cage.positions.size(); ++i)
    for (int k = 0; k < 3; ++k) setup.cage_points[3 * i + k] = cage.positions[i][k];
  setup.cage_uvs.resize(2 * cage.uvs.size());
  for (size_t i = 0; i < cage.uvs.size(); ++i) setup.cage_uvs[2 * i] = cage.uvs[i].x, setup.cage_uvs[2 * i + 1] = cage.uvs[i].y;
  return setup;
}

// The cage as patches for the dicer: its faces, edges and vertices from the refiner's base level.
patch_surface subdivision_patches(const surface_setup& setup, const polygon_mesh& cage, const std::string& object_name) {
  const Far::TopologyLevel& base = setup.refiner->GetLevel(0);
  patch_surface out;
  out.source = cage.source;
  out.object_name = object_name;
  out.vertex_count = base.GetNumVertices();
  out.edge_count = base.GetNumEdges();
  out.has_uv = setup.has_uv;
  const int face_count = base.GetNumFaces();
  out.face_offset.assign(face_count + 1, 0);
  for (int f = 0; f < face_count; ++f) {
    Far::ConstIndexArray vertices = base.GetFaceVertices(f), edges = base.GetFaceEdges(f);
    for (int i = 0; i < vertices.size(); ++i) out.corner_vertex.push_back(vertices[i]), out.corner_edge.push_back(edges[i]);
    out.face_offset[f + 1] = int(out.corner_vertex.size());
  }
  const Sdc::SchemeType scheme = setup.refiner->GetSchemeType();
  out.smooth_edge = setup.smooth_edge;
  out.smooth_vertex = setup.smooth_vertex;
  out.parameterization = [&setup, scheme](int f, int size) {
    return Bfr::Parameterization(setup.bilinear_face[f] ? Sdc::SCHEME_BILINEAR : scheme, size);
  };
  out.make_evaluator = [&setup]() -> std::unique_ptr<patch_evaluator> { return std::make_unique<subdivision_evaluator>(setup); };
  return out;
}

// Each thread's evaluator, made on first use, reused from face to face.
struct evaluators {
  const patch_surface& patches;
  tbb::enumerable_thread_specific<std::unique_ptr<patch_evaluator>> per_thread;
  patch_evaluator& local() {
    std::unique_ptr<patch_evaluator>& e = per_thread.local();
    if (!e) e = patches.make_evaluator();
    return *e;
  }
};

// What measured_surface holds (see tessellation.h): passes 1 and 2 of the dicer.
patch_measure measure_patch_surface(const patch_surface& patches, const subdivision_settings& settings,
                                    const dicing_settings& dicing, const dicing_view& view,
                                    const displacement_settings& displacement) {
  const int face_count = patches.face_count(), edge_count = patches.edge_count, vertex_count = patches.vertex_count;
  evaluators eval{patches, {}};
  patch_measure out;
  out.adaptive = settings.adaptive && view.camera;

  // Each vertex and each edge's midpoint is evaluated once, by its first face (the lowest-numbered
  // one around it), or, where that face has no surface (a hole), by its owner afterwards. An edge's
  // length is then its owner's polyline through its two vertices and its midpoint. Each face
  // evaluating the corners of its edges itself evaluated a vertex about three times.
  std::vector<int> first_face(edge_count, no_face), first_vertex_face(vertex_count, no_face);
  for (int f = 0; f < face_count; ++f)
    for (int c = patches.face_offset[f]; c < patches.face_offset[f + 1]; ++c) {
      if (first_face[patches.corner_edge[c]] == no_face) first_face[patches.corner_edge[c]] = f;
      if (first_vertex_face[patches.corner_vertex[c]] == no_face) first_vertex_face[patches.corner_vertex[c]] = f;
    }
  std::vector<vec3> vertex_world(out.adaptive ? vertex_count : 0), middle_world(out.adaptive ? edge_count : 0);
  // Face f's vertices for which evaluates_vertex(v) holds, and the midpoints of its edges for which
  // evaluates_edge(e) does, on screen (world space).
  auto evaluate_points = [&](patch_evaluator& e, int f, const auto& evaluates_vertex, const auto& evaluates_edge) {
    Bfr::Parameterization param = e.parameterization();
    const int first = patches.face_offset[f], n = param.GetFaceSize();
    // Displaced when the material displaces: the dicing sees the displaced size.
    auto world_at = [&](const float uv[2]) {
      vec3 p = displacement.displace ? evaluate_limit(e, uv, displacement, vec2(0.25f)).p : e.position(uv);
      return vec3(view.world_from_object * vec4(p, 1));
    };
    for (int i = 0; i < n; ++i) {
      float uv[2];
      if (const int v = patches.corner_vertex[first + i]; evaluates_vertex(v)) {
        param.GetVertexCoord(i, uv);
        vertex_world[v] = world_at(uv);
      }
      if (const int edge = patches.corner_edge[first + i]; evaluates_edge(edge)) {
        param.GetEdgeCoord(i, 0.5f, uv);
        middle_world[edge] = world_at(uv);
      }
    }
  };

  // Pass 1: which faces have a surface, and (adaptive) the points each face is first around.
  out.has_surface.assign(face_count, 0);
  tbb::parallel_for(0, face_count, [&](int f) {
    patch_evaluator& e = eval.local();
    if (!e.begin_face(f, bool(displacement.displace))) return;
    out.has_surface[f] = 1;
    if (out.adaptive)
      evaluate_points(e, f, [&](int v) { return first_vertex_face[v] == f; }, [&](int edge) { return first_face[edge] == f; });
  });

  // Pass 2: one owner per edge and per vertex, the lowest-numbered face with a surface; an edge's
  // length is its owner's measurement, so both faces of an edge will use the same integer rate.
  out.edge_owner.assign(edge_count, no_face);
  out.vertex_owner.assign(vertex_count, no_face);
  std::vector<int> late_faces;  // owners of points whose first face has no surface
  for (int f = 0; f < face_count; ++f) {
    if (!out.has_surface[f]) continue;
    bool late = false;
    for (int c = patches.face_offset[f]; c < patches.face_offset[f + 1]; ++c) {
      int e = patches.corner_edge[c], v = patches.corner_vertex[c];
      if (out.vertex_owner[v] == no_face) out.vertex_owner[v] = f, late = late || first_vertex_face[v] != f;
      if (out.edge_owner[e] == no_face) out.edge_owner[e] = f, late = late || first_face[e] != f;
    }
    if (late) late_faces.push_back(f);
  }
  if (out.adaptive)
    tbb::parallel_for(size_t(0), late_faces.size(), [&](size_t i) {
      const int f = late_faces[i];
      patch_evaluator& e = eval.local();
      e.begin_face(f, bool(displacement.displace));
      evaluate_points(
          e, f, [&](int v) { return out.vertex_owner[v] == f && first_vertex_face[v] != f; },
          [&](int edge) { return out.edge_owner[edge] == f && first_face[edge] != f; });
    });
  out.edge_px.assign(edge_count, 0);
  std::vector<char> edge_on_screen(edge_count, 1);
  if (out.adaptive)
    for (int f = 0; f < face_count; ++f) {
      const int first = patches.face_offset[f], n = patches.face_offset[f + 1] - first;
      for (int i = 0; i < n; ++i) {
        const int edge = patches.corner_edge[first + i];
        if (out.edge_owner[edge] != f) continue;
        vec3 world[3] = {vertex_world[patches.corner_vertex[first + i]], middle_world[edge],
                         vertex_world[patches.corner_vertex[first + (i + 1) % n]]};
        bool on_screen = true;
        out.edge_px[edge] = projected_length_px(*view.camera, world, 3, dicing.offscreen_scale, &on_screen);
        edge_on_screen[edge] = on_screen;
      }
    }

  // The interiors of faces with an edge off screen: lines across the face (quads: seven each way),
  // each measured at its densest on screen (densest_length_px), the longest line along u and along v
  // (lines close together, so that some cross the frame's edge where the face comes nearest). Undisplaced: the interior's size, not its detail, is what the edges missed.
  if (out.adaptive) {
    std::vector<char> measures_inside(face_count, 0);
    bool any = false;
    for (int f = 0; f < face_count; ++f) {
      if (!out.has_surface[f]) continue;
      for (int c = patches.face_offset[f]; c < patches.face_offset[f + 1]; ++c)
        if (!edge_on_screen[patches.corner_edge[c]]) measures_inside[f] = 1, any = true;
    }
    if (any) {
      out.inner_px.assign(face_count, vec2(0));
      tbb::parallel_for(0, face_count, [&](int f) {
        if (!measures_inside[f]) return;
        patch_evaluator& e = eval.local();
        e.begin_face(f, false);
        const Bfr::Parameterization param = e.parameterization();
        const int n = param.GetFaceSize();
        auto world_at = [&](vec2 uv) {
          const float coord[2] = {uv.x, uv.y};
          return vec3(view.world_from_object * vec4(e.position(coord), 1));
        };
        // A line of the face's (u, v) in eight segments: its length were it all as dense on screen
        // as its densest segment. A face no line of which is in view dices as its edges say.
        bool in_view = false;
        const auto same = [](vec2 uv) { return uv; };
        auto line_px = [&](vec2 from, vec2 to, const auto& to_uv) {  // to_uv: the line's coordinates to the face's
          constexpr int segments = 8;
          float densest = 0;
          vec3 previous = world_at(to_uv(from));
          for (int k = 1; k <= segments; ++k) {
            const vec3 next = world_at(to_uv(from + (to - from) * (float(k) / segments)));
            densest = std::max(densest, densest_length_px(*view.camera, previous, next, dicing.offscreen_scale, in_view));
            previous = next;
          }
          return densest * segments;
        };
        vec2 inner(0);
        if (param.GetType() == Bfr::Parameterization::QUAD) {
          for (int line = 1; line < 8; ++line) {
            const float t = line / 8.0f;
            inner.x = std::max(inner.x, line_px({0, t}, {1, t}, same));
            inner.y = std::max(inner.y, line_px({t, 0}, {t, 1}, same));
          }
        } else if (param.GetType() == Bfr::Parameterization::TRI) {
          // From each corner across the centre to the middle of the far side, one inner rate.
          float centre[2], corner[2], middle[2];
          param.GetCenterCoord(centre);
          for (int i = 0; i < n; ++i) {
            param.GetVertexCoord(i, corner);
            param.GetEdgeCoord((i + n / 2) % n, 0.5f, middle);
            const float across = line_px({corner[0], corner[1]}, {centre[0], centre[1]}, same) +
                                 line_px({centre[0], centre[1]}, {middle[0], middle[1]}, same);
            inner.x = inner.y = std::max(inner.x, across);
          }
        } else {
          // Quad sub-faces (n-gons, and Catmull-Clark's triangles), each half the face across and
          // diced at half the face's inner rate: lines across each, twice over, give that rate.
          for (int k = 0; k < n; ++k) {
            const auto in_sub_face = [&](vec2 st) {
              const float normalized[2] = {st.x, st.y};
              float uv[2];
              param.ConvertNormalizedSubFaceToCoord(k, normalized, uv);
              return vec2(uv[0], uv[1]);
            };
            for (float t : {0.125f, 0.375f, 0.625f, 0.875f})
              inner.x = std::max({inner.x, 2 * line_px({0, t}, {1, t}, in_sub_face), 2 * line_px({t, 0}, {t, 1}, in_sub_face)});
          }
          inner.y = inner.x;
        }
        if (in_view) out.inner_px[size_t(f)] = inner;
      });
    }
  }
  return out;
}

int max_rate_of(const subdivision_settings& settings, const dicing_settings& dicing) {
  return 1 << (dicing.max_level_override >= 0 ? dicing.max_level_override : settings.max_level);
}

int rate_for_px(float px, int max_rate, const dicing_settings& dicing) {
  const float rate = std::ceil(px / dicing.dicing_rate);
  return std::isfinite(rate) ? int(std::clamp(rate, 1.0f, float(max_rate))) : 1;
}

// One rate per shared edge: uniform 2^level, or (adaptive) its length over the dicing rate; within
// 2^max_level. Edges of no face with a surface get 1.
std::vector<int> patch_edge_rates(const patch_measure& measure, const subdivision_settings& settings, const dicing_settings& dicing) {
  const int max_level = dicing.max_level_override >= 0 ? dicing.max_level_override : settings.max_level;
  const int max_rate = max_rate_of(settings, dicing);
  const int uniform_rate = 1 << std::min(settings.level, max_level);
  std::vector<int> rates(measure.edge_owner.size(), 1);
  for (size_t e = 0; e < rates.size(); ++e) {
    if (measure.edge_owner[e] == no_face) continue;
    if (!measure.adaptive) {
      rates[e] = uniform_rate;
      continue;
    }
    rates[e] = rate_for_px(measure.edge_px[e], max_rate, dicing);
  }
  return rates;
}

// Face f's rates for Bfr::Tessellation into `rates`: its edges' and, where its interior was measured
// (patch_measure::inner_px), its inner rates, never below what its edges would give (quads: along u
// and v; other faces: one).
void face_rates(const patch_surface& patches, const patch_measure& measure, const std::vector<int>& edge_rate,
                int max_rate, const dicing_settings& dicing, int f, Bfr::Parameterization::Type type, std::vector<int>& rates) {
  const int first = patches.face_offset[f], n = patches.face_offset[f + 1] - first;
  rates.resize(size_t(n));
  for (int i = 0; i < n; ++i) rates[size_t(i)] = edge_rate[size_t(patches.corner_edge[size_t(first + i)])];
  if (measure.inner_px.empty() || measure.inner_px[size_t(f)] == vec2(0)) return;
  const vec2 px = measure.inner_px[size_t(f)];
  if (type == Bfr::Parameterization::QUAD) {
    const int along_u = std::max({rate_for_px(px.x, max_rate, dicing), rates[0], rates[2]});
    const int along_v = std::max({rate_for_px(px.y, max_rate, dicing), rates[1], rates[3]});
    rates.push_back(along_u), rates.push_back(along_v);
  } else {  // triangles and quad sub-faces: one inner rate
    rates.push_back(std::max(rate_for_px(px.x, max_rate, dicing), *std::max_element(rates.begin(), rates.end())));
  }
}

// The min, median and max of the rates of the edges diced (of a face with a surface).
void record_edge_rates(const patch_measure& measure, const std::vector<int>& edge_rate, tessellation_stats& stats) {
  std::vector<int> used;
  for (size_t e = 0; e < edge_rate.size(); ++e)
    if (measure.edge_owner[e] != no_face) used.push_back(edge_rate[e]);
  std::sort(used.begin(), used.end());
  stats.min_rate = used.empty() ? 0 : used.front();
  stats.max_rate = used.empty() ? 0 : used.back();
  stats.median_rate = used.empty() ? 0 : used[used.size() / 2];
}

}  // namespace

void record_edge_rates(const measured_surface& m, const dicing_settings& dicing, tessellation_stats& stats) {
  record_edge_rates(m.measure, patch_edge_rates(m.measure, m.settings, dicing), stats);
}

namespace {

// Faces with this many tessellated vertices or more are evaluated by all threads together.
constexpr int parallel_face_coords = 8192;

// Per-thread buffers of the dicer, reused from face to face: no allocation per evaluated vertex.
struct dice_scratch {
  std::vector<float> coords;
  std::vector<int> facets, boundary_ids, rates;
  std::vector<char> roles;  // what this face does for each of its boundary points (point_role)
};

// A face's part in one of its boundary points: evaluates it as the owner (and, where the point is
// smooth and shared, as every face's), evaluates its own copy (not the owner: only its normal, UV and
// tangent are kept), or copies the owner's vertex after all faces are evaluated.
enum point_role : char { evaluate_own_copy, evaluate_owner, evaluate_for_all, copy_owner };

}  // namespace

measured_surface measure_patches(patch_surface patches, const subdivision_settings& settings, const dicing_settings& dicing,
                                 const dicing_view& view, const displacement_settings& displacement) {
  auto start = std::chrono::steady_clock::now();
  measured_surface m;
  m.patches = std::move(patches);
  m.settings = settings;
  m.displacement = displacement;
  m.measure = measure_patch_surface(m.patches, settings, dicing, view, displacement);
  m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return m;
}

uint64_t count_triangles(const measured_surface& m, const dicing_settings& dicing) {
  const std::vector<int> edge_rate = patch_edge_rates(m.measure, m.settings, dicing);
  Bfr::Tessellation::Options options;
  options.SetFacetSize(3);
  const int max_rate = max_rate_of(m.settings, dicing);
  uint64_t triangles = 0;
  std::vector<int> rates;
  for (int f = 0; f < m.patches.face_count(); ++f) {
    if (!m.measure.has_surface[f]) continue;
    Bfr::Parameterization param = m.patches.parameterization(f, m.patches.face_offset[f + 1] - m.patches.face_offset[f]);
    face_rates(m.patches, m.measure, edge_rate, max_rate, dicing, f, param.GetType(), rates);
    triangles += uint64_t(Bfr::Tessellation(param, int(rates.size()), rates.data(), options).GetNumFacets());
  }
  return triangles;
}

std::vector<int> corner_rates(const measured_surface& m, const dicing_settings& dicing, std::vector<float>* corner_px) {
  const std::vector<int> edge_rate = patch_edge_rates(m.measure, m.settings, dicing);
  const std::vector<int>& corner_edge = m.patches.corner_edge;
  std::vector<int> rates(corner_edge.size(), 1);
  if (corner_px) corner_px->assign(rates.size(), 0);
  for (size_t c = 0; c < rates.size(); ++c) {
    rates[c] = edge_rate[corner_edge[c]];
    if (corner_px) (*corner_px)[c] = m.measure.edge_px[corner_edge[c]];
  }
  return rates;
}

glm::vec2 micro_quad_size(const int* rates, int count, bool embree_grid) {
  if (count == 4 && embree_grid)
    return 1.0f / glm::max(vec2(std::max(rates[0], rates[2]), std::max(rates[1], rates[3])), vec2(1));
  if (count == 4) return 1.0f / glm::max(vec2((rates[0] + rates[2]) / 2, (rates[1] + rates[3]) / 2), vec2(1));
  float mean_rate = 0;
  for (int k = 0; k < count; ++k) mean_rate += float(rates[k]) / count;
  return vec2(1 / std::max(mean_rate, 1.0f));
}

triangle_mesh dice(const measured_surface& m, const dicing_settings& dicing, tessellation_stats* stats) {
  auto start = std::chrono::steady_clock::now();
  const patch_surface& patches = m.patches;
  const displacement_settings& displacement = m.displacement;
  const int face_count = patches.face_count(), edge_count = patches.edge_count, vertex_count = patches.vertex_count;
  const bool has_uv = patches.has_uv;

  evaluators eval{patches, {}};
  const std::vector<char>& has_surface = m.measure.has_surface;
  const std::vector<int>& edge_owner = m.measure.edge_owner;
  const std::vector<int>& vertex_owner = m.measure.vertex_owner;
  const std::vector<int> edge_rate = patch_edge_rates(m.measure, m.settings, dicing);
  const int max_rate = max_rate_of(m.settings, dicing);
  tbb::enumerable_thread_specific<dice_scratch> scratch;

  // Pass 3: sizes of every face's tessellation, then prefix sums give each face and edge its ranges.
  Bfr::Tessellation::Options tess_options;
  tess_options.SetFacetSize(3);
  std::vector<int> face_coords(face_count, 0), face_interior(face_count, 0), face_facets(face_count, 0);
  tbb::parallel_for(0, face_count, [&](int f) {
    if (!has_surface[f]) return;
    dice_scratch& s = scratch.local();
    const int n = patches.face_offset[f + 1] - patches.face_offset[f];
    // The same parameterization pass 4 will use: bilinear fallback faces have their own.
    const Bfr::Parameterization param = patches.parameterization(f, n);
    face_rates(patches, m.measure, edge_rate, max_rate, dicing, f, param.GetType(), s.rates);
    Bfr::Tessellation pattern(param, int(s.rates.size()), s.rates.data(), tess_options);
    face_coords[f] = pattern.GetNumCoords();
    face_interior[f] = pattern.GetNumInteriorCoords();
    face_facets[f] = pattern.GetNumFacets();
  });
  std::vector<uint32_t> edge_point_base(edge_count), interior_point_base(face_count), vertex_base(face_count),
      triangle_base(face_count);
  // Sums in 64 bits: a tessellation past 32-bit indices is an error, not a wrap-around.
  uint64_t total_points = uint64_t(vertex_count), total_vertices = 0, total_triangles = 0;
  for (int e = 0; e < edge_count; ++e) edge_point_base[e] = uint32_t(total_points), total_points += uint64_t(edge_rate[e] - 1);
  const uint64_t boundary_points = total_points;  // cage vertices and edge points; the faces' interiors follow
  for (int f = 0; f < face_count; ++f) {
    interior_point_base[f] = uint32_t(total_points), total_points += uint64_t(face_interior[f]);
    vertex_base[f] = uint32_t(total_vertices), total_vertices += uint64_t(face_coords[f]);
    triangle_base[f] = uint32_t(total_triangles), total_triangles += uint64_t(face_facets[f]);
    if (total_points > UINT32_MAX || total_vertices > UINT32_MAX || total_triangles > UINT32_MAX)
      throw scene_error(patches.source, "object '" + patches.object_name + "'",
                        "the tessellation would exceed 4 billion vertices or triangles; lower the level, max_level or "
                        "raise dicing_rate");
  }
  const uint32_t points = uint32_t(total_points), vertices = uint32_t(total_vertices), triangles = uint32_t(total_triangles);

  triangle_mesh mesh;
  std::vector<vec3> limit_points;
  // Resizing zero-fills (and page-faults) each array on the calling thread: one array per task, so
  // the threads share that work instead of it running alone before pass 4.
  const bool patch_data = dicing.patch_data, tangents = has_uv && dicing.tangents;
  const bool share = !patch_data && !patches.smooth_edge.empty();
  // The vertex that evaluated each smooth shared point for all its faces (share only).
  constexpr uint32_t no_vertex = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> point_vertex(share ? boundary_points : 0, no_vertex);
  std::vector<int> face_copies(face_count, 0);
  tbb::parallel_invoke(
      [&] { limit_points.resize(points); },
      [&] {
        mesh.positions.reserve(size_t(vertices) + 1);  // room for Embree's over-read: it shares the array
        mesh.positions.resize(vertices);
      },
      [&] { mesh.normals.resize(vertices); }, [&] { mesh.point_ids.resize(vertices); },
      [&] { if (patch_data) mesh.dpdu.resize(vertices); }, [&] { if (patch_data) mesh.dpdv.resize(vertices); },
      [&] { if (patch_data) mesh.patch_coords.resize(vertices); }, [&] { if (has_uv) mesh.uvs.resize(vertices); },
      [&] { if (tangents) mesh.tangents.resize(vertices); },
      [&] {
        if (displacement.displace) mesh.displacement.resize(vertices);
        mesh.triangle_faces.resize(triangles);
      },
      [&] { mesh.triangles.resize(triangles); });

  // Pass 4: evaluate. Each face writes its own vertices and triangles, and the shared points it owns:
  // every output value has exactly one writer, whatever the thread count.
  tbb::parallel_for(0, face_count, [&](int f) {
    if (!has_surface[f]) return;
    dice_scratch& s = scratch.local();
    patch_evaluator& e = eval.local();
    e.begin_face(f, true);
    const int first = patches.face_offset[f], n = patches.face_offset[f + 1] - first;
    const int* face_vertices = &patches.corner_vertex[first];
    const int* edges = &patches.corner_edge[first];
    face_rates(patches, m.measure, edge_rate, max_rate, dicing, f, e.parameterization().GetType(), s.rates);
    Bfr::Tessellation pattern(e.parameterization(), int(s.rates.size()), s.rates.data(), tess_options);
    int coord_count = pattern.GetNumCoords();
    s.coords.resize(2 * size_t(coord_count));
    pattern.GetCoords(s.coords.data());

    // The shared point behind each boundary coord: vertex 0, edge 0's points, vertex 1, ... An edge's
    // interior points are stored from its lower-numbered vertex to its higher one; a face that walks
    // the edge the other way reads them backwards.
    s.boundary_ids.resize(pattern.GetNumBoundaryCoords());
    std::vector<char>& roles = s.roles;
    roles.assign(s.boundary_ids.size(), evaluate_own_copy);
    auto role = [](bool owner, bool smooth) {
      if (!smooth) return owner ? evaluate_owner : evaluate_own_copy;
      return owner ? evaluate_for_all : copy_owner;
    };
    int b = 0;
    for (int i = 0; i < n; ++i) {
      roles[b] = role(vertex_owner[face_vertices[i]] == f, share && patches.smooth_vertex[face_vertices[i]]);
      s.boundary_ids[b++] = uint32_t(face_vertices[i]);
      int interior = edge_rate[edges[i]] - 1;
      bool forward = face_vertices[i] < face_vertices[(i + 1) % n];
      for (int j = 0; j < interior; ++j) {
        roles[b] = role(edge_owner[edges[i]] == f, share && patches.smooth_edge[edges[i]]);
        s.boundary_ids[b++] = int(edge_point_base[edges[i]] + uint32_t(forward ? j : interior - 1 - j));
      }
    }
    face_copies[f] = int(std::count(roles.begin(), roles.end(), copy_owner));

    // The micro-quads' size: from the inner rates where the interior was measured.
    const vec2 micro_step = int(s.rates.size()) == n + 2 ? 1.0f / vec2(s.rates[size_t(n)], s.rates[size_t(n) + 1])
                            : int(s.rates.size()) == n + 1 ? vec2(1.0f / float(s.rates[size_t(n)]))
                                                           : micro_quad_size(s.rates.data(), n);
    auto evaluate = [&](patch_evaluator& ev, const float* coords, const int* boundary_ids, const char* roles,
                        int boundary_count, int k0, int k1) {
      for (int k = k0; k < k1; ++k) {
        const uint32_t vertex = vertex_base[f] + uint32_t(k);
        const bool boundary = k < boundary_count;
        const uint32_t point = boundary ? uint32_t(boundary_ids[k]) : interior_point_base[f] + uint32_t(k - boundary_count);
        const point_role role = boundary ? point_role(roles[k]) : evaluate_owner;
        mesh.point_ids[vertex] = point;
        if (role == copy_owner) continue;
        if (role == evaluate_for_all) point_vertex[point] = vertex;
        const float* uv = &coords[2 * size_t(k)];
        limit_sample sample = evaluate_limit(ev, uv, displacement, micro_step);
        if (role != evaluate_own_copy) limit_points[point] = sample.p;
        mesh.normals[vertex] = sample.n;
        if (patch_data) mesh.dpdu[vertex] = sample.dpdu, mesh.dpdv[vertex] = sample.dpdv, mesh.patch_coords[vertex] = {uv[0], uv[1]};
        if (has_uv) mesh.uvs[vertex] = sample.uv;
        if (tangents) mesh.tangents[vertex] = limit_tangent(sample);
        if (displacement.displace) mesh.displacement[vertex] = sample.displacement;
      }
    };
    const int boundary_count = int(s.boundary_ids.size());
    if (coord_count < parallel_face_coords) {
      evaluate(e, s.coords.data(), s.boundary_ids.data(), roles.data(), boundary_count, 0, coord_count);
    } else {
      // A big face (one displaced quad diced to a million triangles) is shared out among the threads
      // too, or a cage of few faces would tessellate on one core. A thread waiting here may start
      // another face with its scratch and evaluator: this face keeps its own copies of the arrays,
      // and each chunk sets up its thread's evaluator for this face.
      const std::vector<float> coords = s.coords;
      const std::vector<int> ids = s.boundary_ids;
      const std::vector<char> own_roles = roles;
      tbb::parallel_for(tbb::blocked_range<int>(0, coord_count, parallel_face_coords / 4), [&](const tbb::blocked_range<int>& r) {
        patch_evaluator& ev = eval.local();
        ev.begin_face(f, true);
        evaluate(ev, coords.data(), ids.data(), own_roles.data(), boundary_count, r.begin(), r.end());
      });
    }

    s.facets.resize(3 * size_t(pattern.GetNumFacets()));
    pattern.GetFacets(s.facets.data());
    pattern.TransformFacetCoordIndices(s.facets.data(), int(vertex_base[f]));
    for (int t = 0; t < pattern.GetNumFacets(); ++t) {
      mesh.triangles[triangle_base[f] + t] = {uint32_t(s.facets[3 * t]), uint32_t(s.facets[3 * t + 1]),
                                              uint32_t(s.facets[3 * t + 2])};
      mesh.triangle_faces[triangle_base[f] + t] = f;
    }
  });

  // Pass 5: every vertex takes its shared point's position, so faces meet bit for bit, and a copy of a
  // smooth shared point takes the rest of its owner's vertex.
  tbb::parallel_for(uint32_t(0), vertices, [&](uint32_t v) {
    const uint32_t point = mesh.point_ids[v];
    mesh.positions[v] = limit_points[point];
    const uint32_t source = point < point_vertex.size() ? point_vertex[point] : no_vertex;
    if (source == no_vertex || source == v) return;
    mesh.normals[v] = mesh.normals[source];
    if (has_uv) mesh.uvs[v] = mesh.uvs[source];
    if (tangents) mesh.tangents[v] = mesh.tangents[source];
    if (displacement.displace) mesh.displacement[v] = mesh.displacement[source];
  });

  // `smooth` displaced normals: recomputed from the displaced triangles, area-weighted per shared
  // point (as Cycles does), instead of the analytic ones.
  if (displacement.displace && displacement.normals == displaced_normals::smooth) {
    std::vector<vec3> sums(points, vec3(0));
    for (const glm::uvec3& t : mesh.triangles) {
      vec3 n = glm::cross(mesh.positions[t[1]] - mesh.positions[t[0]], mesh.positions[t[2]] - mesh.positions[t[0]]);
      for (int k = 0; k < 3; ++k) sums[mesh.point_ids[t[k]]] += n;
    }
    tbb::parallel_for(uint32_t(0), vertices, [&](uint32_t v) {
      vec3 n = sums[mesh.point_ids[v]];
      if (glm::length(n) > 0) mesh.normals[v] = glm::normalize(n);
    });
  }

  if (stats) {
    stats->faces = size_t(face_count);
    stats->faces_without_surface = size_t(std::count(has_surface.begin(), has_surface.end(), 0));
    stats->vertices = vertices;
    stats->evaluated = vertices - size_t(std::accumulate(face_copies.begin(), face_copies.end(), uint64_t(0)));
    stats->points = points;
    stats->triangles = triangles;
    record_edge_rates(m.measure, edge_rate, *stats);
    // The measurement is part of the tessellation's cost, wherever it was made.
    stats->seconds = m.seconds + std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return mesh;
}

triangle_mesh dice_patches(const patch_surface& patches, const subdivision_settings& settings, const dicing_settings& dicing,
                           const dicing_view& view, tessellation_stats* stats, const displacement_settings& displacement) {
  return dice(measure_patches(patches, settings, dicing, view, displacement), dicing, stats);
}

measured_surface measure_subdivision(const polygon_mesh& cage, const subdivision_settings& settings, const dicing_settings& dicing,
                                     const dicing_view& view, const std::string& object_name,
                                     const displacement_settings& displacement) {
  auto start = std::chrono::steady_clock::now();
  auto setup = std::make_shared<const surface_setup>(make_surface_setup(cage, settings, object_name));
  measured_surface m = measure_patches(subdivision_patches(*setup, cage, object_name), settings, dicing, view, displacement);
  m.owner = setup;  // the patches' evaluators read the refiner and factories it holds
  m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return m;
}

std::vector<int> subdivision_edge_rates(const polygon_mesh& cage, const subdivision_settings& settings,
                                        const dicing_settings& dicing, const dicing_view& view,
                                        const std::string& object_name, const displacement_settings& displacement,
                                        std::vector<float>* corner_px) {
  return corner_rates(measure_subdivision(cage, settings, dicing, view, object_name, displacement), dicing, corner_px);
}

triangle_mesh tessellate_subdivision(const polygon_mesh& cage, const subdivision_settings& settings,
                                     const dicing_settings& dicing, const dicing_view& view,
                                     const std::string& object_name, tessellation_stats* stats,
                                     const displacement_settings& displacement) {
  return dice(measure_subdivision(cage, settings, dicing, view, object_name, displacement), dicing, stats);
}

triangle_mesh subdivide_lecture(const polygon_mesh& cage, const subdivision_settings& settings,
                                const std::string& object_name) {
  const std::string where = "object '" + object_name + "'";
  std::vector<glm::ivec4> quads;
  try {
    quads = quads_from_polygons(cage.face_sizes, cage.face_vertices);
  } catch (const std::invalid_argument& e) {
    throw scene_error(cage.source, where, std::string("the lecture's method takes triangles and quads only: ") + e.what());
  }
  if (!settings.creases.empty() || !settings.corners.empty() || !settings.holes.empty())
    log_warning(where + ": the lecture's method ignores creases, corners and holes");
  auto [refined_quads, points] = subdivide_catmullclark(quads, cage.positions, settings.level, false);

  // The UVs have their own face-varying topology; refine it the same way, boundaries locked.
  std::vector<glm::ivec4> refined_uv_quads;
  std::vector<vec3> refined_uvs;
  if (!cage.face_uvs.empty()) {
    std::vector<vec3> uvs3;
    for (const vec2& t : cage.uvs) uvs3.push_back({t.x, t.y, 0});
    std::tie(refined_uv_quads, refined_uvs) =
        subdivide_catmullclark(quads_from_polygons(cage.face_sizes, cage.face_uvs), uvs3, settings.level, true);
  }

  polygon_mesh refined;
  refined.source = cage.source;
  refined.positions = points;
  for (size_t q = 0; q < refined_quads.size(); ++q) {
    refined.face_sizes.push_back(4);
    for (int k = 0; k < 4; ++k) refined.face_vertices.push_back(refined_quads[q][k]);
    if (!refined_uv_quads.empty())
      for (int k = 0; k < 4; ++k) refined.face_uvs.push_back(refined_uv_quads[q][k]);
  }
  for (const vec3& t : refined_uvs) refined.uvs.push_back({t.x, t.y});

  // Smooth shading: area-weighted vertex normals of the refined control mesh.
  std::vector<vec3> normals(points.size(), vec3(0));
  for (const glm::ivec4& q : refined_quads) {
    vec3 n = glm::cross(points[q[2]] - points[q[0]], points[q[3]] - points[q[1]]);
    for (int k = 0; k < 4; ++k) normals[q[k]] += n;
  }
  for (vec3& n : normals) n = glm::length(n) > 0 ? glm::normalize(n) : vec3(0, 0, 1);
  refined.normals = normals;
  refined.face_normals = refined.face_vertices;
  return triangulate_polygons(refined, {});
}

}  // namespace relief
