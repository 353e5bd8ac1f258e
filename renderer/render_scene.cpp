#include "render_scene.h"

#include "parametric.h"

#include "log.h"
#include "normal_bake.h"
#include "sampling.h"
#include "scene_error.h"
#include "scene_loader.h"
#include "tangents.h"
#include "texture_loader.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <cmath>
#include <limits>
#include <map>

namespace relief {

// The tessellator's bookkeeping (patch derivatives and coordinates, shared-point ids) is for tests and
// tools; shading interpolates the rest. 36 bytes a vertex back before rendering.
static void release_tessellation_bookkeeping(triangle_mesh& mesh) {
  std::vector<vec3>().swap(mesh.dpdu);
  std::vector<vec3>().swap(mesh.dpdv);
  std::vector<vec2>().swap(mesh.patch_coords);
  std::vector<uint32_t>().swap(mesh.point_ids);
}

static material_data default_material() {
  material_data m;
  m.name = "<default>";
  m.type = material_type::diffuse;
  m.base_color = {{0.8f, 0.8f, 0.8f}, -1};
  return m;
}

// Embree's subdivision modes for Relief's boundary and UV rules. Embree has no "corners plus one/two"
// (OpenSubdiv's rules that also pin the UV boundary where islands meet): those pin corners only.
static RTCSubdivisionMode embree_boundary_mode(boundary_interpolation b) {
  switch (b) {
    case boundary_interpolation::none: return RTC_SUBDIVISION_MODE_NO_BOUNDARY;
    case boundary_interpolation::edge_only: return RTC_SUBDIVISION_MODE_SMOOTH_BOUNDARY;
    case boundary_interpolation::edge_and_corner: break;
  }
  return RTC_SUBDIVISION_MODE_PIN_CORNERS;
}

static RTCSubdivisionMode embree_uv_mode(uv_interpolation u) {
  switch (u) {
    case uv_interpolation::none: return RTC_SUBDIVISION_MODE_SMOOTH_BOUNDARY;
    case uv_interpolation::boundaries: return RTC_SUBDIVISION_MODE_PIN_BOUNDARY;
    case uv_interpolation::all: return RTC_SUBDIVISION_MODE_PIN_ALL;
    default: return RTC_SUBDIVISION_MODE_PIN_CORNERS;
  }
}

constexpr int embree_max_face_size = 15;
constexpr size_t embree_max_valence = 64;  // past it, Embree 3 drops every face around the vertex, silently

// The cage's edges (smaller vertex first): how many faces use each, and the sum of the directions
// they run it in (+1 from the smaller vertex): two faces wound alike sum to 0.
struct cage_edge {
  int faces = 0, direction = 0;
};
static std::map<std::pair<int, int>, cage_edge> cage_edges(const polygon_mesh& cage) {
  std::map<std::pair<int, int>, cage_edge> edges;
  for (size_t f = 0, first = 0; f < cage.face_sizes.size(); first += size_t(cage.face_sizes[f]), ++f)
    for (int k = 0; k < cage.face_sizes[f]; ++k) {
      int a = cage.face_vertices[first + size_t(k)], b = cage.face_vertices[first + size_t((k + 1) % cage.face_sizes[f])];
      cage_edge& e = edges[{std::min(a, b), std::max(a, b)}];
      ++e.faces;
      e.direction += a < b ? 1 : -1;
    }
  return edges;
}

// The cage's vertices: how many edges each has, and how many of those are on the boundary (one face).
struct cage_vertex {
  size_t edges = 0, boundary_edges = 0;
};
static std::vector<cage_vertex> cage_vertices(const polygon_mesh& cage, const std::map<std::pair<int, int>, cage_edge>& edges) {
  std::vector<cage_vertex> vertices(cage.positions.size());
  for (const auto& [edge, use] : edges)
    for (int v : {edge.first, edge.second}) ++vertices[size_t(v)].edges, vertices[size_t(v)].boundary_edges += use.faces == 1;
  return vertices;
}

// Why an object cannot go to Embree's subdivision geometry, or empty when it can.
static std::string embree_refusal(const polygon_mesh& cage, const std::map<std::pair<int, int>, cage_edge>& edges,
                                  const subdivision_settings& s, const material_data& m, const mat4& world_from_object) {
  if (s.scheme != subdivision_scheme::catmull_clark)
    return std::string("Embree's subdivision geometry is Catmull-Clark only, this object is ") + enum_to_name(s.scheme);
  if (s.method == subdivision_method::lecture) return "the lecture's method is its own tessellation";
  if (is_emissive(m)) return "emissive surfaces are sampled as triangles";
  for (int size : cage.face_sizes)
    if (size > embree_max_face_size) return "Embree takes faces of at most 15 vertices, it has one of " + std::to_string(size);
  size_t most = 0;
  for (const cage_vertex& v : cage_vertices(cage, edges)) most = std::max(most, v.edges);
  if (most > embree_max_valence)
    return "Embree drops the faces around a vertex of more than 64 edges, it has one of " + std::to_string(most);
  // Measured: a unit cube scaled 1e12 renders as OpenSubdiv's does; scaled 1e13, Embree's grids are
  // never hit and the object vanishes without a word (OpenSubdiv's triangles render it).
  constexpr float embree_largest_coordinate = 1e12f;
  for (vec3 p : cage.positions) {
    const vec3 w = vec3(world_from_object * vec4(p, 1));
    if (std::max({std::abs(w.x), std::abs(w.y), std::abs(w.z)}) > embree_largest_coordinate)
      return "Embree's subdivision geometry misses surfaces more than 1e12 from the origin (nothing is hit), it reaches that far";
  }
  return {};
}

// What Embree 3's surface makes differently from OpenSubdiv's on this cage (README, "Agreement"), or
// empty: the render then shows Embree's shape, not the one `osd` would.
static std::string embree_differences(const polygon_mesh& cage, const std::map<std::pair<int, int>, cage_edge>& edges,
                                      const subdivision_settings& s) {
  std::vector<std::string> found;
  // How far the faces around a hole move depends on the cage (12% on the regression shapes, 26% of the
  // height of a cube with one face a hole): no number is given.
  if (!s.holes.empty())
    found.push_back("holes (Embree drops hole faces from the topology, so the faces around a hole end at a boundary; "
                    "OpenSubdiv keeps the hole as their neighbour: those faces take another shape, by an amount that depends "
                    "on the cage)");
  auto on_boundary = [&](const crease_data& c) {
    auto e = edges.find({std::min(c.v0, c.v1), std::max(c.v0, c.v1)});
    return e != edges.end() && e->second.faces == 1;
  };
  // A boundary edge is sharp already, unless `boundary` is none: a crease there changes nothing then.
  bool semi_sharp = false, boundary_creases = false;
  for (const crease_data& c : s.creases) {
    semi_sharp = semi_sharp || (c.sharpness > 0 && c.sharpness < 10 && !on_boundary(c));
    boundary_creases = boundary_creases || (c.sharpness > 0 && on_boundary(c));
  }
  for (const corner_data& c : s.corners) semi_sharp = semi_sharp || (c.sharpness > 0 && c.sharpness < 10);
  if (semi_sharp) found.push_back("semi-sharp creases (Embree's rule is neither OpenSubdiv's uniform nor its Chaikin one: up to 5%)");
  // Under edge-only, a corner of the boundary (two edges, both on it) is smoothed by Embree's own
  // rule, unless an infinitely sharp corner pins it (measured with bare Embree: not Relief's mapping).
  std::vector<cage_vertex> vertices = cage_vertices(cage, edges);
  std::vector<char> pinned(vertices.size(), 0);
  for (const corner_data& c : s.corners) pinned[size_t(c.vertex)] = pinned[size_t(c.vertex)] || c.sharpness >= 10;
  bool smoothed_corner = false;
  for (size_t v = 0; v < vertices.size(); ++v)
    smoothed_corner = smoothed_corner || (vertices[v].edges == 2 && vertices[v].boundary_edges == 2 && !pinned[v]);
  if (smoothed_corner && s.boundary == boundary_interpolation::edge_only)
    found.push_back("boundary edge-only at corners of the boundary (Embree's smooth boundary rounds them differently: 0.15% of the shape's size)");
  if (boundary_creases && s.boundary == boundary_interpolation::none)
    found.push_back("creases on boundary edges under boundary none (Embree drops the boundary faces; OpenSubdiv keeps them)");
  if (std::any_of(edges.begin(), edges.end(), [](const auto& e) { return e.second.faces > 2 || std::abs(e.second.direction) > 1; }))
    found.push_back("non-manifold edges or faces wound against their neighbours (the back ends' non-manifold rules differ)");
  // corners-plus1 and plus2 also sharpen the UVs where three or more UV charts meet; Embree's
  // PIN_CORNERS pins a chart's corners alone (a vertex with one face in its chart), as corners-only.
  // They differ where a chart with more faces than one there turns a corner (its faces' UV angles at
  // the vertex far from a straight 180 degrees), which the other rule rounds: a triangulated box's
  // corners (0.014 in the mean albedo).
  if ((s.uv_interp == uv_interpolation::corners_plus1 || s.uv_interp == uv_interpolation::corners_plus2) &&
      !cage.face_uvs.empty()) {
    struct chart_corner {
      int faces = 0;
      float angle = 0;  // the sum of the chart's faces' UV angles at the vertex, radians
    };
    std::vector<std::map<int, chart_corner>> charts_at(cage.positions.size());
    for (size_t f = 0, first = 0; f < cage.face_sizes.size(); first += size_t(cage.face_sizes[f]), ++f) {
      const size_t n = size_t(cage.face_sizes[f]);
      for (size_t k = 0; k < n; ++k) {
        const int uv = cage.face_uvs[first + k];
        const vec2 at = cage.uvs[size_t(uv)], next = cage.uvs[size_t(cage.face_uvs[first + (k + 1) % n])] - at,
                   previous = cage.uvs[size_t(cage.face_uvs[first + (k + n - 1) % n])] - at;
        chart_corner& c = charts_at[size_t(cage.face_vertices[first + k])][uv];
        ++c.faces;
        c.angle += std::abs(std::atan2(next.x * previous.y - next.y * previous.x, glm::dot(next, previous)));
      }
    }
    const auto junctions = std::count_if(charts_at.begin(), charts_at.end(), [](const std::map<int, chart_corner>& charts) {
      return charts.size() >= 3 && std::any_of(charts.begin(), charts.end(), [](const auto& c) {
               return c.second.faces > 1 && std::abs(c.second.angle - pi) > glm::radians(30.0f);
             });
    });
    // Said where they are a share of the cage that shows: Spot's 12 of 2930 (0.4%) moved its albedo by
    // 2.5e-6 (RMSE), a warning on every Embree render of the default scene for nothing to see.
    if (junctions > 0 && double(junctions) >= 0.01 * double(cage.positions.size()))
      found.push_back("uv_interpolation " + std::string(enum_to_name(s.uv_interp)) + " at " + std::to_string(junctions) + " of " +
                      std::to_string(cage.positions.size()) +
                      " vertices, where three or more UV charts meet at a chart's corner (Embree pins only corners with one "
                      "face in their chart, as corners-only: the texture moves on the faces around them)");
  }
  if (s.triangles == triangle_subdivision::smooth && std::count(cage.face_sizes.begin(), cage.face_sizes.end(), 3))
    found.push_back("triangle_subdivision smooth (Embree has only the Catmull-Clark rule for triangles)");
  std::string said;
  for (const std::string& f : found) said += (said.empty() ? "" : "; ") + f;
  return said;
}

// The cage as Embree's buffers: the same data the OpenSubdiv path reads, and its edge rates.
static embree_subdivision_cage make_embree_cage(const polygon_mesh& cage, const subdivision_settings& s, const std::vector<int>& rates) {
  embree_subdivision_cage e;
  e.face_sizes.assign(cage.face_sizes.begin(), cage.face_sizes.end());
  e.indices.assign(cage.face_vertices.begin(), cage.face_vertices.end());
  e.positions = cage.positions;
  // Embree builds the UV topology from its index buffer alone, so a `vt` index reused at other vertices
  // (cube.obj's six faces share vt 1..4) would glue faces that are not neighbours. OpenSubdiv's
  // face-varying topology is relative to the vertices: one UV index per (vertex, uv) pair matches it.
  std::map<std::pair<int, int>, uint32_t> uv_index;
  for (size_t i = 0; i < cage.face_uvs.size(); ++i) {
    auto [it, added] = uv_index.emplace(std::make_pair(cage.face_vertices[i], cage.face_uvs[i]), uint32_t(e.uvs.size()));
    if (added) e.uvs.push_back(cage.uvs[size_t(cage.face_uvs[i])]);
    e.uv_indices.push_back(it->second);
  }
  e.levels.assign(rates.begin(), rates.end());
  // Sharpness 10 is OpenSubdiv's "infinitely sharp"; an edge given twice keeps its last sharpness.
  auto weight = [](float sharpness) { return sharpness >= 10 ? std::numeric_limits<float>::infinity() : sharpness; };
  std::map<std::pair<int, int>, float> creases;
  for (const crease_data& c : s.creases) creases[{std::min(c.v0, c.v1), std::max(c.v0, c.v1)}] = c.sharpness;
  for (const auto& [edge, sharpness] : creases)
    if (sharpness > 0) e.crease_edges.push_back({uint32_t(edge.first), uint32_t(edge.second)}), e.crease_weights.push_back(weight(sharpness));
  std::map<int, float> corners;
  for (const corner_data& c : s.corners) corners[c.vertex] = c.sharpness;
  for (const auto& [vertex, sharpness] : corners)
    if (sharpness > 0) e.crease_vertices.push_back(uint32_t(vertex)), e.vertex_weights.push_back(weight(sharpness));
  e.holes.assign(s.holes.begin(), s.holes.end());
  e.boundary = embree_boundary_mode(s.boundary);
  e.uv_boundary = embree_uv_mode(s.uv_interp);
  return e;
}

dicing_settings scene_dicing_settings(const scene_data& scene) {
  dicing_settings dicing;
  dicing.dicing_rate = scene.render.dicing_rate;
  return dicing;
}

std::unique_ptr<render_scene> prepare_render_scene(const scene_data& scene, int width, int height) {
  return prepare_render_scene(scene, width, height, scene_dicing_settings(scene));
}

prepare_options scene_prepare_options(const scene_data& scene) {
  prepare_options options;
  options.dicing = scene_dicing_settings(scene);
  options.detail = scene.render.detail;
  options.backend = scene.render.subdivision;
  return options;
}

std::unique_ptr<render_scene> prepare_render_scene(const scene_data& scene, int width, int height,
                                                   const dicing_settings& dicing) {
  prepare_options options = scene_prepare_options(scene);
  options.dicing = dicing;
  return prepare_render_scene(scene, width, height, options);
}

// Triangle meshes are traced and shaded in world space: their positions, normals and tangents are
// moved there once, here, so Embree shares the positions instead of copying them, and no hit
// transforms them again. Normals stay unnormalised (N n, with N the inverse transpose), so that
// interpolating them, and their differences for dN/du, is what it was in object space.
static void move_mesh_to_world(render_object& ro) {
  const mat4 m = ro.world_from_object;
  if (m == mat4(1)) return;
  const glm::mat3 linear(m), normal_matrix = ro.normal_world_from_object;
  const float mirror = glm::determinant(linear) < 0 ? -1.0f : 1.0f;
  triangle_mesh& mesh = ro.mesh;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, mesh.positions.size(), 16384), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i < r.end(); ++i) {
      mesh.positions[i] = vec3(m * vec4(mesh.positions[i], 1));
      if (!mesh.normals.empty()) mesh.normals[i] = normal_matrix * mesh.normals[i];
      // A mirroring transform flips the frame's handedness: the bitangent sign follows it.
      if (!mesh.tangents.empty()) mesh.tangents[i] = glm::vec4(linear * vec3(mesh.tangents[i]), mesh.tangents[i].w * mirror);
    }
  });
  // The geometric normal is the object-space winding's, N (p1 - p0) x (p2 - p0), which a mirror
  // reverses in world space.
  ro.winding = mirror;
  ro.world_from_object = mat4(1);
  ro.normal_world_from_object = glm::mat3(1);
}

