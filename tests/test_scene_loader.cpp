// Scene parsing: the whole format contract, and error messages that name the file and JSON path.
#include "log.h"
#include "render_scene.h"
#include "scene_error.h"
#include "scene_loader.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

using namespace relief;

namespace {

const std::string cube_inline = R"("mesh": { "positions": [[0,0,0],[1,0,0],[1,1,0],[0,1,0]], "faces": [[0,1,2,3]] })";

std::string error_of(const std::string& text, const std::string& path = "test.json") {
  try {
    parse_scene_json(text, path);
  } catch (const scene_error& e) {
    return e.what();
  }
  return "<no error>";
}

TEST(SceneLoader, ParsesEverySection) {
  std::string text = R"({
    // comments are allowed
    "relief": 1,
    "camera": { "from": [0, 1.5, 4], "to": [0, 0.5, 0], "up": [0, 1, 0], "yfov": 35, "aperture": 0.1, "focus_distance": 4 },
    "film": { "width": 64, "height": 48, "filter": "box" },
    "render": { "spp": 8, "max_bounces": 3, "seed": 7, "subdivision": "embree", "dicing_rate": 2.0, "detail": "bump",
                "sampler": "independent" },
    "materials": {
      "rock": { "type": "pbr", "base_color": [0.5, 0.4, 0.3], "metallic": 0.2, "roughness": 0.6, "emission": [0, 0, 0] },
      "lamp": { "type": "diffuse", "emission": [5, 5, 5] }
    },
    "objects": [
      { "name": "rock", )" + cube_inline + R"(, "material": "rock",
        "transform": { "translate": [1, 2, 3], "rotate": [0, 90, 0], "scale": [2, 2, 2] },
        "subdivision": { "scheme": "loop", "adaptive": false, "level": 2, "max_level": 5, "boundary": "edge-only",
                         "crease_method": "chaikin", "triangle_subdivision": "smooth", "uv_interpolation": "boundaries",
                         "creases": [[0, 1, 2.0]], "corners": [[2, 10.0]], "holes": [0] } },
      { )" + cube_inline + R"(, "material": "lamp" }
    ],
    "lights": [
      { "type": "point", "position": [2, 4, 2], "intensity": [50, 50, 50] },
      { "type": "directional", "direction": [-1, -1, -0.5], "irradiance": [3, 3, 3], "angle": 0.5 },
      { "type": "rect", "center": [0, 3, 0], "u": [1, 0, 0], "v": [0, 0, 1], "radiance": [10, 10, 10] }
    ],
    "environment": { "color": [0.1, 0.2, 0.3], "intensity": 2 }
  })";
  scene_data s = parse_scene_json(text, "/tmp/scene.json");
  ASSERT_TRUE(s.camera);
  EXPECT_FLOAT_EQ(s.camera->yfov, 35);
  EXPECT_FLOAT_EQ(s.camera->aperture, 0.1f);
  EXPECT_EQ(s.film.width, 64);
  EXPECT_EQ(s.render.spp, 8);
  EXPECT_EQ(s.render.max_bounces, 3);
  EXPECT_EQ(s.render.seed, 7u);
  EXPECT_EQ(s.render.subdivision, subdivision_backend::embree);
  EXPECT_EQ(s.render.detail, detail_mode::bump);
  EXPECT_EQ(s.render.sampler, sample_pattern::independent);
  EXPECT_EQ(parse_scene_json(R"({"relief": 1})", "/tmp/default.json").render.sampler, sample_pattern::sobol);
  EXPECT_NE(error_of(R"({"relief": 1, "render": {"sampler": "halton"}})").find("render.sampler"), std::string::npos);
  ASSERT_EQ(s.materials.size(), 2u);
  const material_data& rock_material = s.materials[s.objects[0].material];
  EXPECT_EQ(rock_material.name, "rock");
  EXPECT_EQ(rock_material.base_color.factor, vec3(0.5f, 0.4f, 0.3f));
  EXPECT_FLOAT_EQ(rock_material.roughness.factor, 0.6f);
  EXPECT_EQ(s.materials[s.objects[1].material].type, material_type::diffuse);
  ASSERT_EQ(s.objects.size(), 2u);
  const object_data& rock = s.objects[0];
  EXPECT_EQ(rock.name, "rock");
  EXPECT_EQ(s.objects[1].name, "object1");
  EXPECT_EQ(rock.subdivision.scheme, subdivision_scheme::loop);
  EXPECT_FALSE(rock.subdivision.adaptive);
  EXPECT_EQ(rock.subdivision.level, 2);
  EXPECT_EQ(rock.subdivision.max_level, 5);
  EXPECT_EQ(rock.subdivision.boundary, boundary_interpolation::edge_only);
  EXPECT_EQ(rock.subdivision.creasing, crease_method::chaikin);
  EXPECT_EQ(rock.subdivision.triangles, triangle_subdivision::smooth);
  EXPECT_EQ(rock.subdivision.uv_interp, uv_interpolation::boundaries);
  ASSERT_EQ(rock.subdivision.creases.size(), 1u);
  EXPECT_FLOAT_EQ(rock.subdivision.creases[0].sharpness, 2.0f);
  ASSERT_EQ(rock.subdivision.corners.size(), 1u);
  EXPECT_EQ(rock.subdivision.holes, std::vector<int>{0});
  // Scale, then rotate 90 degrees about Y, then translate: (1, 0, 0) -> (2, 0, 0) -> (0, 0, -2) -> (1, 2, 1).
  vec4 p = rock.world_from_object * vec4(1, 0, 0, 1);
  EXPECT_NEAR(p.x, 1, 1e-5);
  EXPECT_NEAR(p.y, 2, 1e-5);
  EXPECT_NEAR(p.z, 1, 1e-5);
  ASSERT_EQ(s.lights.size(), 3u);
  EXPECT_EQ(s.lights[1].type, light_type::directional);
  EXPECT_NEAR(glm::length(s.lights[1].direction), 1, 1e-6);
  EXPECT_EQ(s.environment.color, vec3(0.1f, 0.2f, 0.3f));
  EXPECT_FLOAT_EQ(s.environment.intensity, 2);
}

TEST(SceneLoader, DefaultsWhenSectionsAreMissing) {
  scene_data s = parse_scene_json(R"({ "relief": 1, "objects": [ { )" + cube_inline + R"( } ] })", "x.json");
  EXPECT_FALSE(s.camera);
  EXPECT_EQ(s.film.width, 640);
  EXPECT_EQ(s.render.spp, 64);
  EXPECT_EQ(s.objects[0].material, -1);
  EXPECT_EQ(s.objects[0].subdivision.scheme, subdivision_scheme::none);
  // A subdivision block without a scheme means Catmull-Clark.
  scene_data t = parse_scene_json(R"({ "relief": 1, "objects": [ { )" + cube_inline + R"(, "subdivision": {} } ] })", "x.json");
  EXPECT_EQ(t.objects[0].subdivision.scheme, subdivision_scheme::catmull_clark);
  EXPECT_EQ(t.objects[0].subdivision.boundary, boundary_interpolation::edge_and_corner);
}

TEST(SceneLoader, MatrixTransformIsColumnMajor) {
  scene_data s = parse_scene_json(R"({ "relief": 1, "objects": [ { )" + cube_inline +
                                      R"(, "transform": { "matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 5,6,7,1] } } ] })",
                                  "x.json");
  vec4 p = s.objects[0].world_from_object * vec4(0, 0, 0, 1);
  EXPECT_EQ(vec3(p), vec3(5, 6, 7));
}

