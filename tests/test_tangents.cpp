// Tangent generation and normal-map decoding: a flat grid gets the UV-aligned tangent and the glTF
// handedness, a mirrored grid the opposite sign, the dominant handedness wins at a vertex shared by
// both; results do not depend on triangle order or index rotation; tangents are unit and orthogonal to
// the normals; a UV sphere's tangents follow longitude; degenerate input gives no NaNs; the texel decode;
// the frame of a map read through a UV transform.
#include "tangents.h"
#include "texture.h"

#include <gtest/gtest.h>

#include <cmath>
#include <utility>

using namespace relief;

namespace {

constexpr float pi_f = 3.14159265358979323846f;

struct mesh {
  std::vector<glm::vec3> positions, normals;
  std::vector<glm::vec2> uvs;
  std::vector<glm::uvec3> triangles;
};

std::vector<glm::vec4> tangents_of(const mesh& m) {
  return generate_tangents(m.positions, m.normals, m.uvs, m.triangles);
}

// An n x n grid over [-1,1]^2 in the XZ plane, normal +Y, wound counter-clockwise seen from +Y, with
// uv = uv_of(x, z). `bend` > 0 makes it a height field y = bend sin 2x cos 3z (normals from the gradient).
template <typename UV>
mesh make_grid(int n, UV uv_of, float bend = 0) {
  mesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      float x = -1 + 2.0f * i / n, z = -1 + 2.0f * j / n;
      float y = bend * std::sin(2 * x) * std::cos(3 * z);
      glm::vec3 gradient(bend * 2 * std::cos(2 * x) * std::cos(3 * z), 0, -bend * 3 * std::sin(2 * x) * std::sin(3 * z));
      m.positions.push_back({x, y, z});
      m.normals.push_back(glm::normalize(glm::vec3(-gradient.x, 1, -gradient.z)));
      m.uvs.push_back(uv_of(x, z));
    }
  auto at = [n](int i, int j) { return unsigned(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      // cross(e1, e2) is +Y for both triangles.
      m.triangles.push_back({at(i, j), at(i, j + 1), at(i + 1, j + 1)});
      m.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i + 1, j)});
    }
  return m;
}

glm::vec3 bitangent(glm::vec3 n, glm::vec4 t) { return t.w * glm::cross(n, glm::vec3(t)); }

void expect_near(glm::vec3 a, glm::vec3 b, float tol, const char* what, size_t i) {
  EXPECT_NEAR(a.x, b.x, tol) << what << " " << i;
  EXPECT_NEAR(a.y, b.y, tol) << what << " " << i;
  EXPECT_NEAR(a.z, b.z, tol) << what << " " << i;
}

void expect_unit_and_orthogonal(const mesh& m, const std::vector<glm::vec4>& t) {
  ASSERT_EQ(t.size(), m.positions.size());
  for (size_t i = 0; i < t.size(); ++i) {
    glm::vec3 tv(t[i]);
    ASSERT_TRUE(std::isfinite(tv.x) && std::isfinite(tv.y) && std::isfinite(tv.z)) << "vertex " << i;
    EXPECT_NEAR(glm::length(tv), 1, 1e-5) << "vertex " << i;
    EXPECT_NEAR(glm::dot(tv, glm::normalize(m.normals[i])), 0, 1e-5) << "vertex " << i;
    EXPECT_TRUE(t[i].w == 1 || t[i].w == -1) << "vertex " << i << " w " << t[i].w;
  }
}

}  // namespace

TEST(Tangents, FlatGridFollowsU) {
  mesh m = make_grid(4, [](float x, float z) { return glm::vec2(x, -z); });
  auto t = tangents_of(m);
  expect_unit_and_orthogonal(m, t);
  for (size_t i = 0; i < t.size(); ++i) {
    expect_near(glm::vec3(t[i]), {1, 0, 0}, 1e-5f, "tangent", i);
    expect_near(bitangent(m.normals[i], t[i]), {0, 0, -1}, 1e-5f, "bitangent", i);
    EXPECT_EQ(t[i].w, 1) << i;
  }
}