// `normal` detail without a normal map: a bake of the object's own displaced surface (normal_bake.h),
// as large as the height texture's detail across the UVs (at most 2048 texels), cached by its inputs
// beside the MIP-mapped textures so later runs skip the bake.
static normal_map_data baked_normal_map(render_scene& rs, const render_object& ro, const material_data& material) {
  normal_bake_settings settings;
  settings.world_from_object = ro.linear_world_from_object;
  int detail_texels = 256;
  std::vector<std::string> identities;
  // Every texture the displacement reads: the maps, and the textures giving their scale or midlevel.
  for (int t : {material.height.texture, material.vector_displacement.texture, material.height.scale.texture,
                material.height.midlevel.texture, material.vector_displacement.scale.texture}) {
    if (t < 0) continue;
    const texture_binding& b = rs.textures[size_t(t)];
    float repeats = std::max(std::abs(b.transform.scale.x), std::abs(b.transform.scale.y));
    detail_texels = std::max(detail_texels, int(std::max(b.width, b.height) * std::max(repeats, 1.0f)));
    const texture_data& source = rs.scene->textures[size_t(t)];
    std::string identity = !source.mipmap_file.empty() ? source.mipmap_file
                           : source.image ? stable_hash(source.image->texels.data(), source.image->texels.size() * sizeof(glm::vec4))
                                          : source.file;
    identities.push_back(identity + "@" + std::to_string(b.transform.offset.x) + "," +
                         std::to_string(b.transform.offset.y) + "," + std::to_string(b.transform.scale.x) + "," +
                         std::to_string(b.transform.scale.y) + "," + std::to_string(b.transform.rotation) + "," +
                         std::to_string(int(b.wrap_u)) + std::to_string(int(b.wrap_v)) +
                         std::to_string(int(b.interpolation)));
  }
  settings.resolution = 256;
  while (settings.resolution < std::min(detail_texels, 2048)) settings.resolution *= 2;
  std::string key = normal_bake_key(*ro.cage, ro.subdivision, material, identities, settings);
  std::string file = find_cached_mipmap(key).file;
  if (file.empty()) {
    log_note("object '" + ro.name + "': baking a " + std::to_string(settings.resolution) + "^2 normal map from its displacement");
    auto image = bake_normal_map(*ro.cage, ro.subdivision, material, rs.textures, settings, ro.name);
    file = make_mipmap(*image, key, ro.cage->source);
  } else {
    warn_if_uv_charts_overlap(*ro.cage, ro.name);
  }
  texture_binding b = bind_texture_file(file);
  b.width = b.height = settings.resolution;
  rs.textures.push_back(b);
  return {int(rs.textures.size()) - 1, {1, -1, 0}, normal_map_convention::opengl};
}

