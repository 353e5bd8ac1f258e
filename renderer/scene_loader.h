// Loads a scene: Relief's JSON scene format (SCENE_FORMAT.md, strictly validated: unknown keys, wrong
// types, dangling names and out-of-range indices are errors naming the file and the JSON path), or a
// .gltf / .glb / .obj rendered directly with a default camera and environment. Meshes and textures
// are read here too, so every input error surfaces before rendering starts.
#pragma once

#include "scene.h"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>

namespace relief {

// With a frame, the scene as its animation block has it at that frame (animation.h); without, the
// scene as written.
scene_data load_scene(const std::string& path, std::optional<int> frame = std::nullopt);

// The files the scene was read from: the scene file, its meshes, patch files, textures and glTF
// buffers. No output may replace one of them.
std::vector<std::string> scene_input_files(const scene_data& scene);

// Makes the MIP-mapped copy of every texture (texture_loader.h) and releases the decoded texels of
// all but the environment map. load_scene does this; parse_scene_json does not.
void prepare_textures(scene_data& scene);

// The JSON format from text; `path` names the file in messages and anchors relative paths.
scene_data parse_scene_json(const std::string& text, const std::string& path,
                            std::optional<int> frame = std::nullopt);

// JSON with comments, as Relief's files are read: a key given twice in one object is a scene_error
// naming `path` and the key's JSON path (nlohmann::json would keep the last without a word). Syntax
// errors are nlohmann::json's exceptions.
nlohmann::json parse_relief_json(const std::string& text, const std::string& path);

// Subdivision settings from a mesh file's OpenSubdiv tags (creases, corners, holes, boundary, UV and
// crease rules); the scene's keys are applied on top of these: its creases add to the file's, its
// corners and holes (an empty list too) replace the file's, its other keys override.
subdivision_settings settings_from_tags(const subdivision_tags& tags);

// A camera that frames the bounds of the scene's objects (used when the scene has none).
camera_data default_camera_for(const scene_data& scene);

// Axis-aligned bounds of all objects in world space (cage vertices); empty scenes give a unit box.
void scene_bounds(const scene_data& scene, vec3& lo, vec3& hi);

}  // namespace relief