TEST(Tangents, MirroredGridFlipsSign) {
  mesh m = make_grid(4, [](float x, float z) { return glm::vec2(-x, -z); });
  auto t = tangents_of(m);
  expect_unit_and_orthogonal(m, t);
  for (size_t i = 0; i < t.size(); ++i) {
    expect_near(glm::vec3(t[i]), {-1, 0, 0}, 1e-5f, "tangent", i);
    expect_near(bitangent(m.normals[i], t[i]), {0, 0, -1}, 1e-5f, "bitangent", i);  // still along +v
    EXPECT_EQ(t[i].w, -1) << i;
  }
}

TEST(Tangents, WindingDoesNotChangeHandedness) {
  // The sign comes from the vertex normal, not from the triangles' winding.
  mesh m = make_grid(3, [](float x, float z) { return glm::vec2(x, -z); });
  for (auto& tri : m.triangles) std::swap(tri.y, tri.z);
  auto t = tangents_of(m);
  for (size_t i = 0; i < t.size(); ++i) {
    expect_near(glm::vec3(t[i]), {1, 0, 0}, 1e-5f, "tangent", i);
    EXPECT_EQ(t[i].w, 1) << i;
  }
}

// A fan of six 60-degree triangles around a shared centre vertex 0, each with its own outer vertices
// (2k+1, 2k+2): triangle k maps uv = (x, -z) (w = +1, tangent +x), or uv = (z, -x) when mirrored[k]
// (w = -1, tangent +z).
mesh make_fan(const bool (&mirrored)[6]) {
  mesh m;
  m.positions.push_back({0, 0, 0});
  m.normals.push_back({0, 1, 0});
  m.uvs.push_back({0, 0});
  for (unsigned k = 0; k < 6; ++k) {
    for (unsigned c = 0; c < 2; ++c) {
      float a = -(float(k + c) * pi_f / 3);
      glm::vec3 p(std::cos(a), 0, std::sin(a));
      m.positions.push_back(p);
      m.normals.push_back({0, 1, 0});
      m.uvs.push_back(mirrored[k] ? glm::vec2(p.z, -p.x) : glm::vec2(p.x, -p.z));
    }
    m.triangles.push_back({0, 1 + 2 * k, 2 + 2 * k});
  }
  return m;
}

TEST(Tangents, DominantHandednessWinsAtSharedVertex) {
  // Four triangles one way, two mirrored: averaging all six would tilt the centre's tangent halfway
  // to the other group's; the dominant group gives its own tangent and sign exactly.
  mesh m = make_fan({false, true, false, false, true, false});
  auto t = tangents_of(m);
  expect_unit_and_orthogonal(m, t);
  expect_near(glm::vec3(t[0]), {1, 0, 0}, 1e-5f, "centre tangent", 0);
  EXPECT_EQ(t[0].w, 1);
  // The outer vertices of the mirrored triangles get their own handedness.
  expect_near(glm::vec3(t[3]), {0, 0, 1}, 1e-5f, "mirrored tangent", 3);
  EXPECT_EQ(t[3].w, -1);
  expect_near(bitangent(m.normals[3], t[3]), {-1, 0, 0}, 1e-5f, "mirrored bitangent", 3);  // along +v

  // And the other way round.
  m = make_fan({true, false, true, true, false, true});
  t = tangents_of(m);
  expect_near(glm::vec3(t[0]), {0, 0, 1}, 1e-5f, "centre tangent, mirrored majority", 0);
  EXPECT_EQ(t[0].w, -1);
}