TEST(SceneLoader, UnknownKeyNamesItsPath) {
  std::string e = error_of(R"({ "relief": 1, "objects": [ {}, { )" + cube_inline + R"(, "subdivision": { "sheme": "loop" } } ] })",
                           "scenes/typo.json");
  EXPECT_NE(e.find("scenes/typo.json"), std::string::npos) << e;
  EXPECT_NE(e.find("objects[0]: missing key 'mesh'"), std::string::npos) << e;
  e = error_of(R"({ "relief": 1, "objects": [ { )" + cube_inline + R"( }, { )" + cube_inline +
               R"(, "subdivision": { "sheme": "loop" } } ] })", "scenes/typo.json");
  EXPECT_NE(e.find("objects[1].subdivision.sheme: unknown key"), std::string::npos) << e;
  EXPECT_NE(error_of(R"({ "relief": 1, "camra": {} })").find("camra: unknown key"), std::string::npos);
}

TEST(SceneLoader, WrongTypesAndRanges) {
  EXPECT_NE(error_of(R"({ "relief": 1, "render": { "spp": "many" } })").find("render.spp: expected an integer"), std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "render": { "spp": -1 } })").find("render.spp: value -1 is outside"), std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "film": { "width": 0 } })").find("film.width"), std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "render": { "dicing_rate": 0 } })").find("render.dicing_rate"), std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "camera": { "from": [0, 1] } })").find("camera.from: expected an array of 3 numbers"), std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "render": { "subdivision": "osdd" } })").find("unknown value 'osdd' (expected osd|embree)"), std::string::npos);
  std::string level = error_of(R"({ "relief": 1, "objects": [ { )" + cube_inline + R"(, "subdivision": { "level": 40 } } ] })");
  EXPECT_NE(level.find("objects[0].subdivision.level: value 40 is outside [0, 12]"), std::string::npos) << level;
  EXPECT_NE(error_of(R"({ "relief": 2 })").find("relief"), std::string::npos);
  EXPECT_NE(error_of(R"({ "camera": {} })").find("missing format version"), std::string::npos);
  EXPECT_NE(error_of(R"([1, 2])").find("expected an object"), std::string::npos);
}

TEST(SceneLoader, NegativeColoursAndLightsAreErrors) {
  // They rendered negative pixels (a rect light of radiance -1: R down to -0.03).
  EXPECT_NE(error_of(R"({ "relief": 1, "lights": [ { "type": "rect", "center": [0, 1, 0], "u": [1, 0, 0], "v": [0, 0, 1],
                                                       "radiance": [1, -1, 1] } ] })")
                .find("lights[0].radiance[1]: value -1 is negative"), std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "lights": [ { "type": "point", "position": [0, 1, 0], "intensity": [-5, 1, 1] } ] })")
                .find("lights[0].intensity[0]: value -5 is negative"), std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "materials": { "m": { "base_color": -0.5 } } })").find("materials.m.base_color: value -0.5 is negative"),
            std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "materials": { "m": { "emission": [0, 0, -1] } } })").find("materials.m.emission[2]"),
            std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "environment": { "color": [0.1, -0.2, 0.3] } })").find("environment.color[1]"),
            std::string::npos);
  EXPECT_EQ(error_of(R"({ "relief": 1, "materials": { "m": { "base_color": [0, 0.5, 1], "emission": 2 } } })"), "<no error>");
}

TEST(SceneLoader, InlineFacesAreRepairedAsOBJFacesAre) {
  // The same repair and warnings as an OBJ cage's (repair_polygon_faces): [0, 0, 1, 2] loses its
  // repeat, [1, 1, 1] is removed, and UVs follow their corners.
  clear_recorded_warnings();
  scene_data s = parse_scene_json(R"({ "relief": 1, "objects": [ { "mesh": {
      "positions": [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], "faces": [[0, 0, 1, 2], [1, 1, 1], [0, 2, 3]],
      "uvs": [[0, 0], [1, 0], [1, 1], [0, 1]], "uv_faces": [[3, 0, 1, 2], [1, 1, 1], [0, 2, 3]] } } ] })", "r.json");
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.meshes[0].face_sizes, (std::vector<int>{3, 3}));
  EXPECT_EQ(s.meshes[0].face_vertices, (std::vector<int>{0, 1, 2, 0, 2, 3}));
  EXPECT_EQ(s.meshes[0].face_uvs, (std::vector<int>{3, 1, 2, 0, 2, 3})) << "the first corner of vertex 0 keeps its UV";
  auto warnings = recorded_warnings();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("r.json: objects[0].mesh.faces: 2 face(s) repeat a vertex: the repeats are dropped, and 1 face(s) "
                             "left with fewer than 3 vertices are removed"), std::string::npos) << warnings[0];
  EXPECT_NE(error_of(R"({ "relief": 1, "objects": [ { "mesh": { "positions": [[0, 0, 0], [1, 0, 0]], "faces": [[0, 0, 1]] } } ] })")
                .find("objects[0].mesh.faces: no face is left with 3 different vertices"), std::string::npos);
  // Holes count faces as the file does: face 2 is the repaired mesh's face 1; a hole on the removed
  // face 1 has nothing to cut; face 3 does not exist.
  const std::string repaired_mesh = R"("mesh": { "positions": [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]],
                                                 "faces": [[0, 1, 2], [1, 1, 1], [0, 2, 3]] })";
  scene_data holed = parse_scene_json(R"({ "relief": 1, "objects": [ { )" + repaired_mesh +
                                          R"(, "subdivision": { "holes": [2, 1] } } ] })", "r.json");
  EXPECT_EQ(holed.objects[0].subdivision.holes, std::vector<int>{1});
  EXPECT_NE(error_of(R"({ "relief": 1, "objects": [ { )" + repaired_mesh + R"(, "subdivision": { "holes": [3] } } ] })")
                .find("objects[0].subdivision.holes[0]: value 3 is outside [0, 2]"), std::string::npos);
}

// JSON would keep the last of two equal keys without a word: the second is refused, with its path.
TEST(SceneLoader, DuplicateKeysAreErrors) {
  EXPECT_NE(error_of(R"({ "relief": 1, "render": { "spp": 4, "spp": 64 } })").find("test.json: render.spp: this key appears twice"),
            std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "objects": [ { )" + cube_inline + R"( }, { "name": "b", )" + cube_inline + R"(, "name": "c" } ] })")
                .find("objects[1].name: this key appears twice"),
            std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "relief": 1 })").find("test.json: relief: this key appears twice"), std::string::npos);
  // Equal keys in different objects are fine.
  EXPECT_EQ(error_of(R"({ "relief": 1, "camera": { "yfov": 30 }, "film": { "width": 8, "height": 8 }, "render": { "spp": 1 } })"), "<no error>");
}

