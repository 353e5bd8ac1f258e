// The animation block: per-value keyframe curves, linear between keys, held outside them and for
// non-numbers; object and material overrides by name; output names per frame.
#include "animation.h"
#include "log.h"
#include "scene_error.h"
#include "scene_loader.h"

#include <gtest/gtest.h>

using namespace relief;
using json = nlohmann::json;

namespace {

json scene_with(const std::string& animation) {
  return json::parse(R"({
    "relief": 1,
    "camera": { "from": [0, 0, 5], "to": [0, 0, 0], "yfov": 30 },
    "materials": { "clay": { "type": "pbr", "roughness": 0.5 } },
    "objects": [ { "name": "cube", "material": "clay", "transform": { "translate": [0, 0, 0] },
                   "mesh": { "positions": [[0,0,0],[1,0,0],[1,1,0]], "faces": [[0,1,2]] } } ],
    "animation": )" + animation + "}");
}

const char* two_keys = R"({ "keys": [
  { "frame": 10, "camera": { "from": [0, 0, 5], "yfov": 30 }, "objects": { "cube": { "transform": { "translate": [0, 0, 0] } } },
    "materials": { "clay": { "roughness": 0.2, "type": "pbr" } } },
  { "frame": 20, "camera": { "from": [10, 0, 5] }, "objects": { "cube": { "transform": { "translate": [0, 4, 0] } } },
    "materials": { "clay": { "roughness": 0.7, "type": "diffuse" } } } ] })";

}  // namespace

TEST(Animation, InterpolatesNumbersLinearlyBetweenKeys) {
  json root = scene_with(two_keys);
  json at15 = scene_json_at_frame(root, 15, "a.json");
  EXPECT_FALSE(at15.contains("animation"));
  EXPECT_DOUBLE_EQ(at15["camera"]["from"][0].get<double>(), 5.0);
  EXPECT_DOUBLE_EQ(at15["camera"]["from"][2].get<double>(), 5.0);
  EXPECT_DOUBLE_EQ(at15["objects"][0]["transform"]["translate"][1].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(at15["materials"]["clay"]["roughness"].get<double>(), 0.45);
  json at12 = scene_json_at_frame(root, 12, "a.json");
  EXPECT_DOUBLE_EQ(at12["camera"]["from"][0].get<double>(), 2.0);
  // Keys are exact at their own frames.
  EXPECT_DOUBLE_EQ(scene_json_at_frame(root, 20, "a.json")["camera"]["from"][0].get<double>(), 10.0);
  // Values not in the animation stay as written.
  EXPECT_EQ(at15["camera"]["to"], json::parse("[0, 0, 0]"));
}

// An integer keyed at two frames stays an integer where the line between them is whole (a level 2
// at frame 15 between 1 and 3 was 2.0, refused as "expected an integer"); where it is not, the frame's
// error says why.
TEST(Animation, IntegersStayIntegersBetweenKeys) {
  const std::string levels = R"({ "keys": [
    { "frame": 10, "objects": { "cube": { "subdivision": { "level": 1, "adaptive": false } } } },
    { "frame": 20, "objects": { "cube": { "subdivision": { "level": 3, "adaptive": false } } } } ] })";
  json at15 = scene_json_at_frame(scene_with(levels), 15, "a.json");
  EXPECT_TRUE(at15["objects"][0]["subdivision"]["level"].is_number_integer());
  EXPECT_EQ(at15["objects"][0]["subdivision"]["level"].get<int>(), 2);
  EXPECT_EQ(parse_scene_json(scene_with(levels).dump(), "a.json", 15).objects[0].subdivision.level, 2);
  try {
    parse_scene_json(scene_with(levels).dump(), "a.json", 12);
    ADD_FAILURE() << "level 1.4 was read";
  } catch (const scene_error& e) {
    EXPECT_NE(std::string(e.what()).find("a.json: frame 12: objects[0].subdivision.level: value 1.4 is not a whole number"),
              std::string::npos) << e.what();
  }
  // Numbers written as integers still move smoothly where the values they feed are not integers.
  EXPECT_DOUBLE_EQ(scene_json_at_frame(scene_with(two_keys), 11, "a.json")["camera"]["from"][0].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(scene_json_at_frame(scene_with(two_keys), 13, "a.json")["objects"][0]["transform"]["translate"][1].get<double>(), 1.2);
}

