#include "embree_scene.h"

#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <cmath>
#include <exception>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>

namespace relief {

// Embree calls this from C code, so it must not throw: remember the message, check after commits.
static thread_local std::string last_embree_error;
static void embree_error(void*, RTCError code, const char* message) {
  last_embree_error = "Embree error " + std::to_string(int(code)) + ": " + (message ? message : "");
}

static void check_device(RTCDevice device) {
  if (rtcGetDeviceError(device) != RTC_ERROR_NONE) throw std::runtime_error(last_embree_error);
}

// Every scene robust: Embree's fast mode lets a ray slip between two triangles that share an edge
// (a camera ray through a closed, watertight Catmull-Clark cube at 256x256 saw its inside), so the
// bit-exact shared vertices of the dicer would not make the surface closed for rays.
static RTCScene new_scene(RTCDevice device) {
  RTCScene scene = rtcNewScene(device);
  rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
  return scene;
}

embree_scene::embree_scene() {
  device_ = rtcNewDevice(nullptr);
  if (!device_) throw std::runtime_error("cannot create an Embree device");
  rtcSetDeviceErrorFunction(device_, embree_error, nullptr);
  scene_ = new_scene(device_);
}

static subdivision_point interpolate(RTCGeometry geometry, bool has_uv, unsigned face, float u, float v);

// Displacement must move a point shared by several faces to one place, or the surface cracks: a UV
// seam gives each face its own texture coordinates there. So each point on a cage edge or at a cage
// vertex is evaluated from one owner face (the lowest-numbered face with a surface around it, as in
// the OpenSubdiv path), mapped into that face's (u, v). Faces of any size: Embree splits a face of
// n != 4 vertices into n quads around its centre (sub-patch i: corner 0 at vertex i, u towards the
// midpoint of edge i, v towards that of edge i - 1, the centre at (1, 1)) and encodes the sub-patch in
// (u, v) (rtcSetGeometryDisplacementFunction and RTC_GEOMETRY_TYPE_SUBDIVISION's "Parametrization").
// Points on the edges between two sub-patches, and the centre, are evaluated from one sub-patch too.
struct shared_point_owners {
  std::vector<uint32_t> face_first, face_size;
  std::vector<int> edge_face, edge_local;  // per face corner: the owner of the edge to the next corner
  std::vector<char> edge_reversed;         // whether the owner walks that edge the other way
  std::vector<int> vertex_face, vertex_local;  // per vertex: the owner face and the vertex's corner in it

  void build(const embree_subdivision_cage& cage) {
    size_t faces = cage.face_sizes.size();
    std::vector<char> hole(faces, 0);
    for (uint32_t h : cage.holes)
      if (h < faces) hole[h] = 1;
    face_first.resize(faces);
    face_size.assign(cage.face_sizes.begin(), cage.face_sizes.end());
    uint32_t corner = 0;
    for (size_t f = 0; f < faces; ++f) face_first[f] = corner, corner += face_size[f];
    edge_face.assign(corner, -1), edge_local.assign(corner, 0), edge_reversed.assign(corner, 0);
    vertex_face.assign(cage.positions.size(), -1), vertex_local.assign(cage.positions.size(), 0);
    std::map<std::pair<uint32_t, uint32_t>, std::pair<int, int>> owner;  // unordered edge -> (face, local edge)
    for (size_t f = 0; f < faces; ++f) {
      if (hole[f]) continue;
      const uint32_t n = face_size[f];
      for (uint32_t k = 0; k < n; ++k) {
        uint32_t a = cage.indices[face_first[f] + k], b = cage.indices[face_first[f] + (k + 1) % n];
        owner.emplace(std::make_pair(std::min(a, b), std::max(a, b)), std::make_pair(int(f), int(k)));  // first = lowest
        if (a < vertex_face.size() && vertex_face[a] < 0) vertex_face[a] = int(f), vertex_local[a] = int(k);
      }
    }
    for (size_t f = 0; f < faces; ++f)
      for (uint32_t k = 0; k < face_size[f]; ++k) {
        uint32_t a = cage.indices[face_first[f] + k], b = cage.indices[face_first[f] + (k + 1) % face_size[f]];
        auto it = owner.find({std::min(a, b), std::max(a, b)});
        if (it == owner.end()) continue;
        auto [g, j] = it->second;
        edge_face[face_first[f] + k] = g, edge_local[face_first[f] + k] = j;
        edge_reversed[face_first[f] + k] = cage.indices[face_first[size_t(g)] + j] != a;
      }
  }

