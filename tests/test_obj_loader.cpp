// OBJ cages: faces keep their arity, UVs stay face-varying, OpenSubdiv tags are read.
#include "log.h"
#include "obj_loader.h"
#include "scene_error.h"

#include <cmath>
#include <filesystem>
#include <gtest/gtest.h>

using namespace relief;

namespace {

std::string error_of(const std::string& text) {
  try {
    parse_obj(text, "cage.obj");
  } catch (const scene_error& e) {
    return e.what();
  }
  return "<no error>";
}

TEST(ObjLoader, KeepsArityAndFaceVaryingUvs) {
  polygon_mesh m = parse_obj(
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\nv 1.5 2 0\n"
      "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\n"
      "f 1/1 2/2 3/3 4/4\n"          // quad
      "f 2/1 5/2 6/3\n"              // triangle
      "f 3/5 2/1 5/2 6/3 7/4\n",     // pentagon
      "cage.obj");
  EXPECT_EQ(m.positions.size(), 7u);
  EXPECT_EQ(m.face_sizes, (std::vector<int>{4, 3, 5}));
  EXPECT_EQ(m.face_vertices.size(), 12u);
  EXPECT_EQ(m.face_uvs.size(), 12u);
  EXPECT_EQ(m.face_vertices[4], 1);  // "2/1" -> vertex 1, uv 0: the same vertex has different UVs
  EXPECT_EQ(m.face_uvs[4], 0);
  EXPECT_EQ(m.face_uvs[8], 0);
  EXPECT_EQ(m.face_vertices[7], 2);
  EXPECT_EQ(m.face_uvs[7], 4);
  EXPECT_EQ(m.uvs[4], vec2(0.5f, 0.5f));
  EXPECT_TRUE(m.face_normals.empty());
}

TEST(ObjLoader, ReadsOpenSubdivTags) {
  polygon_mesh m = parse_obj(
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\n"
      "f 1 2 3 4\nf 2 5 6 3\n"
      "t crease 2/1/0 0 1 2.5\n"
      "t crease 2/1/0 1 2 10\n"
      "t corner 1/1/0 3 4.0\n"
      "t hole 1/0/0 1\n"
      "t interpolateboundary 1/0/0 2\n"
      "t facevaryinginterpolateboundary 1/0/0 5\n"
      "t creasemethod 0/0/1 chaikin\n"
      "t smoothtriangles 0/0/1 smooth\n",
      "cage.obj");
  ASSERT_EQ(m.tags.creases.size(), 2u);
  EXPECT_EQ(m.tags.creases[0].v0, 0);
  EXPECT_EQ(m.tags.creases[0].v1, 1);
  EXPECT_FLOAT_EQ(m.tags.creases[0].sharpness, 2.5f);
  EXPECT_FLOAT_EQ(m.tags.creases[1].sharpness, 10.0f);
  ASSERT_EQ(m.tags.corners.size(), 1u);
  EXPECT_EQ(m.tags.corners[0].vertex, 3);
  EXPECT_EQ(m.tags.holes, std::vector<int>{1});
  EXPECT_EQ(m.tags.boundary, boundary_interpolation::edge_only);
  EXPECT_EQ(m.tags.uv_interp, uv_interpolation::all);
  EXPECT_EQ(m.tags.creasing, crease_method::chaikin);
  EXPECT_EQ(m.tags.triangles, triangle_subdivision::smooth);
}

TEST(ObjLoader, ReadsTheOpenSubdivRegressionShapes) {
  std::string dir = std::string(RELIEF_SOURCE_DIR) + "/scenes/assets/subdiv/opensubdiv/";
  polygon_mesh cube = load_obj(dir + "catmark_cube_creases1.obj");
  EXPECT_EQ(cube.positions.size(), 8u);
  EXPECT_EQ(cube.face_sizes.size(), 6u);
  EXPECT_EQ(cube.tags.creases.size(), 12u);
  EXPECT_EQ(cube.tags.boundary, boundary_interpolation::edge_only);
  polygon_mesh nonquads = load_obj(dir + "catmark_nonquads.obj");
  int tris = 0, quads = 0, ngons = 0;
  for (int n : nonquads.face_sizes) (n == 3 ? tris : n == 4 ? quads : ngons)++;
  EXPECT_EQ(tris, 7);
  EXPECT_EQ(quads, 7);
  EXPECT_EQ(ngons, 3);
  polygon_mesh holes = load_obj(dir + "catmark_hole_test2.obj");
  EXPECT_EQ(holes.tags.holes, (std::vector<int>{5, 6, 9, 10}));
}

// Hole tags count faces as the file does, also when the repair removes a face before them.
TEST(ObjLoader, HolesNameTheFilesFacesAfterARepair) {
  polygon_mesh m = parse_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 2 2 2\nf 1 3 4\nt hole 2/0/0 2 1\n", "cage.obj");
  EXPECT_EQ(m.face_sizes.size(), 2u);
  EXPECT_EQ(m.removed_faces, std::vector<int>{1});
  EXPECT_EQ(m.tags.holes, std::vector<int>{1}) << "face 2 of the file is face 1 now; the removed face 1 needs no hole";
  EXPECT_EQ(repaired_face_index(m, 0), 0);
  EXPECT_EQ(repaired_face_index(m, 1), -1);
  EXPECT_EQ(repaired_face_index(m, 2), 1);
}

// A byte-order mark is not part of the first line (tinyobjloader skipped that line: every index
// shifted by one); hexadecimal numbers and vertices short of z are errors (tinyobjloader read 0).
TEST(ObjLoader, ByteOrderMarkHexAndShortVertices) {
  polygon_mesh m = parse_obj("\xEF\xBB\xBFv 9 9 9\nv 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n", "bom.obj");
  ASSERT_EQ(m.positions.size(), 4u);
  EXPECT_EQ(m.positions[0], vec3(9, 9, 9));
  auto error = [](const std::string& text) {
    try {
      parse_obj(text, "cage.obj");
    } catch (const scene_error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string rest = "v 1 0 0\nv 1 1 0\nf 1 2 3\n";
  EXPECT_NE(error("v 0x10 0 0\n" + rest).find("cage.obj: line 1: vertex coordinate '0x10' is not a decimal number"), std::string::npos);
  EXPECT_NE(error("v 0 0\n" + rest).find("cage.obj: line 1: a vertex needs 3 numbers, x y z"), std::string::npos);
  EXPECT_NE(error("v 0 0 0\n" + rest + "vn 0 1\n").find("line 5: a normal needs 3 numbers"), std::string::npos);
  EXPECT_EQ(error("v 0 0 0 1\nv 1 0 0 0.5 0.5 0.5\nv 1 1 0\nvt 0.5\nf 1 2 3\n"), "") << "w, vertex colours and 1D UVs still load";
}

// A crease or corner tag given twice with two sharpnesses keeps the last, as OpenSubdiv does, and warns.
TEST(ObjLoader, RepeatedCreasesWarn) {
  const std::string quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
  clear_recorded_warnings();
  polygon_mesh m = parse_obj(quad + "t crease 2/1/0 0 1 2\nt crease 2/1/0 1 0 4\nt corner 1/1/0 2 1\nt corner 1/1/0 2 1\n", "cage.obj");
  EXPECT_EQ(m.tags.creases.size(), 2u);
  auto warnings = recorded_warnings();
  ASSERT_EQ(warnings.size(), 1u) << "the corner repeats its sharpness: nothing to say";
  EXPECT_EQ(warnings[0], "cage.obj: crease or corner tags given twice with two sharpnesses (the last is used): edge 0-1: sharpness 2, then 4");
  clear_recorded_warnings();
  // A generated cage repeating thousands: one warning, three named.
  std::string many = quad;
  for (int i = 0; i < 2000; ++i) many += "t crease 2/1/0 " + std::to_string(i % 4) + " " + std::to_string((i + 1) % 4) + " " + std::to_string(i % 7) + "\n";
  many += "t corner 1/1/0 2 1\nt corner 1/1/0 2 3\nt corner 1/1/0 2 0\n";
  parse_obj(many, "many.obj");
  warnings = recorded_warnings();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "many.obj: crease or corner tags given twice with two sharpnesses (the last is used): vertex 2: 3 sharpnesses, "
                         "the last 0; edge 0-1: 500 sharpnesses, the last 1; edge 0-3: 500 sharpnesses, the last 4; and 2 more");
  clear_recorded_warnings();
}

TEST(ObjLoader, Errors) {
  EXPECT_NE(error_of("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 9\n").find("cage.obj: face 0"), std::string::npos);
  EXPECT_NE(error_of("v 0 0 0\nv 1 0 0\nv 1 1 0\n").find("no faces"), std::string::npos);
  EXPECT_NE(error_of("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\nt crease 2/1/0 0 7 1\n").find("out of range"), std::string::npos);
  EXPECT_NE(error_of("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\nt hole 1/0/0 3\n").find("face index 3 out of range"), std::string::npos);
  EXPECT_NE(error_of("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\nt wobble 1/0/0 3\n").find("unknown OpenSubdiv tag"), std::string::npos);
  EXPECT_NE(error_of("v 0 nan 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n").find("not a finite number"), std::string::npos);
  // tinyobjloader would read these as 0 or inf without a word: the lines are checked first.
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 1 1 0\n";
  EXPECT_NE(error_of(tri + "vn 0 0 nan\nf 1//1 2//1 3//1\n").find("cage.obj: line 4: normal component 'nan' is not a finite number"),
            std::string::npos);
  EXPECT_NE(error_of(tri + "vt 0 1e39\nf 1/1 2/1 3/1\n").find("line 4: texture coordinate '1e39' does not fit a 32-bit float"),
            std::string::npos);
  EXPECT_NE(error_of("v 0 0 -1e39\nv 1 0 0\nv 1 1 0\nf 1 2 3\n").find("line 1: vertex coordinate '-1e39' does not fit"),
            std::string::npos);
  EXPECT_NE(error_of(tri + "f 1 2 3\nt crease 2/1/0 0 1 nan\n").find("line 5: tag 'crease' value 'nan' is not a finite number"),
            std::string::npos);
  EXPECT_NE(error_of(tri + "f 1 2 3\nt corner 1/1/0 2 -1\n").find("line 5: tag 'corner': sharpness -1 is negative"),
            std::string::npos);
  // tinyobjloader keeps a face's size in a byte and wraps indices: both are errors before it reads them.
  std::string ngon;
  for (int i = 0; i < 300; ++i) ngon += "v " + std::to_string(std::cos(i * 0.021)) + " " + std::to_string(std::sin(i * 0.021)) + " 0\n";
  ngon += "f";
  for (int i = 1; i <= 300; ++i) ngon += " " + std::to_string(i);
  EXPECT_NE(error_of(ngon + "\n").find("line 301: a face of 300 vertices: the OBJ reader (tinyobjloader) takes at most 255"),
            std::string::npos);
  EXPECT_NE(error_of(tri + "vt 0 0\nf 1/0 2/1 3/1\n").find("line 5: face index '1/0': OBJ indices start at 1"), std::string::npos);
  // Lines ended by lone CRs (classic Mac OS) read as lines, as tinyobjloader reads them.
  EXPECT_EQ(parse_obj("v 0 0 0\rv 1 0 0\rv 1 1 0\rf 1 2 3\r", "cage.obj").positions.size(), 3u);
  EXPECT_NE(error_of("v 0 0 0\rv 1 0 nan\rv 1 1 0\rf 1 2 3\r").find("line 2: vertex coordinate 'nan'"), std::string::npos);
  // tinyobjloader dropped faces of fewer than 3 vertices, and read a tag's index 0.5 as 0.
  EXPECT_NE(error_of(tri + "f 1 2 3\nf 1 2\n").find("line 5: a face of 2 vertices: a face needs at least 3"), std::string::npos);
  EXPECT_NE(error_of(tri + "f 1 2 3\nf\n").find("line 5: a face of 0 vertices"), std::string::npos);
  EXPECT_NE(error_of(tri + "f 1 2 3\nt crease 2/1/0 0.5 1 2\n").find("line 5: tag 'crease': index '0.5' is not an integer"),
            std::string::npos);
  for (const char* face : {"f 1.5 2 3\n", "f 1 2 3x\n", "f 99999999999 2 3\n", "f 1/1.0 2/1 3/1\n"})
    EXPECT_NE(error_of(tri + "vt 0 0\n" + face).find("line 5: face index"), std::string::npos) << face;
  // Tag counts past the line's values made tinyobjloader read on (1000000000 creases).
  EXPECT_NE(error_of(tri + "f 1 2 3\nt crease 1000000000/1/0 0 1 2\n").find("its counts 1000000000/1/0 do not match the 3 values"),
            std::string::npos);
  EXPECT_EQ(parse_obj(tri + "vn 0 0 1\nvt 0.5 -2e3\nf 1/1/1 2/1/1 3/1/1\nt corner 1/1/0 2 10\n", "cage.obj").tags.corners.size(), 1u)
      << "finite values in range still load";
  EXPECT_NE(error_of("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\nf 1 3 4\n").find("some faces have texture"),
            std::string::npos);
  // A NUL byte cut messages short (tinyobjloader ends a line there); UTF-16 read as "no faces".
  EXPECT_NE(error_of(tri + std::string("f 1 2\0 3\n", 9)).find("cage.obj: line 4: a NUL byte: an OBJ is text"), std::string::npos);
  std::string utf16 = "\xFF\xFE";
  for (char c : tri + "f 1 2 3\n") utf16 += std::string(1, c) + '\0';
  const char lone_crs[] = "v 0 0 0\rv 1 0 0\rv 1 1 0\rf 1 2\0 3\r";
  EXPECT_NE(error_of(std::string(lone_crs, sizeof lone_crs - 1)).find("line 4: a NUL byte"), std::string::npos) << "lone CRs end lines";
  EXPECT_NE(error_of(utf16).find("cage.obj: the file is UTF-16 (or UTF-32) text; save the OBJ as UTF-8 or ASCII"), std::string::npos);
  try {
    load_obj("/nonexistent/cage.obj");
    FAIL();
  } catch (const scene_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/cage.obj: file not found"), std::string::npos) << e.what();
  }
  // A folder opens as a stream and reads as nothing: it was "the OBJ has no faces".
  const std::string folder = (std::filesystem::temp_directory_path() / "relief_obj_folder.obj").string();
  std::filesystem::create_directories(folder);
  try {
    load_obj(folder);
    FAIL();
  } catch (const scene_error& e) {
    EXPECT_NE(std::string(e.what()).find("relief_obj_folder.obj: is a folder, not a file"), std::string::npos) << e.what();
  }
  std::filesystem::remove(folder);
}

}  // namespace

// A zero-area face is one whose fan triangles all have zero area: a bowtie's signed halves cancel,
// yet rays hit both, and it was said to be "of zero area".
TEST(ObjLoader, ABowtieIsNotOfZeroArea) {
  clear_recorded_warnings();
  parse_obj("v 0 0 0\nv 1 1 0\nv 1 0 0\nv 0 1 0\nf 1 2 3 4\n", "bowtie.obj");
  EXPECT_TRUE(recorded_warnings().empty()) << recorded_warnings()[0];
  parse_obj("v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nf 1 2 3 4\n", "line.obj");
  ASSERT_EQ(recorded_warnings().size(), 1u);
  EXPECT_NE(recorded_warnings()[0].find("line.obj: 1 face(s) have zero area"), std::string::npos) << recorded_warnings()[0];
  clear_recorded_warnings();
}

// A crease tag on no edge of the cage is an error, as a scene's crease is: OpenSubdiv only warned
// "Edge 0 specified to be sharp does not exist", naming neither line nor edge, and info counted it.
TEST(ObjLoader, ACreaseTagOffTheCageIsAnError) {
  try {
    parse_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\nt crease 2/1/0 0 2 2\n", "diagonal.obj");
    ADD_FAILURE() << "a crease across the face's diagonal was read";
  } catch (const scene_error& e) {
    EXPECT_NE(std::string(e.what()).find("diagonal.obj: tag 'crease': vertices 0 and 2 are not joined by an edge of the cage"),
              std::string::npos) << e.what();
  }
  EXPECT_EQ(parse_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\nt crease 2/1/0 0 1 2\n", "edge.obj").tags.creases.size(), 1u);
}
