#include "scene_info.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <map>
#include <sstream>

namespace relief {

cage_stats compute_cage_stats(const polygon_mesh& cage, const subdivision_settings& settings) {
  cage_stats s;
  s.vertices = cage.positions.size();
  bool all_triangles = true;
  std::map<std::pair<int, int>, int> edge_uses;
  for (size_t f = 0, offset = 0; f < cage.face_sizes.size(); offset += cage.face_sizes[f++]) {
    int n = cage.face_sizes[f];
    ++s.faces_by_arity[n];
    all_triangles = all_triangles && n == 3;
    for (int k = 0; k < n; ++k) {
      int a = cage.face_vertices[offset + k], b = cage.face_vertices[offset + (k + 1) % n];
      ++edge_uses[{std::min(a, b), std::max(a, b)}];
    }
  }
  std::vector<int> valence(s.vertices, 0);
  std::vector<bool> on_boundary(s.vertices, false);
  for (const auto& [edge, uses] : edge_uses) {
    ++valence[edge.first], ++valence[edge.second];
    if (uses == 1) ++s.boundary_edges, on_boundary[edge.first] = on_boundary[edge.second] = true;
    if (uses > 2) ++s.nonmanifold_edges;
  }
  s.edges = edge_uses.size();
  int regular = all_triangles ? 6 : 4;
  for (size_t v = 0; v < s.vertices; ++v)
    if (valence[v] > 0 && !on_boundary[v] && valence[v] != regular) ++s.extraordinary_vertices;
  s.creases = settings.creases.size();
  s.corners = settings.corners.size();
  s.holes = settings.holes.size();
  return s;
}

size_t mesh_bytes(const triangle_mesh& m) {
  auto bytes = [](const auto& v) { return v.size() * sizeof(v[0]); };
  return bytes(m.positions) + bytes(m.normals) + bytes(m.uvs) + bytes(m.tangents) + bytes(m.triangles) +
         bytes(m.triangle_faces) + bytes(m.dpdu) + bytes(m.dpdv) + bytes(m.patch_coords) + bytes(m.point_ids);
}

static nlohmann::json object_json(const scene_data& scene, const render_object& ro, size_t index, int max_level_override) {
  const object_data& object = scene.objects[index];
  cage_stats c = object.shape == shape_type::mesh ? compute_cage_stats(scene.meshes[object.mesh], object.subdivision) : cage_stats{};
  nlohmann::json faces = nlohmann::json::object();
  for (const auto& [arity, count] : c.faces_by_arity) faces[std::to_string(arity)] = count;
  nlohmann::json j = {
      {"name", ro.name},
      {"scheme", object.shape == shape_type::mesh ? enum_to_name(object.subdivision.scheme) : enum_to_name(object.shape)},
      {"cage", {{"vertices", c.vertices}, {"faces_by_arity", faces}, {"edges", c.edges},
                {"boundary_edges", c.boundary_edges}, {"nonmanifold_edges", c.nonmanifold_edges},
                {"extraordinary_vertices", c.extraordinary_vertices}, {"creases", c.creases},
                {"corners", c.corners}, {"holes", c.holes}}},
      {"backend", ro.embree_subdivision ? "embree" : "osd"},
      {"vertices", ro.mesh.positions.size()},
      {"triangles", ro.embree_subdivision ? ro.tessellation.triangles : ro.mesh.triangles.size()},
      {"memory_bytes", mesh_bytes(ro.mesh)}};
  if (object.shape == shape_type::bezier_patches) j["patches"] = scene.patch_sets[size_t(object.patches)].patches.size();
  if (object.shape == shape_type::bspline_curves) j["curves"] = object.curves.size(), j["curve_segments"] = ro.curve_segments.size();
  if (ro.subdivided) {
    const tessellation_stats& t = ro.tessellation;
    // --max-level replaces every object's max_level: shown as the cap the rates were diced under.
    const int max_level = max_level_override >= 0 ? max_level_override : object.subdivision.max_level;
    j["tessellation"] = {{"adaptive", object.subdivision.adaptive}, {"level", object.subdivision.level},
                         {"max_level", max_level}, {"dicing_rate", t.dicing_rate}, {"min_rate", t.min_rate},
                         {"median_rate", t.median_rate}, {"max_rate", t.max_rate}, {"limit_points", t.points},
                         {"evaluated_vertices", t.evaluated},
                         {"faces_without_surface", t.faces_without_surface}, {"seconds", t.seconds}};
  }
  return j;
}

// The camera's projection, its extent (yfov or ortho_height) and its clip planes: what decides what a
// render sees besides the film. far_clip is null without one.
static nlohmann::json camera_json(const camera_data& camera) {
  nlohmann::json j = {{"projection", enum_to_name(camera.projection)}};
  if (camera.projection == camera_projection::orthographic) j["ortho_height"] = camera.ortho_height;
  else j["yfov"] = camera.yfov;
  j["near_clip"] = camera.near_clip;
  j["far_clip"] = camera.far_clip > 0 ? nlohmann::json(camera.far_clip) : nlohmann::json(nullptr);
  return j;
}

std::string scene_info_json(const scene_data& scene, const render_scene& rs, double prepare_seconds, int max_level_override) {
  nlohmann::json objects = nlohmann::json::array();
  size_t vertices = 0, triangles = 0, bytes = 0;
  for (size_t i = 0; i < rs.objects.size(); ++i) {
    objects.push_back(object_json(scene, rs.objects[i], i, max_level_override));
    vertices += rs.objects[i].mesh.positions.size();
    // The objects' own counts (Embree's objects: their grids' estimate), so the total is their sum.
    triangles += objects.back()["triangles"].get<size_t>();
    bytes += mesh_bytes(rs.objects[i].mesh);
  }
  nlohmann::json j = {{"scene", scene.path},
                      {"film", {{"width", rs.camera.width}, {"height", rs.camera.height}}},
                      {"camera", camera_json(scene.camera.value_or(camera_data{}))},
                      {"dicing_rate", scene.render.dicing_rate},
                      {"objects", objects},
                      {"totals", {{"vertices", vertices}, {"triangles", triangles},
                                  {"embree_grid_triangles", rs.embree_grid_triangles}, {"memory_bytes", bytes},
                                  {"prepare_seconds", prepare_seconds}}}};
  return j.dump(2) + "\n";
}

std::string scene_info_text(const scene_data& scene, const render_scene& rs, double prepare_seconds, int max_level_override) {
  nlohmann::json j = nlohmann::json::parse(scene_info_json(scene, rs, prepare_seconds, max_level_override));
  std::ostringstream out;
  out << scene.path << ": " << rs.camera.width << "x" << rs.camera.height << ", dicing rate "
      << scene.render.dicing_rate << " px\n";
  const auto& camera = j["camera"];
  out << "  camera: " << camera["projection"].get<std::string>();
  if (camera.contains("yfov")) out << ", yfov " << camera["yfov"].get<float>() << " degrees";
  else out << ", ortho_height " << camera["ortho_height"].get<float>();
  out << ", near clip " << camera["near_clip"].get<float>() << ", far clip ";
  if (camera["far_clip"].is_null()) out << "none";
  else out << camera["far_clip"].get<float>();
  out << "\n";
  for (const auto& o : j["objects"]) {
    const auto& c = o["cage"];
    out << "  " << o["name"].get<std::string>() << " (" << o["scheme"].get<std::string>() << ")\n";
    if (o.contains("patches")) out << "    " << o["patches"] << " patches\n";
    if (o.contains("curves")) out << "    " << o["curves"] << " curves, " << o["curve_segments"] << " segments (Embree round curves)\n";
    if (c["vertices"] != 0) {
      out << "    cage: " << c["vertices"] << " vertices, faces";
      for (const auto& [arity, count] : c["faces_by_arity"].items()) out << " " << count << "x" << arity;
      out << ", " << c["extraordinary_vertices"] << " extraordinary, " << c["boundary_edges"] << " boundary edges, "
          << c["creases"] << " creases, " << c["corners"] << " corners, " << c["holes"] << " holes\n";
    }
    if (o.contains("curves")) continue;
    if (o["backend"] == "embree")
      out << "    Embree subdivision geometry: ~" << o["triangles"] << " triangles in its grids (estimated)";
    else
      out << "    mesh: " << o["vertices"] << " vertices, " << o["triangles"] << " triangles, "
          << o["memory_bytes"].get<size_t>() / 1024 << " KiB";
    if (o.contains("tessellation")) {
      const auto& t = o["tessellation"];
      char line[160];
      std::snprintf(line, sizeof line, "; edge rates %d / %d / %d (min / median / max), %.3f s",
                    t["min_rate"].get<int>(), t["median_rate"].get<int>(), t["max_rate"].get<int>(),
                    t["seconds"].get<double>());
      out << line;
      // The triangle budget coarsens the dicing of the objects that make the excess: said per object.
      if (t["adaptive"].get<bool>() && t["dicing_rate"].get<float>() != j["dicing_rate"].get<float>())
        out << "; diced at " << t["dicing_rate"].get<float>() << " px (render.max_triangles)";
    }
    out << "\n";
  }
  const auto& totals = j["totals"];
  out << "  total: " << totals["vertices"] << " vertices, " << totals["triangles"] << " triangles";
  if (totals["embree_grid_triangles"] != 0) out << " (~" << totals["embree_grid_triangles"] << " of them in Embree subdivision grids, estimated)";
  out << ", "
      << totals["memory_bytes"].get<size_t>() / (1024 * 1024) << " MiB of meshes, prepared in "
      << totals["prepare_seconds"].get<double>() << " s\n";
  return out.str();
}

}  // namespace relief