TEST(Animation, HoldsOutsideTheKeysAndForNonNumbers) {
  json root = scene_with(two_keys);
  EXPECT_DOUBLE_EQ(scene_json_at_frame(root, -3, "a.json")["camera"]["from"][0].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(scene_json_at_frame(root, 99, "a.json")["camera"]["from"][0].get<double>(), 10.0);
  // A string steps at the next key; a value only one key sets is that value everywhere.
  EXPECT_EQ(scene_json_at_frame(root, 19, "a.json")["materials"]["clay"]["type"], "pbr");
  EXPECT_EQ(scene_json_at_frame(root, 20, "a.json")["materials"]["clay"]["type"], "diffuse");
  EXPECT_DOUBLE_EQ(scene_json_at_frame(root, 19, "a.json")["camera"]["yfov"].get<double>(), 30.0);
}

TEST(Animation, EachValueHasItsOwnCurve) {
  // from is keyed at 0 and 10, yfov at 5 and 15: each interpolates between its own keys.
  json root = scene_with(R"({ "keys": [
    { "frame": 0, "camera": { "from": [0, 0, 0] } }, { "frame": 5, "camera": { "yfov": 20 } },
    { "frame": 10, "camera": { "from": [10, 0, 0] } }, { "frame": 15, "camera": { "yfov": 40 } } ] })");
  json at5 = scene_json_at_frame(root, 5, "a.json");
  EXPECT_DOUBLE_EQ(at5["camera"]["from"][0].get<double>(), 5.0);
  EXPECT_DOUBLE_EQ(at5["camera"]["yfov"].get<double>(), 20.0);
  EXPECT_DOUBLE_EQ(scene_json_at_frame(root, 10, "a.json")["camera"]["yfov"].get<double>(), 30.0);
  frame_range range = animation_frames(root, "a.json");
  EXPECT_EQ(range.first, 0);
  EXPECT_EQ(range.last, 15);
}

TEST(Animation, ErrorsNameTheFileAndTheKey) {
  auto error_of = [](const std::string& animation) -> std::string {
    try {
      scene_json_at_frame(scene_with(animation), 1, "a.json");
    } catch (const scene_error& e) {
      return e.what();
    }
    return "<no error>";
  };
  EXPECT_NE(error_of(R"({ "keys": [ { "frame": 1, "objects": { "teapot": { "transform": {} } } } ] })").find("object 'teapot'"), std::string::npos);
  EXPECT_NE(error_of(R"({ "keys": [ { "frame": 1, "lights": {} } ] })").find("animation.keys[0].lights"), std::string::npos);
  EXPECT_NE(error_of(R"({ "keys": [ { "camera": {} } ] })").find("animation.keys[0].frame"), std::string::npos);
  EXPECT_NE(error_of(R"({ "keys": [ { "frame": 1 }, { "frame": 1 } ] })").find("two keys for frame 1"), std::string::npos);
  // Key frames past +-10^6 (as --frames) are refused: 4294967298 was read as frame 2, and keys at 1
  // and 4294967297 were "two keys for frame 1".
  EXPECT_NE(error_of(R"({ "keys": [ { "frame": 1 }, { "frame": 4294967297 } ] })")
                .find("animation.keys[1].frame: frame 4294967297 is outside -1000000..1000000"),
            std::string::npos);
  EXPECT_NE(error_of(R"({ "keys": [ { "frame": -1000001 } ] })").find("is outside -1000000..1000000"), std::string::npos);
  EXPECT_NE(error_of(R"({ "keys": [ { "frame": 18446744073709551615 } ] })").find("is outside"), std::string::npos);
  try {
    animation_frames(scene_with(R"({ "frames": [1, 4294967298], "keys": [ { "frame": 1 } ] })"), "a.json");
    ADD_FAILURE() << "animation.frames past 10^6 was read";
  } catch (const scene_error& e) {
    EXPECT_NE(std::string(e.what()).find("animation.frames[1]: frame 4294967298 is outside"), std::string::npos) << e.what();
  }
  EXPECT_NE(error_of(R"({ "keys": [] })").find("a.json"), std::string::npos);
  // A frame's errors name the frame: its values may lie between keys, in no line of the file.
  try {
    parse_scene_json(scene_with(R"({ "keys": [ { "frame": 1, "camera": { "from": [0, 0, 5] } },
                                                { "frame": 3, "camera": { "from": [0, 0, -5] } } ] })")
                         .dump(),
                     "s.json", 2);
    ADD_FAILURE() << "frame 2 puts the camera on its target";
  } catch (const scene_error& e) {
    EXPECT_NE(std::string(e.what()).find("s.json: frame 2: camera: 'from' and 'to' are the same point"), std::string::npos) << e.what();
  }
  // The whole loader: a frame of a scene without animation is an error, one with it parses.
  EXPECT_THROW(parse_scene_json(R"({ "relief": 1 })", "s.json", 3), scene_error);
  scene_data s = parse_scene_json(scene_with(two_keys).dump(), "s.json", 15);
  ASSERT_TRUE(s.camera);
  EXPECT_FLOAT_EQ(s.materials[0].roughness.factor, 0.45f);
}

