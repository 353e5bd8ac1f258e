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
  EXPECT_NE(error_of("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 9\n").find("cage.obj: line 4: vertex index 9 out of range"), std::string::npos);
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
  // True whether or not the scene subdivides it: a subdivided cage's limit patches there have area.
  EXPECT_EQ(recorded_warnings()[0].find("nothing can hit them"), std::string::npos) << recorded_warnings()[0];
  EXPECT_NE(recorded_warnings()[0].find("unsubdivided, no ray can hit them, but subdivided, their limit patches have area and may be hit"),
            std::string::npos) << recorded_warnings()[0];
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

namespace {

// The 8-vertex, 6-quad cube, its faces listed apart so that groups can go between them.
const std::string cube_vertices = "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n";
const char* const cube_faces[6] = {"f 1 4 3 2\n", "f 5 6 7 8\n", "f 1 2 6 5\n", "f 2 3 7 6\n", "f 3 4 8 7\n", "f 4 1 5 8\n"};
const std::string cube_tags = "t crease 2/1/0 0 1 10\nt hole 1/0/0 0\n";

std::string error_in(const std::string& text, const std::string& path = "cage.obj") {
  try {
    parse_obj(text, path);
  } catch (const scene_error& e) {
    return e.what();
  }
  return "<no error>";
}

}  // namespace

// tinyobjloader copies the tags read so far into each group that has faces: tags after an empty
// last group were lost, and tags before later groups were read once for each of them.
TEST(ObjLoader, TagsAreReadOnceWhateverTheGroups) {
  std::string faces;
  for (const char* f : cube_faces) faces += f;
  for (const char* empty : {"g tags\n", "o tags\n", "g \n"}) {
    polygon_mesh m = parse_obj(cube_vertices + "g a\n" + faces + empty + cube_tags, "cage.obj");
    EXPECT_EQ(m.tags.creases.size(), 1u) << "after '" << empty << "'";
    EXPECT_EQ(m.tags.holes, std::vector<int>{0}) << "after '" << empty << "'";
  }
  clear_recorded_warnings();
  std::string groups = cube_vertices + "g a\n" + cube_faces[0] + cube_tags + "g b\n" + cube_faces[1] + cube_faces[2] + "g c\n" +
                       cube_faces[3] + cube_faces[4] + "g d\n" + cube_faces[5];
  polygon_mesh m = parse_obj(groups, "cage.obj");
  ASSERT_EQ(m.tags.creases.size(), 1u);
  EXPECT_EQ(m.tags.creases[0].v0, 0);
  EXPECT_EQ(m.tags.creases[0].v1, 1);
  EXPECT_EQ(m.tags.holes, std::vector<int>{0});
  EXPECT_TRUE(recorded_warnings().empty()) << recorded_warnings()[0];
  // Tags before the first face, and their errors named by line.
  EXPECT_EQ(parse_obj(cube_vertices + cube_tags + faces, "cage.obj").tags.creases.size(), 1u);
  EXPECT_EQ(error_in(cube_vertices + faces + "t wobble 1/0/0 3\n"), "cage.obj: line 15: tag 'wobble': unknown OpenSubdiv tag");
  EXPECT_EQ(error_in(cube_vertices + faces + "t crease 0 1 10\n"),
            "cage.obj: line 15: tag 'crease' needs its counts after the name, nint/nfloat/nstring (as in t crease 2/1/0 0 1 10)");
  clear_recorded_warnings();
}

