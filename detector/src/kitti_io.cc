#include "sparksim/detector/kitti_io.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string_view>

namespace sparksim {
namespace {

// Fixed-point text, locale-independent; a value that rounds to zero is written without sign.
std::string Fixed(double value, int decimals = 6) {
  char buf[64];
  const auto [end, ec] =
      std::to_chars(buf, buf + sizeof(buf), value, std::chars_format::fixed, decimals);
  if (ec != std::errc() || !std::isfinite(value)) {
    throw std::invalid_argument("KITTI: cannot write the number " + std::to_string(value));
  }
  std::string s(buf, end);
  if (s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

// %.12e, KITTI's calib format (e.g. 7.215377000000e+02), locale-independent.
std::string Scientific(double value) {
  char buf[64];
  const auto [end, ec] =
      std::to_chars(buf, buf + sizeof(buf), value, std::chars_format::scientific, 12);
  if (ec != std::errc() || !std::isfinite(value)) {
    throw std::invalid_argument("KITTI calib: cannot write the number " + std::to_string(value));
  }
  return std::string(buf, end);
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> fields;
  std::istringstream words(line);
  std::string word;
  while (words >> word) fields.push_back(word);
  return fields;
}


// A finite number, or nullopt.
std::optional<double> ParseNumber(const std::string& f) {
  double value = 0.0;
  const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), value);
  if (ec != std::errc() || end != f.data() + f.size() || !std::isfinite(value)) {
    return std::nullopt;
  }
  return value;
}

// An angle in [-pi, pi) with 6 decimals, rounded toward zero where rounding to nearest would
// leave [-pi, pi] (-pi itself would read -3.141593 < -pi).
std::string FixedAngle(double angle) {
  std::string s = Fixed(angle);
  const double written = ParseNumber(s).value();
  if (written < -std::numbers::pi) s = "-3.141592";
  if (written > std::numbers::pi) s = "3.141592";
  return s;
}

std::string MatrixText(const Eigen::MatrixXd& m) {
  std::string s;
  for (int r = 0; r < m.rows(); ++r) {
    for (int c = 0; c < m.cols(); ++c) s += ' ' + Scientific(m(r, c));
  }
  return s;
}

}  // namespace

double KittiWrapAngle(double angle) {
  constexpr double kPi = std::numbers::pi;
  double a = std::remainder(angle, 2.0 * kPi);  // [-pi, pi]
  if (a >= kPi) a -= 2.0 * kPi;
  if (a < -kPi) a += 2.0 * kPi;
  return a;
}

Eigen::Vector3d KittiObjectFromVehicle(const Eigen::Vector3d& p) { return {p.x(), -p.z(), p.y()}; }

Eigen::Matrix3d KittiRotationY(double ry) {
  const double c = std::cos(ry), s = std::sin(ry);
  Eigen::Matrix3d r;
  r << c, 0, s, 0, 1, 0, -s, 0, c;
  return r;
}

Eigen::Isometry3d KittiCamFromCar(const KittiObject& object) {
  Eigen::Matrix3d object_from_vehicle;
  object_from_vehicle << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = KittiRotationY(object.rotation_y) * object_from_vehicle;
  pose.translation() = object.location;
  return pose;
}

std::string KittiObjectText(const KittiObject& o) {
  std::string text = o.type + ' ' + Fixed(o.truncated) + ' ' + std::to_string(o.occluded) + ' ' +
                     FixedAngle(o.alpha);
  for (double b : o.bbox) text += ' ' + Fixed(b);
  for (double d : {o.h, o.w, o.l}) text += ' ' + Fixed(d);
  for (int i = 0; i < 3; ++i) text += ' ' + Fixed(o.location[i]);
  text += ' ' + FixedAngle(o.rotation_y);
  if (o.score) text += ' ' + Fixed(*o.score);
  text += '\n';
  return text;
}

KittiObject KittiObjectFromPose(const Eigen::Isometry3d& cam_from_car, double length, double width,
                                double height) {
  KittiObject o;
  o.h = height;
  o.w = width;
  o.l = length;
  o.location = cam_from_car.translation();
  const Eigen::Vector3d forward = cam_from_car.linear().col(0);
  o.rotation_y = KittiWrapAngle(std::atan2(-forward.z(), forward.x()));
  o.alpha = KittiWrapAngle(o.rotation_y - std::atan2(o.location.x(), o.location.z()));
  return o;
}

// KITTI's label_2 column names, in order (the devkit's readme).
constexpr std::array<const char*, 16> kKittiFields = {
    "type", "truncated", "occluded", "alpha", "bbox_left", "bbox_top", "bbox_right", "bbox_bottom",
    "h",    "w",         "l",        "x",     "y",         "z",        "rotation_y", "score"};

bool KittiTypeIs(const std::string& type, const char* name) {
  const std::string_view v(name);
  return type.size() == v.size() &&
         std::equal(type.begin(), type.end(), v.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

std::vector<KittiObject> ParseKittiLabelText(const std::string& text) {
  std::vector<KittiObject> objects;
  std::istringstream in(text);
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const auto fail = [&](int field, const std::string& why) {
      throw KittiParseError(line_number, field < 0 ? "" : kKittiFields[field],
                            "KITTI label line " + std::to_string(line_number) + ": " + why);
    };
    const std::vector<std::string> f = Split(line);
    if (f.empty()) continue;
    if (f.size() != 15 && f.size() != 16) {
      fail(-1, "expected 15 or 16 fields, got " + std::to_string(f.size()));
    }
    const auto number = [&](int i) {
      const std::optional<double> v = ParseNumber(f[i]);
      if (!v) {
        fail(i, std::string(kKittiFields[i]) + " (field " + std::to_string(i + 1) + ") '" + f[i] +
                    "' is not a finite number");
      }
      return *v;
    };
    KittiObject o;
    o.line = line_number;
    o.type = f[0];
    o.truncated = number(1);
    const double occluded = number(2);
    if (occluded != std::floor(occluded) || std::abs(occluded) > 1e9) {
      fail(2, "occluded '" + f[2] + "' is not an integer");
    }
    o.occluded = static_cast<int>(occluded);
    o.alpha = number(3);
    for (int i = 0; i < 4; ++i) o.bbox[i] = number(4 + i);
    o.h = number(8);
    o.w = number(9);
    o.l = number(10);
    if (!KittiTypeIs(o.type, "DontCare")) {
      for (const int i : {8, 9, 10}) {
        if (number(i) < 0.0) {
          fail(i, std::string(kKittiFields[i]) + " " + f[i] + " of a '" + o.type +
                      "' box is negative (only DontCare lines have -1 dimensions)");
        }
      }
    }
    o.location = Eigen::Vector3d(number(11), number(12), number(13));
    o.rotation_y = number(14);
    if (f.size() == 16) o.score = number(15);
    objects.push_back(o);
  }
  return objects;
}

std::string KittiCalibText(const Eigen::Matrix3d& K, const Eigen::Isometry3d& cam_from_vehicle) {
  Eigen::Matrix<double, 3, 4> p = Eigen::Matrix<double, 3, 4>::Zero();
  p.leftCols<3>() = K;
  const Eigen::Matrix<double, 3, 4> tr = cam_from_vehicle.matrix().topRows<3>();
  Eigen::Matrix<double, 3, 4> identity = Eigen::Matrix<double, 3, 4>::Identity();
  std::string text;
  const auto add_line = [&text](const std::string& key, const Eigen::MatrixXd& m) {
    text += key;
    text += ':';
    text += MatrixText(m);
    text += '\n';
  };
  for (const char* key : {"P0", "P1", "P2", "P3"}) add_line(key, p);
  add_line("R0_rect", Eigen::Matrix3d::Identity());
  add_line("Tr_velo_to_cam", tr);
  add_line("Tr_imu_to_velo", identity);
  return text;
}

KittiCalib ParseKittiCalibText(const std::string& text) {
  std::map<std::string, std::vector<double>> values;
  std::istringstream in(text);
  std::string line;
  int line_number = 0;
  static const std::map<std::string, int> kCounts = {{"P0", 12},
                                                     {"P1", 12},
                                                     {"P2", 12},
                                                     {"P3", 12},
                                                     {"R0_rect", 9},
                                                     {"Tr_velo_to_cam", 12},
                                                     {"Tr_imu_to_velo", 12}};
  while (std::getline(in, line)) {
    ++line_number;
    std::string key;
    const auto fail = [&](const std::string& why) {
      throw KittiParseError(line_number, key,
                            "KITTI calib line " + std::to_string(line_number) + ": " + why);
    };
    if (Split(line).empty()) continue;
    const std::size_t colon = line.find(':');
    if (colon == std::string::npos) fail("expected 'key: numbers'");
    const std::vector<std::string> key_words = Split(line.substr(0, colon));
    if (key_words.size() != 1) fail("expected one key before ':'");
    key = key_words[0];
    const auto count = kCounts.find(key);
    if (count == kCounts.end()) continue;  // other keys (e.g. of KITTI raw) are not ours
    if (values.count(key)) fail("'" + key + "' given twice");
    const std::vector<std::string> f = Split(line.substr(colon + 1));
    if (static_cast<int>(f.size()) != count->second) {
      fail("'" + key + "' needs " + std::to_string(count->second) + " numbers, got " +
           std::to_string(f.size()));
    }
    std::vector<double>& v = values[key];
    for (const std::string& s : f) {
      const std::optional<double> x = ParseNumber(s);
      if (!x) fail("'" + key + "': '" + s + "' is not a finite number");
      v.push_back(*x);
    }
  }
  const auto matrix34 = [&](const std::string& key) {
    Eigen::Matrix<double, 3, 4> m;
    const std::vector<double>& v = values.at(key);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) m(r, c) = v[4 * r + c];
    return m;
  };
  if (!values.count("P2")) throw KittiParseError(0, "P2", "KITTI calib: missing 'P2'");
  KittiCalib calib;
  for (int i = 0; i < 4; ++i) {
    const std::string key = "P" + std::to_string(i);
    calib.P[i] = matrix34(values.count(key) ? key : "P2");
  }
  if (values.count("R0_rect")) {
    const std::vector<double>& v = values.at("R0_rect");
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) calib.R0_rect(r, c) = v[3 * r + c];
  }
  calib.Tr_velo_to_cam = values.count("Tr_velo_to_cam") ? matrix34("Tr_velo_to_cam")
                                                        : Eigen::Matrix<double, 3, 4>::Identity();
  calib.Tr_imu_to_velo = values.count("Tr_imu_to_velo") ? matrix34("Tr_imu_to_velo")
                                                        : Eigen::Matrix<double, 3, 4>::Identity();
  return calib;
}

}  // namespace sparksim