TEST(Tangents, WeightedByCornerAngle) {
  // Two triangles share vertex 0, same handedness: one with a 90-degree corner there and tangent +x,
  // one with a 30-degree corner and tangent +z. MikkTSpace's angle weighting gives (3, 0, 1) / sqrt 10.
  mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 0, -1}, {1, 0, 0}, {std::cos(pi_f / 6), 0, -std::sin(pi_f / 6)}};
  m.normals.assign(5, {0, 1, 0});
  for (size_t i = 0; i < 5; ++i) {
    glm::vec3 p = m.positions[i];
    m.uvs.push_back(i < 3 ? glm::vec2(p.x, -p.z) : glm::vec2(p.z, p.x));
  }
  m.triangles = {{0, 1, 2}, {0, 3, 4}};
  auto t = tangents_of(m);
  expect_unit_and_orthogonal(m, t);
  expect_near(glm::vec3(t[0]), glm::normalize(glm::vec3(3, 0, 1)), 1e-5f, "weighted tangent", 0);
  EXPECT_EQ(t[0].w, 1);
  EXPECT_EQ(t[4].w, 1);
}

TEST(Tangents, IndependentOfTriangleOrderAndIndexRotation) {
  // A bent grid with a warped UV layout, so tangents differ from vertex to vertex.
  mesh m = make_grid(6, [](float x, float z) { return glm::vec2(x + 0.2f * z * z, -z + 0.3f * std::sin(2 * x)); }, 0.25f);
  auto reference = tangents_of(m);
  expect_unit_and_orthogonal(m, reference);

  mesh shuffled = m;
  const size_t n = m.triangles.size();
  for (size_t i = 0; i < n; ++i) {
    glm::uvec3 tri = m.triangles[(i * 7 + 3) % n];  // 7 is coprime with n = 72: a permutation
    for (size_t r = 0; r < i % 3; ++r) tri = glm::uvec3(tri.y, tri.z, tri.x);
    shuffled.triangles[i] = tri;
  }
  auto t = tangents_of(shuffled);
  ASSERT_EQ(t.size(), reference.size());
  for (size_t i = 0; i < t.size(); ++i) {
    expect_near(glm::vec3(t[i]), glm::vec3(reference[i]), 1e-5f, "tangent", i);
    EXPECT_EQ(t[i].w, reference[i].w) << i;
  }

  // Renumbering the vertices permutes the output the same way.
  mesh renumbered = m;
  const size_t nv = m.positions.size();
  auto new_index = [nv](size_t v) { return unsigned((v * 5 + 11) % nv); };  // 5 coprime with 49
  for (size_t v = 0; v < nv; ++v) {
    renumbered.positions[new_index(v)] = m.positions[v];
    renumbered.normals[new_index(v)] = m.normals[v];
    renumbered.uvs[new_index(v)] = m.uvs[v];
  }
  for (auto& tri : renumbered.triangles) tri = {new_index(tri.x), new_index(tri.y), new_index(tri.z)};
  t = tangents_of(renumbered);
  for (size_t v = 0; v < nv; ++v) {
    expect_near(glm::vec3(t[new_index(v)]), glm::vec3(reference[v]), 1e-5f, "tangent", v);
    EXPECT_EQ(t[new_index(v)].w, reference[v].w) << v;
  }
}