std::unique_ptr<render_scene> prepare_render_scene(const scene_data& scene, int width, int height,
                                                   const prepare_options& options) {
  auto rs = std::make_unique<render_scene>();
  rs->scene = &scene;
  rs->camera = make_camera_model(scene.camera.value_or(camera_data{}), width, height);
  if (!within_embree_range(rs->camera.position))
    throw scene_error(scene.path, "camera", "'from' lies more than 1e18 from the origin, beyond the coordinates Embree traces");
  rs->materials = scene.materials;
  rs->materials.push_back(default_material());
  int default_id = int(rs->materials.size()) - 1;
  for (const auto& t : scene.textures) {
    texture_binding b = t.mipmap_file.empty() ? texture_binding{} : bind_texture_file(t.mipmap_file);
    b.image = t.image.get();
    b.width = t.image ? t.image->width : t.width;
    b.height = t.image ? t.image->height : t.height;
    b.wrap_u = t.wrap_u;
    b.wrap_v = t.wrap_v;
    b.interpolation = t.interpolation;
    b.transform = t.transform;
    rs->textures.push_back(b);
  }
  rs->embree = std::make_unique<embree_scene>();
  rs->objects.reserve(scene.objects.size());
  for (const auto& object : scene.objects) {
    render_object ro;
    ro.name = object.name;
    ro.world_from_object = object.world_from_object;
    ro.linear_world_from_object = glm::mat3(object.world_from_object);
    ro.material = object.material >= 0 ? object.material : default_id;
    const material_data& material = rs->materials[ro.material];
    ro.detail = resolve_detail(material, options.detail);
    // A vector displacement map can only move the surface (bump and normal modes read the height map).
    if (material.vector_displacement.texture >= 0 && ro.detail != detail_mode::displacement)
      log_warning(scene.path + ": object '" + object.name + "': its material '" + material.name +
                  "' has a vector_displacement map, which only the displacement detail uses; the detail here is " +
                  enum_to_name(ro.detail) + " (set the material's \"detail\": \"displacement\", or --detail displacement)");
    ro.shape = object.shape;
    if (object.shape == shape_type::bspline_curves) {
      for (const bspline_curve& curve : object.curves) {
        const uint32_t first = uint32_t(ro.curve_points.size()), segments = uint32_t(curve.points.size() - 3);
        for (size_t k = 0; k < curve.points.size(); ++k) ro.curve_points.push_back(glm::vec4(curve.points[k], curve.radii[k]));
        for (uint32_t k = 0; k < segments; ++k)
          ro.curve_segments.push_back(first + k), ro.segment_along.push_back({float(k), float(segments)});
      }
      if (ro.detail != detail_mode::none)
        log_warning("object '" + object.name + "': curves take no surface detail; its material's detail is ignored");
      ro.detail = detail_mode::none;
      rs->objects.push_back(std::move(ro));
      continue;
    }
    const polygon_mesh* cage = object.shape == shape_type::mesh ? &scene.meshes[object.mesh] : nullptr;  // shapes: none
    subdivision_settings subdivision = object.subdivision;
    displacement_settings displacement;
    if (ro.detail == detail_mode::displacement) {
      const std::vector<texture_binding>& textures = rs->textures;
      displacement.displace = [&material, &textures](const displacement_input& in) {
        return displace(material, textures, in);
      };
      if (displacement_log* log = options.record_displacement)
        displacement.displace = [log, shade = displacement.displace, id = ro.material](const displacement_input& in) {
          {
            std::lock_guard<std::mutex> lock(log->mutex);
            log->calls.emplace_back(id, in);
          }
          return shade(in);
        };
      // A vector displacement tears at UV seams, where each face's own frame and texels move a shared
      // point differently (its one owner places it): a neighbour's analytic normal there belongs to
      // another surface (dark streaks along the seams, measured). Normals from the displaced triangles
      // follow the geometry as placed. So do they for a `closest` height map: its steps have no slope
      // to make an analytic normal of, and their walls would shade as flat as the treads.
      const bool stepped_height = material.height.texture >= 0 &&
                                  rs->textures[size_t(material.height.texture)].interpolation == texture_interpolation::closest;
      displacement.normals = material.smooth_displaced_normals || material.vector_displacement.texture >= 0 || stepped_height
                                 ? displaced_normals::smooth
                                 : displaced_normals::analytic;
      // A plain mesh is displaced on its own flat patches: a bilinear "subdivision" diced for the view.
      if (subdivision.scheme == subdivision_scheme::none) subdivision.scheme = subdivision_scheme::bilinear;
    }
    ro.subdivided = subdivision.scheme != subdivision_scheme::none || object.shape != shape_type::mesh;
    ro.cage = cage;
    ro.subdivision = subdivision;
    bool wants_embree = ro.cage && ro.subdivided && object.subdivision.scheme != subdivision_scheme::none &&
                        options.backend == subdivision_backend::embree;
    if (wants_embree) {
      const std::map<std::pair<int, int>, cage_edge> edges = cage_edges(*cage);
      std::string refusal = embree_refusal(*cage, edges, subdivision, material, object.world_from_object);
      if (refusal.empty()) ro.embree_subdivision = true;
      else log_warning("object '" + object.name + "': " + refusal + "; it is tessellated by OpenSubdiv instead");
      if (std::string differences = refusal.empty() ? embree_differences(*cage, edges, subdivision) : ""; !differences.empty())
        log_warning("object '" + object.name + "': Embree's subdivision surface differs from OpenSubdiv's here: " + differences);
    }
    ro.displace = displacement.displace;
    ro.smooth_displaced = displacement.normals == displaced_normals::smooth;
    rs->objects.push_back(std::move(ro));
  }

  // The triangle budget (render.max_triangles): count what each object would make, and when the total
  // is over, coarsen the dicing of the adaptive objects that make the excess (those above a fair
  // share of the budget), rather than exhaust memory.
  std::vector<dicing_settings> dicing(rs->objects.size(), options.dicing);
  for (size_t i = 0; i < dicing.size(); ++i) {
    dicing[i].patch_data = false;  // rendering interpolates only the rest
    dicing[i].tangents = rs->objects[i].detail == detail_mode::normal;
  }
  // Each diced object is measured once (its edges' lengths on screen); counting and dicing reuse that.
  std::vector<std::unique_ptr<measured_surface>> measured(rs->objects.size());
  for (size_t i = 0; i < measured.size(); ++i) {
    const render_object& ro = rs->objects[i];
    const object_data& object = scene.objects[i];
    if (!ro.subdivided || ro.subdivision.method == subdivision_method::lecture || ro.shape == shape_type::bspline_curves) continue;
    displacement_settings displacement{ro.displace, ro.smooth_displaced ? displaced_normals::smooth : displaced_normals::analytic};
    const dicing_view view{&rs->camera, object.world_from_object};
    measured[i] = std::make_unique<measured_surface>(
        ro.cage ? measure_subdivision(*ro.cage, ro.subdivision, dicing[i], view, ro.name, displacement)
                : measure_patches(object_patches(scene, object), ro.subdivision, dicing[i], view, displacement));
  }
  {
    std::vector<uint64_t> counts(rs->objects.size(), 0);
    auto count = [&](size_t i) { return measured[i] ? count_triangles(*measured[i], dicing[i]) : uint64_t(0); };
    uint64_t total = 0;
    for (size_t i = 0; i < counts.size(); ++i) total += counts[i] = count(i);
    const uint64_t budget = scene.render.max_triangles;
    const std::vector<uint64_t> first_counts = counts;
    const uint64_t first_total = total;
    std::vector<float> first_rates(counts.size());
    for (size_t i = 0; i < counts.size(); ++i) first_rates[i] = dicing[i].dicing_rate;
    bool at_floor = false;  // coarser rates no longer remove triangles: one quad per cage face
    for (int attempt = 0; total > budget && attempt < 8 && !at_floor; ++attempt) {
      std::vector<float> rates_before(counts.size());
      for (size_t i = 0; i < counts.size(); ++i) rates_before[i] = dicing[i].dicing_rate;
      const double share = double(budget) / double(counts.size());
      uint64_t heavy = 0, light = 0;
      for (size_t i = 0; i < counts.size(); ++i)
        (rs->objects[i].subdivision.adaptive && double(counts[i]) > share ? heavy : light) += counts[i];
      // Triangles go as 1 / rate^2: shrink the heavy objects' part to what leaves 10% of room.
      double room = double(budget) * 0.9 - double(light);
      double factor = heavy > 0 && room > 0 ? std::max(1.25, std::sqrt(double(heavy) / room)) : 0;
      if (factor == 0) break;  // the excess is in objects with a fixed level
      for (size_t i = 0; i < counts.size(); ++i) {
        if (!(rs->objects[i].subdivision.adaptive && double(counts[i]) > share)) continue;
        dicing[i].dicing_rate = float(dicing[i].dicing_rate * factor);
        counts[i] = count(i);
      }
      const uint64_t previous = total;
      total = 0;
      for (uint64_t c : counts) total += c;
      at_floor = total >= previous;
      if (at_floor)  // nothing gained: keep the rates that last did
        for (size_t i = 0; i < counts.size(); ++i) dicing[i].dicing_rate = rates_before[i];
    }
    // One warning per coarsened object, from where it started to where it ended.
    for (size_t i = 0; i < counts.size(); ++i)
      if (dicing[i].dicing_rate != first_rates[i])
        log_warning("object '" + rs->objects[i].name + "': " + std::to_string(first_counts[i]) + " triangles, the scene " +
                    std::to_string(first_total) + ", over the budget of " + std::to_string(budget) +
                    " (render.max_triangles): dicing rate " + std::to_string(first_rates[i]) + " -> " +
                    std::to_string(dicing[i].dicing_rate) + " px, " + std::to_string(counts[i]) + " triangles");
    if (total > budget)
      throw scene_error(scene.path, "render.max_triangles",
                        "the tessellation needs " + std::to_string(total) + " triangles even coarsened (" +
                            (at_floor ? "the adaptive objects are down to their cages' own faces"
                                      : "objects with a fixed level are not coarsened") +
                            "): " + (at_floor ? "use coarser cages" : "lower their level") + ", or raise the budget");
  }

  for (size_t i = 0; i < rs->objects.size(); ++i) {
    render_object& ro = rs->objects[i];
    const object_data& object = scene.objects[i];
    const subdivision_settings& subdivision = ro.subdivision;
    ro.normal_world_from_object = glm::transpose(glm::inverse(glm::mat3(object.world_from_object)));
    if (ro.shape == shape_type::bspline_curves) continue;
    if (ro.embree_subdivision) {
      const polygon_mesh& cage = *ro.cage;
      // The same view-dependent edge rates as the OpenSubdiv path, handed to Embree's level buffer.
      auto start = std::chrono::steady_clock::now();
      std::vector<float> corner_px;
      std::vector<int> rates = corner_rates(*measured[i], dicing[i], &corner_px);
      ro.embree_cage = make_embree_cage(cage, subdivision, rates);
      size_t corner = 0;
      double grid_triangles = 0;
      std::vector<char> hole(cage.face_sizes.size(), 0);  // Embree dices no grid there
      for (int h : subdivision.holes)
        if (h >= 0 && size_t(h) < hole.size()) hole[size_t(h)] = 1;
      for (size_t face = 0; face < cage.face_sizes.size(); ++face) {
        const int size = cage.face_sizes[face];
        float mean_rate = 0, dicing_px = 0;
        for (int k = 0; k < size; ++k) mean_rate += float(rates[corner + k]) / size, dicing_px += corner_px[corner + k] / rates[corner + k] / size;
        ro.face_micro_step.push_back(micro_quad_size(&rates[corner], size, true));
        ro.face_dicing_px.push_back(dicing_px);
        // Embree dices a quad into a grid of about rate x rate quads, another face into `size` quads
        // of half the rate.
        if (!hole[face])
          grid_triangles += size == 4 ? 2.0 * mean_rate * mean_rate : size * 2.0 * std::max(1.0f, mean_rate / 2) * std::max(1.0f, mean_rate / 2);
        corner += size;
      }
      ro.tessellation.faces = cage.face_sizes.size();
      ro.tessellation.triangles = size_t(grid_triangles);
      record_edge_rates(*measured[i], dicing[i], ro.tessellation);
      rs->embree_grid_triangles += ro.tessellation.triangles;
      ro.tessellation.seconds = measured[i]->seconds + std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      ro.tessellation.dicing_rate = dicing[i].dicing_rate;
    } else if (measured[i]) {  // a subdivision cage, a parametric shape or Bezier patches
      ro.mesh = dice(*measured[i], dicing[i], &ro.tessellation);
      ro.tessellation.dicing_rate = dicing[i].dicing_rate;
      release_tessellation_bookkeeping(ro.mesh);
    } else if (ro.subdivided && subdivision.method == subdivision_method::lecture)
      ro.mesh = subdivide_lecture(*ro.cage, subdivision, object.name);
    else
      ro.mesh = triangulate_polygons(*ro.cage, subdivision.holes);
    // Normal maps need tangents: the file's (glTF TANGENT) or generated, MikkTSpace-like.
    triangle_mesh& m = ro.mesh;
    if (ro.detail == detail_mode::normal && m.tangents.empty() && !m.uvs.empty() && !m.normals.empty())
      m.tangents = generate_tangents(m.positions, m.normals, m.uvs, m.triangles);
    if (!ro.embree_subdivision) move_mesh_to_world(ro);
    // A finite transform or displacement can still take vertices past a float's range, whose
    // triangles Embree would drop without a word, or past the coordinates Embree traces, where its
    // rays fail (Embree's cages: their vertices, transformed).
    const std::vector<vec3>& points = ro.embree_subdivision ? ro.cage->positions : ro.mesh.positions;
    for (vec3 p : points) {
      if (ro.embree_subdivision) p = vec3(ro.world_from_object * vec4(p, 1));
      if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)))
        throw scene_error(scene.path, "object '" + ro.name + "'",
                          "its transform or displacement takes vertices past a float's range (infinite positions)");
      if (!within_embree_range(p))
        throw scene_error(scene.path, "object '" + ro.name + "'",
                          "a vertex lies more than 1e18 from the origin, beyond the coordinates Embree traces");
    }
    rs->triangle_count += ro.mesh.triangles.size();
    measured[i].reset();  // its refiner and Bfr factories are done with
  }

  // Normal mode without a normal map: each object gets a bake of its own displaced surface.
  for (render_object& ro : rs->objects) {
    const material_data& material = rs->materials[size_t(ro.material)];
    if (ro.detail != detail_mode::normal || material.normal_map.texture >= 0 || !displaces(material)) continue;
    if (ro.cage && !ro.cage->face_uvs.empty()) ro.baked_normal_map = baked_normal_map(*rs, ro, material);
    else if (!ro.cage && ro.shape != shape_type::bspline_curves)
      log_warning("object '" + ro.name + "': normal mode bakes subdivision cages only; give the material a normal_map "
                  "(relief bake-normal) or use bump");
  }

  for (size_t i = 0; i < rs->objects.size(); ++i) {
    const render_object& ro = rs->objects[i];
    if (ro.shape == shape_type::bspline_curves) {
      rs->embree->add_curve_object(ro.curve_points, ro.curve_segments, ro.world_from_object);
      continue;
    }
    if (!ro.embree_subdivision) {
      rs->embree->add_object(ro.mesh);  // in world space (move_mesh_to_world)
      continue;
    }
    subdivision_displacement displace;
    if (ro.displace)
      displace = [&ro, &scene](unsigned face, const subdivision_point& q) {
        const vec3 p = ro.displace(embree_displacement_input(ro, face, q)).p;
        // As the tessellated objects' vertices are checked: Embree dropped the object past a float's
        // range without a word, and rays from points past 1e18 aborted the render.
        if (!within_embree_range(vec3(ro.world_from_object * vec4(p, 1))))
          throw scene_error(scene.path, "object '" + ro.name + "'",
                            "its displacement takes vertices more than 1e18 from the origin, beyond the coordinates "
                            "Embree traces (or past a float's range)");
        return p;
      };
    rs->embree->add_subdivision_object(ro.embree_cage, ro.world_from_object, displace);
  }
  rs->embree->commit();
  for (const auto& ro : rs->objects) rs->has_cutouts = rs->has_cutouts || has_cutout(rs->materials[ro.material]);
  vec3 lo, hi;
  scene_bounds(scene, lo, hi);
  const float size = glm::length(hi - lo);
  if (size > 0 && size < 1) rs->ray_offset_floor = size;
  rs->lights = build_light_table(*rs);
  return rs;
}

