#include "obj_writer.h"

#include "log.h"

#include "atomic_write.h"

#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace relief {

static void write_obj(const render_scene& rs, const std::string& path, const std::string& temporary) {
  FILE* file = std::fopen(temporary.c_str(), "w");
  if (!file) throw std::runtime_error(path + ": cannot open for writing");
  std::fprintf(file, "# written by relief tessellate: world space, as rendered\n");
  size_t base = 1;
  for (const render_object& o : rs.objects) {
    const triangle_mesh& m = o.mesh;
    // A newline in a name (glTF and scene names can hold one) ended the line, and the rest read as
    // OBJ statements: control bytes are written as \xNN, as in Relief's messages.
    std::fprintf(file, "o %s\n", printable_utf8(o.name, false).c_str());
    for (const vec3& p : m.positions) {
      vec3 w = vec3(o.world_from_object * vec4(p, 1));
      std::fprintf(file, "v %.9g %.9g %.9g\n", w.x, w.y, w.z);
    }
    for (const vec3& n : m.normals) {
      vec3 w = glm::normalize(o.normal_world_from_object * n);
      std::fprintf(file, "vn %.7g %.7g %.7g\n", w.x, w.y, w.z);
    }
    for (const vec2& t : m.uvs) std::fprintf(file, "vt %.7g %.7g\n", t.x, t.y);
    bool n = !m.normals.empty(), t = !m.uvs.empty();
    for (const glm::uvec3& tri : m.triangles) {
      std::fprintf(file, "f");
      for (int k = 0; k < 3; ++k) {
        size_t i = base + tri[k];
        if (n && t) std::fprintf(file, " %zu/%zu/%zu", i, i, i);
        else if (t) std::fprintf(file, " %zu/%zu", i, i);
        else if (n) std::fprintf(file, " %zu//%zu", i, i);
        else std::fprintf(file, " %zu", i);
      }
      std::fprintf(file, "\n");
    }
    base += m.positions.size();
  }
  bool ok = std::ferror(file) == 0;
  ok = (std::fclose(file) == 0) && ok;
  if (!ok) throw std::runtime_error(path + ": write failed");
}

void write_render_meshes_obj(const render_scene& rs, const std::string& path) {
  write_atomically(path, [&](const std::string& temporary) { write_obj(rs, path, temporary); });
}

}  // namespace relief