TEST(Tangents, SphereFollowsLongitude) {
  // UV sphere, y up: p = (sin th cos ph, cos th, sin th sin ph), u = ph / 2pi, v = 1 - th / pi. The seam
  // column is duplicated (u = 0 and u = 1); each pole has one vertex per segment.
  const int segments = 24, rings = 12;
  mesh m;
  for (int j = 0; j <= rings; ++j)
    for (int i = 0; i <= segments; ++i) {
      float th = pi_f * j / rings, ph = 2 * pi_f * i / segments;
      glm::vec3 p(std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph));
      m.positions.push_back(p);
      m.normals.push_back(glm::normalize(p));
      m.uvs.push_back({(i + (j == 0 || j == rings ? 0.5f : 0.0f)) / segments, 1 - float(j) / rings});
    }
  auto at = [](int i, int j) { return unsigned(j * (segments + 1) + i); };
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < segments; ++i) {
      // Wound outwards; one triangle per segment at each pole, using pole vertex i.
      if (j != 0) m.triangles.push_back({at(i, j), at(i + 1, j), at(i, j + 1)});
      if (j == 0) m.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
      else if (j != rings - 1) m.triangles.push_back({at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  auto t = tangents_of(m);
  expect_unit_and_orthogonal(m, t);
  for (int j = 0; j <= rings; ++j)
    for (int i = 0; i <= segments; ++i) {
      bool pole = j == 0 || j == rings;
      if (pole && i == segments) continue;  // unused
      size_t v = at(i, j);
      float th = pi_f * j / rings, ph = 2 * pi_f * (i + (pole ? 0.5f : 0.0f)) / segments;
      glm::vec3 along_longitude(-std::sin(ph), 0, std::cos(ph));     // dP/du, normalised
      glm::vec3 along_v(-std::cos(th) * std::cos(ph), std::sin(th), -std::cos(th) * std::sin(ph));  // -dP/dth
      EXPECT_GT(glm::dot(glm::vec3(t[v]), along_longitude), 0.99f) << "ring " << j << " segment " << i;
      EXPECT_GT(glm::dot(bitangent(m.normals[v], t[v]), along_v), 0.99f) << "ring " << j << " segment " << i;
      EXPECT_EQ(t[v].w, -1) << "ring " << j << " segment " << i;  // (N, dP/du, dP/dv) is left-handed here
    }
}

TEST(Tangents, DegenerateInputGivesFiniteFallback) {
  // Coincident UVs, collinear UVs, a zero-area triangle and a vertex no triangle uses.
  mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 0, 1}, {0, 1, 0}, {0, 1, 0}, {0, 1, 0}, {5, 5, 5}};
  m.normals = {{0, 1, 0}, {0, 1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, -1}, {0, 0, -1}, {0.3f, -0.4f, 0.5f}};
  m.uvs = {{0.5f, 0.5f}, {0.5f, 0.5f}, {0.5f, 0.5f}, {0, 0}, {1, 0}, {0, 1}, {0, 0}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}};
  auto t = tangents_of(m);
  expect_unit_and_orthogonal(m, t);
  for (auto& v : t) EXPECT_EQ(v.w, 1);

  // Collinear UVs: (0,0), (0.1,0.2), (0.3,0.6) are collinear up to float rounding.
  mesh c;
  c.positions = {{0, 0, 0}, {1, 0, 0}, {0, 0, 1}};
  c.normals = {{0, 1, 0}, {0, 1, 0}, {0, 1, 0}};
  c.uvs = {{0, 0}, {0.1f, 0.2f}, {0.3f, 0.6f}};
  c.triangles = {{0, 1, 2}};
  t = tangents_of(c);
  expect_unit_and_orthogonal(c, t);
  for (auto& v : t) EXPECT_EQ(v.w, 1);

  // Zero normals and a NaN UV do not poison the output either.
  mesh z = c;
  z.normals[1] = {0, 0, 0};
  z.uvs = {{0, 0}, {1, 0}, {std::nanf(""), 1}};
  t = tangents_of(z);
  for (auto& v : t) EXPECT_TRUE(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) && std::isfinite(v.w));
}

TEST(Tangents, RejectsBadIndices) {
  mesh m = make_grid(1, [](float x, float z) { return glm::vec2(x, z); });
  m.triangles.push_back({0, 1, 4});
  EXPECT_THROW(tangents_of(m), std::out_of_range);
  m = make_grid(1, [](float x, float z) { return glm::vec2(x, z); });
  m.uvs.pop_back();
  EXPECT_THROW(tangents_of(m), std::invalid_argument);
}