static vec3 unit_normal(vec3 dpdu, vec3 dpdv, vec3 fallback) { return unit_or(glm::cross(dpdu, dpdv), fallback); }

displacement_input embree_displacement_input(const render_object& object, unsigned face, const subdivision_point& q) {
  vec3 n = unit_normal(q.dpdu, q.dpdv, vec3(0, 0, 1));
  vec2 step = face < object.face_micro_step.size() ? object.face_micro_step[face] : vec2(0);
  return limit_displacement_input(q.p, n, q.dpdu, q.dpdv, q.dpduu, q.dpduv, q.dpdvv, q.uv,
                                  q.has_uv ? q.duv_du : vec2(1, 0), q.has_uv ? q.duv_dv : vec2(0, 1), step);
}

// What every kind of hit starts from: which object, primitive and material, and the position from
// the ray (exact along the ray; the barycentric or limit-surface point can drift off it).
static surface_point hit_point(const render_scene& rs, const ray_hit& hit, vec3 origin, vec3 direction) {
  surface_point sp;
  sp.object = hit.object;
  sp.triangle = hit.triangle;
  sp.material = rs.objects[hit.object].material;
  sp.position = origin + direction * hit.t;
  return sp;
}

// A hit on an Embree subdivision object: everything from the limit surface at Embree's (face, u, v).
// rtcInterpolate knows nothing of displacement, so displaced objects run the displacement shader again
// for the displaced surface's derivatives, and shade with its analytic normal.
static surface_point embree_surface_point(const render_scene& rs, const ray_hit& hit, vec3 origin, vec3 direction) {
  const render_object& object = rs.objects[hit.object];
  surface_point sp = hit_point(rs, hit, origin, direction);
  subdivision_point q = rs.embree->evaluate_subdivision(hit.object, unsigned(hit.triangle), hit.b1, hit.b2);
  displacement_input in = embree_displacement_input(object, unsigned(hit.triangle), q);
  vec3 n = in.n, dpdu = q.dpdu, dpdv = q.dpdv, limit = q.p;
  if (object.displace) {
    displacement_output moved = object.displace(in);
    limit = moved.p;
    vec3 displaced = unit_normal(moved.dpdu, moved.dpdv, n);
    n = glm::dot(displaced, n) >= 0 ? displaced : -displaced;
    dpdu = moved.dpdu, dpdv = moved.dpdv;
    sp.displacement = moved.amount;
  }
  const glm::mat3 linear(object.world_from_object);
  sp.limit_position = vec3(object.world_from_object * vec4(limit, 1));
  vec3 n_world = glm::normalize(object.normal_world_from_object * n);
  // Embree's normal of the micro-triangle hit, turned to the limit surface's side.
  const vec3 ng = unit_or(object.normal_world_from_object * hit.ng, n_world);
  sp.geometric_normal = glm::dot(ng, n_world) >= 0 ? ng : -ng;
  sp.shading_normal = n_world;
  vec3 dpdu_world = linear * dpdu, dpdv_world = linear * dpdv;
  if (q.has_uv) {
    sp.uv = q.uv;
    vec3 dp_ds, dp_dt;
    if (uv_derivatives(dpdu_world, dpdv_world, q.duv_du, q.duv_dv, dp_ds, dp_dt)) sp.dp_du = dp_ds, sp.dp_dv = dp_dt;
    vec3 dn_ds, dn_dt;
    if (uv_derivatives(object.normal_world_from_object * in.dndu, object.normal_world_from_object * in.dndv, q.duv_du,
                       q.duv_dv, dn_ds, dn_dt))
      sp.dn_du = dn_ds, sp.dn_dv = dn_dt;
    sp.tangent = uv_aligned_tangent(n_world, dpdu_world, dpdv_world, q.duv_du, q.duv_dv);
  }
  sp.barycentric = {1 - hit.b1 - hit.b2, hit.b1, hit.b2};
  return sp;
}