  // Embree's (u, v) of sub-patch i of a non-quad face at local (s, t) in [0, 1]^2.
  static void encode(uint32_t i, float s, float t, float& u, float& v) {
    u = 2.0f * float(i % 4) + 0.5f + s, v = 2.0f * float(i / 4) + 0.5f + t;
  }

  // A face's (u, v) at its corner k.
  static void corner_point(uint32_t n, int k, float& u, float& v) {
    if (n == 4) {
      const float corner_u[4] = {0, 1, 1, 0}, corner_v[4] = {0, 0, 1, 1};
      u = corner_u[k], v = corner_v[k];
    } else {
      encode(uint32_t(k), 0, 0, u, v);
    }
  }

  // A face's (u, v) at parameter t along its edge k (from corner k to corner k + 1). On a non-quad
  // face the first half lies on sub-patch k's v = 0 edge, the second on sub-patch k + 1's u = 0 edge.
  static void edge_point(uint32_t n, int k, float t, float& u, float& v) {
    if (n == 4) {
      switch (k) {
        case 0: u = t, v = 0; break;
        case 1: u = 1, v = t; break;
        case 2: u = 1 - t, v = 1; break;
        default: u = 0, v = 1 - t; break;
      }
    } else if (t <= 0.5f) {
      encode(uint32_t(k), 2 * t, 0, u, v);
    } else {
      encode((uint32_t(k) + 1) % n, 0, 2 * (1 - t), u, v);
    }
  }

  // Moves (face, u, v) to the owner's evaluation of the same point.
  void remap(unsigned& face, float& u, float& v, const std::vector<uint32_t>& indices) const {
    if (face >= face_size.size()) return;
    const uint32_t n = face_size[face];
    // Embree's encoded corners of a non-quad face's sub-patches can be an ulp or two off (measured:
    // under 1e-6 in the sub-patch's own coordinates), hence the wider eps there.
    const float eps = n == 4 ? 1e-6f : 1e-5f;
    int corner = -1, k = -1;  // the point's cage corner, or its cage edge and parameter t on it
    float t = 0;
    if (n == 4) {
      bool u0 = u <= eps, u1 = u >= 1 - eps, v0 = v <= eps, v1 = v >= 1 - eps;
      if ((u0 || u1) && (v0 || v1)) corner = u0 ? (v0 ? 0 : 3) : (v0 ? 1 : 2);
      else if (v0) k = 0, t = u;
      else if (u1) k = 1, t = v;
      else if (v1) k = 2, t = 1 - u;
      else if (u0) k = 3, t = 1 - v;
      else return;
    } else {
      // Decoded as Embree's documentation does: sub-patch i, local (s, r) in [0, 1].
      if (!(u >= 0 && v >= 0)) return;
      float hu = 0.5f * u, hv = 0.5f * v;
      uint32_t i = 4 * uint32_t(std::floor(hv)) + uint32_t(std::floor(hu));
      if (i >= n) return;
      float s = 2 * (hu - std::floor(hu)) - 0.5f, r = 2 * (hv - std::floor(hv)) - 0.5f;
      bool s0 = s <= eps, s1 = s >= 1 - eps, r0 = r <= eps, r1 = r >= 1 - eps;
      if (s0 && r0) corner = int(i);
      else if (r0) k = int(i), t = s1 ? 0.5f : 0.5f * s;
      else if (s0) k = int((i + n - 1) % n), t = r1 ? 0.5f : 1 - 0.5f * r;
      else {
        // Inside the cage face: the centre, and the edges between sub-patches (sub-patch i's u = 1
        // edge is sub-patch i + 1's v = 1 edge), go to one sub-patch of the same face.
        if (s1 && r1) encode(0, 1, 1, u, v);
        else if (r1) encode((i + n - 1) % n, 1, s, u, v);
        return;
      }
    }
    if (corner >= 0) {
      uint32_t vertex = indices[face_first[face] + uint32_t(corner)];
      if (vertex >= vertex_face.size() || vertex_face[vertex] < 0) return;
      face = unsigned(vertex_face[vertex]);
      corner_point(face_size[face], vertex_local[vertex], u, v);
      return;
    }
    uint32_t c = face_first[face] + uint32_t(k);
    if (edge_face[c] < 0) return;
    face = unsigned(edge_face[c]);
    edge_point(face_size[face], edge_local[c], edge_reversed[c] ? 1 - t : t, u, v);
  }
};

struct embree_scene::subdivision_record {
  RTCGeometry geometry = nullptr;
  bool has_uv = false;
  subdivision_displacement displace;
  shared_point_owners owners;
  std::vector<uint32_t> indices;