TEST(TangentFrame, OrthonormalWithSign) {
  tangent_frame f = make_tangent_frame({0, 2, 0}, {0.8f, 0.3f, 0, 1});  // unnormalised, not orthogonal
  expect_near(f.n, {0, 1, 0}, 1e-6f, "n", 0);
  expect_near(f.t, {1, 0, 0}, 1e-6f, "t", 0);
  expect_near(f.b, {0, 0, -1}, 1e-6f, "b", 0);
  tangent_frame g = make_tangent_frame({0, 2, 0}, {0.8f, 0.3f, 0, -1});
  expect_near(g.b, {0, 0, 1}, 1e-6f, "mirrored b", 0);
  // A tangent parallel to the normal still gives an orthonormal frame.
  tangent_frame h = make_tangent_frame({0, 0, 1}, {0, 0, 3, 1});
  EXPECT_NEAR(glm::length(h.t), 1, 1e-6);
  EXPECT_NEAR(glm::dot(h.t, h.n), 0, 1e-6);
  EXPECT_NEAR(glm::dot(h.b, h.n), 0, 1e-6);
  EXPECT_NEAR(glm::dot(h.t, h.b), 0, 1e-6);
}

TEST(NormalMap, Decode) {
  // A tilted frame: n along (1,1,0)/sqrt2.
  glm::vec3 n = glm::normalize(glm::vec3(1, 1, 0));
  tangent_frame f = make_tangent_frame(n, {1, -1, 0.5f, 1});
  const glm::vec3 flat(0.5f, 0.5f, 1);
  expect_near(apply_normal_map(f, flat, 1, false), f.n, 1e-6f, "flat", 0);
  expect_near(apply_normal_map(f, flat, 1, true), f.n, 1e-6f, "flat, green down", 0);

  glm::vec3 tilted = apply_normal_map(f, {1, 0.5f, 0.5f}, 1, false);  // c = (1, 0, 0)
  EXPECT_NEAR(glm::length(tilted), 1, 1e-6);
  expect_near(tilted, f.t, 1e-6f, "tilted +x", 0);
  glm::vec3 halfway = apply_normal_map(f, {0.75f, 0.5f, 1}, 1, false);  // c = (0.5, 0, 1)
  EXPECT_GT(glm::dot(halfway, f.t), 0.4f);
  EXPECT_GT(glm::dot(halfway, f.n), 0.85f);

  // Green down negates the bitangent component and nothing else.
  glm::vec3 texel(0.6f, 0.8f, 0.9f);
  glm::vec3 up = apply_normal_map(f, texel, 1, false), down = apply_normal_map(f, texel, 1, true);
  EXPECT_GT(glm::dot(up, f.b), 0.1f);
  EXPECT_NEAR(glm::dot(down, f.b), -glm::dot(up, f.b), 1e-6);
  EXPECT_NEAR(glm::dot(down, f.t), glm::dot(up, f.t), 1e-6);
  EXPECT_NEAR(glm::dot(down, f.n), glm::dot(up, f.n), 1e-6);

  // Strength 0 returns N, strength scales the tilt (glTF normalTexture.scale).
  expect_near(apply_normal_map(f, texel, 0, false), f.n, 1e-6f, "strength 0", 0);
  expect_near(apply_normal_map(f, {1, 0, 0.75f}, 0, true), f.n, 1e-6f, "strength 0", 1);
  glm::vec3 weak = apply_normal_map(f, texel, 0.5f, false);
  EXPECT_GT(glm::dot(weak, f.n), glm::dot(up, f.n));
  // Past 1 the tilt grows toward the surface, a negative strength mirrors it in x and y (glTF scales
  // x and y only), and a strength past a float's square root did not overflow to N.
  auto scaled = [&](float s) {
    const glm::vec3 c = 2.0f * texel - 1.0f;
    return glm::normalize(s * c.x * f.t + s * c.y * f.b + c.z * f.n);
  };
  for (float s : {1.5f, 4.0f, -1.0f, -3.0f, 1e3f})
    expect_near(apply_normal_map(f, texel, s, false), scaled(s), 1e-6f, "strength", int(s));
  const glm::vec3 huge = apply_normal_map(f, texel, 1e30f, false);
  EXPECT_NEAR(glm::dot(huge, f.n), 0, 1e-6);
  EXPECT_NEAR(glm::dot(huge, f.t), 0.2 / std::sqrt(0.4), 1e-6) << "tilted all the way along c's (0.2, 0.6), not the unmapped normal";

  // A texel that decodes to zero keeps N.
  expect_near(apply_normal_map(f, {0.5f, 0.5f, 0.5f}, 1, false), f.n, 1e-6f, "zero texel", 0);
}