// Without --frames the scene renders as written, but a key value --frames would refuse is refused
// now, naming the key: before, `roughness: 5` at frame 20 passed until that frame was rendered.
TEST(Animation, KeyValuesCheckedWithoutFrames) {
  auto error_without_frames = [](const std::string& key) -> std::string {
    std::string animation = R"({ "keys": [ { "frame": 10, "camera": { "yfov": 30 } }, )" + key + " ] }";
    try {
      parse_scene_json(scene_with(animation).dump(), "s.json", std::nullopt);
    } catch (const scene_error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error_without_frames(R"({ "frame": 20, "materials": { "clay": { "roughness": 5 } } })")
                .find("s.json: animation.keys[1] (frame 20): materials.clay.roughness: value 5 is outside [0.0, 1.0]"),
            std::string::npos)
      << error_without_frames(R"({ "frame": 20, "materials": { "clay": { "roughness": 5 } } })");
  EXPECT_NE(error_without_frames(R"({ "frame": 20, "camera": { "yfov": 500 } })").find("animation.keys[1] (frame 20): camera.yfov"),
            std::string::npos);
  EXPECT_NE(error_without_frames(R"({ "frame": 20, "objects": { "cube": { "transform": { "scale": [1, "a", 1] } } } })")
                .find("animation.keys[1] (frame 20): objects[0].transform.scale"),
            std::string::npos);
  EXPECT_NE(error_without_frames(R"({ "frame": 20, "objects": { "cube": { "material": "glass" } } })")
                .find("animation.keys[1] (frame 20): objects[0].material: unknown material 'glass'"),
            std::string::npos);
  EXPECT_NE(error_without_frames(R"({ "frame": 20, "objects": { "cube": { "trasnform": {} } } })")
                .find("animation.keys[1] (frame 20): objects[0].trasnform"),
            std::string::npos);
  EXPECT_EQ(error_without_frames(R"({ "frame": 20, "materials": { "clay": { "roughness": 0.9 } } })"), "");
  // A key's mesh file is checked too (it failed only when --frames reached it).
  EXPECT_NE(error_without_frames(R"({ "frame": 20, "objects": { "cube": { "mesh": "/nonexistent/other.obj" } } })")
                .find("animation.keys[1] (frame 20): objects[0].mesh: mesh file not found: /nonexistent/other.obj"),
            std::string::npos);
  // So is the rest of a changed object, as --frames would read it (each passed without it); and keys
  // find objects by name, so a key renaming one is refused, with or without --frames.
  const std::pair<const char*, const char*> changed_objects[] = {
      {R"({ "subdivision": { "level": 40 } })", "animation.keys[1] (frame 20): objects[0].subdivision.level: value 40 is outside [0, 12]"},
      {R"({ "sphere": { "radius": 1 } })", "animation.keys[1] (frame 20): objects[0]: give one of mesh, sphere"},
      {R"({ "name": "box" })", "animation.keys[1].objects.cube.name: a key animates an object's values, not its name"}};
  for (const auto& [cube, message] : changed_objects) {
    const std::string error = error_without_frames(R"({ "frame": 20, "objects": { "cube": )" + std::string(cube) + " } }");
    EXPECT_NE(error.find(message), std::string::npos) << error;
  }
  // Warnings name the key too: a key that scales the object to zero warned as if the scene did.
  clear_recorded_warnings();
  EXPECT_EQ(error_without_frames(R"({ "frame": 20, "objects": { "cube": { "transform": { "scale": [1, 0, 1] } } } })"), "");
  const std::vector<std::string> warnings = recorded_warnings();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("s.json: animation.keys[1] (frame 20): objects[0].transform: the transform collapses the object"),
            std::string::npos)
      << warnings[0];
  // The values in the file are what renders without --frames.
  scene_data s = parse_scene_json(scene_with(two_keys).dump(), "s.json", std::nullopt);
  EXPECT_FLOAT_EQ(s.materials[0].roughness.factor, 0.5f);
}

