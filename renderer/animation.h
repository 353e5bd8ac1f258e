// The scene file's `animation` block: keyframes that override the camera, named objects and named
// materials per frame. Each overridden value has its own list of keys (like an animation curve):
// numbers and arrays of numbers are interpolated linearly between the two keys around the frame,
// anything else holds the earlier key's value, and before the first / after the last key a value
// keeps that key's value. `relief render --frames A..B` renders one scene per frame from this.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace relief {

struct frame_range {
  int first = 1, last = 1;
};

// The scene document as it is at `frame`: the animation block removed, the frame's values merged in.
// Errors (a malformed block, an unknown object name) are scene_errors naming `path` and the JSON path.
nlohmann::json scene_json_at_frame(const nlohmann::json& root, int frame, const std::string& path);

// The range `animation.frames` declares, or the first to the last key when it declares none.
frame_range animation_frames(const nlohmann::json& root, const std::string& path);

// "A..B" or "A" -> the range; throws std::runtime_error on anything else.
frame_range parse_frame_range(const std::string& text);

// The output path for a frame: the last run of '#' becomes the zero-padded frame number
// ("out_####.exr" -> "out_0007.exr"); without '#', "_NNNN" goes before the extension.
std::string frame_output_path(const std::string& pattern, int frame);

}  // namespace relief
