#include "normal_bake.h"

#include "film.h"
#include "log.h"
#include "displacement.h"
#include "scene_error.h"
#include "tangents.h"
#include "tessellation.h"
#include "texture_loader.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace relief {

namespace {

constexpr int bake_version = 2;  // 2: the height's gradient centred on the texel
constexpr int dilation_texels = 16;

// A uniform level with micro-triangles of a few texels: the surface between them is nearly flat, and
// the displaced normal is evaluated per texel anyway.
int bake_level(size_t faces, int resolution) {
  double texels_per_face_edge = resolution / std::sqrt(double(std::max<size_t>(faces, 1)));
  int level = int(std::floor(std::log2(std::max(texels_per_face_edge, 1.0)))) - 1;
  return std::clamp(level, 1, 10);
}

// Half a texel of `t` as steps along the mesh's u and v, through its UV transform (bump mode's steps).
vec2 half_texel_steps(const texture_binding& t) {
  const vec2 fallback(5e-4f);
  if (t.width <= 0 || t.height <= 0) return fallback;
  const glm::mat2 j = uv_transform_jacobian(t.transform);
  // Texels crossed per unit of u (of v), along the texture's two axes: the step keeps both within half.
  const float per_u = std::max(std::abs(j[0].x) * float(t.width), std::abs(j[0].y) * float(t.height));
  const float per_v = std::max(std::abs(j[1].x) * float(t.width), std::abs(j[1].y) * float(t.height));
  return {per_u > 0 ? 0.5f / per_u : fallback.x, per_v > 0 ? 0.5f / per_v : fallback.y};
}

// The steps of the bake's central differences along u and v: half the bake's texel (the footprint its
// lookups are filtered to), at least half a texel of the finest texture the displacement reads, as bump
// mode steps for the same footprint.
vec2 gradient_steps(const material_data& m, const std::vector<texture_binding>& textures, float texel) {
  vec2 finest(std::numeric_limits<float>::infinity());
  for (int t : {m.height.texture, m.height.scale.texture, m.height.midlevel.texture, m.vector_displacement.texture,
                m.vector_displacement.scale.texture})
    if (t >= 0 && size_t(t) < textures.size()) finest = glm::min(finest, half_texel_steps(textures[size_t(t)]));
  return glm::max(vec2(0.5f * texel), std::isinf(finest.x) ? vec2(0) : finest);
}

}  // namespace

void warn_if_uv_charts_overlap(const polygon_mesh& cage, const std::string& object_name) {
  // Texel centres of a 256^2 grid under the cage's UV faces (fans; UVs repeat as lookups do). A
  // centre exactly on an edge counts for neither side, so faces that only meet never overlap.
  constexpr int n = 256;
  std::vector<unsigned char> layers(size_t(n) * n, 0);
  for (size_t f = 0, first = 0; f < cage.face_sizes.size() && !cage.face_uvs.empty(); first += size_t(cage.face_sizes[f++])) {
    auto at = [&](size_t corner) { return cage.uvs[size_t(cage.face_uvs[first + corner])] * float(n) - 0.5f; };
    for (size_t k = 1; k + 1 < size_t(cage.face_sizes[f]); ++k) {
      const vec2 p[3] = {at(0), at(k), at(k + 1)};
      const float area = (p[1].x - p[0].x) * (p[2].y - p[0].y) - (p[2].x - p[0].x) * (p[1].y - p[0].y);
      if (!(std::abs(area) > 1e-12f)) continue;
      const float x0 = std::floor(std::min({p[0].x, p[1].x, p[2].x})), x1 = std::ceil(std::max({p[0].x, p[1].x, p[2].x}));
      const float y0 = std::floor(std::min({p[0].y, p[1].y, p[2].y})), y1 = std::ceil(std::max({p[0].y, p[1].y, p[2].y}));
      if ((x1 - x0 + 1) * (y1 - y0 + 1) > 64.0f * n * n) continue;  // the bake refuses such UVs itself
      for (float y = y0; y <= y1; ++y)
        for (float x = x0; x <= x1; ++x) {
          auto edge = [&](vec2 a, vec2 b) { return ((b.x - a.x) * (y - a.y) - (x - a.x) * (b.y - a.y)) / area; };
          if (!(edge(p[1], p[2]) > 0 && edge(p[2], p[0]) > 0 && edge(p[0], p[1]) > 0)) continue;
          const int tx = ((int(x) % n) + n) % n, ty = ((int(y) % n) + n) % n;
          unsigned char& l = layers[size_t(ty) * n + tx];
          l = std::min(l + 1, 2);
        }
    }
  }
  const size_t covered = size_t(std::count_if(layers.begin(), layers.end(), [](unsigned char l) { return l > 0; }));
  const size_t overlapped = size_t(std::count(layers.begin(), layers.end(), 2));
  if (covered > 0 && overlapped > covered / 100)
    log_warning(cage.source + ": object '" + object_name + "': " + std::to_string(overlapped * 100 / covered) +
                "% of its UV area lies under more than one face (UV charts overlap, or UVs repeat past [0, 1]): a baked "
                "normal map holds their normals' mean there, so normal mapping differs from bump; give the mesh UVs "
                "that do not overlap");
}

