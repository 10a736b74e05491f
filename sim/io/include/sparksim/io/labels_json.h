// labels.json: FrameLabels (sparksim/geometry/labels.h) as JSON text and back, the per-frame
// ground truth that every dataset writer, `detect`, `eval` and `run` read (docs/labels.md).
#pragma once

#include <string>

#include "sparksim/geometry/labels.h"

namespace sparksim {

// labels.json text (full double precision) and back. kIndented is nlohmann's dump(1) layout
// (the per-frame files); kOneLine its dump() layout, no line break (a line of a JSON Lines
// pack). FrameLabelsFromJson reads either and throws std::invalid_argument naming the key on
// malformed input.
enum class JsonLayout { kIndented, kOneLine };
std::string FrameLabelsToJson(const FrameLabels& labels, JsonLayout layout = JsonLayout::kIndented);
FrameLabels FrameLabelsFromJson(const std::string& text);

}  // namespace sparksim
