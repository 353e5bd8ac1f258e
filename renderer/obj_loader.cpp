#include "obj_loader.h"

#include "log.h"
#include "read_file.h"

#include "scene_error.h"

#include <tiny_obj_loader.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <vector>

namespace relief {

// OpenSubdiv's shape tags (OpenSubdiv regression/shapes, `t NAME nint/nfloat/nstring ...`), `line` of
// the file.
static void read_tag(const tinyobj::tag_t& tag, const std::string& path, int line, subdivision_tags& tags) {
  auto where = "line " + std::to_string(line) + ": tag '" + tag.name + "'";
  auto need = [&](bool ok, const char* what) {
    if (!ok) throw scene_error(path, where, what);
  };
  const auto& ints = tag.intValues;
  const auto& floats = tag.floatValues;
  if (tag.name == "crease") {
    need(ints.size() >= 2 && ints.size() % 2 == 0, "crease needs pairs of vertex indices");
    size_t pairs = ints.size() / 2;
    need(floats.size() == 1 || floats.size() == pairs, "crease needs one sharpness per edge");
    for (size_t i = 0; i < pairs; ++i)
      tags.creases.push_back({ints[2 * i], ints[2 * i + 1], float(floats[floats.size() == 1 ? 0 : i])});
  } else if (tag.name == "corner") {
    need(!ints.empty(), "corner needs vertex indices");
    need(floats.size() == 1 || floats.size() == ints.size(), "corner needs one sharpness per vertex");
    for (size_t i = 0; i < ints.size(); ++i)
      tags.corners.push_back({ints[i], float(floats[floats.size() == 1 ? 0 : i])});
  } else if (tag.name == "hole") {
    tags.holes.insert(tags.holes.end(), ints.begin(), ints.end());
  } else if (tag.name == "interpolateboundary") {
    need(ints.size() == 1 && ints[0] >= 0 && ints[0] <= 2, "interpolateboundary needs 0, 1 or 2");
    const boundary_interpolation modes[] = {boundary_interpolation::none,
                                            boundary_interpolation::edge_and_corner,
                                            boundary_interpolation::edge_only};
    tags.boundary = modes[ints[0]];
  } else if (tag.name == "facevaryinginterpolateboundary") {
    // OpenSubdiv's Sdc::Options::FVarLinearInterpolation order.
    const uv_interpolation modes[] = {uv_interpolation::none,          uv_interpolation::corners_only,
                                      uv_interpolation::corners_plus1, uv_interpolation::corners_plus2,
                                      uv_interpolation::boundaries,    uv_interpolation::all};
    need(ints.size() == 1 && ints[0] >= 0 && ints[0] <= 5, "facevaryinginterpolateboundary needs 0..5");
    tags.uv_interp = modes[ints[0]];
  } else if (tag.name == "creasemethod") {
    need(tag.stringValues.size() == 1, "creasemethod needs one string");
    const std::string& s = tag.stringValues[0];
    if (s == "normal" || s == "uniform") tags.creasing = crease_method::uniform;
    else if (s == "chaikin") tags.creasing = crease_method::chaikin;
    else throw scene_error(path, where, "unknown crease method '" + s + "'");
  } else if (tag.name == "smoothtriangles") {
    need(tag.stringValues.size() == 1, "smoothtriangles needs one string");
    const std::string& s = tag.stringValues[0];
    if (s == "catmark") tags.triangles = triangle_subdivision::catmark;
    else if (s == "smooth") tags.triangles = triangle_subdivision::smooth;
    else throw scene_error(path, where, "unknown triangle rule '" + s + "'");
  } else {
    throw scene_error(path, where, "unknown OpenSubdiv tag");
  }
}

// OBJ's comments run from `#` to the end of the line, and a line ending in `\` goes on in the next;
// tinyobjloader knows only whole-line comments ("v 1 1 1 # c0" read '#' as a coordinate) and no
// continued lines. Both are undone here for it and the checks alike (the comment goes first: a `\`
// in a comment continues nothing): a continued line is joined into its first line, and the line
// breaks it took go after it, so later lines keep their numbers.
static std::string without_comments_and_continuations(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  size_t joined = 0;  // line breaks taken by the continued line being built
  for (size_t begin = 0; begin < text.size();) {
    const size_t end = std::min(text.find('\n', begin), text.size());
    const size_t content_end = size_t(std::find(text.begin() + long(begin), text.begin() + long(end), '#') - text.begin());
    size_t last = content_end;
    while (last > begin && (text[last - 1] == ' ' || text[last - 1] == '\t' || text[last - 1] == '\r')) --last;
    if (last > begin && text[last - 1] == '\\') {  // the next line goes on here (the file's last line has none)
      out.append(text, begin, last - 1 - begin);
      out += ' ';
      joined += end < text.size();
    } else {
      out.append(text, begin, content_end - begin);
      out.append(joined + (end < text.size()), '\n');
      joined = 0;
    }
    begin = end + 1;
  }
  out.append(joined, '\n');
  return out;
}

// tinyobjloader reads "nan" or "inf" as 0 and a number past a float's range as inf, wraps face
// indices and sizes, takes a negative index past the start for "none" (the normals were dropped) or
// for another index (-50 was named -46), and reads tags past their line, all without a word: the
// numbers of v, vt and vn lines, faces' indices and sizes, and tags are checked in the text first. The tags are read here too, once and in
// the file's order: tinyobjloader copies the tags read so far into each group with faces, so tags
// after the last face (an empty `g tags`) were lost and tags before it repeated in every later group.
static subdivision_tags check_lines_and_read_tags(const std::string& text, const std::string& path) {
  // A scan of the text without streams: the check added 0.1-0.5 s to a 20 MB cage when it built one
  // per line.
  subdivision_tags tags;
  struct index_kind {
    const char *name, *plural;
    size_t count;             // lines read so far: a negative index counts back from here
    long long largest;        // the largest positive index, checked against the file's count at its end
    std::string largest_text;
    int largest_line;
  } kinds[3] = {{"vertex", "vertices", 0, 0, "", 0}, {"texture coordinate", "texture coordinates", 0, 0, "", 0},
                {"normal", "normals", 0, 0, "", 0}};  // f v/vt/vn
  auto has = [](const index_kind& kind, size_t count) { return std::to_string(count) + " " + (count == 1 ? kind.name : kind.plural); };
  std::vector<std::string> tokens;
  int number = 0;
  for (size_t line_begin = 0; line_begin < text.size();) {
    const size_t line_end = std::min(text.find('\n', line_begin), text.size());
    ++number;
    tokens.clear();
    for (size_t i = line_begin; i < line_end;) {
      while (i < line_end && (text[i] == ' ' || text[i] == '\t' || text[i] == '\r')) ++i;
      size_t j = i;
      while (j < line_end && text[j] != ' ' && text[j] != '\t' && text[j] != '\r') ++j;
      if (j > i) tokens.emplace_back(text, i, j - i);
      // Only v, vt, vn, f and t lines are checked: past the keyword of any other, stop.
      if (tokens.size() == 1 && tokens[0] != "v" && tokens[0] != "vt" && tokens[0] != "vn" && tokens[0] != "f" && tokens[0] != "t") break;
      i = j;
    }
    line_begin = line_end + 1;
    if (tokens.empty()) continue;
    auto fail = [&](const std::string& problem) { throw scene_error(path, "line " + std::to_string(number), problem); };
    auto check = [&](const std::string& what, const std::string& token) {
      char* end = nullptr;
      double value = std::strtod(token.c_str(), &end);
      if (end == token.c_str() || *end != '\0' || !std::isfinite(value)) fail(what + " '" + token + "' is not a finite number");
      if (token.find_first_of("xX") != std::string::npos) fail(what + " '" + token + "' is not a decimal number");  // tinyobjloader reads 0x10 as 0
      if (!fits_float(value)) fail(what + " '" + token + "' does not fit a 32-bit float");
      return value;
    };
    const std::string& keyword = tokens[0];
    const char* what = keyword == "v" ? "vertex coordinate" : keyword == "vt" ? "texture coordinate" : keyword == "vn" ? "normal component" : nullptr;
    if (what) {
      for (size_t k = 1; k < tokens.size(); ++k) check(what, tokens[k]);
      // tinyobjloader fills a missing coordinate with 0: "v 1 2" would become (1, 2, 0).
      if (keyword != "vt" && tokens.size() < 4) fail(std::string(keyword == "v" ? "a vertex" : "a normal") + " needs 3 numbers, x y z");
      ++kinds[keyword == "v" ? 0 : keyword == "vt" ? 1 : 2].count;
    } else if (keyword == "f") {
      // tinyobjloader keeps a face's size in a byte (300 vertices read as 44) and its indices as
      // wrapping ints (99999999999, 1.5 and 3x all read as some vertex).
      for (size_t k = 1; k < tokens.size(); ++k) {
        const std::string& token = tokens[k];
        size_t part = 0;  // v, v/vt, v//vn, v/vt/vn
        for (size_t begin = 0; begin < token.size(); ++part) {
          const size_t slash = std::min(token.find('/', begin), token.size());
          if (slash > begin) {
            char* end = nullptr;
            errno = 0;
            long long index = std::strtoll(token.c_str() + begin, &end, 10);
            if (end != token.c_str() + slash || errno == ERANGE || index < INT_MIN + 1 || index > INT_MAX)
              fail("face index '" + token + "' is not an integer within 32 bits");
            if (index == 0) fail("face index '" + token + "': OBJ indices start at 1 (or count back from -1)");
            if (part < 3) {  // the index as written, with this line, whichever its sign
              index_kind& kind = kinds[part];
              if (index < 0 && size_t(-index) > kind.count)
                fail(std::string(kind.name) + " index " + token.substr(begin, slash - begin) + " out of range (the file has " +
                     has(kind, kind.count) + " before this line)");
              if (index > kind.largest) kind.largest = index, kind.largest_text = token.substr(begin, slash - begin), kind.largest_line = number;
            }
          }
          begin = slash + 1;
        }
      }
      if (tokens.size() - 1 > 255)
        fail("a face of " + std::to_string(tokens.size() - 1) + " vertices: the OBJ reader (tinyobjloader) takes at most 255");
      // tinyobjloader drops a face of one or two vertices without a word.
      if (tokens.size() - 1 < 3) fail("a face of " + std::to_string(tokens.size() - 1) + " vertices: a face needs at least 3");
    } else if (keyword == "t") {  // t NAME nint/nfloat/nstring ints... floats... strings...
      const std::string name = tokens.size() > 1 ? tokens[1] : "";
      int ints = 0, floats = 0, strings = 0, read = 0;
      if (tokens.size() < 3 || std::sscanf(tokens[2].c_str(), "%d/%d/%d%n", &ints, &floats, &strings, &read) != 3 ||
          size_t(read) != tokens[2].size())
        fail("tag '" + name + "' needs its counts after the name, nint/nfloat/nstring (as in t crease 2/1/0 0 1 10)");
      const std::string& counts = tokens[2];
      // The counts must say the line's values (tinyobjloader read on past the line's end).
      const size_t values = tokens.size() - 3;
      if (ints < 0 || floats < 0 || strings < 0 || size_t(ints) + size_t(floats) + size_t(strings) != values)
        fail("tag '" + name + "': its counts " + counts + " do not match the " + std::to_string(values) + " values on the line");
      tinyobj::tag_t tag;
      tag.name = name;
      // Integers only (tinyobjloader's atoi read index 0.5 as vertex 0).
      for (size_t i = 3; i < 3 + size_t(ints); ++i) {
        char* end = nullptr;
        errno = 0;
        const long long value = std::strtoll(tokens[i].c_str(), &end, 10);
        if (*end != '\0' || end == tokens[i].c_str() || errno == ERANGE || value < INT_MIN || value > INT_MAX)
          fail("tag '" + name + "': index '" + tokens[i] + "' is not an integer within 32 bits");
        tag.intValues.push_back(int(value));
      }
      for (size_t i = 3 + size_t(ints); i < 3 + size_t(ints) + size_t(floats); ++i) {
        const double value = check("tag '" + name + "' value", tokens[i]);
        if (value < 0 && (name == "crease" || name == "corner")) fail("tag '" + name + "': sharpness " + tokens[i] + " is negative");
        tag.floatValues.push_back(tinyobj::real_t(value));
      }
      tag.stringValues.assign(tokens.begin() + 3 + ints + floats, tokens.end());
      read_tag(tag, path, number, tags);
    }
  }
  for (const index_kind& kind : kinds)
    if (size_t(kind.largest) > kind.count)
      throw scene_error(path, "line " + std::to_string(kind.largest_line),
                        std::string(kind.name) + " index " + kind.largest_text + " out of range (the file has " + has(kind, kind.count) + ")");
  return tags;
}

polygon_mesh parse_obj(const std::string& text, const std::string& path) {
  // A file saved as UTF-16 (a Windows editor's "Unicode") has a NUL in every other byte, and read as
  // no faces.
  if (text.rfind("\xFF\xFE", 0) == 0 || text.rfind("\xFE\xFF", 0) == 0)
    throw scene_error(path, "", "the file is UTF-16 (or UTF-32) text; save the OBJ as UTF-8 or ASCII");
  // A UTF-8 byte-order mark made tinyobjloader skip the first line; lone CRs it splits as lines, the
  // checks did not, and a file of valid vertices was refused as "'v' is not a finite number".
  if (!has_unix_lines(text)) return parse_obj(unix_lines(text), path);
  // tinyobjloader stops a line at a NUL byte, and messages quoting the line were cut there.
  if (size_t nul = text.find('\0'); nul != std::string::npos)
    throw scene_error(path, "line " + std::to_string(1 + std::count(text.begin(), text.begin() + long(nul), '\n')),
                      "a NUL byte: an OBJ is text (UTF-16, or binary data?)");
  const bool plain = text.find_first_of("#\\") == std::string::npos;  // then no copy is made
  const std::string stripped = plain ? std::string() : without_comments_and_continuations(text);
  const std::string& obj = plain ? text : stripped;
  subdivision_tags tags = check_lines_and_read_tags(obj, path);
  tinyobj::ObjReaderConfig config;
  config.triangulate = false;  // faces keep their arity: they are a subdivision cage
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  if (!reader.ParseFromString(obj, "", config))
    throw scene_error(path, "", "malformed OBJ: " + reader.Error().substr(0, reader.Error().find_last_not_of("\n") + 1));

  const tinyobj::attrib_t& attrib = reader.GetAttrib();
  polygon_mesh mesh;
  mesh.source = path;
  size_t vertex_count = attrib.vertices.size() / 3;
  mesh.positions.resize(vertex_count);
  for (size_t i = 0; i < vertex_count; ++i) {
    vec3 p = {attrib.vertices[3 * i], attrib.vertices[3 * i + 1], attrib.vertices[3 * i + 2]};
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw scene_error(path, "vertex " + std::to_string(i), "position is not a finite number");
    mesh.positions[i] = p;
  }
  for (size_t i = 0; i + 1 < attrib.texcoords.size(); i += 2)
    mesh.uvs.push_back({attrib.texcoords[i], attrib.texcoords[i + 1]});
  for (size_t i = 0; i + 2 < attrib.normals.size(); i += 3)
    mesh.normals.push_back({attrib.normals[i], attrib.normals[i + 1], attrib.normals[i + 2]});

  bool any_uv = false, all_uv = true, any_normal = false, all_normal = true;
  for (const auto& shape : reader.GetShapes())
    for (const auto& index : shape.mesh.indices) {
      if (index.texcoord_index >= 0) any_uv = true; else all_uv = false;
      if (index.normal_index >= 0) any_normal = true; else all_normal = false;
    }
  if (any_uv && !all_uv)
    throw scene_error(path, "", "some faces have texture coordinates (f v/vt) and others do not");
  // Blender imports such a file, with its own normals where a face has none; a cage here has normals
  // on every face or none. A normal is a shading hint the surface can stand in for, while a missing
  // UV has nothing to stand in for it (its textures): so a warning here, where UVs are an error.
  if (any_normal && !all_normal)
    log_warning(path + ": some faces have normals (f v//vn) and others do not: the normals are ignored, and the surface's own are used");
  bool use_normals = any_normal && all_normal;

  size_t face_base = 0;
  for (const auto& shape : reader.GetShapes()) {
    size_t offset = 0;
    for (size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f) {
      int size = shape.mesh.num_face_vertices[f];
      std::string where = "face " + std::to_string(face_base + f) + " (object '" + shape.name + "')";
      if (size < 3) throw scene_error(path, where, "a face needs at least 3 vertices");
      for (int k = 0; k < size; ++k) {
        const tinyobj::index_t& index = shape.mesh.indices[offset + k];
        // The scan named any index out of range, as written and with its line; this guards the mesh.
        if (index.vertex_index < 0 || size_t(index.vertex_index) >= vertex_count ||
            (any_uv && size_t(index.texcoord_index) >= mesh.uvs.size()) ||
            (use_normals && size_t(index.normal_index) >= mesh.normals.size()))
          throw scene_error(path, where, "an index out of range");
        mesh.face_vertices.push_back(index.vertex_index);
        if (any_uv) mesh.face_uvs.push_back(index.texcoord_index);
        if (use_normals) mesh.face_normals.push_back(index.normal_index);
      }
      offset += size;
      mesh.face_sizes.push_back(size);
    }
    face_base += shape.mesh.num_face_vertices.size();
  }
  mesh.tags = std::move(tags);
  repair_polygon_faces(mesh);
  if (!use_normals) mesh.normals.clear();
  if (!any_uv) mesh.uvs.clear();
  if (mesh.face_sizes.empty()) throw scene_error(path, "", "the OBJ has no faces");

  const int face_count = int(mesh.face_sizes.size() + mesh.removed_faces.size());  // as the file numbers them
  auto check_vertex = [&](int v, const std::string& what) {
    if (v < 0 || size_t(v) >= vertex_count)
      throw scene_error(path, "tag '" + what + "'", "vertex index " + std::to_string(v) + " out of range");
  };
  for (const auto& c : mesh.tags.creases) check_vertex(c.v0, "crease"), check_vertex(c.v1, "crease");
  for (const auto& c : mesh.tags.corners) check_vertex(c.vertex, "corner");
  // As a scene's crease off the cage is an error (OpenSubdiv's own warning named neither line nor edge).
  if (long off = crease_off_the_cage(mesh, mesh.tags.creases); off >= 0)
    throw scene_error(path, "tag 'crease'", "vertices " + std::to_string(mesh.tags.creases[size_t(off)].v0) + " and " +
                                                std::to_string(mesh.tags.creases[size_t(off)].v1) +
                                                " are not joined by an edge of the cage");
  std::vector<int> holes;  // a hole on a removed face has nothing left to cut
  for (int h : mesh.tags.holes) {
    if (h < 0 || h >= face_count)
      throw scene_error(path, "tag 'hole'", "face index " + std::to_string(h) + " out of range");
    if (int repaired = repaired_face_index(mesh, h); repaired >= 0) holes.push_back(repaired);
  }
  mesh.tags.holes = std::move(holes);
  if (std::string repeats = repeated_sharpnesses(mesh.tags.creases, mesh.tags.corners); !repeats.empty())
    log_warning(path + ": crease or corner tags given twice with two sharpnesses (the last is used): " + repeats);
  return mesh;
}

long crease_off_the_cage(const polygon_mesh& mesh, const std::vector<crease_data>& creases, size_t first) {
  std::set<std::pair<int, int>> edges;
  for (size_t f = 0, start = 0; f < mesh.face_sizes.size(); start += size_t(mesh.face_sizes[f]), ++f)
    for (int k = 0; k < mesh.face_sizes[f]; ++k) {
      int a = mesh.face_vertices[start + size_t(k)], b = mesh.face_vertices[start + size_t((k + 1) % mesh.face_sizes[f])];
      edges.insert({std::min(a, b), std::max(a, b)});
    }
  for (size_t i = first; i < creases.size(); ++i)
    if (!edges.count({std::min(creases[i].v0, creases[i].v1), std::max(creases[i].v0, creases[i].v1)})) return long(i);
  return -1;
}

std::string repeated_sharpnesses(const std::vector<crease_data>& creases, const std::vector<corner_data>& corners,
                                 size_t first_crease, size_t first_corner) {
  struct given {
    std::vector<float> sharpnesses;  // in the order given
    bool differ = false;
  };
  std::map<std::pair<int, int>, given> edges;  // vertex -1 for a corner's
  auto add = [&](std::pair<int, int> key, float sharpness) {
    given& g = edges[key];
    g.differ = g.differ || (!g.sharpnesses.empty() && g.sharpnesses.back() != sharpness);
    g.sharpnesses.push_back(sharpness);
  };
  for (size_t i = first_crease; i < creases.size(); ++i)
    add({std::min(creases[i].v0, creases[i].v1), std::max(creases[i].v0, creases[i].v1)}, creases[i].sharpness);
  for (size_t i = first_corner; i < corners.size(); ++i) add({-1, corners[i].vertex}, corners[i].sharpness);
  std::ostringstream text;
  size_t said = 0, more = 0;
  for (const auto& [key, g] : edges) {
    if (!g.differ) continue;
    if (said == 3) {  // a generated cage may repeat thousands: three say what is going on
      ++more;
      continue;
    }
    text << (said++ ? "; " : "");
    if (key.first < 0) text << "vertex " << key.second;
    else text << "edge " << key.first << "-" << key.second;
    if (g.sharpnesses.size() == 2) text << ": sharpness " << g.sharpnesses[0] << ", then " << g.sharpnesses[1];
    else text << ": " << g.sharpnesses.size() << " sharpnesses, the last " << g.sharpnesses.back();
  }
  if (more) text << "; and " << more << " more";
  return text.str();
}

int repaired_face_index(const polygon_mesh& mesh, int file_face) {
  auto removed = std::lower_bound(mesh.removed_faces.begin(), mesh.removed_faces.end(), file_face);
  if (removed != mesh.removed_faces.end() && *removed == file_face) return -1;
  return file_face - int(removed - mesh.removed_faces.begin());
}

void repair_polygon_faces(polygon_mesh& mesh, const std::string& where) {
  size_t repaired = 0, dropped = 0, zero_area = 0, corner = 0;
  std::vector<int> sizes, vertices, uvs, normals;
  const bool has_uvs = !mesh.face_uvs.empty(), has_normals = !mesh.face_normals.empty();
  mesh.removed_faces.clear();
  for (size_t face = 0; face < mesh.face_sizes.size(); ++face) {
    const int size = mesh.face_sizes[face];
    const size_t first = vertices.size();
    for (int k = 0; k < size; ++k, ++corner) {
      if (std::find(vertices.begin() + long(first), vertices.end(), mesh.face_vertices[corner]) != vertices.end()) continue;
      vertices.push_back(mesh.face_vertices[corner]);
      if (has_uvs) uvs.push_back(mesh.face_uvs[corner]);
      if (has_normals) normals.push_back(mesh.face_normals[corner]);
    }
    const int kept = int(vertices.size() - first);
    repaired += kept != size;
    if (kept < 3) {
      ++dropped;
      mesh.removed_faces.push_back(int(face));
      vertices.resize(first);
      if (has_uvs) uvs.resize(first);
      if (has_normals) normals.resize(first);
      continue;
    }
    // The fan's triangles' own areas: a bowtie's signed halves cancel, yet rays hit both.
    float area = 0;
    const vec3 p0 = mesh.positions[size_t(vertices[first])];
    for (size_t k = first + 1; k + 1 < vertices.size(); ++k)
      area += glm::length(glm::cross(mesh.positions[size_t(vertices[k])] - p0, mesh.positions[size_t(vertices[k + 1])] - p0));
    zero_area += !(area > 0);
    sizes.push_back(kept);
  }
  mesh.face_sizes = std::move(sizes);
  mesh.face_vertices = std::move(vertices);
  if (has_uvs) mesh.face_uvs = std::move(uvs);
  if (has_normals) mesh.face_normals = std::move(normals);
  const std::string source = mesh.source + (where.empty() ? "" : ": " + where);
  if (repaired)
    log_warning(source + ": " + std::to_string(repaired) + " face(s) repeat a vertex: the repeats are dropped" +
                (dropped ? ", and " + std::to_string(dropped) + " face(s) left with fewer than 3 vertices are removed" : std::string()));
  // The loader does not know whether the scene subdivides the mesh, so the words hold either way.
  if (zero_area)
    log_warning(source + ": " + std::to_string(zero_area) + " face(s) have zero area: kept (a subdivision cage may need them); "
                "unsubdivided, no ray can hit them, but subdivided, their limit patches have area and may be hit");
}

polygon_mesh load_obj(const std::string& path) {
  return parse_obj(read_file(path), path);
}

}  // namespace relief
