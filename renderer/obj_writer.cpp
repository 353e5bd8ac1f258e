#include "obj_writer.h"

#include "log.h"

#include "atomic_write.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace relief {

static obj_write_stats write_obj(const render_scene& rs, const std::string& path, const std::string& temporary) {
  FILE* file = std::fopen(temporary.c_str(), "w");
  if (!file) throw std::runtime_error(path + ": cannot open for writing: " + std::strerror(errno));
  errno = 0;  // so that a failed write's reason is its own
  obj_write_stats stats;
  std::fprintf(file, "# written by relief tessellate: world space, as rendered\n");
  // OBJ indices count from the file's start, each kind on its own: an object without normals or
  // UVs (an inline quad) adds vertices but no vn/vt, so one shared offset pointed past the last vn.
  size_t v_base = 1, vt_base = 1, vn_base = 1;
  for (const render_object& o : rs.objects) {
    const triangle_mesh& m = o.mesh;
    // Curves are Embree's round curves, not triangles: an empty group would read as "nothing here".
    if (o.shape == shape_type::bspline_curves) {
      stats.skipped.push_back(o.name);
      continue;
    }
    // A newline in a name (glTF and scene names can hold one) ended the line, and the rest read as
    // OBJ statements: control bytes are written as \xNN, as in Relief's messages.
    std::fprintf(file, "o %s\n", printable_utf8(o.name, false).c_str());
    ++stats.objects;
    for (const vec3& p : m.positions) {
      vec3 w = vec3(o.world_from_object * vec4(p, 1));
      std::fprintf(file, "v %.9g %.9g %.9g\n", w.x, w.y, w.z);
    }
    // A mirroring transform moved into the mesh reverses its triangles' winding; the renderer turns
    // its geometric normal around (render_object::winding), and the OBJ's faces are written reversed
    // so that their winding agrees with their vn, as a mesh tool reads a face's front.
    const bool mirrored = glm::determinant(glm::mat3(o.world_from_object)) < 0;
    const bool reverse = (o.winding < 0) != mirrored;
    auto corner = [&](const glm::uvec3& tri, int k) { return tri[reverse ? (3 - k) % 3 : k]; };
    auto face_normal = [&](const glm::uvec3& tri) {
      vec3 p[3];
      for (int k = 0; k < 3; ++k) p[k] = vec3(o.world_from_object * vec4(m.positions[corner(tri, k)], 1));
      vec3 n = glm::cross(p[1] - p[0], p[2] - p[0]);
      float length = glm::length(n);
      return length > 0 && std::isfinite(length) ? n / length : vec3(0, 0, 1);
    };
    const bool n = !m.normals.empty(), t = !m.uvs.empty();
    // A zero vertex normal (an OBJ's `vn 0 0 0`) normalised to NaN, which no mesh tool reads. The
    // renderer shades there with the other corners' normals, or the face's where all are zero: the
    // OBJ gets the face's normal at that corner, one extra vn per such face, written after the others.
    std::vector<char> zero(m.normals.size(), 0);
    for (size_t i = 0; i < m.normals.size(); ++i) {
      vec3 w = o.normal_world_from_object * m.normals[i];
      float length = glm::length(w);
      if (length > 0 && std::isfinite(length)) {
        w /= length;
      } else {
        zero[i] = 1, ++stats.zero_normals;
        w = vec3(0, 0, 1);  // referenced by no face corner (they use their face's normal)
      }
      std::fprintf(file, "vn %.7g %.7g %.7g\n", w.x, w.y, w.z);
    }
    std::vector<size_t> face_vn(n ? m.triangles.size() : 0, 0);  // 0: none; else the extra vn's index
    size_t extra_vn = 0;
    for (size_t f = 0; f < face_vn.size(); ++f) {
      const glm::uvec3& tri = m.triangles[f];
      if (!zero[tri[0]] && !zero[tri[1]] && !zero[tri[2]]) continue;
      vec3 w = face_normal(tri);
      std::fprintf(file, "vn %.7g %.7g %.7g\n", w.x, w.y, w.z);
      face_vn[f] = vn_base + m.normals.size() + extra_vn++;
    }
    for (const vec2& uv : m.uvs) std::fprintf(file, "vt %.7g %.7g\n", uv.x, uv.y);
    for (size_t f = 0; f < m.triangles.size(); ++f) {
      const glm::uvec3& tri = m.triangles[f];
      std::fprintf(file, "f");
      for (int k = 0; k < 3; ++k) {
        const uint32_t i = corner(tri, k);
        const size_t v = v_base + i, vt = vt_base + i, vn = n && zero[i] ? face_vn[f] : vn_base + i;
        if (n && t) std::fprintf(file, " %zu/%zu/%zu", v, vt, vn);
        else if (t) std::fprintf(file, " %zu/%zu", v, vt);
        else if (n) std::fprintf(file, " %zu//%zu", v, vn);
        else std::fprintf(file, " %zu", v);
      }
      std::fprintf(file, "\n");
    }
    stats.triangles += m.triangles.size();
    v_base += m.positions.size();
    vt_base += m.uvs.size();
    vn_base += m.normals.size() + extra_vn;
  }
  // The system's reason (errno) for the first failed write; a full disk may show only at fclose.
  const bool write_failed = std::ferror(file) != 0;
  const int write_errno = errno;
  errno = 0;
  const bool close_failed = std::fclose(file) != 0;
  const int reason = close_failed && errno != 0 ? errno : write_errno;
  if (write_failed || close_failed)
    throw std::runtime_error(path + ": write failed: " + (reason != 0 ? std::strerror(reason) : "a write error"));
  return stats;
}

obj_write_stats write_render_meshes_obj(const render_scene& rs, const std::string& path) {
  obj_write_stats stats;
  write_atomically(path, [&](const std::string& temporary) { stats = write_obj(rs, path, temporary); });
  return stats;
}

}  // namespace relief
