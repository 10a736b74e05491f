#include "sparksim/io/yolo_format.h"

#include <charconv>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string_view>

namespace sparksim {
namespace {

constexpr int kDecimals = 6;
constexpr int kColumns = 5 + 3 * kNumKeypoints;

// Fixed-point text, locale-independent; a value that rounds to zero is written without sign.
std::string Fixed(double value, int decimals) {
  char buf[64];
  const auto [end, ec] =
      std::to_chars(buf, buf + sizeof(buf), value, std::chars_format::fixed, decimals);
  if (ec != std::errc()) throw std::invalid_argument("YOLO: cannot format a number");
  std::string s(buf, end);
  if (s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

void CheckUnit(double value, const CarLabel& car, const char* what) {
  if (!(value >= 0.0 && value <= 1.0)) {
    throw std::invalid_argument("YOLO: car " + std::to_string(car.id) + ": " + what + " = " +
                                std::to_string(value) + " is outside [0, 1]");
  }
}

}  // namespace

YoloLabel MakeYoloLabel(const CarLabel& car, int width, int height) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("YOLO: image size must be positive");
  const double w = width, h = height;
  const auto& b = car.box2d;
  YoloLabel label;
  label.class_id = 0;
  // Box edges: x1 + 0.5 and x2 + 0.5 in pixel-edge coordinates; check them, not the centre.
  CheckUnit((b[0] + 0.5) / w, car, "box x1");
  CheckUnit((b[2] + 0.5) / w, car, "box x2");
  CheckUnit((b[1] + 0.5) / h, car, "box y1");
  CheckUnit((b[3] + 0.5) / h, car, "box y2");
  if (b[2] < b[0] || b[3] < b[1]) {
    throw std::invalid_argument("YOLO: car " + std::to_string(car.id) + ": empty box");
  }
  label.cx = (0.5 * (b[0] + b[2]) + 0.5) / w;
  label.cy = (0.5 * (b[1] + b[3]) + 0.5) / h;
  label.w = (b[2] - b[0]) / w;
  label.h = (b[3] - b[1]) / h;
  for (int k = 0; k < kNumKeypoints; ++k) {
    const KeypointLabel& kp = car.keypoints[k];
    YoloKeypoint& out = label.keypoints[k];
    if (kp.vis != kOutside && kp.vis != kOccluded && kp.vis != kVisible) {
      throw std::invalid_argument("YOLO: car " + std::to_string(car.id) + ": keypoint " +
                                  std::string(kKeypointNames[k]) + " has visibility " +
                                  std::to_string(kp.vis));
    }
    out.v = kp.vis;
    if (kp.vis == kOutside) continue;  // written 0 0 0
    out.x = (kp.uv.x() + 0.5) / w;
    out.y = (kp.uv.y() + 0.5) / h;
    CheckUnit(out.x, car, "keypoint x");
    CheckUnit(out.y, car, "keypoint y");
  }
  return label;
}

std::string YoloLabelText(const FrameLabels& labels) {
  std::string text;
  for (const CarLabel& car : labels.cars) {
    if (!car.in_view) continue;
    const YoloLabel l = MakeYoloLabel(car, labels.camera.width, labels.camera.height);
    text += std::to_string(l.class_id);
    for (double x : {l.cx, l.cy, l.w, l.h}) text += ' ' + Fixed(x, kDecimals);
    for (const YoloKeypoint& k : l.keypoints) {
      if (k.v == kOutside) {
        text += " 0 0 0";
      } else {
        text +=
            ' ' + Fixed(k.x, kDecimals) + ' ' + Fixed(k.y, kDecimals) + ' ' + std::to_string(k.v);
      }
    }
    text += '\n';
  }
  return text;
}

std::vector<YoloLabel> ParseYoloLabelText(const std::string& text) {
  std::vector<YoloLabel> labels;
  std::istringstream in(text);
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto fail = [&](const std::string& why) {
      throw std::invalid_argument("YOLO label line " + std::to_string(line_number) + ": " + why);
    };
    std::vector<std::string> fields;
    {
      std::istringstream words(line);
      std::string word;
      while (words >> word) fields.push_back(word);
    }
    if (fields.empty()) continue;
    if (static_cast<int>(fields.size()) != kColumns) {
      fail("expected " + std::to_string(kColumns) + " numbers, got " +
           std::to_string(fields.size()));
    }
    const auto number = [&](int i) {
      const std::string& f = fields[i];
      double value = 0.0;
      const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), value);
      if (ec != std::errc() || end != f.data() + f.size() || !std::isfinite(value)) {
        fail("field " + std::to_string(i + 1) + " '" + f + "' is not a finite number");
      }
      return value;
    };
    const auto integer = [&](int i) {
      const double value = number(i);
      if (value != std::floor(value) || std::abs(value) > 1e9) {
        fail("field " + std::to_string(i + 1) + " '" + fields[i] + "' is not an integer");
      }
      return static_cast<int>(value);
    };
    const auto unit = [&](int i) {
      const double value = number(i);
      if (value < 0.0 || value > 1.0) {
        fail("field " + std::to_string(i + 1) + " = " + fields[i] + " is outside [0, 1]");
      }
      return value;
    };
    YoloLabel label;
    label.class_id = integer(0);
    if (label.class_id < 0) fail("negative class");
    label.cx = unit(1);
    label.cy = unit(2);
    label.w = unit(3);
    label.h = unit(4);
    for (int k = 0; k < kNumKeypoints; ++k) {
      YoloKeypoint& kp = label.keypoints[k];
      kp.x = unit(5 + 3 * k);
      kp.y = unit(6 + 3 * k);
      kp.v = integer(7 + 3 * k);
      if (kp.v < 0 || kp.v > 2) {
        fail("keypoint " + std::string(kKeypointNames[k]) + " visibility " + std::to_string(kp.v) +
             " is not 0, 1 or 2");
      }
    }
    labels.push_back(label);
  }
  return labels;
}