// A hit on a round curve: Embree's normal of the tube, u along the curve, the tangent as dP/du.
static surface_point curve_surface_point(const render_scene& rs, const ray_hit& hit, vec3 origin, vec3 direction) {
  const render_object& object = rs.objects[hit.object];
  surface_point sp = hit_point(rs, hit, origin, direction);
  sp.geometric_normal = sp.shading_normal = unit_or(object.normal_world_from_object * hit.ng, -direction);
  glm::vec4 p, dp;
  rs.embree->evaluate_curve(hit.object, unsigned(hit.triangle), hit.b1, p, dp);
  const vec2 along = object.segment_along[size_t(hit.triangle)];
  sp.uv = {(along.x + hit.b1) / along.y, hit.b2};
  sp.dp_du = glm::mat3(object.world_from_object) * vec3(dp) * along.y;
  sp.barycentric = {1 - hit.b1, hit.b1, 0};
  return sp;
}

surface_point make_surface_point(const render_scene& rs, const ray_hit& hit, vec3 origin, vec3 direction) {
  const render_object& object = rs.objects[hit.object];
  if (object.embree_subdivision) return embree_surface_point(rs, hit, origin, direction);
  if (object.shape == shape_type::bspline_curves) return curve_surface_point(rs, hit, origin, direction);
  const triangle_mesh& mesh = object.mesh;
  const glm::uvec3& tri = mesh.triangles[hit.triangle];
  float b0 = 1 - hit.b1 - hit.b2;
  surface_point sp = hit_point(rs, hit, origin, direction);
  // Triangle meshes are in world space (move_mesh_to_world).
  vec3 p0 = mesh.positions[tri[0]], p1 = mesh.positions[tri[1]], p2 = mesh.positions[tri[2]];
  sp.geometric_normal = unit_or(object.winding * glm::cross(p1 - p0, p2 - p0), -direction);
  sp.shading_normal = sp.geometric_normal;
  if (!mesh.normals.empty()) {
    vec3 ns = mesh.normals[tri[0]] * b0 + mesh.normals[tri[1]] * hit.b1 + mesh.normals[tri[2]] * hit.b2;
    float ns_length = glm::length(ns);
    if (ns_length > 0 && std::isfinite(ns_length)) {
      ns /= ns_length;
      // Keep the shading normal on the geometric normal's side as wound.
      sp.shading_normal = glm::dot(ns, sp.geometric_normal) >= 0 ? ns : -ns;
    }
  }
  if (!mesh.colors.empty())
    sp.color = mesh.colors[tri[0]] * b0 + mesh.colors[tri[1]] * hit.b1 + mesh.colors[tri[2]] * hit.b2;
  if (!mesh.uvs.empty()) {
    vec2 t0 = mesh.uvs[tri[0]], t1 = mesh.uvs[tri[1]], t2 = mesh.uvs[tri[2]];
    sp.uv = t0 * b0 + t1 * hit.b1 + t2 * hit.b2;
    vec3 e1 = p1 - p0, e2 = p2 - p0;
    vec2 d1 = t1 - t0, d2 = t2 - t0;
    float det = d1.x * d2.y - d1.y * d2.x;
    if (std::abs(det) > 1e-20f) {
      sp.dp_du = (e1 * d2.y - e2 * d1.y) / det;
      sp.dp_dv = (e2 * d1.x - e1 * d2.x) / det;
      if (!mesh.normals.empty()) {
        vec3 m1 = mesh.normals[tri[1]] - mesh.normals[tri[0]];
        vec3 m2 = mesh.normals[tri[2]] - mesh.normals[tri[0]];
        sp.dn_du = (m1 * d2.y - m2 * d1.y) / det;
        sp.dn_dv = (m2 * d1.x - m1 * d2.x) / det;
      }
    }
  }
  sp.barycentric = {b0, hit.b1, hit.b2};
  if (!mesh.tangents.empty()) {
    glm::vec4 t = mesh.tangents[tri[0]] * b0 + mesh.tangents[tri[1]] * hit.b1 + mesh.tangents[tri[2]] * hit.b2;
    sp.tangent = glm::vec4(vec3(t), mesh.tangents[tri[0]].w < 0 ? -1.0f : 1.0f);
  }
  if (!mesh.displacement.empty())
    sp.displacement = mesh.displacement[tri[0]] * b0 + mesh.displacement[tri[1]] * hit.b1 + mesh.displacement[tri[2]] * hit.b2;
  return sp;
}

