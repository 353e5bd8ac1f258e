// Tessellation of a surface made of faces (dice_patches), and of a subdivision object's limit surface with OpenSubdiv Bfr, uniform (rate 2^level)
// or adaptive to the view (a rate per cage EDGE from its projected length on screen, divided by the
// dicing rate). Every cage vertex and every edge's interior points are evaluated once, by an owner
// face, and reused by the other faces, so the mesh is watertight bit for bit; faces are processed
// in parallel and the output does not depend on the thread count (TECHNIQUES.md §1.4, Bfr tutorial
// 2.2). Displacement, when given, moves each shared point once (from its owner face, so the mesh
// stays watertight), and the edge rates measure the displaced edges.
#pragma once

#include "camera.h"
#include "displacement.h"
#include "render_mesh.h"
#include "scene.h"

#include <opensubdiv/bfr/parameterization.h>

#include <functional>
#include <memory>
#include <vector>

namespace relief {

struct dicing_settings {
  float dicing_rate = 1;       // target edge length in pixels
  float offscreen_scale = 4;   // off-screen edges are diced this much coarser (as Cycles)
  int max_level_override = -1; // >= 0: replaces every object's max_level (CLI --max-level)
  // Also fill the meshes' dpdu, dpdv and patch_coords (tests, tools). These are the face's own, so every
  // face then evaluates all its vertices; without them (rendering), a face's vertex on a smooth edge or
  // vertex it does not own copies the owner's normal, UV and tangent instead of evaluating them again.
  bool patch_data = true;
  bool tangents = true;        // also fill UV-aligned vertex tangents (only normal maps read them)
};

struct tessellation_stats {
  size_t faces = 0, faces_without_surface = 0;
  size_t vertices = 0, points = 0, triangles = 0;
  size_t evaluated = 0;  // vertices evaluated; the rest copy their owner's (a smooth shared point)
  int min_rate = 0, median_rate = 0, max_rate = 0;
  float dicing_rate = 0;  // px, as diced: the scene's, or coarser under render.max_triangles
  double seconds = 0;
};

// How far Bfr refines around irregular features before it approximates with patches (its defaults are
// 2 and 6), measured against Far's exact limit. Smooth level 2 left points next to extraordinary
// vertices 2.7e-3 (relative) off, level 4 1e-7 on the cube and up to 1.6e-4 on some of OpenSubdiv's
// shapes; level 6 made the faces around such vertices disagree on their normals (5.7e-3). Sharp
// level 6 cut creases of sharpness 6 to 10 short (a cube creased at 7.5: points 3.8e-3 of its size
// off, normals 50 degrees); level 10, where sharpness is infinite, is within 1.6e-7.
constexpr int bfr_smooth_level = 4, bfr_sharp_level = 10;

// Where the object is seen from; camera == nullptr, or a non-adaptive object, gives uniform rates.
struct dicing_view {
  const camera_model* camera = nullptr;
  mat4 world_from_object = mat4(1);
};

// The displacement shader of the object's material (shaders/displacement.h), bound to its textures.
using displacement_function = std::function<displacement_output(const displacement_input&)>;

enum class displaced_normals { analytic, smooth };

struct displacement_settings {
  displacement_function displace;  // empty: no displacement
  displaced_normals normals = displaced_normals::analytic;
};

// ---- the dicer: any surface made of faces ----

// A surface at a patch coordinate, before displacement.
struct patch_sample {
  vec3 p, dpdu, dpdv;
  vec3 dpduu = {0, 0, 0}, dpduv = {0, 0, 0}, dpdvv = {0, 0, 0};  // when asked for (displacement)
  vec3 n;  // unit; where dP/du x dP/dv vanishes (poles, collapsed edges) the surface's own choice
  bool has_uv = false;
  vec2 uv = {0, 0}, duv_du = {1, 0}, duv_dv = {0, 1};
};

// Evaluates one face at a time; one per thread, reused from face to face.
class patch_evaluator {
 public:
  virtual ~patch_evaluator() = default;
  // Readies face `f`; false when it has no surface (a hole). `with_uv`: UVs will be wanted.
  virtual bool begin_face(int f, bool with_uv) = 0;
  virtual OpenSubdiv::Bfr::Parameterization parameterization() const = 0;
  virtual vec3 position(const float coord[2]) = 0;
  virtual void evaluate(const float coord[2], bool second_derivatives, patch_sample& out) = 0;
};

// What the dicer needs of a surface made of faces (the faces of a subdivision cage, Bezier patches,
// the faces of a parametric shape's domain): which vertex and which edge each face corner has (edge k
// runs from corner k to k+1; faces that share an edge or a vertex name the same one), and per face
// its parameterization (Bfr's: a quad, a triangle or a quadrangulated n-gon) and its evaluation.
struct patch_surface {
  std::string source, object_name;  // for messages
  std::vector<int> face_offset = {0};  // first corner of each face, and the corner count last
  std::vector<int> corner_vertex, corner_edge;
  int vertex_count = 0, edge_count = 0;
  bool has_uv = false;
  // Per edge and per vertex: 1 where every face around it evaluates the same normal, UV and tangent
  // there (an interior edge or vertex of a smooth surface, no crease, continuous UVs). Such points are
  // evaluated once, by their owner, for all their faces (see dicing_settings::patch_data). Empty: none.
  std::vector<char> smooth_edge, smooth_vertex;
  std::function<OpenSubdiv::Bfr::Parameterization(int face, int size)> parameterization;
  std::function<std::unique_ptr<patch_evaluator>()> make_evaluator;
  int face_count() const { return int(face_offset.size()) - 1; }
};

// What the dicer measures of a surface before it picks edge rates, none of it dependent on the
// dicing rate: which faces have a surface (holes have none), the owner of each shared edge and vertex
// (the lowest-numbered face with a surface, which evaluates it), and (adaptive) each edge's length on
// screen in pixels, displaced when the material displaces.
struct patch_measure {
  bool adaptive = false;
  std::vector<char> has_surface;
  std::vector<int> edge_owner, vertex_owner;
  std::vector<float> edge_px;
  // (adaptive) Per face, its interior's length on screen in pixels, along u and v (a quad; other
  // faces, triangles and n-gons' quad sub-faces: both the same), measured only on faces with an edge off screen or behind the camera, whose
  // edges alone would dice an interior that is on screen too coarsely (a ground quad larger than the
  // view had micro-edges of 22 px near the camera). 0: the interior follows the edges (Bfr infers it).
  std::vector<glm::vec2> inner_px;
};

// A surface measured once, then counted and diced at any dicing rate without being measured again:
// the triangle budget counts it (and, over the budget, re-counts it coarser) before it is diced.
struct measured_surface {
  std::shared_ptr<const void> owner;  // keeps alive what `patches` refers to (a subdivision's refiner, Bfr factories)
  patch_surface patches;
  subdivision_settings settings;  // adaptive, level and max_level
  displacement_settings displacement;
  patch_measure measure;
  double seconds = 0;  // setting up and measuring took
};

// `dicing` gives the off-screen coarsening the lengths are measured with.
measured_surface measure_patches(patch_surface patches, const subdivision_settings& settings, const dicing_settings& dicing,
                                 const dicing_view& view, const displacement_settings& displacement = {});

// The number of triangles `dice` makes at this dicing rate and max level: from the edge rates alone.
uint64_t count_triangles(const measured_surface& surface, const dicing_settings& dicing);

// The tessellation: uniform (rate 2^level) or one rate per shared edge from its measured length;
// shared vertices and edge points are evaluated once, by their owner face, so faces meet bit for bit.
triangle_mesh dice(const measured_surface& surface, const dicing_settings& dicing, tessellation_stats* stats = nullptr);

// The per-edge rates `dice` uses, one per face corner (the edge from a face's k-th vertex to its
// next), as Embree's level buffer wants them: both faces of an edge get the same integer; faces
// without a surface (holes) get 1. `corner_px`, when given, receives each edge's measured length on
// screen (adaptive only, else 0).
std::vector<int> corner_rates(const measured_surface& surface, const dicing_settings& dicing, std::vector<float>* corner_px = nullptr);
// The min, median and max edge rate, one per shared edge diced (as dice reports them), into `stats`:
// for Embree's grids, which take the same rates per face corner.
void record_edge_rates(const measured_surface& surface, const dicing_settings& dicing, tessellation_stats& stats);

// A micro-quad's size on a face's patch along u and v, from the face's edge rates, for filtering
// displacement lookups. A quad's columns and rows follow its opposite edges (0 and 2 along u, 1 and 3
// along v): Bfr takes each pair's mean as the inner rate, Embree's grid the larger of the two. Other
// faces use their mean rate both ways.
glm::vec2 micro_quad_size(const int* rates, int count, bool embree_grid = false);

// Measures and dices in one go.
triangle_mesh dice_patches(const patch_surface& patches, const subdivision_settings& settings, const dicing_settings& dicing,
                           const dicing_view& view, tessellation_stats* stats = nullptr,
                           const displacement_settings& displacement = {});

// ---- subdivision surfaces ----

// A subdivision object's limit surface (OpenSubdiv Bfr) as patches, measured.
measured_surface measure_subdivision(const polygon_mesh& cage, const subdivision_settings& settings, const dicing_settings& dicing,
                                     const dicing_view& view, const std::string& object_name,
                                     const displacement_settings& displacement = {});

// measure_subdivision, then dice or corner_rates: for one-off uses (tools, tests).
triangle_mesh tessellate_subdivision(const polygon_mesh& cage, const subdivision_settings& settings,
                                     const dicing_settings& dicing, const dicing_view& view,
                                     const std::string& object_name, tessellation_stats* stats = nullptr,
                                     const displacement_settings& displacement = {});
std::vector<int> subdivision_edge_rates(const polygon_mesh& cage, const subdivision_settings& settings,
                                        const dicing_settings& dicing, const dicing_view& view,
                                        const std::string& object_name, const displacement_settings& displacement = {},
                                        std::vector<float>* corner_px = nullptr);

// The lecture's factored Catmull-Clark (lecture_subdivision.h), `settings.level` uniform steps on a
// cage of triangles and quads: control points, flat per face with smooth vertex normals; UVs are
// refined with their boundaries locked. Creases, corners and holes do not apply (a warning says so).
triangle_mesh subdivide_lecture(const polygon_mesh& cage, const subdivision_settings& settings,
                                const std::string& object_name);

// Screen-space length in pixels of a polyline through world-space points, or, for points off screen
// or behind the camera, the length it would have at its distance, divided by `offscreen_scale`.
// `on_screen`, when given, says which of the two it was.
float projected_length_px(const camera_model& camera, const vec3* points, int count, float offscreen_scale,
                          bool* on_screen = nullptr);

}  // namespace relief