std::array<int, kNumKeypoints> YoloFlipIndex() {
  std::array<int, kNumKeypoints> flip{};
  for (int k = 0; k < kNumKeypoints; ++k) {
    const int m = kKeypointFlipIndex[k];
    // A flip index is an involution: mirroring twice is the identity.
    if (m < 0 || m >= kNumKeypoints || kKeypointFlipIndex[m] != k) {
      throw std::logic_error("kKeypointFlipIndex is not an involution");
    }
    flip[k] = m;
  }
  return flip;
}

std::string YoloDataYaml(const std::string& root, const std::vector<std::string>& splits) {
  bool has[3] = {false, false, false};
  static constexpr std::string_view kSplits[3] = {"train", "val", "test"};
  for (const std::string& s : splits) {
    int i = 0;
    while (i < 3 && kSplits[i] != s) ++i;
    if (i == 3) {
      throw std::invalid_argument("YOLO data.yaml: unknown split '" + s +
                                  "' (expected train, val or test)");
    }
    if (has[i]) throw std::invalid_argument("YOLO data.yaml: split '" + s + "' given twice");
    has[i] = true;
  }
  if (!has[0] || !has[1]) {
    throw std::invalid_argument(
        "YOLO data.yaml: Ultralytics requires both a 'train' and a 'val' split");
  }
  std::string yaml = "# sparksim YOLO-pose dataset (Ultralytics): 9 EAV24 keypoints\n";
  if (!root.empty()) {
    std::string quoted = "\"";
    for (char c : root) {
      if (c == '"' || c == '\\') {
        quoted += '\\';
        quoted += c;
      } else if (static_cast<unsigned char>(c) < 0x20) {
        throw std::invalid_argument("YOLO data.yaml: control character in the root path");
      } else {
        quoted += c;
      }
    }
    quoted += '"';
    yaml += "path: " + quoted + "\n";
  }
  for (int i = 0; i < 3; ++i) {
    if (has[i]) yaml += std::string(kSplits[i]) + ": images/" + std::string(kSplits[i]) + "\n";
  }
  yaml += "kpt_shape: [" + std::to_string(kNumKeypoints) + ", 3]\n";
  yaml += "flip_idx: [";
  const auto flip = YoloFlipIndex();
  for (int k = 0; k < kNumKeypoints; ++k) {
    if (k > 0) yaml += ", ";
    yaml += std::to_string(flip[k]);
  }
  yaml += "]\n";
  yaml += "names:\n  0: racecar\n";
  return yaml;
}

}  // namespace sparksim