// A normal map read through a UV transform (rotated, scaled, mirrored) has its x along increasing s
// and y along t: the frame texture_tangent_frame makes from the mesh-UV frame must be the one
// generate_tangents makes from the transformed UVs themselves. On a flat grid whose UVs are stretched
// and sheared (so the UV metric matters under a rotation), for each transform. Before, normal mapping
// kept the untransformed frame: a map rotated by 180 degrees was lit inverted.
TEST(TextureTangentFrame, IsTheFrameOfTheTransformedUVs) {
  auto uv_of = [](float x, float z) { return glm::vec2(0.5f * x + 0.2f * z, 0.1f - 0.3f * z); };
  const mesh m = make_grid(4, uv_of);
  const std::vector<glm::vec4> plain = tangents_of(m);
  // The grid is flat, so every triangle has the same dP/du and dP/dv.
  glm::vec3 dp_du, dp_dv;
  {
    const glm::uvec3 tri = m.triangles[0];
    const glm::vec3 e1 = m.positions[tri[1]] - m.positions[tri[0]], e2 = m.positions[tri[2]] - m.positions[tri[0]];
    const glm::vec2 d1 = m.uvs[tri[1]] - m.uvs[tri[0]], d2 = m.uvs[tri[2]] - m.uvs[tri[0]];
    const float det = d1.x * d2.y - d1.y * d2.x;
    dp_du = (e1 * d2.y - e2 * d1.y) / det;
    dp_dv = (e2 * d1.x - e1 * d2.x) / det;
  }
  struct transform_case {
    const char* name;
    glm::vec2 scale;
    float rotation;
  };
  for (transform_case c : {transform_case{"rotated 90", {1, 1}, 90}, transform_case{"rotated 180", {1, 1}, 180},
                           transform_case{"rotated 30, stretched", {1.5f, 0.7f}, 30}, transform_case{"mirrored in u", {-1, 1}, 0},
                           transform_case{"mirrored in v, rotated 45", {1, -2}, 45}, transform_case{"both negated", {-2, -1}, 0},
                           transform_case{"tiled", {4, 2}, 0}}) {
    uv_transform transform;
    transform.scale = c.scale, transform.rotation = c.rotation, transform.offset = {0.3f, -0.2f};
    mesh moved = m;
    for (glm::vec2& uv : moved.uvs) uv = apply_uv_transform(transform, uv);
    const std::vector<glm::vec4> expected = tangents_of(moved);
    for (size_t i = 0; i < m.positions.size(); ++i) {
      const tangent_frame f = texture_tangent_frame(make_tangent_frame(m.normals[i], plain[i]), dp_du, dp_dv,
                                                    uv_transform_jacobian(transform));
      expect_near(f.t, glm::vec3(expected[i]), 1e-5f, c.name, i);
      expect_near(f.b, bitangent(m.normals[i], expected[i]), 1e-5f, c.name, i);
      expect_near(f.n, m.normals[i], 1e-6f, c.name, i);
    }
  }
}

