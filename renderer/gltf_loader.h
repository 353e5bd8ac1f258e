// Imports a glTF 2.0 file (.gltf or .glb, through tinygltf) into the authored scene: triangle meshes
// with UVs, normals and tangents (morphed by their default weights), metallic-roughness materials and
// their textures (with their samplers' wrap modes and nearest or linear filters), the default scene's
// node hierarchy as object transforms, skinned meshes in the pose their joints' node transforms give,
// the first camera, perspective or orthographic (with its znear), and KHR_lights_punctual lights. A
// mesh imported as a subdivision cage has its vertices welded by position (glTF splits them at UV and
// normal seams), its UVs and normals kept per corner. Extensions listed in extensionsUsed that Relief
// does not read are named in one warning. Each primitive carries the one UV set its material's
// textures read. Not imported: animation, points and lines, occlusion.
#pragma once

#include "scene.h"

#include <string>

namespace relief {

struct gltf_import_options {
  glm::mat4 parent = glm::mat4(1);   // world_from_gltf_root, e.g. a scene object's transform
  int material_override = -1;        // >= 0: every imported object uses this scene material
  // Set scene.camera from the first camera node if scene.camera is unset; its aspectRatio, when
  // given, then sets scene.film's width (the height kept) if the film still has its default size.
  bool import_camera = true;
  bool import_lights = true;
  subdivision_settings subdivision;  // copied onto every imported object; a scheme welds the cages
  std::string name_prefix;           // prefix for object names
};

// Appends the file's meshes, materials, textures, objects, lights (and camera) to `scene`.
// Throws scene_error naming `path` (and the JSON path inside it) for anything it cannot read.
void import_gltf(const std::string& path, scene_data& scene, const gltf_import_options& options);

}  // namespace relief