float object_height_scale(const render_object& object, vec3 n) {
  return glm::length(glm::transpose(object.linear_world_from_object) * n);
}

texture_footprint footprint_at(const surface_point& sp, vec3 direction, float width) {
  texture_footprint f;
  if (!(width > 0) || sp.dp_du == vec3(0)) return f;
  vec3 n = sp.geometric_normal;
  float cosine = std::max(std::abs(glm::dot(direction, n)), 0.02f);  // OIIO's anisotropy tops out anyway
  vec3 along = direction - glm::dot(direction, n) * n;
  along = glm::length(along) > 1e-6f ? glm::normalize(along) : glm::normalize(sp.dp_du);
  vec3 across = glm::cross(n, along);
  // World offsets to UV offsets: least squares on [dp_du dp_dv] (exact in the triangle's plane).
  float a = glm::dot(sp.dp_du, sp.dp_du), b = glm::dot(sp.dp_du, sp.dp_dv), c = glm::dot(sp.dp_dv, sp.dp_dv);
  float det = a * c - b * b;
  if (!(det > 0)) return f;
  auto to_uv = [&](vec3 w) {
    float r0 = glm::dot(sp.dp_du, w), r1 = glm::dot(sp.dp_dv, w);
    return vec2(c * r0 - b * r1, a * r1 - b * r0) / det;
  };
  f.duv_dx = to_uv(along * (width / cosine));
  f.duv_dy = to_uv(across * width);
  return f;
}