  vec3 displaced_point(unsigned face, float u, float v) const {
    owners.remap(face, u, v, indices);
    return displace(face, interpolate(geometry, has_uv, face, u, v));
  }
  std::mutex error_mutex;
  std::exception_ptr error;  // the first exception a displacement callback caught
};

embree_scene::~embree_scene() {
  for (RTCGeometry g : curves_)
    if (g) rtcReleaseGeometry(g);
  for (auto& record : subdivisions_)
    if (record) rtcReleaseGeometry(record->geometry);
  for (RTCScene s : object_scenes_)
    if (s) rtcReleaseScene(s);
  if (scene_) rtcReleaseScene(scene_);
  if (device_) rtcReleaseDevice(device_);
}

constexpr size_t compact_triangles = 2'000'000;

void embree_scene::add_object(const triangle_mesh& mesh) {
  const unsigned id = unsigned(object_scenes_.size());
  object_scenes_.push_back(nullptr);
  subdivisions_.push_back(nullptr);
  curves_.push_back(nullptr);
  if (mesh.triangles.empty()) return;
  // Triangle meshes go into the top-level scene itself, not behind an instance: the default scene's
  // rays traced 22% faster so (the instance's ray transform and second BVH root went).
  // Large scenes are built compact (Embree keeps vertex indices in the BVH leaves, not vertex
  // copies): measured on a 5.1 M-triangle Spot, 928 -> 646 MiB peak, for about 14% slower traversal,
  // which is why small scenes keep the fast layout.
  triangles_ += mesh.triangles.size();
  if (triangles_ > compact_triangles) rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_COMPACT);
  RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  static_assert(sizeof(vec3) == 3 * sizeof(float) && sizeof(glm::uvec3) == 3 * sizeof(uint32_t), "packed vectors");
  // The mesh's own arrays, shared rather than copied (24 bytes a triangle less at the BVH build's
  // peak), when the vertex array has room for the 4 bytes Embree's SSE loads may read past its end;
  // otherwise a padded copy.
  if (mesh.positions.capacity() > mesh.positions.size()) {
    rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, mesh.positions.data(), 0,
                               sizeof(vec3), mesh.positions.size());
  } else {
    auto* vertices = static_cast<vec3*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                                sizeof(vec3), mesh.positions.size()));
    std::copy(mesh.positions.begin(), mesh.positions.end(), vertices);
  }
  rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, mesh.triangles.data(), 0,
                             sizeof(glm::uvec3), mesh.triangles.size());
  rtcCommitGeometry(geometry);
  rtcAttachGeometryByID(scene_, geometry, id);  // the object's index, as instances are attached
  rtcReleaseGeometry(geometry);
  check_device(device_);
}

void embree_scene::add_curve_object(const std::vector<glm::vec4>& points, const std::vector<uint32_t>& segments,
                                    const mat4& world_from_object) {
  RTCScene object_scene = new_scene(device_);
  object_scenes_.push_back(object_scene);
  RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_ROUND_BSPLINE_CURVE);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4,
                                                               4 * sizeof(float), points.size()));
  for (size_t i = 0; i < points.size(); ++i)
    for (int k = 0; k < 4; ++k) vertices[4 * i + k] = points[i][k];
  auto* indices = static_cast<uint32_t*>(
      rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT, sizeof(uint32_t), segments.size()));
  std::copy(segments.begin(), segments.end(), indices);
  rtcCommitGeometry(geometry);
  rtcAttachGeometryByID(object_scene, geometry, 0);
  rtcCommitScene(object_scene);
  subdivisions_.push_back(nullptr);
  curves_.push_back(geometry);  // kept for rtcInterpolate
  add_instance(object_scene, world_from_object);
}

void embree_scene::evaluate_curve(int object, unsigned segment, float u, glm::vec4& p, glm::vec4& dp_du) const {
  RTCInterpolateArguments args{};
  args.geometry = curves_[size_t(object)];
  args.primID = segment;
  args.u = u;
  args.v = 0;
  args.bufferType = RTC_BUFFER_TYPE_VERTEX;
  args.bufferSlot = 0;
  args.P = &p[0];
  args.dPdu = &dp_du[0];
  args.valueCount = 4;
  rtcInterpolate(&args);
}