std::shared_ptr<texture_image> bake_normal_map(const polygon_mesh& cage, const subdivision_settings& subdivision,
                                               const material_data& material, const std::vector<texture_binding>& textures,
                                               const normal_bake_settings& settings, const std::string& object_name) {
  const std::string where = "object '" + object_name + "'";
  warn_if_uv_charts_overlap(cage, object_name);
  if (cage.face_uvs.empty()) throw scene_error(cage.source, where, "a normal map needs UVs, and this mesh has none");
  if (!displaces(material)) throw scene_error(cage.source, where, "material '" + material.name + "' has no height or vector displacement to bake");
  subdivision_settings uniform = subdivision;
  if (uniform.scheme == subdivision_scheme::none) uniform.scheme = subdivision_scheme::bilinear;
  uniform.method = subdivision_method::osd;
  uniform.adaptive = false;
  uniform.level = bake_level(cage.face_sizes.size(), settings.resolution);
  uniform.max_level = std::max(uniform.max_level, uniform.level);
  // The undisplaced surface, finely tessellated; the displaced normal is evaluated at every texel
  // (the lecture's analytic normal of the displaced surface, with the height filtered to the texel),
  // so the bake keeps detail finer than the triangles.
  triangle_mesh base = tessellate_subdivision(cage, uniform, dicing_settings{}, {}, object_name);
  if (base.uvs.empty()) throw scene_error(cage.source, where, "the tessellation has no UVs to bake over");

  // The map repeats over UVs past [0, 1], and every texel of every repeat is evaluated: UVs over a
  // 1000 x 1000 range took minutes at any resolution. Tiling bakes of a few repeats are fine.
  constexpr double max_uv_area = 64;
  double uv_area = 0;
  for (const glm::uvec3& t : base.triangles) {
    vec2 d1 = base.uvs[t[1]] - base.uvs[t[0]], d2 = base.uvs[t[2]] - base.uvs[t[0]];
    uv_area += std::abs(double(d1.x) * d2.y - double(d1.y) * d2.x) / 2;
  }
  if (uv_area > max_uv_area)
    throw scene_error(cage.source, where, "its UVs cover " + std::to_string(std::llround(std::min(uv_area, 1e18))) +
                                              " unit squares; a bake repeats the map over at most 64");

  // What the bake costs is the texels it scans: every texel of each triangle's bounding box (the loop
  // below). Thin diagonal UV triangles cover little area but span huge boxes (a quad with UVs from
  // (0, 0) to (1000, 1000), 0.001 wide, covers one unit square and scanned for an hour): the scan is
  // counted first, as the loop makes it, and bounded in unit squares of the map, beyond the few texels
  // any triangle's box takes, however small.
  constexpr double max_scanned_squares = 1024, texels_any_triangle = 16;
  const int n = settings.resolution;
  auto texel_box = [n](const vec2 (&uv)[3], int& x0, int& x1, int& y0, int& y1) {
    // Texel centres are at ((x + 0.5) / n, 1 - (y + 0.5) / n): row 0 is the top, v = 1.
    vec2 p[3];
    for (int k = 0; k < 3; ++k) p[k] = {uv[k].x * n - 0.5f, (1 - uv[k].y) * n - 0.5f};
    x0 = int(std::floor(std::min({p[0].x, p[1].x, p[2].x}))), x1 = int(std::ceil(std::max({p[0].x, p[1].x, p[2].x})));
    y0 = int(std::floor(std::min({p[0].y, p[1].y, p[2].y}))), y1 = int(std::ceil(std::max({p[0].y, p[1].y, p[2].y})));
  };
  double scanned_texels = 0;
  for (const glm::uvec3& t : base.triangles) {
    const vec2 uv[3] = {base.uvs[t[0]], base.uvs[t[1]], base.uvs[t[2]]};
    int x0, x1, y0, y1;
    texel_box(uv, x0, x1, y0, y1);
    scanned_texels += (double(x1) - x0 + 1) * (double(y1) - y0 + 1);
  }
  const double allowance = max_scanned_squares * n * n + texels_any_triangle * double(base.triangles.size());
  if (!(scanned_texels <= allowance))
    throw scene_error(cage.source, where, "its UV triangles' bounding boxes span " +
                                              std::to_string(std::llround(std::min(scanned_texels / (double(n) * n), 1e18))) +
                                              " unit squares of the map (thin or stretched UV triangles), which a bake scans "
                                              "texel by texel; it scans at most " + std::to_string(int(max_scanned_squares)));
  const float texel = 1.0f / n;
  const vec2 step = gradient_steps(material, textures, texel);
  const glm::mat3 normal_matrix = glm::transpose(glm::inverse(settings.world_from_object));
  const float mirror = glm::determinant(settings.world_from_object) < 0 ? -1.0f : 1.0f;  // flips the bitangent
  std::vector<glm::vec3> sum(size_t(n) * n, glm::vec3(0));
  std::vector<char> filled(size_t(n) * n, 0);
  for (const glm::uvec3& t : base.triangles) {
    vec2 uv[3];
    for (int k = 0; k < 3; ++k) uv[k] = base.uvs[t[k]];
    // Per triangle, the derivatives with respect to the texture coordinates: dP/ds, dP/dt and the
    // same for the interpolated normal (the 2x2 solve).
    vec2 d1 = uv[1] - uv[0], d2 = uv[2] - uv[0];
    float det = d1.x * d2.y - d1.y * d2.x;
    if (!(std::abs(det) > 1e-20f)) continue;
    auto solve = [&](vec3 e1, vec3 e2, vec3& ds, vec3& dt) {
      ds = (e1 * d2.y - e2 * d1.y) / det;
      dt = (e2 * d1.x - e1 * d2.x) / det;
    };
    vec3 dp_ds, dp_dt, dn_ds, dn_dt;
    solve(base.positions[t[1]] - base.positions[t[0]], base.positions[t[2]] - base.positions[t[0]], dp_ds, dp_dt);
    solve(base.normals[t[1]] - base.normals[t[0]], base.normals[t[2]] - base.normals[t[0]], dn_ds, dn_dt);
    vec2 p[3];
    for (int k = 0; k < 3; ++k) p[k] = {uv[k].x * n - 0.5f, (1 - uv[k].y) * n - 0.5f};
    float area = (p[1].x - p[0].x) * (p[2].y - p[0].y) - (p[2].x - p[0].x) * (p[1].y - p[0].y);
    if (!(std::abs(area) > 1e-12f)) continue;
    int x0, x1, y0, y1;
    texel_box(uv, x0, x1, y0, y1);  // as counted above
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        auto edge = [&](vec2 a, vec2 b) { return ((b.x - a.x) * (y - a.y) - (x - a.x) * (b.y - a.y)) / area; };
        float b0 = edge(p[1], p[2]), b1 = edge(p[2], p[0]), b2 = edge(p[0], p[1]);
        const float eps = -1e-4f;
        if (b0 < eps || b1 < eps || b2 < eps) continue;
        vec3 n_base = glm::normalize(base.normals[t[0]] * b0 + base.normals[t[1]] * b1 + base.normals[t[2]] * b2);
        glm::vec4 tangent = base.tangents[t[0]] * b0 + base.tangents[t[1]] * b1 + base.tangents[t[2]] * b2;
        tangent.w = base.tangents[t[0]].w;
        displacement_input in;
        in.p = base.positions[t[0]] * b0 + base.positions[t[1]] * b1 + base.positions[t[2]] * b2;
        in.n = n_base;
        // In the normal's tangent plane, so the facets of the tessellation do not show (as bump does).
        in.dpdu = dp_ds - n_base * glm::dot(n_base, dp_ds);
        in.dpdv = dp_dt - n_base * glm::dot(n_base, dp_dt);
        in.dndu = dn_ds, in.dndv = dn_dt;
        in.uv = uv[0] * b0 + uv[1] * b1 + uv[2] * b2;  // the texel centre, in the triangle's own UV range
        in.duv_du = {1, 0}, in.duv_dv = {0, 1};
        in.footprint = {{texel, 0}, {0, texel}};
        // The displacement's derivatives come from the filtered lookup's, which are the bilinear patch's:
        // at a texel centre, the one-sided difference of the cell beyond it (half a texel off). Averaged
        // over the two points half a step to each side, they are central differences, as bump's.
        auto derivatives_at = [&](vec2 offset) {
          displacement_input at = in;
          at.uv += offset;
          return displace(material, textures, at);
        };
        const vec3 dpdu = 0.5f * (derivatives_at({-step.x, 0}).dpdu + derivatives_at({step.x, 0}).dpdu);
        const vec3 dpdv = 0.5f * (derivatives_at({0, -step.y}).dpdv + derivatives_at({0, step.y}).dpdv);
        vec3 n_displaced = glm::cross(dpdu, dpdv);
        if (!(glm::length(n_displaced) > 0) || !std::isfinite(glm::length(n_displaced))) continue;
        n_displaced = glm::normalize(n_displaced);
        if (glm::dot(n_displaced, n_base) < 0) n_displaced = -n_displaced;
        // To world space, where the map is decoded (normals by the inverse transpose).
        n_displaced = glm::normalize(normal_matrix * n_displaced);
        tangent = glm::vec4(settings.world_from_object * vec3(tangent), tangent.w * mirror);
        tangent_frame f = make_tangent_frame(glm::normalize(normal_matrix * n_base), tangent);
        vec3 c(glm::dot(n_displaced, f.t), glm::dot(n_displaced, f.b), glm::dot(n_displaced, f.n));
        if (settings.convention == normal_map_convention::directx) c.y = -c.y;
        // UVs past [0, 1] repeat, as the lookup does.
        int tx = ((x % n) + n) % n, ty = ((y % n) + n) % n;
        sum[size_t(ty) * n + tx] += c;
        filled[size_t(ty) * n + tx] = 1;
      }
  }
  // Dilation: empty texels take the mean of their filled neighbours, ring by ring.
  for (int pass = 0; pass < dilation_texels; ++pass) {
    std::vector<char> next = filled;
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        size_t i = size_t(y) * n + x;
        if (filled[i]) continue;
        glm::vec3 s(0);
        int count = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            int xx = x + dx, yy = y + dy;
            if (xx < 0 || yy < 0 || xx >= n || yy >= n || !filled[size_t(yy) * n + xx]) continue;
            s += glm::normalize(sum[size_t(yy) * n + xx]), ++count;
          }
        if (count) sum[i] = s, next[i] = 1;
      }
    filled.swap(next);
  }
  auto image = std::make_shared<texture_image>();
  image->width = image->height = n;
  image->texels.resize(size_t(n) * n);
  for (size_t i = 0; i < image->texels.size(); ++i) {
    vec3 c = filled[i] && glm::length(sum[i]) > 0 ? glm::normalize(sum[i]) : vec3(0, 0, 1);
    image->texels[i] = glm::vec4(c * 0.5f + 0.5f, 1);
  }
  return image;
}