// Settings that leave the user something else than asked say so.
TEST(SceneLoader, SubdivisionSettingsThatUndoThemselvesWarn) {
  clear_recorded_warnings();
  parse_scene_json(R"({ "relief": 1, "objects": [ { )" + cube_inline + R"(, "subdivision": { "adaptive": false, "level": 10 } } ] })", "l.json");
  parse_scene_json(R"({ "relief": 1, "objects": [ { )" + cube_inline + R"(, "subdivision": { "holes": [0] } } ] })", "h.json");
  auto warnings = recorded_warnings();
  ASSERT_EQ(warnings.size(), 2u);
  // --max-level replaces max_level after the scene is read: the warning must hold under it too.
  EXPECT_EQ(warnings[0], "l.json: objects[0].subdivision.level: 10 is above max_level 8, which caps it: the surface is refined 8 levels "
                         "unless --max-level replaces the cap (raise max_level too)");
  EXPECT_EQ(warnings[1], "h.json: objects[0].subdivision.holes: every face of the cage is a hole: nothing of the object is left to see");
  clear_recorded_warnings();
  parse_scene_json(R"({ "relief": 1, "objects": [ { )" + cube_inline + R"(, "subdivision": { "adaptive": false, "level": 10, "max_level": 10 } } ] })", "ok.json");
  EXPECT_TRUE(recorded_warnings().empty());
  // A curve of radius 0 everywhere cannot be seen (a sphere of radius 0 is an error; a curve may thin to 0 at a point).
  parse_scene_json(R"({ "relief": 1, "objects": [ { "bspline_curves": { "curves": [
                         { "points": [[0,0,0],[1,0,0],[2,0,0],[3,0,0]], "radius": 0 },
                         { "points": [[0,1,0],[1,1,0],[2,1,0],[3,1,0]], "radius": [0, 0.1, 0.1, 0] } ] } } ] })",
                   "curve.json");
  warnings = recorded_warnings();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "curve.json: objects[0].bspline_curves.curves[0].radius: 0 at every control point: the curve has no thickness and cannot be seen");
  clear_recorded_warnings();
  // A crease or corner given twice: the last sharpness is used (OpenSubdiv's and Embree's rule), and it says so.
  parse_scene_json(R"({ "relief": 1, "objects": [ { )" + cube_inline +
                       R"(, "subdivision": { "creases": [[0, 1, 2], [2, 3, 1], [1, 0, 3]], "corners": [[2, 1], [2, 1]] } } ] })",
                   "c.json");
  warnings = recorded_warnings();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "c.json: objects[0].subdivision: creases or corners given twice with two sharpnesses (the last is used): edge 0-1: "
                         "sharpness 2, then 3");
  clear_recorded_warnings();
  // Settings that had no effect said nothing: creases on flat faces, a hole twice
  // (info counted it twice), the default level over a lower max_level.
  const std::pair<const char*, const char*> ignored[] = {
      {R"("scheme": "none", "creases": [[0, 1, 2]])", "objects[0].subdivision.creases: the none scheme keeps the cage's flat faces"},
      {R"("scheme": "bilinear", "corners": [[0, 2]])", "objects[0].subdivision.corners: the bilinear scheme keeps the cage's flat faces"},
      {R"("holes": [0, 0])", "objects[0].subdivision.holes[1]: face 0 is already a hole"},
      {R"("adaptive": false, "max_level": 2)", "objects[0].subdivision.max_level: the default level 3 is above max_level 2"}};
  for (const auto& [settings, message] : ignored) {
    clear_recorded_warnings();
    scene_data s = parse_scene_json(R"({ "relief": 1, "objects": [ { )" + cube_inline + R"(, "subdivision": { )" + settings + " } } ] }",
                                    "i.json");
    warnings = recorded_warnings();
    bool said = false;
    for (const std::string& w : warnings) said = said || w.find(message) != std::string::npos;
    EXPECT_TRUE(said) << settings << (warnings.empty() ? "" : ": " + warnings[0]);
    if (std::string(settings).find("holes") != std::string::npos) {
      EXPECT_EQ(s.objects[0].subdivision.holes.size(), 1u);
    }
  }
  clear_recorded_warnings();
}

TEST(SceneLoader, TextureThatIsAFolder) {
  EXPECT_NE(error_of(R"({ "relief": 1, "textures": { "t": { "file": "." } } })", "/tmp/t.json")
                .find("/tmp/t.json: textures.t.file: the texture is a folder, not an image file: /tmp/"),
            std::string::npos)
      << error_of(R"({ "relief": 1, "textures": { "t": { "file": "." } } })", "/tmp/t.json");
  // An empty name is said to be one (it read as the scene's folder).
  EXPECT_NE(error_of(R"({ "relief": 1, "textures": { "t": { "file": "" } } })", "/tmp/t.json").find("textures.t.file: the file name is empty"),
            std::string::npos);
}

// Values of a type no reader of them takes say what they take; a whole number past 64 bits is out of
// range ("expected an integer" before).
TEST(SceneLoader, MessagesSayWhatAValueMayBe) {
  EXPECT_NE(error_of(R"({ "relief": 1, "materials": { "m": { "base_color": null } } })")
                .find("materials.m.base_color: expected a colour [r, g, b], a number (grey) or a texture name"),
            std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "materials": { "m": { "roughness": [0.5] } } })")
                .find("materials.m.roughness: expected a number or a texture name"),
            std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "render": { "spp": 99999999999999999999999 } })").find("render.spp: value 9.999999999999999e+22 is outside [1, 16777216]"),
            std::string::npos)
      << error_of(R"({ "relief": 1, "render": { "spp": 99999999999999999999999 } })");
  EXPECT_NE(error_of(R"({ "relief": 1, "render": { "spp": 2.5 } })").find("render.spp: expected an integer"), std::string::npos);
}

TEST(SceneLoader, DanglingNamesAndIndices) {
  EXPECT_NE(error_of(R"({ "relief": 1, "objects": [ { )" + cube_inline + R"(, "material": "nope" } ] })")
                .find("objects[0].material: unknown material 'nope'"), std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "materials": { "m": { "base_color": "tex" } } })")
                .find("materials.m.base_color: unknown texture 'tex'"), std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "objects": [ { )" + cube_inline + R"(, "subdivision": { "creases": [[0, 9, 1]] } } ] })")
                .find("objects[0].subdivision.creases[0][1]: value 9 is outside [0, 3]"), std::string::npos);
  // A crease across the quad's diagonal lies on no edge: the scene is named, not the mesh's file.
  EXPECT_NE(error_of(R"({ "relief": 1, "objects": [ { )" + cube_inline + R"(, "subdivision": { "creases": [[0, 1, 1], [0, 2, 1]] } } ] })")
                .find("objects[0].subdivision.creases[1]: vertices 0 and 2 are not joined by an edge of the cage"), std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "objects": [ { )" + cube_inline + R"(, "subdivision": { "holes": [1] } } ] })")
                .find("objects[0].subdivision.holes[0]"), std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "objects": [ { "mesh": { "positions": [[0,0,0]], "faces": [[0, 1, 2]] } } ] })")
                .find("objects[0].mesh.faces[0][1]: value 1 is outside [0, 0]"), std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "objects": [ { "mesh": "missing.obj" } ] })", "/tmp/s.json")
                .find("mesh file not found: /tmp/missing.obj"), std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "textures": { "t": { "file": "missing.png" } } })", "/tmp/s.json")
                .find("textures.t.file: texture file not found: /tmp/missing.png"), std::string::npos);
}

