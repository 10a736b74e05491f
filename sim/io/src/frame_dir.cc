#include "sparksim/io/frame_dir.h"

#include <algorithm>
#include <filesystem>

#include "sparksim/core/error.h"
#include "sparksim/core/file_util.h"
#include "sparksim/io/labels_json.h"

namespace sparksim {
namespace {

namespace fs = std::filesystem;

std::string RenderedImage(const fs::path& dir) {
  for (const char* name : {"rgb.png", "rgb.jpg"}) {
    if (fs::exists(dir / name)) return (dir / name).string();
  }
  return "";
}

}  // namespace

std::string DatasetImagePath(const std::string& dir, const std::string& split,
                             const std::string& name) {
  const fs::path image = fs::path(dir) / "images" / split / (name + ".jpg");
  return fs::exists(image) ? image.string() : "";
}

std::vector<FrameFiles> FindFrames(const std::string& dir) {
  const fs::path root(dir);
  CheckInput(fs::is_directory(root), dir, 0, "", "not a directory");
  std::vector<FrameFiles> frames;
  if (fs::exists(root / "labels.json")) {
    frames.push_back({"", (root / "labels.json").string(), 0, RenderedImage(root)});
    return frames;
  }
  if (fs::is_directory(root / "gt")) {
    for (const fs::directory_entry& e : fs::directory_iterator(root / "gt")) {
      // The image path needs the split, which is in the labels: filled by the reader.
      const std::string stem = e.path().stem().string();
      if (e.path().extension() == ".json") {
        frames.push_back({stem, e.path().string(), 0, ""});
      } else if (e.path().extension() == ".jsonl") {
        // A pack named after its first frame; its lines are the following frames, named with
        // as many digits.
        CheckInput(!stem.empty() && std::all_of(stem.begin(), stem.end(), ::isdigit),
                   e.path().string(), 0, "", "a pack's name is its first frame's number");
        const std::string text = ReadFile(e.path().string());
        const std::int64_t first = std::stoll(stem);
        const std::size_t lines = PackLines(text).size();
        CheckInput(text.empty() || text.back() == '\n', e.path().string(),
                   static_cast<int>(lines) + 1, "",
                   "the pack's last line is cut off (a torn or truncated file)");
        for (std::size_t line = 0; line < lines; ++line) {
          std::string name = std::to_string(first + static_cast<std::int64_t>(line));
          if (name.size() < stem.size()) name.insert(0, stem.size() - name.size(), '0');
          frames.push_back({name, e.path().string(), static_cast<int>(line) + 1, ""});
        }
      }
    }
  } else {
    for (const fs::directory_entry& e : fs::directory_iterator(root)) {
      if (e.is_directory() && fs::exists(e.path() / "labels.json")) {
        frames.push_back({e.path().filename().string(), (e.path() / "labels.json").string(), 0,
                          RenderedImage(e.path())});
      }
    }
  }
  CheckInput(!frames.empty(), dir, 0, "",
             "no frames: expected labels.json, NNNNNN/labels.json, gt/NNNNNN.json or "
             "gt/PPPPPP.jsonl");
  std::sort(frames.begin(), frames.end(),
            [](const FrameFiles& a, const FrameFiles& b) { return a.name < b.name; });
  return frames;
}

std::vector<std::string_view> PackLines(std::string_view text) {
  std::vector<std::string_view> lines;
  for (std::size_t begin = 0;;) {
    const std::size_t end = text.find('\n', begin);
    if (end == std::string_view::npos) return lines;
    lines.push_back(text.substr(begin, end - begin));
    begin = end + 1;
  }
}

FrameLabels ReadFrameLabels(const FrameFiles& frame) {
  std::string text;
  if (frame.labels_line == 0) {
    text = ReadFile(frame.labels_path);
  } else {
    // The last pack this thread read, and its lines.
    struct Pack {
      std::string path, text;
      std::vector<std::string_view> lines;  // into `text`
    };
    thread_local Pack pack;
    if (pack.path != frame.labels_path) {
      pack.path.clear();
      pack.text = ReadFile(frame.labels_path);
      pack.lines = PackLines(pack.text);
      pack.path = frame.labels_path;
    }
    CheckInput(frame.labels_line <= static_cast<int>(pack.lines.size()), frame.labels_path,
               frame.labels_line, "", "the pack has fewer lines");
    text = pack.lines[static_cast<std::size_t>(frame.labels_line - 1)];
  }
  FrameLabels labels;
  try {
    labels = FrameLabelsFromJson(text);
  } catch (const std::invalid_argument& e) {
    throw InputError(frame.labels_path, frame.labels_line, "", e.what());
  }
  // A dataset's frame is named by its number: a pack with a line missing or one too many, or
  // a file renamed, does not hold the frame its place says.
  const bool numbered = !frame.name.empty() && frame.name.size() < 19 &&
                        std::all_of(frame.name.begin(), frame.name.end(), ::isdigit);
  if (numbered && labels.frame != std::stoll(frame.name)) {
    throw InputError(frame.labels_path, frame.labels_line, "frame",
                     "is " + std::to_string(labels.frame) + " where frame " + frame.name +
                         " belongs (a line missing or added in a pack, or a renamed file)");
  }
  return labels;
}

}  // namespace sparksim