std::string normal_bake_key(const polygon_mesh& cage, const subdivision_settings& s, const material_data& m,
                            const std::vector<std::string>& texture_identities, const normal_bake_settings& settings) {
  std::ostringstream k;
  k.precision(9);
  k << "normal-bake " << bake_version << ' ' << settings.resolution << ' ' << int(settings.convention) << ' ' << int(s.scheme) << ' '
    << int(s.boundary) << ' ' << int(s.creasing) << ' ' << int(s.triangles) << ' ' << int(s.uv_interp) << ' '
    << m.height.texture << ' ' << m.height.scale.factor << ' ' << m.height.midlevel.factor << ' ' << m.vector_displacement.texture << ' '
    << int(m.vector_displacement.space) << ' ' << m.vector_displacement.scale.factor;
  for (const float_param* p : {&m.height.scale, &m.height.midlevel, &m.vector_displacement.scale})  // textured: which
    if (p->texture >= 0) k << " texture " << p->texture << ' ' << p->channel;
  for (const crease_data& c : s.creases) k << " c" << c.v0 << ',' << c.v1 << ',' << c.sharpness;
  for (const corner_data& c : s.corners) k << " v" << c.vertex << ',' << c.sharpness;
  for (int h : s.holes) k << " h" << h;
  for (const std::string& t : texture_identities) k << " t" << t;
  // The placement's stretch only: a tangent-space normal does not change under a rotation or a uniform
  // scale, so L^T L over |det L|^(2/3), and the mirror, key it (a rotated instance shares the bake).
  const glm::mat3& l = settings.world_from_object;
  const float det = glm::determinant(l);
  const glm::mat3 stretch = std::abs(det) > 0 ? glm::transpose(l) * l / std::pow(std::abs(det), 2.0f / 3.0f) : l;
  k << (det < 0 ? " mirrored" : " placed");
  for (int c = 0; c < 3; ++c)  // to 4 decimals, so that rounding in the rotation does not tell them apart
    for (int r = c; r < 3; ++r) k << (c + r ? ',' : ' ') << std::round(stretch[c][r] * 1e4f) / 1e4f + 0.0f;
  std::string text = k.str();
  std::string key = stable_hash(text.data(), text.size());
  key = stable_hash(cage.positions.data(), cage.positions.size() * sizeof(vec3), std::stoull(key, nullptr, 16));
  key = stable_hash(cage.face_vertices.data(), cage.face_vertices.size() * sizeof(int), std::stoull(key, nullptr, 16));
  key = stable_hash(cage.face_sizes.data(), cage.face_sizes.size() * sizeof(int), std::stoull(key, nullptr, 16));
  key = stable_hash(cage.uvs.data(), cage.uvs.size() * sizeof(vec2), std::stoull(key, nullptr, 16));
  key = stable_hash(cage.face_uvs.data(), cage.face_uvs.size() * sizeof(int), std::stoull(key, nullptr, 16));
  return "normal-" + key;
}

void write_normal_map(const texture_image& image, const std::string& path) {
  const bool png = lowercase_file_extension(path) == ".png";  // as check_output_path reads it: `.Png` too
  OIIO::ImageSpec spec(image.width, image.height, 3, png ? OIIO::TypeDesc::UINT16 : OIIO::TypeDesc::FLOAT);
  std::vector<float> rgb(size_t(image.width) * image.height * 3);
  for (size_t i = 0; i < image.texels.size(); ++i)
    for (int k = 0; k < 3; ++k) rgb[3 * i + k] = image.texels[i][k];
  if (!png) spec.attribute("compression", "zip");
  // PNG stores 16-bit codes of the [0, 1] values as they are: a normal map is data, not colour.
  write_image_file(path, spec, rgb.data(), OIIO::TypeDesc::FLOAT);
}

}  // namespace relief
