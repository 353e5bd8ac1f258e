#include "subdivision.h"

#include "log.h"
#include "scene_error.h"

#include <opensubdiv/far/error.h>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/topologyDescriptor.h>

#include <algorithm>
#include <map>
#include <mutex>

namespace relief {

using namespace OpenSubdiv;

Sdc::SchemeType sdc_scheme(subdivision_scheme scheme) {
  switch (scheme) {
    case subdivision_scheme::loop: return Sdc::SCHEME_LOOP;
    case subdivision_scheme::bilinear: return Sdc::SCHEME_BILINEAR;
    default: return Sdc::SCHEME_CATMARK;
  }
}

Sdc::Options make_sdc_options(const subdivision_settings& s) {
  Sdc::Options options;
  switch (s.boundary) {
    case boundary_interpolation::none: options.SetVtxBoundaryInterpolation(Sdc::Options::VTX_BOUNDARY_NONE); break;
    case boundary_interpolation::edge_only: options.SetVtxBoundaryInterpolation(Sdc::Options::VTX_BOUNDARY_EDGE_ONLY); break;
    case boundary_interpolation::edge_and_corner:
      options.SetVtxBoundaryInterpolation(Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER);
      break;
  }
  switch (s.uv_interp) {
    case uv_interpolation::none: options.SetFVarLinearInterpolation(Sdc::Options::FVAR_LINEAR_NONE); break;
    case uv_interpolation::corners_only: options.SetFVarLinearInterpolation(Sdc::Options::FVAR_LINEAR_CORNERS_ONLY); break;
    case uv_interpolation::corners_plus1: options.SetFVarLinearInterpolation(Sdc::Options::FVAR_LINEAR_CORNERS_PLUS1); break;
    case uv_interpolation::corners_plus2: options.SetFVarLinearInterpolation(Sdc::Options::FVAR_LINEAR_CORNERS_PLUS2); break;
    case uv_interpolation::boundaries: options.SetFVarLinearInterpolation(Sdc::Options::FVAR_LINEAR_BOUNDARIES); break;
    case uv_interpolation::all: options.SetFVarLinearInterpolation(Sdc::Options::FVAR_LINEAR_ALL); break;
  }
  options.SetCreasingMethod(s.creasing == crease_method::chaikin ? Sdc::Options::CREASE_CHAIKIN
                                                                 : Sdc::Options::CREASE_UNIFORM);
  options.SetTriangleSubdivision(s.triangles == triangle_subdivision::smooth ? Sdc::Options::TRI_SUB_SMOOTH
                                                                             : Sdc::Options::TRI_SUB_CATMARK);
  return options;
}

// OpenSubdiv reports topology problems through a global callback: collect them per build.
static std::mutex far_error_mutex;
static std::vector<std::string>* far_messages = nullptr;
static void collect_far_error(Far::ErrorType, const char* message) {
  if (far_messages) far_messages->push_back(message);
}
static void collect_far_warning(const char* message) {
  if (far_messages) far_messages->push_back(std::string("warning: ") + message);
}

// For each face, the first earlier face with the same vertices in the same cyclic order ([1,2,3,0]
// repeats [0,1,2,3]), or -1. Such a pair shares every edge running the same way, which OpenSubdiv
// tags as faces wound against each other, though neither is reversed.
static std::vector<int> repeated_faces(const polygon_mesh& cage) {
  std::vector<int> repeats(cage.face_sizes.size(), -1);
  std::map<std::vector<int>, int> first_face;  // a face's vertices rotated to start at the smallest
  size_t start = 0;
  for (size_t f = 0; f < cage.face_sizes.size(); start += size_t(cage.face_sizes[f]), ++f) {
    std::vector<int> key(cage.face_vertices.begin() + long(start), cage.face_vertices.begin() + long(start) + cage.face_sizes[f]);
    std::rotate(key.begin(), std::min_element(key.begin(), key.end()), key.end());
    auto [found, inserted] = first_face.emplace(std::move(key), int(f));
    if (!inserted) repeats[f] = found->second;
  }
  return repeats;
}

std::unique_ptr<Far::TopologyRefiner> build_topology_refiner(const polygon_mesh& cage,
                                                             const subdivision_settings& settings,
                                                             const std::string& object_name) {
  const std::string where = "object '" + object_name + "'";
  if (settings.scheme == subdivision_scheme::loop)
    for (size_t f = 0; f < cage.face_sizes.size(); ++f)
      if (cage.face_sizes[f] != 3)
        throw scene_error(cage.source, where, "Loop subdivision needs a triangle cage; face " + std::to_string(f) +
                                                  " has " + std::to_string(cage.face_sizes[f]) + " vertices");

  using Descriptor = Far::TopologyDescriptor;
  Descriptor desc;
  desc.numVertices = int(cage.positions.size());
  desc.numFaces = int(cage.face_sizes.size());
  desc.numVertsPerFace = cage.face_sizes.data();
  desc.vertIndicesPerFace = cage.face_vertices.data();

  std::vector<int> crease_pairs;
  std::vector<float> crease_weights;
  for (const crease_data& c : settings.creases) {
    crease_pairs.push_back(c.v0);
    crease_pairs.push_back(c.v1);
    crease_weights.push_back(c.sharpness);
  }
  desc.numCreases = int(crease_weights.size());
  desc.creaseVertexIndexPairs = crease_pairs.data();
  desc.creaseWeights = crease_weights.data();
  std::vector<int> corner_vertices;
  std::vector<float> corner_weights;
  for (const corner_data& c : settings.corners) {
    corner_vertices.push_back(c.vertex);
    corner_weights.push_back(c.sharpness);
  }
  desc.numCorners = int(corner_vertices.size());
  desc.cornerVertexIndices = corner_vertices.data();
  desc.cornerWeights = corner_weights.data();
  desc.numHoles = int(settings.holes.size());
  desc.holeIndices = settings.holes.data();

  Descriptor::FVarChannel uv_channel;
  if (!cage.face_uvs.empty()) {
    uv_channel.numValues = int(cage.uvs.size());
    uv_channel.valueIndices = cage.face_uvs.data();
    desc.numFVarChannels = 1;
    desc.fvarChannels = &uv_channel;
  }

  Far::TopologyRefinerFactory<Descriptor>::Options options(sdc_scheme(settings.scheme), make_sdc_options(settings));
  std::vector<std::string> messages;
  Far::TopologyRefiner* refiner = nullptr;
  {
    std::lock_guard<std::mutex> lock(far_error_mutex);
    far_messages = &messages;
    Far::SetErrorCallback(collect_far_error);
    Far::SetWarningCallback(collect_far_warning);
    refiner = Far::TopologyRefinerFactory<Descriptor>::Create(desc, options);
    Far::SetErrorCallback(nullptr);
    Far::SetWarningCallback(nullptr);
    far_messages = nullptr;
  }
  std::string joined;
  for (const auto& m : messages) joined += (joined.empty() ? "" : "; ") + m;
  if (!refiner)
    throw scene_error(cage.source, where, "OpenSubdiv rejects this cage" + (joined.empty() ? std::string() : ": " + joined));
  for (const auto& m : messages) log_warning(cage.source + ": " + where + ": OpenSubdiv: " + m);
  // OpenSubdiv tags as non-manifold an edge of 3 or more faces, an edge its two faces run the same
  // way (one face wound against its neighbours), and a vertex where separate fans of faces meet.
  // Each is subdivided as a crease: a reversed face changed the shape without a word.
  const Far::TopologyLevel& base = refiner->GetLevel(0);
  const std::vector<int> repeats = repeated_faces(cage);
  auto root = [&](int f) { return repeats[size_t(f)] >= 0 ? repeats[size_t(f)] : f; };
  int crowded = 0, reversed = 0, vertices = 0;
  std::vector<int> reversed_edges(size_t(base.GetNumFaces()), 0);  // the reversed face has most of them
  for (int e = 0; e < base.GetNumEdges(); ++e) {
    if (!base.IsEdgeNonManifold(e)) continue;
    Far::ConstIndexArray faces = base.GetEdgeFaces(e);
    if (faces.size() > 2) {
      ++crowded;
    } else if (faces.size() == 2 && root(faces[0]) != root(faces[1])) {  // a repeated face is said below
      ++reversed;
      for (int f : faces) ++reversed_edges[size_t(f)];
    }
  }
  const long reversed_face = std::max_element(reversed_edges.begin(), reversed_edges.end()) - reversed_edges.begin();
  for (int v = 0; v < base.GetNumVertices(); ++v) vertices += base.IsVertexNonManifold(v) && base.GetVertexFaces(v).size() > 0;
  const std::string at = cage.source + ": " + where + ": ";
  const long repeating = long(repeats.size()) - std::count(repeats.begin(), repeats.end(), -1);
  if (repeating) {
    const long first = std::find_if(repeats.begin(), repeats.end(), [](int r) { return r >= 0; }) - repeats.begin();
    log_warning(at + std::to_string(repeating) + " face(s) repeat another face, with the same vertices in the same order (face " +
                std::to_string(first) + " repeats face " + std::to_string(repeats[size_t(first)]) +
                "): OpenSubdiv subdivides their edges as creases; remove the repeats");
  }
  if (crowded)
    log_warning(at + std::to_string(crowded) + " non-manifold edge(s) (3 or more faces): OpenSubdiv's non-manifold rules treat them as creases");
  if (reversed)
    log_warning(at + std::to_string(reversed) + " edge(s) between faces wound against each other (face " + std::to_string(reversed_face) +
                ", most likely, is reversed): OpenSubdiv subdivides them as creases; wind the cage's faces one way");
  if (vertices && !crowded && !reversed && !repeating)  // (those edges make their vertices non-manifold too)
    log_warning(at + std::to_string(vertices) + " non-manifold vertex(es) (separate fans of faces meet there): OpenSubdiv's "
                "non-manifold rules apply there, and the Embree back end's differ");
  return std::unique_ptr<Far::TopologyRefiner>(refiner);
}

namespace {
// A point as PrimvarRefiner combines it.
template <typename vector>
struct refined_value {
  vector v{0};
  void Clear(void* = nullptr) { v = vector(0); }
  void AddWithWeight(const refined_value& from, float weight) { v += weight * from.v; }
};

template <typename vector>
std::vector<vector> refine_values(const Far::TopologyRefiner& refiner, const std::vector<vector>& base, bool face_varying) {
  std::vector<refined_value<vector>> from(base.size()), to;
  for (size_t i = 0; i < base.size(); ++i) from[i].v = base[i];
  Far::PrimvarRefiner primvar(refiner);
  for (int level = 1; level <= refiner.GetMaxLevel(); ++level) {
    const Far::TopologyLevel& refined = refiner.GetLevel(level);
    to.assign(size_t(face_varying ? refined.GetNumFVarValues(0) : refined.GetNumVertices()), {});
    refined_value<vector>* destination = to.data();  // PrimvarRefiner takes the destination by reference
    if (face_varying) primvar.InterpolateFaceVarying(level, from.data(), destination, 0);
    else primvar.Interpolate(level, from.data(), destination);
    std::swap(from, to);
  }
  std::vector<vector> values(from.size());
  for (size_t i = 0; i < from.size(); ++i) values[i] = from[i].v;
  return values;
}
}  // namespace

polygon_mesh refine_cage(const polygon_mesh& cage, const subdivision_settings& settings, int levels,
                         const std::string& object_name) {
  subdivision_settings smooth = settings;
  smooth.creases.clear(), smooth.corners.clear(), smooth.holes.clear();
  std::unique_ptr<Far::TopologyRefiner> refiner = build_topology_refiner(cage, smooth, object_name);
  refiner->RefineUniform(Far::TopologyRefiner::UniformOptions(levels));
  polygon_mesh out;
  out.source = cage.source;
  out.tags = cage.tags;  // the interpolation rules; not the tags on the cage's own edges and faces
  out.tags.creases.clear(), out.tags.corners.clear(), out.tags.holes.clear();
  out.positions = refine_values(*refiner, cage.positions, false);
  const bool has_uv = !cage.face_uvs.empty() && refiner->GetNumFVarChannels() > 0;
  if (has_uv) out.uvs = refine_values(*refiner, cage.uvs, true);
  const Far::TopologyLevel& last = refiner->GetLevel(refiner->GetMaxLevel());
  for (int f = 0; f < last.GetNumFaces(); ++f) {
    Far::ConstIndexArray vertices = last.GetFaceVertices(f);
    out.face_sizes.push_back(vertices.size());
    out.face_vertices.insert(out.face_vertices.end(), vertices.begin(), vertices.end());
    if (has_uv) {
      Far::ConstIndexArray uvs = last.GetFaceFVarValues(f, 0);
      out.face_uvs.insert(out.face_uvs.end(), uvs.begin(), uvs.end());
    }
  }
  return out;
}

}  // namespace relief