// Two objects of one name (an animation key moved both), a NUL in a string (a file name ended there),
// and an integer of 2^63 or more (read as a long long it wrapped, and the message quoted -1).
TEST(SceneLoader, UniqueNamesNoNulsAndHugeIntegers) {
  EXPECT_NE(error_of(R"({ "relief": 1, "objects": [ { "name": "a", )" + cube_inline + R"( }, { "name": "a", )" + cube_inline + R"( } ] })")
                .find("objects[1].name: 'a' is also the name of objects[0]: object names must be unique"),
            std::string::npos);
  // An unnamed object's default name ("object1") is no name a key can give: it does not clash.
  EXPECT_EQ(error_of(R"({ "relief": 1, "objects": [ { "name": "object1", )" + cube_inline + R"( }, { )" + cube_inline + R"( } ] })"),
            "<no error>");
  EXPECT_NE(error_of(R"({ "relief": 1, "textures": { "t": { "file": "a.png\u0000.exr" } } })")
                .find("textures.t.file: the string holds a NUL character"),
            std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "render": { "max_bounces": 18446744073709551615 } })")
                .find("render.max_bounces: value 18446744073709551615 is outside [0, 1024]"),
            std::string::npos)
      << error_of(R"({ "relief": 1, "render": { "max_bounces": 18446744073709551615 } })");
  EXPECT_NE(error_of(R"({ "relief": 1, "render": { "max_bounces": 9223372036854775808 } })").find("value 9223372036854775808 is outside"),
            std::string::npos);
}

// Angles are reduced to one turn before they become floats: 1e10 degrees (280 plus whole turns) kept
// none of its angle and turned the sky elsewhere. Rect lights past 1e9 lit nothing.
TEST(SceneLoader, HugeAnglesAndLights) {
  scene_data s = parse_scene_json(R"({ "relief": 1, "environment": { "color": [1, 1, 1], "rotation": 1e10 } })", "s.json");
  EXPECT_NEAR(s.environment.rotation, 280.0f, 1e-3f);
  EXPECT_NE(error_of(R"({ "relief": 1, "lights": [ { "type": "rect", "center": [0, 1, 0], "u": [1e10, 0, 0],
                          "v": [0, 0, 1], "radiance": [1, 1, 1] } ] })")
                .find("lights[0]: rect light edges u and v must be at most 1e9 long"),
            std::string::npos);
}

// A spot light's inner angle may equal its outer one as written: 12.2, 0.7 and 15.2 were refused
// ("outside [0.0, 12.199999809265137]"), the bound being the outer angle rounded to float.
TEST(SceneLoader, SpotInnerAngleMayEqualTheOuterOne) {
  for (const char* angle : {"12.2", "0.7", "15.2", "90"}) {
    std::string light = std::string(R"({ "type": "spot", "position": [0, 1, 0], "direction": [0, -1, 0], "intensity": [1, 1, 1],
                                         "outer_angle": )") + angle + R"(, "inner_angle": )" + angle + " }";
    scene_data s = parse_scene_json(R"({ "relief": 1, "lights": [ )" + light + " ] }", "s.json");
    ASSERT_EQ(s.lights.size(), 1u);
    EXPECT_EQ(s.lights[0].inner_angle, s.lights[0].outer_angle) << angle;
  }
  EXPECT_NE(error_of(R"({ "relief": 1, "lights": [ { "type": "spot", "position": [0, 1, 0], "direction": [0, -1, 0],
                          "intensity": [1, 1, 1], "outer_angle": 12.2, "inner_angle": 12.21 } ] })")
                .find("lights[0].inner_angle"),
            std::string::npos);
}

// nlohmann::json ends a document at a NUL byte: what followed went unread, and the file loaded.
TEST(SceneLoader, NulByteIsNotText) {
  const std::string text("{ \"relief\": 1 }\0{ garbage", 26);
  EXPECT_NE(error_of(text).find("test.json: line 1, column 16: malformed JSON (a NUL byte: the file is not text)"), std::string::npos)
      << error_of(text);
}

TEST(SceneLoader, BaseColourAtMostOne) {
  EXPECT_NE(error_of(R"({ "relief": 1, "materials": { "m": { "base_color": [0.5, 5, 0.5] } } })")
                .find("materials.m.base_color[1]: value 5 is outside [0, 1]: a base colour reflects at most all the light"),
            std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "materials": { "m": { "base_color": 1.5 } } })").find("materials.m.base_color: value 1.5 is outside"),
            std::string::npos);
  EXPECT_EQ(error_of(R"({ "relief": 1, "materials": { "m": { "base_color": [1, 1, 1], "emission": [5, 5, 5] } } })"), "<no error>");
}

TEST(SceneLoader, ZeroUpAndEmptyPositions) {
  EXPECT_NE(error_of(R"({ "relief": 1, "camera": { "from": [0, 0, 5], "to": [0, 0, 0], "up": [0, 0, 0] } })")
                .find("camera.up: 'up' is the zero vector"),
            std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "objects": [ { "mesh": { "positions": [], "faces": [[0, 1, 2]] } } ] })")
                .find("objects[0].mesh.positions: the mesh has no positions"),
            std::string::npos);
}

TEST(SceneLoader, RectLightEdgesMustBePerpendicular) {
  std::string e = error_of(R"({ "relief": 1, "lights": [ { "type": "rect", "center": [0, 1, 0], "u": [1, 0, 0],
                               "v": [0.9, 0, 1], "radiance": [1, 1, 1] } ] })");
  EXPECT_NE(e.find("lights[0]: rect light edges u and v must be perpendicular"), std::string::npos) << e;
}

// Perpendicular edges of 1e-12 make an area no float holds: "too small", not "parallel".
TEST(SceneLoader, RectLightOfZeroAreaSaysWhy) {
  auto rect = [](const std::string& u, const std::string& v) {
    return error_of(R"({ "relief": 1, "lights": [ { "type": "rect", "center": [0, 1, 0], "u": )" + u + R"(, "v": )" + v +
                    R"(, "radiance": [1, 1, 1] } ] })");
  };
  std::string e = rect("[1e-12, 0, 0]", "[0, 0, 1e-12]");
  EXPECT_NE(e.find("lights[0]: rect light area 4e-24 is too small for the renderer's 32-bit floats"), std::string::npos) << e;
  EXPECT_EQ(e.find("parallel"), std::string::npos) << e;
  e = rect("[1, 0, 0]", "[2, 0, 0]");
  EXPECT_NE(e.find("lights[0]: rect light has zero area (u and v parallel)"), std::string::npos) << e;
  e = rect("[1, 0, 0]", "[0, 0, 0]");
  EXPECT_NE(e.find("lights[0]: rect light has zero area (v is zero)"), std::string::npos) << e;
}

// A height or normal map on a mesh without UVs read one texel everywhere, without a word: a
// displacement moved the whole object by one amount, bump and normal maps did nothing.
TEST(SceneLoader, DetailMapsOnAMeshWithoutUVsWarn) {
  const std::string height = std::string(RELIEF_SOURCE_DIR) + "/scenes/assets/textures/relief_cobblestone/cobblestone_height.png";
  auto scene = [&](const std::string& material, const std::string& uvs) {
    return R"({ "relief": 1, "textures": { "h": { "file": ")" + height + R"(" } }, "materials": { "stone": )" + material +
           R"( }, "objects": [ { "name": "quad", "material": "stone", "mesh": { "positions": [[0,0,0],[1,0,0],[1,1,0],[0,1,0]],
           "faces": [[0,1,2,3]])" + uvs + " } } ] }";
  };
  const std::string no_uvs = "", uvs = R"(, "uvs": [[0,0],[1,0],[1,1],[0,1]])";
  clear_recorded_warnings();
  parse_scene_json(scene(R"({ "height": { "texture": "h" }, "detail": "displacement" })", no_uvs), "nouv.json");
  auto warnings = recorded_warnings();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "nouv.json: objects[0].mesh: object 'quad': its material 'stone' has a height map, but the mesh given inline "
                         "has no UVs: the map reads UV (0, 0), one texel, everywhere (a displacement moves the whole object by one "
                         "amount; bump and normal maps change nothing); give the mesh UVs (OBJ vt, or \"uvs\")");
  clear_recorded_warnings();
  parse_scene_json(scene(R"({ "normal_map": { "texture": "h" } })", no_uvs), "nouv.json");
  warnings = recorded_warnings();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("its material 'stone' has a normal map, but the mesh given inline has no UVs"), std::string::npos)
      << warnings[0];
  clear_recorded_warnings();
  parse_scene_json(scene(R"({ "height": { "texture": "h" } })", uvs), "uv.json");
  parse_scene_json(scene(R"({ "base_color": "h" })", no_uvs), "colour.json");  // a colour reads one texel too, but is no detail map
  EXPECT_TRUE(recorded_warnings().empty()) << recorded_warnings()[0];
  clear_recorded_warnings();
}

