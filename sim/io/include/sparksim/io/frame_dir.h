// Finding the frames of a directory written by `sparksim render` or `sparksim dataset`, for
// the commands that read frames back (`sparksim detect`, `run`, `eval`):
//
//   DIR/labels.json (+ rgb.png|rgb.jpg)            one rendered frame (`render --frame K`)
//   DIR/NNNNNN/labels.json (+ rgb.*)               rendered frames (`render --frames A:B`)
//   DIR/gt/NNNNNN.json (+ images/SPLIT/NNNNNN.jpg) a dataset (`dataset`, images unless
//                                                  --labels-only)
//   DIR/gt/PPPPPP.jsonl                            a dataset written with --pack: a frame
//                                                  per line
//
// Frames are returned sorted by name (the zero-padded frame number), so every consumer sees
// them in one order.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "sparksim/geometry/labels.h"

namespace sparksim {

struct FrameFiles {
  std::string name;         // "000042"; "" for a single rendered frame
  std::string labels_path;  // labels.json of the frame, or the pack holding it
  int labels_line = 0;      // the frame's 1-based line in a pack; 0: the whole file
  std::string image_path;   // the camera image, "" when there is none (labels only)
};

// Throws InputError naming `dir` when it holds none of the layouts above (and, for packs, the
// file and line of a line that names no frame).
std::vector<FrameFiles> FindFrames(const std::string& dir);

// The lines of a labels pack, each ended by '\n' (without it); text after the last '\n' (a
// torn line) is not among them.
std::vector<std::string_view> PackLines(std::string_view text);

// The frame's labels; InputError naming the file (and line) when they do not parse. Frames of
// one pack read in order on one thread read the pack once.
FrameLabels ReadFrameLabels(const FrameFiles& frame);

// The image of a dataset frame (its split is in the labels): "" when the file does not exist.
std::string DatasetImagePath(const std::string& dir, const std::string& split,
                             const std::string& name);

}  // namespace sparksim