// Some faces with normals and others without: the normals are dropped (a cage has them on every
// face or none), and it is said; before, they were dropped without a word.
TEST(ObjLoader, NormalsOnSomeFacesOnlyWarn) {
  clear_recorded_warnings();
  polygon_mesh m = parse_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1\nf 2 5 3\n", "mixed.obj");
  EXPECT_TRUE(m.face_normals.empty());
  EXPECT_TRUE(m.normals.empty());
  ASSERT_EQ(recorded_warnings().size(), 1u);
  EXPECT_EQ(recorded_warnings()[0],
            "mixed.obj: some faces have normals (f v//vn) and others do not: the normals are ignored, and the surface's own are used");
  clear_recorded_warnings();
  EXPECT_EQ(parse_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n", "all.obj").face_normals.size(), 3u);
  EXPECT_TRUE(recorded_warnings().empty());
}

// An index out of range is an error whichever its sign, named as the file writes it, with its line:
// tinyobjloader took a negative normal or UV index past the start for "none" (normals dropped, or
// "some faces have texture coordinates and others do not"), and the message printed -46 for -50.
TEST(ObjLoader, IndicesOutOfRangeAreNamedAsWritten) {
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 1 1 0\n";
  EXPECT_EQ(error_in(tri + "f -1 -2 -5\n"), "cage.obj: line 4: vertex index -5 out of range (the file has 3 vertices before this line)");
  EXPECT_EQ(error_in(tri + "f 1 2 9\n"), "cage.obj: line 4: vertex index 9 out of range (the file has 3 vertices)");
  EXPECT_EQ(error_in(tri + "vn 0 0 1\nf 1//1 2//1 3//-3\n"),
            "cage.obj: line 5: normal index -3 out of range (the file has 1 normal before this line)");
  EXPECT_EQ(error_in(tri + "vn 0 0 1\nf 1//1 2//1 3//7\n"), "cage.obj: line 5: normal index 7 out of range (the file has 1 normal)");
  EXPECT_EQ(error_in(tri + "vt 0 0\nf 1/1 2/-2 3/1\n"),
            "cage.obj: line 5: texture coordinate index -2 out of range (the file has 1 texture coordinate before this line)");
  EXPECT_EQ(error_in(tri + "vt 0 0\nf 1/1 2/1 3/4\n"),
            "cage.obj: line 5: texture coordinate index 4 out of range (the file has 1 texture coordinate)");
  // A negative index counts back from the line, not from the end of the file.
  EXPECT_EQ(error_in("v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 1 1 0\nf 1 2 3\n"),
            "cage.obj: line 3: vertex index -3 out of range (the file has 2 vertices before this line)");
  polygon_mesh m = parse_obj(tri + "vn 0 0 1\nvt 0 0\nvt 1 1\nf -3/-2/-1 -2/-1/1 -1/1/-1\n", "cage.obj");
  EXPECT_EQ(m.face_vertices, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(m.face_uvs, (std::vector<int>{0, 1, 0}));
  EXPECT_EQ(m.face_normals, (std::vector<int>{0, 0, 0}));
}

// `#` starts a comment anywhere on a line, as exporters write them; it was read as a number.
TEST(ObjLoader, CommentsEndingALine) {
  const std::string plain = "v -1 -1 -1\nv 1 -1 -1\nv 1 1 1\nv -1 1 1\nvt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\n"
                            "o quad\nf 1/1/1 2/2/1 3/3/1 4/1/1\nt crease 2/1/0 0 1 2\nt corner 1/1/0 2 3\n";
  const std::string commented = "# header\nv -1 -1 -1 # c0\nv 1 -1 -1\t# c1\nv 1 1 1#tight\nv -1 1 1 #\nvt 0 0 # uv\nvt 1 0\nvt 1 1#\n"
                                "vn 0 0 1 # up\no quad # named\nf 1/1/1 2/2/1 3/3/1 4/1/1 # the face\n"
                                "t crease 2/1/0 0 1 2 # sharp\nt corner 1/1/0 2 3#x\r\n";
  polygon_mesh a = parse_obj(plain, "plain.obj"), b = parse_obj(commented, "commented.obj");
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.uvs, b.uvs);
  EXPECT_EQ(a.normals, b.normals);
  EXPECT_EQ(a.face_sizes, b.face_sizes);
  EXPECT_EQ(a.face_vertices, b.face_vertices);
  EXPECT_EQ(a.face_uvs, b.face_uvs);
  EXPECT_EQ(a.face_normals, b.face_normals);
  ASSERT_EQ(b.tags.creases.size(), 1u);
  EXPECT_FLOAT_EQ(b.tags.creases[0].sharpness, 2);
  ASSERT_EQ(b.tags.corners.size(), 1u);
  EXPECT_FLOAT_EQ(b.tags.corners[0].sharpness, 3);
  EXPECT_EQ(a.positions[2], vec3(1, 1, 1));
  // What is left of a line is still checked, with the line's number.
  EXPECT_EQ(error_in("# header\nv 0 0 # z forgotten\n"), "cage.obj: line 2: a vertex needs 3 numbers, x y z");
}

// A line ending in `\` goes on in the next (the OBJ spec): it was "face index '\' is not an integer".
TEST(ObjLoader, ContinuedLines) {
  std::string faces;
  for (const char* f : cube_faces) faces += f;
  polygon_mesh a = parse_obj(cube_vertices + faces, "plain.obj");
  std::string continued = faces;
  continued.replace(0, 10, "f 1 4 \\\n3 2\n");
  polygon_mesh b = parse_obj("v -1 -1 -1 \\\r\n\t\\\n  \n" + cube_vertices.substr(11) + continued, "continued.obj");
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.face_sizes, b.face_sizes);
  EXPECT_EQ(a.face_vertices, b.face_vertices);
  // A continued line counts as its first; the lines after it keep their numbers.
  EXPECT_EQ(error_in("v 0 0 \\\n0\nv 1 0 0\nv 1 1 0\nf 1 2 3 \\\n4\n"), "cage.obj: line 5: vertex index 4 out of range (the file has 3 vertices)");
  EXPECT_EQ(error_in("v 0 0 \\\n0\nv 1 0 0\nv 1 1 0\nf 1 2 3\nv nan 0 0\n"), "cage.obj: line 6: vertex coordinate 'nan' is not a finite number");
  EXPECT_EQ(parse_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3 \\", "cage.obj").face_sizes, std::vector<int>{3}) << "a last line ending in '\\'";
}