TEST(SceneLoader, MalformedJsonGivesLineAndColumn) {
  std::string e = error_of("{\n  \"relief\": 1,\n  \"film\": { \"width\": 64,, }\n}", "bad.json");
  EXPECT_NE(e.find("bad.json: line 3, column"), std::string::npos) << e;
  EXPECT_NE(e.find("malformed JSON"), std::string::npos) << e;
  EXPECT_NE(error_of("{ \"relief\": 1, ", "cut.json").find("cut.json: line 1"), std::string::npos);
}

// Transforms are affine: a projective last row is refused (points are never divided by w), and a
// scale of zero warns.
TEST(SceneLoader, ProjectiveAndCollapsingTransforms) {
  auto with_transform = [](const std::string& transform) {
    return R"({ "relief": 1, "objects": [ { )" + cube_inline + R"(, "transform": )" + transform + " } ] }";
  };
  EXPECT_NE(error_of(with_transform(R"({ "matrix": [1,0,0,1, 0,1,0,0, 0,0,1,0, 0,0,0,1] })"))
                .find("objects[0].transform.matrix: the last row (elements 3, 7, 11, 15) must be 0, 0, 0, 1"),
            std::string::npos);
  EXPECT_NE(error_of(with_transform(R"({ "matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,0] })")).find("must be 0, 0, 0, 1"),
            std::string::npos);
  clear_recorded_warnings();
  parse_scene_json(with_transform(R"({ "scale": [1, 0, 1] })"), "flat.json");
  auto warnings = recorded_warnings();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "flat.json: objects[0].transform: the transform collapses the object (a scale of zero): nothing of it can be seen");
  clear_recorded_warnings();
  parse_scene_json(with_transform(R"({ "matrix": [2,0,0,0, 0,2,0,0, 0,0,2,0, 1,2,3,1] })"), "fine.json");
  EXPECT_TRUE(recorded_warnings().empty());
}

// Messages quote files; what reaches the terminal keeps UTF-8 text and shows other bytes as \xNN.
TEST(SceneLoader, MessagesPrintOnlyText) {
  EXPECT_EQ(printable_utf8("caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x90\x84 ok\n"), "caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x90\x84 ok\n");
  EXPECT_EQ(printable_utf8("\xff\xfe"), "\\xFF\\xFE");
  EXPECT_EQ(printable_utf8("a\x1b[31mb\x7f"), "a\\x1B[31mb\\x7F");  // no terminal escapes
  EXPECT_EQ(printable_utf8("\xc3"), "\\xC3");                          // a sequence cut short
  EXPECT_EQ(printable_utf8("\xc3("), "\\xC3(");                        // a lead byte without its continuation
}

TEST(SceneLoader, NumbersPastTheirRangeNameTheFileAndThePlace) {
  // Past a double's range nlohmann::json throws out_of_range, not parse_error: still the file's message.
  std::string e = error_of(R"({ "relief": 1, "camera": { "yfov": 1e400 } })", "big.json");
  EXPECT_NE(e.find("big.json: malformed JSON (number overflow parsing '1e400')"), std::string::npos) << e;
  // Past a float's range every number would turn infinite when stored.
  e = error_of(R"({ "relief": 1, "camera": { "from": [0, 0, -1e39] } })", "big.json");
  EXPECT_NE(e.find("big.json: camera.from[2]: value -1e+39 does not fit a 32-bit float"), std::string::npos) << e;
  e = error_of(R"({ "relief": 1, "camera": { "from": [0, 0, 3e38] } })", "big.json");
  EXPECT_NE(e.find("big.json: camera: 'from' and 'to' are too far apart"), std::string::npos) << e;
  EXPECT_EQ(error_of(R"({ "relief": 1, "lights": [ { "type": "directional", "direction": [0, -1, 0],
                                                       "irradiance": [3e38, 1, 1] } ] })"),
            "<no error>") << "the largest floats still load";
}