void embree_scene::add_instance(RTCScene object_scene, const mat4& world_from_object) {
  RTCGeometry instance = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_INSTANCE);
  rtcSetGeometryInstancedScene(instance, object_scene);
  rtcSetGeometryTransform(instance, 0, RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR, glm::value_ptr(world_from_object));
  rtcCommitGeometry(instance);
  rtcAttachGeometryByID(scene_, instance, unsigned(object_scenes_.size() - 1));
  rtcReleaseGeometry(instance);
  check_device(device_);
}

template <typename T>
static T* new_buffer(RTCGeometry geometry, RTCBufferType type, unsigned slot, RTCFormat format, size_t stride, size_t count) {
  return static_cast<T*>(rtcSetNewGeometryBuffer(geometry, type, slot, format, stride, count));
}

static subdivision_point interpolate(RTCGeometry geometry, bool has_uv, unsigned face, float u, float v) {
  // rtcInterpolate reads and writes 16 bytes at a time: 4-float outputs.
  float p[4], du[4], dv[4], duu[4], dvv[4], duv[4];
  RTCInterpolateArguments args = {};
  args.geometry = geometry;
  args.primID = face;
  args.u = u;
  args.v = v;
  args.bufferType = RTC_BUFFER_TYPE_VERTEX;
  args.bufferSlot = 0;
  args.P = p, args.dPdu = du, args.dPdv = dv, args.ddPdudu = duu, args.ddPdvdv = dvv, args.ddPdudv = duv;
  args.valueCount = 3;
  rtcInterpolate(&args);
  subdivision_point q;
  q.p = {p[0], p[1], p[2]};
  q.dpdu = {du[0], du[1], du[2]};
  q.dpdv = {dv[0], dv[1], dv[2]};
  q.dpduu = {duu[0], duu[1], duu[2]};
  q.dpdvv = {dvv[0], dvv[1], dvv[2]};
  q.dpduv = {duv[0], duv[1], duv[2]};
  if (has_uv) {
    float t[4], tu[4], tv[4];
    RTCInterpolateArguments uv_args = {};
    uv_args.geometry = geometry;
    uv_args.primID = face;
    uv_args.u = u;
    uv_args.v = v;
    uv_args.bufferType = RTC_BUFFER_TYPE_VERTEX_ATTRIBUTE;
    uv_args.bufferSlot = 0;
    uv_args.P = t, uv_args.dPdu = tu, uv_args.dPdv = tv;
    uv_args.valueCount = 2;
    rtcInterpolate(&uv_args);
    q.uv = {t[0], t[1]};
    q.duv_du = {tu[0], tu[1]};
    q.duv_dv = {tv[0], tv[1]};
    q.has_uv = true;
  }
  return q;
}