// A value that warns in every frame warns once, naming the first frame: an object kept at zero
// scale through 3 frames warned 3 times with --frames, and once per key without.
TEST(Animation, RepeatedWarningsSaidOnce) {
  const char* collapsed = R"({ "keys": [
    { "frame": 1, "objects": { "cube": { "transform": { "scale": [1, 0, 1] } } } },
    { "frame": 3, "objects": { "cube": { "transform": { "scale": [2, 0, 1] } } } } ] })";
  json scene = scene_with(collapsed);
  scene["objects"][0]["transform"] = json::parse(R"({ "scale": [1, 0, 1] })");
  clear_recorded_warnings();
  for (int frame = 1; frame <= 3; ++frame) parse_scene_json(scene.dump(), "s.json", frame);
  std::vector<std::string> warnings = recorded_warnings();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("s.json: frame 1: objects[0].transform: the transform collapses the object"), std::string::npos)
      << warnings[0];
  clear_recorded_warnings();
  parse_scene_json(scene.dump(), "s.json", std::nullopt);
  warnings = recorded_warnings();
  ASSERT_EQ(warnings.size(), 1u) << warnings[1];
  EXPECT_NE(warnings[0].find("objects[0].transform: the transform collapses the object"), std::string::npos) << warnings[0];
  clear_recorded_warnings();
}

TEST(Animation, FrameRangesAndOutputNames) {
  EXPECT_EQ(parse_frame_range("3..7").first, 3);
  EXPECT_EQ(parse_frame_range("3..7").last, 7);
  EXPECT_EQ(parse_frame_range("12").last, 12);
  EXPECT_THROW(parse_frame_range("7..3"), std::runtime_error);
  EXPECT_THROW(parse_frame_range("a..b"), std::runtime_error);
  EXPECT_EQ(parse_frame_range("-5..-2").first, -5);
  // sscanf's %d wrapped these to other frames, and a range ending at INT_MAX never ended.
  EXPECT_THROW(parse_frame_range("99999999999"), std::runtime_error);
  EXPECT_THROW(parse_frame_range("1..2147483647"), std::runtime_error);
  EXPECT_THROW(parse_frame_range("1...3"), std::runtime_error);
  EXPECT_THROW(parse_frame_range("3x"), std::runtime_error);
  EXPECT_THROW(parse_frame_range(""), std::runtime_error);
  EXPECT_THROW(parse_frame_range("3..7x"), std::runtime_error);
  EXPECT_EQ(frame_output_path("out/t_####.exr", 7), "out/t_0007.exr");
  EXPECT_EQ(frame_output_path("out/t_#.exr", 12), "out/t_12.exr");
  EXPECT_EQ(frame_output_path("out/t.exr", 7), "out/t_0007.exr");
  // Negative frames as printf's %04d (and Blender) write them: the sign takes one place.
  EXPECT_EQ(frame_output_path("out/t.exr", -5), "out/t_-005.exr");
  EXPECT_EQ(frame_output_path("out/t_##.exr", -12), "out/t_-12.exr");
  EXPECT_EQ(frame_output_path("out/t_###.exr", -1000000), "out/t_-1000000.exr");
  // As many digits as '#'s: past 16 they were cut to 16.
  EXPECT_EQ(frame_output_path("t_" + std::string(20, '#') + ".exr", 7), "t_" + std::string(19, '0') + "7.exr");
  EXPECT_EQ(frame_output_path("t_" + std::string(20, '#') + ".exr", -7), "t_-" + std::string(18, '0') + "7.exr");
}

// A key nested 20,000 deep is refused by name: it was recursed into with a JSON pointer built per
// level (gigabytes), then the stack overflowed.
TEST(Animation, DeeplyNestedKeysAreRefused) {
  json deep = 1;
  for (int i = 0; i < 20000; ++i) {
    json outer = json::object();
    outer["a"] = std::move(deep);
    deep = std::move(outer);
  }
  for (const char* where : {"keys", "scene"}) {
    json root = scene_with(R"({ "keys": [ { "frame": 1, "camera": { "yfov": 40 } } ] })");
    if (std::string(where) == "keys") root["animation"]["keys"][0]["camera"] = std::move(deep);
    else root["film"] = std::move(deep);  // the rest of the scene is copied into each frame's
    try {
      scene_json_at_frame(root, 1, "deep.json");
      ADD_FAILURE() << where << ": accepted";
    } catch (const scene_error& e) {
      const std::string expected = std::string(where) == "keys" ? "deep.json: animation.keys[0].camera: nested deeper than 1000 levels"
                                                                 : "deep.json: film: nested deeper than 1000 levels";
      EXPECT_EQ(std::string(e.what()), expected);
    }
    deep = std::move(std::string(where) == "keys" ? root["animation"]["keys"][0]["camera"] : root["film"]);
  }
}