TEST(SceneLoader, RelativePathsAndTexturesFromTheSceneFolder) {
  namespace fs = std::filesystem;
  fs::path dir = fs::temp_directory_path() / "relief_scene_loader_test";
  fs::create_directories(dir / "meshes");
  std::ofstream(dir / "meshes" / "quad.obj") << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                                                "f 1/1 2/2 3/3 4/4\nt crease 2/1/0 0 1 3.0\n";
  std::ofstream(dir / "scene.json") << R"({ "relief": 1, "objects": [
      { "mesh": "meshes/quad.obj", "subdivision": { "creases": [[1, 2, 1.0]] } },
      { "mesh": "meshes/quad.obj" } ] })";
  scene_data s = load_scene((dir / "scene.json").string());
  ASSERT_EQ(s.meshes.size(), 1u) << "the same OBJ is loaded once";
  ASSERT_EQ(s.objects.size(), 2u);
  // The OBJ's crease tag plus the scene's own crease.
  EXPECT_EQ(s.objects[0].subdivision.creases.size(), 2u);
  EXPECT_EQ(s.objects[1].subdivision.creases.size(), 1u);
  EXPECT_TRUE(s.camera) << "a default camera frames the scene";
  // It frames the vertices the faces use: two unused ones far off (an OBJ's leftovers) framed an
  // empty image.
  std::ofstream(dir / "leftovers.obj") << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 100 100 100\nv 50 50 50\nf 1 2 3 4\n";
  scene_data leftovers = load_scene((dir / "leftovers.obj").string());
  ASSERT_TRUE(leftovers.camera);
  EXPECT_LT(glm::length(leftovers.camera->to - vec3(0.5f, 0.5f, 0)), 1e-5f) << "the camera looks at the quad's centre";
  EXPECT_LT(glm::length(leftovers.camera->from - leftovers.camera->to), 10) << "and stands near it";
  // Geometry too far out for a framing camera says so (the camera's 'from' was blamed).
  std::ofstream(dir / "far.obj") << "v 0 0 0\nv 1e30 0 0\nv 0 1 0\nf 1 2 3\n";
  try {
    load_scene((dir / "far.obj").string());
    ADD_FAILURE() << "a camera framed geometry 1e30 away";
  } catch (const scene_error& e) {
    EXPECT_NE(std::string(e.what()).find("far.obj: object 'far': the scene has no camera, and one framing its geometry (which reaches "
                                         "1e+30 from the origin) would stand beyond the 1e18 that Embree traces"),
              std::string::npos) << e.what();
  }
  std::ofstream(dir / "two.json") << R"({ "relief": 1, "objects": [ { "name": "near", "mesh": "far.obj", "transform": { "scale": [1e-30, 1e-30, 1e-30] } },
                                                                  { "name": "faraway", "mesh": "far.obj" } ] })";
  try {
    load_scene((dir / "two.json").string());
    ADD_FAILURE() << "a camera framed geometry 1e30 away";
  } catch (const scene_error& e) {
    EXPECT_NE(std::string(e.what()).find("two.json: object 'faraway': the scene has no camera"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

// A texture without "colorspace" is read as its use and its file say: a PNG normal map decoded as
// sRGB tilted a flat normal by 39 degrees, and a float TIFF height map moved 0.21 for 0.5.
TEST(SceneLoader, DefaultColourSpaceFollowsTheUseAndTheFile) {
  namespace fs = std::filesystem;
  fs::path dir = fs::temp_directory_path() / "relief_colorspace_test";
  fs::create_directories(dir);
  auto write = [&](const std::string& name, OIIO::TypeDesc format) {
    const float grey[4] = {0.5f, 0.5f, 0.5f, 0.5f};
    auto out = OIIO::ImageOutput::create(name);
    ASSERT_TRUE(out);
    OIIO::ImageSpec spec(1, 1, 3, format);
    ASSERT_TRUE(out->open((dir / name).string(), spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, grey));
    out->close();
  };
  write("grey.png", OIIO::TypeDesc::UINT8);
  write("grey.tif", OIIO::TypeDesc::FLOAT);
  std::ofstream(dir / "scene.json") << R"({ "relief": 1,
    "textures": { "colour": { "file": "grey.png" }, "normals": { "file": "grey.png" }, "rough": { "file": "grey.png" },
                  "height": { "file": "grey.tif" }, "float_colour": { "file": "grey.tif" }, "both": { "file": "grey.png" },
                  "told": { "file": "grey.png", "colorspace": "srgb" }, "keyed": { "file": "grey.png" } },
    "materials": { "m": { "base_color": "colour", "roughness": "rough", "normal_map": { "texture": "normals" },
                          "height": { "texture": "height" }, "emission": "float_colour", "detail": "normal" },
                   "n": { "base_color": "both", "metallic": "both", "normal_map": { "texture": "told" } } },
    "objects": [ { "material": "m", "mesh": { "positions": [[0,0,0],[1,0,0],[1,1,0],[0,1,0]], "faces": [[0,1,2,3]],
                                              "uvs": [[0,0],[1,0],[1,1],[0,1]] } } ],
    "animation": { "keys": [ { "frame": 1, "materials": { "m": { "metallic": "keyed" } } } ] } })";
  clear_recorded_warnings();
  scene_data s = load_scene((dir / "scene.json").string());
  auto colorspace_of = [&](const std::string& name) {
    for (const texture_data& t : s.textures)
      if (t.name == name) return t.colorspace;
    ADD_FAILURE() << name;
    return texture_colorspace::srgb;
  };
  EXPECT_EQ(colorspace_of("colour"), texture_colorspace::srgb);
  EXPECT_EQ(colorspace_of("normals"), texture_colorspace::linear);
  EXPECT_EQ(colorspace_of("rough"), texture_colorspace::linear);
  EXPECT_EQ(colorspace_of("height"), texture_colorspace::linear);
  EXPECT_EQ(colorspace_of("float_colour"), texture_colorspace::linear) << "float pixels are linear";
  EXPECT_EQ(colorspace_of("told"), texture_colorspace::srgb) << "an explicit colorspace wins";
  EXPECT_EQ(colorspace_of("keyed"), texture_colorspace::linear) << "an animation key's use counts";
  EXPECT_EQ(colorspace_of("both"), texture_colorspace::srgb);
  const std::vector<std::string> warnings = recorded_warnings();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("textures.both: read as colour and as data"), std::string::npos) << warnings[0];
  for (const texture_data& t : s.textures) {
    if (t.name == "normals" && t.image) {  // unless cached
      EXPECT_NEAR(t.image->texels[0].x, 128 / 255.0f, 1e-6f);
    }
  }
  clear_recorded_warnings();
  fs::remove_all(dir);
}

// An environment that cannot show what it was given says so: no colour nor texture rendered black, and
// a sky texture's UV transform was ignored.
TEST(SceneLoader, EnvironmentSettingsThatDoNothingWarn) {
  clear_recorded_warnings();
  parse_scene_json(R"({ "relief": 1, "environment": { "intensity": 2 } })", "e.json");
  std::vector<std::string> warnings = recorded_warnings();
  EXPECT_NE(std::find(warnings.begin(), warnings.end(), "e.json: environment: gives neither 'color' nor 'texture': the environment is black"),
            warnings.end());
  clear_recorded_warnings();
  const std::string sky = std::string(RELIEF_SOURCE_DIR) + "/scenes/assets/envmaps/venice_sunset_1k.hdr";
  parse_scene_json(R"({ "relief": 1, "textures": { "sky": { "file": ")" + sky + R"(", "offset": [0.5, 0] } },
                        "environment": { "texture": "sky" } })",
                   "t.json");
  warnings = recorded_warnings();
  EXPECT_NE(std::find(warnings.begin(), warnings.end(),
                      "t.json: environment.texture: texture 'sky' is given 'offset', which the sky does not use (it maps directions; "
                      "turn it with environment.rotation)"),
            warnings.end());
  clear_recorded_warnings();
}

// Material values that are never used warn: a diffuse material's metallic and roughness, a cutoff
// without mask, a detail mode with no map to apply.
TEST(SceneLoader, MaterialValuesThatDoNothingWarn) {
  const std::pair<const char*, const char*> unused[] = {
      {R"("type": "diffuse", "metallic": 1, "roughness": 0.1, "transmission": 1)",
       "materials.m: a diffuse material is Lambertian and does not use metallic, roughness, transmission (type \"pbr\" does)"},
      {R"("alpha_cutoff": 0.3)", "materials.m.alpha_cutoff: used only with \"alpha_mode\": \"mask\""},
      {R"("detail": "displacement")", "materials.m.detail: 'displacement' has nothing to apply: the material has no height or vector"},
      {R"("detail": "bump")", "materials.m.detail: 'bump' has nothing to apply: the material has no height map"}};
  for (const auto& [material, message] : unused) {
    clear_recorded_warnings();
    parse_scene_json(R"({ "relief": 1, "materials": { "m": { )" + std::string(material) + " } } }", "m.json");
    const std::vector<std::string> warnings = recorded_warnings();
    ASSERT_EQ(warnings.size(), 2u) << material;  // and "the scene has no objects"
    EXPECT_NE(warnings[0].find(std::string("m.json: ") + message), std::string::npos) << warnings[0];
  }
  clear_recorded_warnings();
  parse_scene_json(R"({ "relief": 1, "materials": { "m": { "type": "pbr", "metallic": 1, "alpha_mode": "mask", "alpha_cutoff": 0.3,
                        "detail": "none" } } })",
                   "m.json");
  EXPECT_EQ(recorded_warnings().size(), 1u);
  clear_recorded_warnings();
}