void embree_scene::add_subdivision_object(const embree_subdivision_cage& cage, const mat4& world_from_object,
                                          subdivision_displacement displace) {
  auto record = std::make_unique<subdivision_record>();
  RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_SUBDIVISION);
  record->geometry = geometry;
  record->has_uv = !cage.uv_indices.empty();
  record->displace = std::move(displace);
  if (record->displace) record->owners.build(cage), record->indices = cage.indices;
  const size_t corners = cage.indices.size();
  auto* faces = new_buffer<uint32_t>(geometry, RTC_BUFFER_TYPE_FACE, 0, RTC_FORMAT_UINT, 4, cage.face_sizes.size());
  std::copy(cage.face_sizes.begin(), cage.face_sizes.end(), faces);
  auto* indices = new_buffer<uint32_t>(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT, 4, corners);
  std::copy(cage.indices.begin(), cage.indices.end(), indices);
  // 16-byte strides: Embree's SSE loads of the last item stay inside the buffer.
  auto* vertices = new_buffer<float>(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 16, cage.positions.size());
  for (size_t i = 0; i < cage.positions.size(); ++i)
    for (int k = 0; k < 4; ++k) vertices[4 * i + k] = k < 3 ? cage.positions[i][k] : 0.0f;
  auto* levels = new_buffer<float>(geometry, RTC_BUFFER_TYPE_LEVEL, 0, RTC_FORMAT_FLOAT, 4, corners);
  std::copy(cage.levels.begin(), cage.levels.end(), levels);
  if (!cage.crease_edges.empty()) {
    auto* edges = new_buffer<uint32_t>(geometry, RTC_BUFFER_TYPE_EDGE_CREASE_INDEX, 0, RTC_FORMAT_UINT2, 8, cage.crease_edges.size());
    for (size_t i = 0; i < cage.crease_edges.size(); ++i) edges[2 * i] = cage.crease_edges[i].x, edges[2 * i + 1] = cage.crease_edges[i].y;
    auto* weights = new_buffer<float>(geometry, RTC_BUFFER_TYPE_EDGE_CREASE_WEIGHT, 0, RTC_FORMAT_FLOAT, 4, cage.crease_weights.size());
    std::copy(cage.crease_weights.begin(), cage.crease_weights.end(), weights);
  }
  if (!cage.crease_vertices.empty()) {
    auto* vs = new_buffer<uint32_t>(geometry, RTC_BUFFER_TYPE_VERTEX_CREASE_INDEX, 0, RTC_FORMAT_UINT, 4, cage.crease_vertices.size());
    std::copy(cage.crease_vertices.begin(), cage.crease_vertices.end(), vs);
    auto* weights = new_buffer<float>(geometry, RTC_BUFFER_TYPE_VERTEX_CREASE_WEIGHT, 0, RTC_FORMAT_FLOAT, 4, cage.vertex_weights.size());
    std::copy(cage.vertex_weights.begin(), cage.vertex_weights.end(), weights);
  }
  if (!cage.holes.empty()) {
    auto* holes = new_buffer<uint32_t>(geometry, RTC_BUFFER_TYPE_HOLE, 0, RTC_FORMAT_UINT, 4, cage.holes.size());
    std::copy(cage.holes.begin(), cage.holes.end(), holes);
  }
  rtcSetGeometrySubdivisionMode(geometry, 0, cage.boundary);
  if (record->has_uv) {
    rtcSetGeometryTopologyCount(geometry, 2);
    auto* uv_indices = new_buffer<uint32_t>(geometry, RTC_BUFFER_TYPE_INDEX, 1, RTC_FORMAT_UINT, 4, corners);
    std::copy(cage.uv_indices.begin(), cage.uv_indices.end(), uv_indices);
    rtcSetGeometryVertexAttributeCount(geometry, 1);
    auto* uvs = new_buffer<float>(geometry, RTC_BUFFER_TYPE_VERTEX_ATTRIBUTE, 0, RTC_FORMAT_FLOAT2, 16, cage.uvs.size());
    for (size_t i = 0; i < cage.uvs.size(); ++i) uvs[4 * i] = cage.uvs[i].x, uvs[4 * i + 1] = cage.uvs[i].y, uvs[4 * i + 2] = uvs[4 * i + 3] = 0;
    rtcSetGeometryVertexAttributeTopology(geometry, 0, 1);
    rtcSetGeometrySubdivisionMode(geometry, 1, cage.uv_boundary);
  }
  if (record->displace) {
    rtcSetGeometryUserData(geometry, record.get());
    rtcSetGeometryDisplacementFunction(geometry, [](const RTCDisplacementFunctionNArguments* args) {
      auto* r = static_cast<subdivision_record*>(args->geometryUserPtr);
      try {
        for (unsigned i = 0; i < args->N; ++i) {
          vec3 p = r->displaced_point(args->primID, args->u[i], args->v[i]);
          args->P_x[i] = p.x, args->P_y[i] = p.y, args->P_z[i] = p.z;
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(r->error_mutex);
        if (!r->error) r->error = std::current_exception();
      }
    });
  }
  rtcCommitGeometry(geometry);
  check_device(device_);

  RTCScene object_scene = new_scene(device_);
  object_scenes_.push_back(object_scene);
  rtcAttachGeometryByID(object_scene, geometry, 0);
  rtcRetainGeometry(geometry);  // the record keeps it for rtcInterpolate at hits
  rtcReleaseGeometry(geometry);
  subdivisions_.push_back(std::move(record));
  curves_.push_back(nullptr);
  add_instance(object_scene, world_from_object);
}

vec3 embree_scene::displaced_point(int object, unsigned face, float u, float v) const {
  return subdivisions_[size_t(object)]->displaced_point(face, u, v);
}

