#include "sparksim/dataset/layout.h"

namespace sparksim {

std::string FrameName(std::int64_t frame, std::int64_t num_frames) {
  int digits = 6;
  for (std::int64_t n = 1000000; n < num_frames && digits < 19; n *= 10) ++digits;
  std::string s = std::to_string(frame);
  if (static_cast<int>(s.size()) < digits) s.insert(0, digits - s.size(), '0');
  return s;
}

LabelsLocation FrameLabelsLocation(std::int64_t frame, std::int64_t num_frames, int pack,
                                   const std::string& dir) {
  if (pack <= 1) return {dir + "/" + FrameName(frame, num_frames) + ".json", 0};
  const std::int64_t first = frame / pack * pack;
  return {dir + "/" + FrameName(first, num_frames) + ".jsonl", static_cast<int>(frame - first) + 1};
}

std::int64_t UnitFrames(int pack) { return pack > 1 ? pack : 64; }

}  // namespace sparksim