// A glTF mesh's creases, corners and holes were refused as unknown keys, which the README documents.
TEST(SceneLoader, GltfMeshesSayWhyTheyTakeNoCageTags) {
  const std::string box = std::string(RELIEF_SOURCE_DIR) + "/scenes/assets/gltf/BoxTextured/BoxTextured.gltf";
  for (const char* key : {"creases", "corners", "holes"}) {
    std::string error = error_of(R"({ "relief": 1, "objects": [ { "mesh": ")" + box + R"(", "subdivision": { ")" + key + R"(": [] } } ] })");
    EXPECT_NE(error.find(std::string("objects[0].subdivision.") + key + ": " + key + " take OBJ and inline cages, not glTF meshes"),
              std::string::npos)
        << error;
  }
}

// The scene's corners and holes replace the OBJ's tags (SCENE_FORMAT.md: "Keys in the scene's
// subdivision block override the tags"; only creases are documented to add). They were appended:
// "holes": [] kept the OBJ's hole and "holes": [0] made two.
TEST(SceneLoader, SceneCornersAndHolesReplaceTheObjTags) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "relief_scene_loader_tags_test";
  fs::create_directories(dir);
  std::ofstream(dir / "cube.obj") << "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n"
                                     "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 3 4 8 7\nf 1 5 8 4\nf 2 3 7 6\n"
                                     "t hole 1/0/0 1\nt corner 1/1/0 6 10\nt crease 2/1/0 0 1 3\n";
  const std::string scene_path = (dir / "s.json").string();
  auto settings = [&](const std::string& block) {
    return parse_scene_json(R"({ "relief": 1, "objects": [ { "mesh": "cube.obj", "subdivision": { )" + block + " } } ] }", scene_path)
        .objects[0]
        .subdivision;
  };
  const subdivision_settings tags = settings(R"("scheme": "catmull-clark")");
  EXPECT_EQ(tags.holes, std::vector<int>({1}));
  ASSERT_EQ(tags.corners.size(), 1u);
  EXPECT_EQ(tags.corners[0].vertex, 6);
  EXPECT_EQ(tags.creases.size(), 1u);
  EXPECT_TRUE(settings(R"("holes": [])").holes.empty()) << "an empty list overrides too";
  EXPECT_EQ(settings(R"("holes": [0])").holes, std::vector<int>({0}));
  EXPECT_EQ(settings(R"("holes": [1])").holes, std::vector<int>({1}));
  EXPECT_TRUE(settings(R"("corners": [])").corners.empty());
  const subdivision_settings corner = settings(R"("corners": [[2, 4.0]])");
  ASSERT_EQ(corner.corners.size(), 1u);
  EXPECT_EQ(corner.corners[0].vertex, 2);
  EXPECT_FLOAT_EQ(corner.corners[0].sharpness, 4.0f);
  // Creases add to the OBJ's, as documented; the other lists are kept when the scene leaves them out.
  const subdivision_settings creased = settings(R"("creases": [[1, 2, 1.0]], "holes": [])");
  EXPECT_EQ(creased.creases.size(), 2u);
  EXPECT_EQ(creased.corners.size(), 1u);
  EXPECT_TRUE(creased.holes.empty());
  // A face the scene gives twice still warns; the OBJ's own hole given again is no repeat any more.
  clear_recorded_warnings();
  settings(R"("holes": [1])");
  EXPECT_TRUE(recorded_warnings().empty()) << recorded_warnings()[0];
  fs::remove_all(dir);
  clear_recorded_warnings();
}

// A number with a whole value is an integer where one is expected: Python's json module writes 64.0
// for a float 64 (those were "expected an integer"). A fraction is still refused, and so is a whole
// value out of range.
TEST(SceneLoader, WholeNumberFloatsAreIntegers) {
  scene_data s = parse_scene_json(R"({ "relief": 1.0, "film": { "width": 32.0, "height": 24.0 },
      "render": { "spp": 64.0, "max_bounces": 0.0, "seed": 7.0, "max_triangles": 2e6 },
      "objects": [ { )" + cube_inline + R"(, "subdivision": { "adaptive": false, "level": 3.0, "max_level": 5.0 } },
                   { "mesh": { "positions": [[0,0,0],[1,0,0],[1,1,0],[0,1,0]], "faces": [[0.0, 1.0, 2.0, 3.0]] },
                     "subdivision": { "creases": [[0.0, 1.0, 2]], "corners": [[2.0, 1]], "holes": [] } } ] })",
                                  "w.json");
  EXPECT_EQ(s.render.spp, 64);
  EXPECT_EQ(s.render.max_bounces, 0);
  EXPECT_EQ(s.render.seed, 7u);
  EXPECT_EQ(s.render.max_triangles, 2000000u);
  EXPECT_EQ(s.film.width, 32);
  EXPECT_EQ(s.objects[0].subdivision.level, 3);
  EXPECT_EQ(s.objects[0].subdivision.max_level, 5);
  EXPECT_EQ(s.objects[1].subdivision.creases.size(), 1u);
  // Past an int's range: 3e9 triangles wrapped to a negative int and read back as 1.8e19.
  EXPECT_EQ(parse_scene_json(R"({ "relief": 1, "render": { "max_triangles": 3000000000 } })", "t.json").render.max_triangles, 3000000000u);
  EXPECT_EQ(parse_scene_json(R"({ "relief": 1, "render": { "max_triangles": 3e9 } })", "t.json").render.max_triangles, 3000000000u);
  EXPECT_NE(error_of(R"({ "relief": 1, "render": { "max_triangles": 5e9 } })").find("render.max_triangles: value 5000000000.0 is outside [1000, 4000000000]"),
            std::string::npos) << error_of(R"({ "relief": 1, "render": { "max_triangles": 5e9 } })");
  EXPECT_EQ(error_of(R"({ "relief": 1, "render": { "spp": 64.5 } })"), error_of(R"({ "relief": 1, "render": { "spp": 2.5 } })"));
  EXPECT_NE(error_of(R"({ "relief": 1, "render": { "spp": 64.5 } })").find("test.json: render.spp: expected an integer"), std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "render": { "spp": 0.0 } })").find("render.spp: value 0.0 is outside [1, 16777216]"), std::string::npos)
      << error_of(R"({ "relief": 1, "render": { "spp": 0.0 } })");
  EXPECT_NE(error_of(R"({ "relief": 2.0 })").find("relief: value 2.0 is outside [1, 1]"), std::string::npos) << error_of(R"({ "relief": 2.0 })");
  EXPECT_NE(error_of(R"({ "relief": 1, "objects": [ { )" + cube_inline + R"(, "subdivision": { "level": 13.0 } } ] })")
                .find("objects[0].subdivision.level: value 13.0 is outside [0, 12]"), std::string::npos);
  // Between animation keys too: a level keyed as 3.0 is level 3 at its frame, 2 halfway from a 1.
  const std::string animated = R"({ "relief": 1, "objects": [ { "name": "c", )" + cube_inline + R"(, "subdivision": { "adaptive": false, "level": 1 } } ],
      "animation": { "keys": [ { "frame": 1, "objects": { "c": { "subdivision": { "level": 1 } } } },
                               { "frame": 3, "objects": { "c": { "subdivision": { "level": 3.0 } } } } ] } })";
  EXPECT_EQ(parse_scene_json(animated, "a.json").objects[0].subdivision.level, 1);
  EXPECT_EQ(parse_scene_json(animated, "a.json", 2).objects[0].subdivision.level, 2);
  EXPECT_EQ(parse_scene_json(animated, "a.json", 3).objects[0].subdivision.level, 3);
}