subdivision_point embree_scene::evaluate_subdivision(int object, unsigned face, float u, float v) const {
  const subdivision_record& r = *subdivisions_[size_t(object)];
  return interpolate(r.geometry, r.has_uv, face, u, v);
}

void embree_scene::commit() {
  // Object scenes first: their commit runs the displacement callbacks (and builds the grids).
  for (size_t i = 0; i < object_scenes_.size(); ++i)
    if (subdivisions_[i]) rtcCommitScene(object_scenes_[i]);
  rtcCommitScene(scene_);
  check_device(device_);
  for (const auto& record : subdivisions_)
    if (record && record->error) std::rethrow_exception(record->error);
}

// The object a hit belongs to: its instance's ID, or, for a triangle mesh in the top-level scene
// itself, its geometry's (both are the object's index).
static int object_hit(unsigned instance, unsigned geometry) {
  return int(instance != RTC_INVALID_GEOMETRY_ID ? instance : geometry);
}

static RTCRay make_ray(vec3 origin, vec3 direction, float tmin, float tmax) {
  RTCRay ray;
  ray.org_x = origin.x, ray.org_y = origin.y, ray.org_z = origin.z;
  ray.dir_x = direction.x, ray.dir_y = direction.y, ray.dir_z = direction.z;
  ray.tnear = tmin;
  ray.tfar = tmax;
  ray.time = 0;
  ray.mask = ~0u;
  ray.id = 0;
  ray.flags = 0;
  return ray;
}

static bool traceable(vec3 origin, vec3 direction) { return within_embree_range(origin) && within_embree_range(direction); }

ray_hit embree_scene::intersect(vec3 origin, vec3 direction, float tmin, float tmax) const {
  if (!traceable(origin, direction)) return {};
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit query;
  query.ray = make_ray(origin, direction, tmin, tmax);
  query.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  query.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene_, &context, &query);
  ray_hit hit;
  if (query.hit.geomID == RTC_INVALID_GEOMETRY_ID) return hit;
  hit.t = query.ray.tfar;
  hit.object = object_hit(query.hit.instID[0], query.hit.geomID);
  hit.triangle = int(query.hit.primID);
  hit.b1 = query.hit.u;
  hit.b2 = query.hit.v;
  hit.ng = {query.hit.Ng_x, query.hit.Ng_y, query.hit.Ng_z};
  return hit;
}

void embree_scene::intersect8(int count, const vec3* origins, const vec3* directions, float tmax, ray_hit* hits) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(32) RTCRayHit8 query;
  alignas(32) int valid[8];
  for (int k = 0; k < 8; ++k) {
    bool active = k < count && traceable(origins[k], directions[k]);
    valid[k] = active ? -1 : 0;
    vec3 o = active ? origins[k] : vec3(0), d = active ? directions[k] : vec3(0, 0, 1);
    query.ray.org_x[k] = o.x, query.ray.org_y[k] = o.y, query.ray.org_z[k] = o.z;
    query.ray.dir_x[k] = d.x, query.ray.dir_y[k] = d.y, query.ray.dir_z[k] = d.z;
    query.ray.tnear[k] = 0, query.ray.tfar[k] = tmax, query.ray.time[k] = 0;
    query.ray.mask[k] = ~0u, query.ray.id[k] = unsigned(k), query.ray.flags[k] = 0;
    query.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID, query.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
  }
  rtcIntersect8(valid, scene_, &context, &query);
  for (int k = 0; k < count; ++k) {
    ray_hit& hit = hits[k];
    hit = ray_hit{};
    if (query.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
    hit.t = query.ray.tfar[k];
    hit.object = object_hit(query.hit.instID[0][k], query.hit.geomID[k]);
    hit.triangle = int(query.hit.primID[k]);
    hit.b1 = query.hit.u[k];
    hit.b2 = query.hit.v[k];
    hit.ng = {query.hit.Ng_x[k], query.hit.Ng_y[k], query.hit.Ng_z[k]};
  }
}

bool embree_scene::occluded(vec3 origin, vec3 direction, float tmin, float tmax) const {
  if (!traceable(origin, direction)) return true;  // no light along a ray that cannot be traced
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray = make_ray(origin, direction, tmin, tmax);
  rtcOccluded1(scene_, &context, &ray);
  return ray.tfar < 0;  // Embree sets tfar to -inf on a hit
}

}  // namespace relief