float triangle_dicing_px(const render_scene& rs, int object_index, int triangle) {
  const render_object& object = rs.objects[size_t(object_index)];
  if (object.embree_subdivision) return object.face_dicing_px[size_t(triangle)];
  if (object.shape == shape_type::bspline_curves) return 0;  // not diced
  const glm::uvec3& tri = object.mesh.triangles[size_t(triangle)];
  vec3 world[4];  // triangle meshes are in world space (move_mesh_to_world)
  for (int k = 0; k < 3; ++k) world[k] = object.mesh.positions[tri[k]];
  world[3] = world[0];
  // A triangle hit is on screen, even when its corners are not (a large one seen from near by): in
  // front of the camera its edges project as they are, however far past the frame they reach. The
  // dicer's off-screen estimate (the length at the nearest corner's distance) made a 20-unit edge
  // 5 units away 7.9 px for 21.
  const camera_model& camera = rs.camera;
  glm::vec2 raster[4];
  bool in_front = true;
  for (int k = 0; k < 4 && in_front; ++k) {
    const vec3 q = camera_space(camera, world[k]);
    in_front = q.z > 1e-6f;
    raster[k] = film_position(camera, q);
  }
  if (!in_front) return projected_length_px(camera, world, 4, 1) / 3;
  return (glm::length(raster[1] - raster[0]) + glm::length(raster[2] - raster[1]) + glm::length(raster[3] - raster[2])) / 3;
}

}  // namespace relief