// Without a rotation or a mirror (a positive scale, tiling) the frame is kept bit for bit; a singular
// transform keeps it too; without a usable dP/du and dP/dv (a curve's) the frame's own metric serves.
TEST(TextureTangentFrame, PlainTransformsKeepTheFrame) {
  const tangent_frame f = make_tangent_frame(glm::normalize(glm::vec3(0.2f, 1, 0.1f)), {1, 0.1f, -0.3f, -1});
  auto same = [&](const tangent_frame& g) { return g.t == f.t && g.b == f.b && g.n == f.n; };
  const glm::vec3 dp_du(2, 0, 0.1f), dp_dv(0.3f, 0, -1);
  EXPECT_TRUE(same(texture_tangent_frame(f, dp_du, dp_dv, glm::mat2(1))));
  EXPECT_TRUE(same(texture_tangent_frame(f, dp_du, dp_dv, glm::mat2(8, 0, 0, 0.25f))));
  EXPECT_TRUE(same(texture_tangent_frame(f, dp_du, dp_dv, glm::mat2(0))));
  EXPECT_TRUE(same(texture_tangent_frame(f, glm::vec3(0), glm::vec3(0), glm::mat2(3, 0, 0, 2))));
  // Rotated by 180 degrees with no metric: t and b both turn round; mirrored in u: t turns, b stays.
  uv_transform half_turn;
  half_turn.rotation = 180;
  const tangent_frame r = texture_tangent_frame(f, glm::vec3(0), glm::vec3(0), uv_transform_jacobian(half_turn));
  expect_near(r.t, -f.t, 1e-6f, "half turn t", 0);
  expect_near(r.b, -f.b, 1e-6f, "half turn b", 0);
  const tangent_frame mirrored = texture_tangent_frame(f, glm::vec3(0), glm::vec3(0), glm::mat2(-1, 0, 0, 1));
  expect_near(mirrored.t, -f.t, 1e-6f, "mirrored t", 0);
  expect_near(mirrored.b, f.b, 1e-6f, "mirrored b", 0);
}

// The Jacobian of the coordinates a lookup reads, against finite differences of lookups in ramps
// along s and along t: through a rotated, scaled transform, and in the odd repeats of a mirror wrap,
// which read the image backwards.
TEST(TextureTangentFrame, StJacobianMatchesTheLookups) {
  const int size = 64;
  texture_image ramp_s, ramp_t;
  ramp_s.width = ramp_t.width = ramp_s.height = ramp_t.height = size;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const float s = (x + 0.5f) / size, t = 1 - (y + 0.5f) / size;  // row 0 at the top: t = 1
      ramp_s.texels.push_back(glm::vec4(s, s, s, 1));
      ramp_t.texels.push_back(glm::vec4(t, t, t, 1));
    }
  for (texture_wrap wrap : {texture_wrap::mirror, texture_wrap::repeat}) {
    texture_binding b;
    b.wrap_u = b.wrap_v = wrap;
    b.width = b.height = size;
    b.transform.rotation = 30, b.transform.scale = {1.3f, -0.8f}, b.transform.offset = {0.1f, 0.2f};
    int checked = 0;
    for (float u = -1.9f; u < 2; u += 0.137f)
      for (float v = -1.9f; v < 2; v += 0.151f) {
        const glm::vec2 uv(u, v), st = apply_uv_transform(b.transform, uv);
        // Away from the repeats' edges, where a ramp jumps or folds.
        const glm::vec2 f = st - glm::floor(st);
        if (f.x < 0.05f || f.x > 0.95f || f.y < 0.05f || f.y > 0.95f) continue;
        const glm::mat2 j = texture_st_jacobian(b, uv);
        const float h = 1e-3f;
        for (int axis = 0; axis < 2; ++axis) {
          b.image = axis == 0 ? &ramp_s : &ramp_t;
          auto at = [&](glm::vec2 p) { return lookup_texture(b, p).x; };
          const glm::vec2 gradient((at(uv + glm::vec2(h, 0)) - at(uv - glm::vec2(h, 0))) / (2 * h),
                                   (at(uv + glm::vec2(0, h)) - at(uv - glm::vec2(0, h))) / (2 * h));
          // d(value)/du = d(st[axis])/du: row `axis` of the Jacobian.
          EXPECT_NEAR(gradient.x, j[0][axis], 2e-2f) << "wrap " << int(wrap) << " at " << u << "," << v << " axis " << axis;
          EXPECT_NEAR(gradient.y, j[1][axis], 2e-2f) << "wrap " << int(wrap) << " at " << u << "," << v << " axis " << axis;
        }
        ++checked;
      }
    EXPECT_GT(checked, 100);
  }
}
