// Names and places in a dataset directory (the layout is in dataset.h): a frame's file stem
// and where its labels are, for the commands that write datasets and those that read them.
#pragma once

#include <cstdint>
#include <string>

namespace sparksim {

// The zero-padded frame name (at least 6 digits; more when num_frames needs them).
std::string FrameName(std::int64_t frame, std::int64_t num_frames);

// Where frame `frame`'s labels are, relative to the output directory: `dir`/NNNNNN.json
// (line 0: the whole file), or with packs `dir`/PPPPPP.jsonl and the frame's 1-based line.
struct LabelsLocation {
  std::string file;
  int line = 0;
};
LabelsLocation FrameLabelsLocation(std::int64_t frame, std::int64_t num_frames, int pack,
                                   const std::string& dir = "gt");

// The frames a run makes and a merge reads as one unit of work: a pack, or (unpacked) 64
// frames.
std::int64_t UnitFrames(int pack);

}  // namespace sparksim