// A material with a height and a normal map realizes one of them (the height, under the default
// bump): the normal map was dropped without a word.
TEST(SceneLoader, NormalMapBesideAHeightSaysWhichIsUsed) {
  const std::string logo = std::string(RELIEF_SOURCE_DIR) + "/scenes/assets/gltf/BoxTextured/CesiumLogoFlat.png";
  auto warnings_of = [&](const std::string& render, const std::string& detail) {
    clear_recorded_warnings();
    parse_scene_json(R"({ "relief": 1, "render": { )" + render + R"( }, "textures": { "t": { "file": ")" + logo + R"(" } },
        "materials": { "rock": { "height": { "texture": "t" }, "normal_map": { "texture": "t" } )" + detail + R"( } },
        "objects": [ { )" + cube_inline + R"(, "material": "rock" }, { )" + cube_inline + R"(, "material": "rock" } ] })",
                     "n.json");
    std::vector<std::string> said;
    for (const std::string& w : recorded_warnings())
      if (w.find("normal_map") != std::string::npos) said.push_back(w);
    clear_recorded_warnings();
    return said;
  };
  std::vector<std::string> said = warnings_of("", "");
  ASSERT_EQ(said.size(), 1u) << "once per material";
  EXPECT_EQ(said[0], "n.json: materials.rock: has both a height and a normal_map: its detail is 'bump' (the default with a height), "
                     "which realizes the height, so the normal map is not applied; give \"detail\": \"normal\" to apply the normal map "
                     "instead (the height is then unused)");
  said = warnings_of("", R"(, "detail": "displacement")");
  ASSERT_EQ(said.size(), 1u);
  EXPECT_NE(said[0].find("its detail is 'displacement', which realizes the height, so the normal map is not applied"), std::string::npos) << said[0];
  said = warnings_of("", R"(, "detail": "none")");
  ASSERT_EQ(said.size(), 1u);
  EXPECT_NE(said[0].find("its detail is 'none', which applies neither, so the normal map is not applied"), std::string::npos) << said[0];
  EXPECT_TRUE(warnings_of("", R"(, "detail": "normal")").empty());
  EXPECT_TRUE(warnings_of(R"("detail": "normal")", "").empty()) << "render.detail normal applies the normal map";
  said = warnings_of(R"("detail": "bump")", R"(, "detail": "normal")");
  ASSERT_EQ(said.size(), 1u);
  EXPECT_NE(said[0].find("render.detail 'bump' overrides every material's"), std::string::npos) << said[0];
}

// The Embree back end's warning about holes gave "up to 12% of the shape's size", a number measured
// on other shapes (a cube with one face a hole differs by 26% of its height): it says what Embree
// does differently instead.
TEST(SceneLoader, EmbreeHoleWarningStatesNoUnmeasuredBound) {
  scene_data s = parse_scene_json(R"({ "relief": 1, "camera": { "from": [0, -20, 0], "to": [0, 0, 0], "up": [0, 0, 1], "yfov": 8 },
      "render": { "subdivision": "embree" },
      "objects": [ { "name": "o", "mesh": { "positions": [[-1,-1,-1],[1,-1,-1],[1,1,-1],[-1,1,-1],[-1,-1,1],[1,-1,1],[1,1,1],[-1,1,1]],
                                             "faces": [[0,3,2,1],[4,5,6,7],[0,1,5,4],[2,3,7,6],[0,4,7,3],[1,2,6,5]] },
                     "subdivision": { "holes": [1] } } ] })",
                                  "e.json");
  clear_recorded_warnings();
  prepare_render_scene(s, 16, 16, scene_prepare_options(s));
  std::string holes;
  for (const std::string& w : recorded_warnings())
    if (w.find("differs from OpenSubdiv's here: holes") != std::string::npos) holes = w;
  clear_recorded_warnings();
  ASSERT_FALSE(holes.empty());
  EXPECT_EQ(holes.find('%'), std::string::npos) << holes;
  EXPECT_NE(holes.find("boundary"), std::string::npos) << holes;
}

TEST(SceneLoader, TheShippedScenesLoad) {
  for (const char* name : {"default.json"}) {
    scene_data s = load_scene(std::string(RELIEF_SOURCE_DIR) + "/scenes/" + name);
    EXPECT_FALSE(s.objects.empty()) << name;
  }
}

// camera.projection "orthographic" with its ortho_height (the film's full height in world units): bad
// values name the file and key; keys the projection does not use warn and are not refused (a camera
// switched to orthographic, as in Blender, keeps its lens settings and renders as a pinhole).
TEST(SceneLoader, OrthographicCameras) {
  scene_data s = parse_scene_json(R"({ "relief": 1, "camera": { "projection": "orthographic", "ortho_height": 3.5 } })", "o.json");
  ASSERT_TRUE(s.camera.has_value());
  EXPECT_EQ(s.camera->projection, camera_projection::orthographic);
  EXPECT_FLOAT_EQ(s.camera->ortho_height, 3.5f);
  EXPECT_EQ(parse_scene_json(R"({ "relief": 1, "camera": {} })", "p.json").camera->projection, camera_projection::perspective);
  EXPECT_NE(error_of(R"({ "relief": 1, "camera": { "projection": "ortho" } })", "bad.json")
                .find("bad.json: camera.projection: unknown value 'ortho' (expected perspective|orthographic)"),
            std::string::npos);
  for (const char* height : {"0", "-2", "1e-50", "2000000000.0"}) {
    const std::string e = error_of(std::string(R"({ "relief": 1, "camera": { "projection": "orthographic", "ortho_height": )") + height + " } }",
                                   "h.json");
    EXPECT_NE(e.find("h.json: camera.ortho_height: value " + std::string(height)), std::string::npos) << e;
  }
  EXPECT_NE(error_of(R"({ "relief": 1, "camera": { "projection": "orthographic", "ortho_height": 0 } })", "h.json")
                .find("h.json: camera.ortho_height: value 0 is not above 0 (the film's height in world units)"),
            std::string::npos);
  EXPECT_NE(error_of(R"({ "relief": 1, "camera": { "ortho_height": "tall" } })", "h.json").find("h.json: camera.ortho_height: expected a number"),
            std::string::npos);

  const std::pair<const char*, const char*> unused[] = {
      {R"("projection": "orthographic", "aperture": 0.2)",
       "c.json: camera.aperture: not used: an orthographic camera is a pinhole here (no depth of field)"},
      {R"("projection": "orthographic", "yfov": 20)", "c.json: camera.yfov: not used by an orthographic camera (ortho_height sets its extent)"},
      {R"("projection": "orthographic", "focus_distance": 3)", "c.json: camera.focus_distance: not used: an orthographic camera has no lens"},
      {R"("ortho_height": 3)", "c.json: camera.ortho_height: used only with \"projection\": \"orthographic\""}};
  for (const auto& [camera, message] : unused) {
    clear_recorded_warnings();
    parse_scene_json(R"({ "relief": 1, "camera": { )" + std::string(camera) + " } }", "c.json");
    const std::vector<std::string> warnings = recorded_warnings();
    EXPECT_NE(std::find(warnings.begin(), warnings.end(), message), warnings.end()) << camera;
  }
  clear_recorded_warnings();
  parse_scene_json(R"({ "relief": 1, "camera": { "projection": "orthographic", "aperture": 0, "near_clip": 1 } })", "c.json");
  for (const std::string& w : recorded_warnings()) EXPECT_EQ(w.find("camera"), std::string::npos) << w;
  clear_recorded_warnings();
}

}  // namespace
