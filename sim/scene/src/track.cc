#include "sparksim/scene/track.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "sparksim/core/error.h"
#include "sparksim/core/yaml_reader.h"

namespace sparksim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

double WrapAngle(double a) { return std::remainder(a, 2.0 * kPi); }

std::string Num(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Track.

double TrackSegment::Curvature() const {
  if (type == SegmentType::kStraight) return 0.0;
  return angle > 0.0 ? 1.0 / radius : -1.0 / radius;
}

Track::Track(const TrackStart& start, std::vector<TrackSegment> segments, double width, bool closed,
             double transition_m)
    : start_(start),
      segments_(std::move(segments)),
      width_(width),
      transition_m_(transition_m),
      closed_(closed) {
  if (segments_.empty()) throw std::invalid_argument("a track needs at least one segment");
  if (!(width_ > 0.0)) throw std::invalid_argument("track width must be positive");
  if (!(transition_m_ >= 0.0)) throw std::invalid_argument("transition_m must be >= 0");
  if (!start_.position.allFinite() || !std::isfinite(start_.heading)) {
    throw std::invalid_argument("track start must be finite");
  }
  double s = 0.0;
  Eigen::Vector2d xy = start_.position.head<2>();
  double heading = start_.heading;
  for (std::size_t i = 0; i < segments_.size(); ++i) {
    TrackSegment& seg = segments_[i];
    const std::string where = "segment " + std::to_string(i) + ": ";
    if (seg.type == SegmentType::kArc) {
      if (!(seg.radius > half_width())) {
        throw std::invalid_argument(where + "arc radius must exceed half the track width");
      }
      if (!(seg.angle != 0.0 && std::abs(seg.angle) <= 2.0 * kPi + 1e-12)) {
        throw std::invalid_argument(where + "arc angle must be non-zero and at most 360 deg");
      }
      seg.length = seg.radius * std::abs(seg.angle);
    }
    if (!(seg.length > 0.0) || !std::isfinite(seg.length)) {
      throw std::invalid_argument(where + "length must be positive");
    }
    if (!(std::abs(seg.bank) < 0.25 * kPi) || !(std::abs(seg.grade) <= 0.25)) {
      throw std::invalid_argument(where + "bank or grade out of range");
    }
    start_s_.push_back(s);
    start_xy_.push_back(xy);
    start_heading_.push_back(heading);
    s += seg.length;
    xy = PlanPoint(static_cast<int>(i), s);
    heading += seg.Curvature() * seg.length;
  }
  length_ = s;
  start_s_.push_back(s);
  start_xy_.push_back(xy);
  start_heading_.push_back(heading);

  std::vector<double> banks, grades;
  for (const TrackSegment& seg : segments_) {
    banks.push_back(seg.bank);
    grades.push_back(seg.grade);
  }
  bank_ = BuildProfile(banks);
  grade_ = BuildProfile(grades);

  if (closed_) {
    const Eigen::Vector3d gap = ClosureGap();
    const double heading_gap = ClosureHeadingGap();
    if (gap.norm() > kClosureTolerance || std::abs(heading_gap) > kClosureHeadingTolerance) {
      throw std::invalid_argument("the closed track does not close: its end is " + Num(gap.norm()) +
                                  " m from its start (dx " + Num(gap.x()) + ", dy " + Num(gap.y()) +
                                  ", dz " + Num(gap.z()) + ") and its heading is off by " +
                                  Num(heading_gap / kDeg) + " deg (tolerance 0.01 m and 0.01 deg)");
    }
  }
}

Track::Profile Track::BuildProfile(const std::vector<double>& values) const {
  const int n = static_cast<int>(segments_.size());
  auto half_transition = [&](int a, int b) {
    return std::min({0.5 * transition_m_, 0.5 * segments_[a].length, 0.5 * segments_[b].length});
  };
  Profile p;
  auto add = [&](double s, double v) {
    p.s.push_back(s);
    p.value.push_back(v);
  };
  double w0 = 0.0;
  if (closed_) {
    w0 = half_transition(n - 1, 0);
    add(0.0, 0.5 * (values[n - 1] + values[0]));
    if (w0 > 0.0) add(w0, values[0]);
  } else {
    add(0.0, values[0]);
  }
  for (int j = 1; j < n; ++j) {
    const double w = half_transition(j - 1, j);
    add(start_s_[j] - w, values[j - 1]);
    add(start_s_[j] + w, values[j]);
  }
  if (closed_) {
    if (w0 > 0.0) add(length_ - w0, values[n - 1]);
    add(length_, 0.5 * (values[n - 1] + values[0]));
  } else {
    add(length_, values[n - 1]);
  }
  p.integral.assign(p.s.size(), 0.0);
  for (std::size_t k = 1; k < p.s.size(); ++k) {
    p.integral[k] = p.integral[k - 1] + (p.s[k] - p.s[k - 1]) * 0.5 * (p.value[k - 1] + p.value[k]);
  }
  return p;
}

double Track::Profile::Value(double at) const {
  const auto it = std::upper_bound(s.begin(), s.end(), at);
  if (it == s.begin()) return value.front();
  if (it == s.end()) return value.back();
  const std::size_t k = static_cast<std::size_t>(it - s.begin()) - 1;
  const double span = s[k + 1] - s[k];
  if (span <= 0.0) return value[k + 1];
  const double t = (at - s[k]) / span;
  return value[k] + t * (value[k + 1] - value[k]);
}

double Track::Profile::Integral(double at) const {
  const auto it = std::upper_bound(s.begin(), s.end(), at);
  if (it == s.begin()) return 0.0;
  const std::size_t k = static_cast<std::size_t>(it - s.begin()) - 1;
  return integral[k] + (at - s[k]) * 0.5 * (value[k] + Value(at));
}

double Track::StartS(int index) const { return start_s_.at(index); }

double Track::WrapS(double s) const {
  if (closed_) {
    double r = std::fmod(s, length_);
    if (r < 0.0) r += length_;
    if (r >= length_) r = 0.0;
    return r;
  }
  if (!(s >= 0.0 && s <= length_)) {
    throw std::out_of_range("s = " + Num(s) + " m lies outside the open track [0, " + Num(length_) +
                            "] m");
  }
  return s;
}

int Track::SegmentAt(double s) const {
  s = WrapS(s);
  const auto end = start_s_.end() - 1;  // the last entry is length()
  const auto it = std::upper_bound(start_s_.begin(), end, s);
  const int index = static_cast<int>(it - start_s_.begin()) - 1;
  return std::clamp(index, 0, static_cast<int>(segments_.size()) - 1);
}

Eigen::Vector2d Track::PlanPoint(int index, double s) const {
  const double ds = s - start_s_[index];
  const double h0 = start_heading_[index];
  const double k = segments_[index].Curvature();
  if (k == 0.0) return start_xy_[index] + ds * Eigen::Vector2d(std::cos(h0), std::sin(h0));
  // Chord form: stable for small curvature.
  const double half = 0.5 * k * ds;
  const double chord = 2.0 * std::sin(half) / k;
  return start_xy_[index] + chord * Eigen::Vector2d(std::cos(h0 + half), std::sin(h0 + half));
}

double Track::Heading(double s) const {
  s = WrapS(s);
  const int i = SegmentAt(s);
  return start_heading_[i] + segments_[i].Curvature() * (s - start_s_[i]);
}

double Track::Curvature(double s) const { return segments_[SegmentAt(s)].Curvature(); }
double Track::Bank(double s) const { return bank_.Value(WrapS(s)); }
double Track::Grade(double s) const { return grade_.Value(WrapS(s)); }

Eigen::Vector3d Track::Centreline(double s) const {
  s = WrapS(s);
  const Eigen::Vector2d xy = PlanPoint(SegmentAt(s), s);
  return {xy.x(), xy.y(), start_.position.z() + grade_.Integral(s)};
}

Eigen::Isometry3d Track::WorldFromTrack(double s, double d) const {
  s = WrapS(s);
  const int i = SegmentAt(s);
  const double heading = start_heading_[i] + segments_[i].Curvature() * (s - start_s_[i]);
  const Eigen::Vector2d xy = PlanPoint(i, s);
  const double z = start_.position.z() + grade_.Integral(s);
  const double pitch = std::atan(grade_.Value(s));
  const double bank = bank_.Value(s);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = (Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(-pitch, Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(-bank, Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  pose.translation() = Eigen::Vector3d(xy.x(), xy.y(), z) + d * pose.linear().col(1);
  return pose;
}

Eigen::Vector3d Track::WorldPoint(double s, double d, double h) const {
  const Eigen::Isometry3d pose = WorldFromTrack(s, d);
  return pose.translation() + h * pose.linear().col(2);
}

TrackCoordinates Track::ProjectToTrack(const Eigen::Vector3d& point_in_world) const {
  const Eigen::Vector2d p = point_in_world.head<2>();
  // Nearest centreline point in plan view, segment by segment.
  double best_s = 0.0;
  double best_dist = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < segments_.size(); ++i) {
    const TrackSegment& seg = segments_[i];
    const double h0 = start_heading_[i];
    double t = 0.0;  // along the segment
    if (seg.type == SegmentType::kStraight) {
      t = std::clamp((p - start_xy_[i]).dot(Eigen::Vector2d(std::cos(h0), std::sin(h0))), 0.0,
                     seg.length);
    } else {
      const double k = seg.Curvature();
      const Eigen::Vector2d centre =
          start_xy_[i] + Eigen::Vector2d(-std::sin(h0), std::cos(h0)) / k;
      const Eigen::Vector2d r0 = start_xy_[i] - centre;
      const Eigen::Vector2d v = p - centre;
      double phi = std::atan2(r0.x() * v.y() - r0.y() * v.x(), r0.dot(v));
      if (k < 0.0) phi = -phi;  // measured in the direction of travel
      if (phi < 0.0) phi += 2.0 * kPi;
      const double sweep = std::abs(seg.angle);
      if (phi > sweep) phi = (phi - sweep < 2.0 * kPi - phi) ? sweep : 0.0;
      t = phi * seg.radius;
    }
    const double s = start_s_[i] + t;
    const double dist = (PlanPoint(static_cast<int>(i), s) - p).norm();
    if (dist < best_dist) {
      best_dist = dist;
      best_s = s;
    }
  }
  // Newton on point = c(s) + d y(s) + h z(s).
  auto clamp_s = [&](double s) { return closed_ ? s : std::clamp(s, 0.0, length_); };
  TrackCoordinates out;
  out.s = clamp_s(best_s);
  {
    const Eigen::Isometry3d pose = WorldFromTrack(out.s);
    const Eigen::Vector3d r = point_in_world - pose.translation();
    out.d = r.dot(pose.linear().col(1));
    out.h = r.dot(pose.linear().col(2));
  }
  for (int iteration = 0; iteration < 20; ++iteration) {
    const Eigen::Vector3d q = WorldPoint(out.s, out.d, out.h);
    const Eigen::Vector3d r = point_in_world - q;
    if (r.norm() < 1e-10) break;
    const double eps = 1e-4;
    const double s_lo = clamp_s(out.s - eps), s_hi = clamp_s(out.s + eps);
    Eigen::Matrix3d jacobian;
    jacobian.col(0) =
        (WorldPoint(s_hi, out.d, out.h) - WorldPoint(s_lo, out.d, out.h)) / (s_hi - s_lo);
    const Eigen::Matrix3d axes = WorldFromTrack(out.s, out.d).linear();
    jacobian.col(1) = axes.col(1);
    jacobian.col(2) = axes.col(2);
    const Eigen::Vector3d step = jacobian.partialPivLu().solve(r);
    if (!step.allFinite()) break;
    out.s = clamp_s(out.s + step.x());
    out.d += step.y();
    out.h += step.z();
  }
  if (closed_) out.s = WrapS(out.s);
  return out;
}

Eigen::Vector3d Track::ClosureGap() const {
  const Eigen::Vector2d xy = start_xy_.back() - start_xy_.front();
  return {xy.x(), xy.y(), grade_.Integral(length_)};
}

double Track::ClosureHeadingGap() const {
  return WrapAngle(start_heading_.back() - start_heading_.front());
}

// ---------------------------------------------------------------------------------------------
// Cross-section.

double Barrier::Depth() const {
  switch (type) {
    case BarrierType::kNone:
      return 0.0;
    case BarrierType::kWall:
    case BarrierType::kTecpro:
      return thickness;
    case BarrierType::kArmco:
    case BarrierType::kFence:
      return kBarrierVergeWidth;
  }
  return 0.0;
}

double SideLayout::RunoffWidth() const {
  double w = 0.0;
  for (const RunoffBand& band : runoff) w += band.width;
  return w;
}

double SideLayout::BarrierOffset() const { return kerb.width + RunoffWidth(); }
double SideLayout::Extent() const { return BarrierOffset() + barrier.Depth(); }

Eigen::Vector3d Sun::DirectionToSun() const {
  return {std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth),
          std::sin(elevation)};
}

// ---------------------------------------------------------------------------------------------
// Colours.

Eigen::Vector3f ParseColor(const std::string& value) {
  static const std::map<std::string, std::string> kNamed = {
      {"white", "#f0f0f0"},     {"black", "#101010"},     {"red", "#c8161e"},
      {"blue", "#1f4fb4"},      {"yellow", "#f2c40c"},    {"green", "#2f8f3a"},
      {"orange", "#f07820"},    {"grey", "#808080"},      {"light_grey", "#b8b8b8"},
      {"dark_grey", "#484848"}, {"asphalt", "#505052"},   {"concrete", "#b9b5ab"},
      {"grass", "#4f7a2c"},     {"dry_grass", "#a09a62"}, {"sand", "#d4bc8e"},
      {"gravel", "#c4b18a"},    {"steel", "#a7adb2"},     {"teal", "#2b7a86"}};
  std::string hex = value;
  if (const auto it = kNamed.find(value); it != kNamed.end()) hex = it->second;
  if (hex.size() != 7 || hex[0] != '#' ||
      !std::all_of(hex.begin() + 1, hex.end(), [](char c) { return std::isxdigit(c); })) {
    std::string names;
    for (const auto& [name, unused] : kNamed) names += (names.empty() ? "" : ", ") + name;
    throw std::invalid_argument("unknown colour '" + value + "': use a name (" + names +
                                ") or a quoted \"#rrggbb\"");
  }
  Eigen::Vector3f linear;
  for (int c = 0; c < 3; ++c) {
    const double srgb = std::stoi(hex.substr(1 + 2 * c, 2), nullptr, 16) / 255.0;
    linear[c] =
        static_cast<float>(srgb <= 0.04045 ? srgb / 12.92 : std::pow((srgb + 0.055) / 1.055, 2.4));
  }
  return linear;
}

// ---------------------------------------------------------------------------------------------
// Parsing.

namespace {

// A colour key: absent gives `default_value`; an empty value (most often an unquoted hex,
// which YAML reads as a comment) is an error.
Eigen::Vector3f ReadColor(const YamlMap& map, const std::string& key,
                          const std::string& default_value) {
  const std::vector<std::string> keys = map.Keys();
  const bool present = std::find(keys.begin(), keys.end(), key) != keys.end();
  const std::string value = map.Get<std::string>(key, default_value);
  if (present && !map.Has(key)) {
    map.Fail(key, "empty colour (a '#' starts a YAML comment: quote hex colours, \"#rrggbb\")");
  }
  try {
    return ParseColor(value);
  } catch (const std::invalid_argument& e) {
    map.Fail(key, e.what());
  }
}

std::vector<Eigen::Vector3f> ReadColorList(const YamlMap& map, const std::string& key,
                                           const std::vector<std::string>& default_value) {
  const std::vector<std::string> values = map.Get<std::vector<std::string>>(key, default_value);
  std::vector<Eigen::Vector3f> out;
  for (const std::string& value : values) {
    try {
      out.push_back(ParseColor(value));
    } catch (const std::invalid_argument& e) {
      map.Fail(key, e.what());
    }
  }
  return out;
}

double ReadPositive(const YamlMap& map, const std::string& key, double default_value) {
  const double v = map.Get<double>(key, default_value);
  map.Check(v > 0.0, key, "must be positive, got " + Num(v));
  return v;
}

// A spacing or a length that sets how many pieces a scene is made of: at least `min` (the
// bound keeps a scene's triangles, and its memory, to what a track needs).
double ReadAtLeast(const YamlMap& map, const std::string& key, double default_value, double min,
                   const std::string& why) {
  const double v = map.Get<double>(key, default_value);
  map.Check(v >= min, key, "must be at least " + Num(min) + " m (" + why + "), got " + Num(v));
  return v;
}

double ReadNonNegative(const YamlMap& map, const std::string& key, double default_value) {
  const double v = map.Get<double>(key, default_value);
  map.Check(v >= 0.0, key, "must not be negative, got " + Num(v));
  return v;
}

// The blocks one roadside mapping gives; absent ones are left to less specific levels.
struct SideBlocks {
  std::optional<Kerb> kerb;
  std::optional<std::vector<RunoffBand>> runoff;
  std::optional<Barrier> barrier;
  std::optional<YamlMap> barrier_map;  // where the barrier was given, for later checks
};

Kerb ParseKerb(const YamlMap& map) {
  Kerb kerb;
  kerb.width = ReadNonNegative(map, "width", 1.0);
  kerb.height = ReadNonNegative(map, "height", 0.05);
  map.Check(kerb.height <= 0.3, "height", "kerb height must be at most 0.3 m");
  kerb.stripe_length = ReadAtLeast(map, "stripe_length", 1.0, 0.1, "kerb stripes are 1-5 m long");
  const std::vector<Eigen::Vector3f> colors = ReadColorList(map, "colors", {"red", "white"});
  map.Check(colors.size() == 2, "colors", "expected two colours, [a, b]");
  kerb.color_a = colors[0];
  kerb.color_b = colors[1];
  return kerb;
}

std::vector<RunoffBand> ParseRunoff(const YamlMap& parent) {
  std::vector<RunoffBand> bands;
  for (const YamlMap& map : parent.MapList("runoff")) {
    RunoffBand band;
    const std::string surface = map.Require<std::string>("surface");
    std::string default_color;
    if (surface == "grass") {
      band.surface = RunoffSurface::kGrass;
      default_color = "grass";
    } else if (surface == "asphalt") {
      band.surface = RunoffSurface::kAsphalt;
      default_color = "asphalt";
    } else if (surface == "painted_asphalt") {
      band.surface = RunoffSurface::kPaintedAsphalt;
      default_color = "teal";
    } else if (surface == "gravel") {
      band.surface = RunoffSurface::kGravel;
      default_color = "gravel";
    } else {
      map.Fail("surface", "unknown surface '" + surface +
                              "': expected grass, asphalt, painted_asphalt or gravel");
    }
    band.width = map.Require<double>("width");
    map.Check(band.width > 0.0, "width", "must be positive, got " + Num(band.width));
    band.color = ReadColor(map, "color", default_color);
    bands.push_back(band);
  }
  return bands;
}

Barrier ParseBarrier(const YamlMap& map) {
  Barrier b;
  const std::string type = map.Require<std::string>("type");
  if (type == "none") {
    b.type = BarrierType::kNone;
  } else if (type == "wall" || type == "tecpro") {
    b.type = type == "wall" ? BarrierType::kWall : BarrierType::kTecpro;
    b.height = ReadPositive(map, "height", 1.0);
    b.thickness = ReadPositive(map, "thickness", 0.4);
    b.fence_height = ReadNonNegative(map, "fence_height", 0.0);
    b.color = ReadColor(map, "color", "concrete");
    b.post_spacing = 3.0;
    if (b.type == BarrierType::kTecpro) {
      b.rows = map.Get<int>("rows", 1);
      map.Check(b.rows >= 1 && b.rows <= 4, "rows", "must be 1 to 4");
      b.block_colors = ReadColorList(map, "colors", {"red", "blue"});
      map.Check(!b.block_colors.empty(), "colors", "needs at least one colour");
      map.Check(b.height >= kTecproBlockHeight, "height",
                "the wall behind TecPro blocks must be at least as high as a block (1.0 m)");
    }
  } else if (type == "armco") {
    b.type = BarrierType::kArmco;
    b.rails = map.Get<int>("rails", 2);
    map.Check(b.rails >= 1 && b.rails <= 3, "rails", "must be 1 to 3");
    b.height = ReadPositive(map, "height", 0.35 + 0.35 * b.rails);
    map.Check(b.height >= 0.35 * b.rails + 0.1, "height",
              "too low for " + std::to_string(b.rails) + " rails (0.35 m each, 0.1 m clear)");
    b.post_spacing = ReadAtLeast(map, "post_spacing", 2.0, 0.5, "barrier posts stand 2-4 m apart");
    b.color = ReadColor(map, "color", "steel");
  } else if (type == "fence") {
    b.type = BarrierType::kFence;
    b.height = ReadPositive(map, "height", 3.0);
    b.post_spacing = ReadAtLeast(map, "post_spacing", 3.0, 0.5, "fence posts stand 2-4 m apart");
    b.color = ReadColor(map, "color", "dark_grey");
  } else {
    map.Fail("type",
             "unknown barrier type '" + type + "': expected none, wall, tecpro, armco or fence");
  }
  return b;
}

SideBlocks ParseSideBlocks(const std::optional<YamlMap>& map) {
  SideBlocks blocks;
  if (!map) return blocks;
  // A block given without a value (`kerb:`, `barrier:`, `runoff: []`) means none.
  const std::vector<std::string> keys = map->Keys();
  auto given = [&](const char* key) {
    return std::find(keys.begin(), keys.end(), key) != keys.end();
  };
  if (given("kerb")) {
    const std::optional<YamlMap> kerb = map->OptionalMap("kerb");
    blocks.kerb = kerb ? ParseKerb(*kerb) : Kerb{};
  }
  if (given("runoff")) blocks.runoff = ParseRunoff(*map);
  if (given("barrier")) {
    const std::optional<YamlMap> barrier = map->OptionalMap("barrier");
    blocks.barrier = barrier ? ParseBarrier(*barrier) : Barrier{};
    blocks.barrier_map = barrier;
  }
  return blocks;
}

// The most specific level that gives a block wins (levels from least to most specific).
SideLayout Resolve(const std::vector<const SideBlocks*>& levels,
                   std::optional<YamlMap>* barrier_map) {
  SideLayout layout;
  for (const SideBlocks* level : levels) {
    if (level->kerb) layout.kerb = *level->kerb;
    if (level->runoff) layout.runoff = *level->runoff;
    if (level->barrier) {
      layout.barrier = *level->barrier;
      *barrier_map = level->barrier_map;
    }
  }
  return layout;
}

int ReadSide(const YamlMap& map, const std::string& key) {
  const std::string side = map.Require<std::string>(key);
  if (side == "left") return 1;
  if (side == "right") return -1;
  map.Fail(key, "expected left or right, got '" + side + "'");
}

// A position along the track, in [0, length].
double ReadTrackS(const YamlMap& map, const std::string& key, std::optional<double> default_value,
                  const Track& track) {
  const double s = default_value ? map.Get<double>(key, *default_value) : map.Require<double>(key);
  map.Check(s >= 0.0 && s <= track.length(), key,
            "must lie on the track, in [0, " + Num(track.length()) + "] m, got " + Num(s));
  return s;
}

void ParseProps(const YamlMap& root, const Track& track, Props& props) {
  const std::vector<YamlMap> maps = root.MapList("props");
  // A prop entry is a row of objects along the track; thousands of entries are a generated
  // file gone wrong, and each costs its triangles.
  constexpr std::size_t kMaxPropEntries = 1000;
  root.Check(maps.size() <= kMaxPropEntries, "props",
             "at most " + std::to_string(kMaxPropEntries) + " entries, got " +
                 std::to_string(maps.size()));
  for (const YamlMap& map : maps) {
    const std::string type = map.Require<std::string>("type");
    if (type == "grandstand") {
      Grandstand g;
      g.s = ReadTrackS(map, "s", std::nullopt, track);
      g.side = ReadSide(map, "side");
      g.distance = ReadNonNegative(map, "distance", g.distance);
      g.length = ReadPositive(map, "length", g.length);
      g.rows = map.Get<int>("rows", g.rows);
      map.Check(g.rows >= 1 && g.rows <= 60, "rows", "must be 1 to 60");
      g.row_depth = ReadPositive(map, "row_depth", g.row_depth);
      g.row_rise = ReadPositive(map, "row_rise", g.row_rise);
      g.roof = map.Get<bool>("roof", g.roof);
      g.color = ReadColor(map, "color", "blue");
      props.grandstands.push_back(g);
    } else if (type == "gantry") {
      Gantry g;
      g.s = ReadTrackS(map, "s", std::nullopt, track);
      g.height = ReadPositive(map, "height", g.height);
      g.post_distance = ReadNonNegative(map, "post_distance", g.post_distance);
      g.color = ReadColor(map, "color", "light_grey");
      props.gantries.push_back(g);
    } else if (type == "light_poles") {
      LightPoles p;
      const std::string side = map.Require<std::string>("side");
      if (side == "left" || side == "both") p.left = true;
      if (side == "right" || side == "both") p.right = true;
      map.Check(p.left || p.right, "side", "expected left, right or both, got '" + side + "'");
      p.from_s = ReadTrackS(map, "from_s", 0.0, track);
      p.to_s = ReadTrackS(map, "to_s", track.length(), track);
      map.Check(p.from_s <= p.to_s, "to_s", "must not be below from_s");
      p.spacing =
          ReadAtLeast(map, "spacing", p.spacing, 5.0, "floodlight poles stand 20-60 m apart");
      p.distance = ReadNonNegative(map, "distance", p.distance);
      p.height = ReadPositive(map, "height", p.height);
      props.light_poles.push_back(p);
    } else {
      map.Fail("type", "unknown prop type '" + type +
                           "': expected grandstand, gantry or "
                           "light_poles");
    }
  }
}

// Ground, sky and sun; absent mappings keep their defaults.
void ParseEnvironment(const YamlMap& root, Scene& scene) {
  const std::optional<YamlMap> ground = root.OptionalMap("ground");
  const std::optional<YamlMap> sky = root.OptionalMap("sky");
  const std::optional<YamlMap> sun = root.OptionalMap("sun");
  auto color = [](const std::optional<YamlMap>& map, const std::string& key,
                  const std::string& default_value) {
    return map ? ReadColor(*map, key, default_value) : ParseColor(default_value);
  };
  auto number = [](const std::optional<YamlMap>& map, const std::string& key,
                   double default_value) {
    return map ? map->Get<double>(key, default_value) : default_value;
  };
  auto check = [](const std::optional<YamlMap>& map, bool condition, const std::string& key,
                  const std::string& message) {
    if (map) map->Check(condition, key, message);
  };

  scene.ground.color = color(ground, "color", "dry_grass");
  scene.ground.margin = number(ground, "margin", 600.0);
  check(ground, scene.ground.margin > 0.0, "margin", "must be positive");
  scene.ground.clearance = number(ground, "clearance", 0.05);
  check(ground, scene.ground.clearance > 0.0, "clearance", "must be positive");

  scene.sky.zenith_color = color(sky, "zenith_color", "#3d6fb6");
  scene.sky.horizon_color = color(sky, "horizon_color", "#bcd3e6");
  scene.sky.intensity = static_cast<float>(number(sky, "intensity", 1.0));
  check(sky, scene.sky.intensity >= 0.0f, "intensity", "must not be negative");
  scene.sky.haze_density = static_cast<float>(number(sky, "haze_density", 0.0004));
  check(sky, scene.sky.haze_density >= 0.0f, "haze_density", "must not be negative");
  scene.sky.haze_color =
      (sky && sky->Has("haze_color")) ? color(sky, "haze_color", "white") : scene.sky.horizon_color;
  if (sky) {
    const std::string shading = sky->Get<std::string>("shading", "flat");
    sky->Check(shading == "flat" || shading == "pbr", "shading",
               "expected flat or pbr, got '" + shading + "'");
    scene.sky.pbr = shading == "pbr";
    const std::string model = sky->Get<std::string>("model", "gradient");
    sky->Check(model == "gradient" || model == "preetham", "model",
               "expected gradient or preetham, got '" + model + "'");
    scene.sky.preetham = model == "preetham";
    scene.sky.turbidity = static_cast<float>(number(sky, "turbidity", 3.0));
    sky->Check(scene.sky.turbidity >= 2.0f && scene.sky.turbidity <= 10.0f, "turbidity",
               "must be within [2, 10]");
  }

  if (const std::optional<YamlMap> surfaces = root.OptionalMap("surfaces")) {
    scene.surfaces.textures = surfaces->Get<bool>("textures", false);
    const int seed = surfaces->Get<int>("seed", 0);
    surfaces->Check(seed >= 0, "seed", "must not be negative");
    scene.surfaces.seed = static_cast<std::uint64_t>(seed);
    scene.surfaces.strength = surfaces->Get<double>("strength", 1.0);
    surfaces->Check(scene.surfaces.strength >= 0.0 && scene.surfaces.strength <= 2.0, "strength",
                    "must be within [0, 2]");
    scene.surfaces.wear = surfaces->Get<double>("wear", 0.3);
    surfaces->Check(scene.surfaces.wear >= 0.0 && scene.surfaces.wear <= 1.0, "wear",
                    "must be within [0, 1]");
    scene.surfaces.stain = surfaces->Get<double>("stain", 0.5);
    surfaces->Check(scene.surfaces.stain >= 0.0 && scene.surfaces.stain <= 1.0, "stain",
                    "must be within [0, 1]");
  }

  if (const std::optional<YamlMap> night = root.OptionalMap("night")) {
    Night& n = scene.night;
    n.on = true;
    n.floodlights = night->Get<bool>("floodlights", true);
    n.lamps = night->Get<int>("lamps", n.lamps);
    night->Check(n.lamps >= 1 && n.lamps <= 4, "lamps", "must be within [1, 4]");
    n.intensity = static_cast<float>(night->Get<double>("intensity", n.intensity));
    night->Check(n.intensity >= 0.0f, "intensity", "must not be negative");
    n.color = ReadColor(*night, "color", "#fff1dc");
    n.beam = night->Get<double>("beam_deg", 60.0) * kDeg;
    night->Check(n.beam >= 10.0 * kDeg - 1e-12 && n.beam <= 85.0 * kDeg + 1e-12, "beam_deg",
                 "must be within [10, 85]");
    n.aim = night->Get<double>("aim_deg", 40.0) * kDeg;
    night->Check(n.aim >= 0.0 && n.aim <= 90.0 * kDeg + 1e-12, "aim_deg", "must be within [0, 90]");
    n.zenith_color = ReadColor(*night, "zenith_color", "#05070d");
    n.horizon_color = ReadColor(*night, "horizon_color", "#1c1a1f");
    n.rain_lights = night->Get<bool>("rain_lights", true);
  }

  scene.sun.elevation = number(sun, "elevation_deg", 45.0) * kDeg;
  check(sun, std::abs(scene.sun.elevation) <= 0.5 * kPi, "elevation_deg",
        "must be within [-90, 90]");
  scene.sun.azimuth = number(sun, "azimuth_deg", 135.0) * kDeg;
  scene.sun.color = color(sun, "color", "#fff3e0");
  scene.sun.intensity = static_cast<float>(number(sun, "intensity", 3.0));
  check(sun, scene.sun.intensity >= 0.0f, "intensity", "must not be negative");
  scene.sun.angular_diameter = number(sun, "angular_diameter_deg", 0.53) * kDeg;
  check(sun, scene.sun.angular_diameter >= 0.0 && scene.sun.angular_diameter <= 5.0 * kDeg,
        "angular_diameter_deg", "must be within [0, 5]");
}

Scene ParseScene(YamlFile& file) {
  YamlMap root = file.Root();
  Scene scene;
  scene.path = file.path();
  scene.name = root.Get<std::string>("name", std::filesystem::path(file.path()).stem().string());
  const bool closed = root.Get<bool>("closed", false);

  TrackStart start;
  if (const std::optional<YamlMap> map = root.OptionalMap("start")) {
    start.position = Eigen::Vector3d(map->Get<double>("x", 0.0), map->Get<double>("y", 0.0),
                                     map->Get<double>("z", 0.0));
    start.heading = map->GetAngleDeg("heading_deg", 0.0);
  }

  const YamlMap track_map = root.Map("track");
  const double width = track_map.Require<double>("width");
  track_map.Check(width > 0.0, "width", "must be positive, got " + Num(width));
  const double half_width = 0.5 * width;
  scene.edge_line_width = ReadNonNegative(track_map, "edge_line_width", 0.2);
  track_map.Check(scene.edge_line_width < 0.25 * width, "edge_line_width",
                  "must be below a quarter of the track width");
  const double transition_m = ReadNonNegative(track_map, "transition_m", 20.0);
  scene.asphalt_color = ReadColor(track_map, "color", "asphalt");
  scene.edge_line_color = ReadColor(track_map, "edge_line_color", "white");

  const SideBlocks both = ParseSideBlocks(root.OptionalMap("roadside"));
  const SideBlocks left = ParseSideBlocks(root.OptionalMap("left"));
  const SideBlocks right = ParseSideBlocks(root.OptionalMap("right"));

  const std::vector<YamlMap> segment_maps = root.MapList("segments");
  root.Check(!segment_maps.empty(), "segments", "a track needs at least one segment");
  std::vector<TrackSegment> segments;
  for (std::size_t index = 0; index < segment_maps.size(); ++index) {
    const YamlMap& map = segment_maps[index];
    TrackSegment seg;
    const std::string type = map.Require<std::string>("type");
    if (type == "straight") {
      seg.type = SegmentType::kStraight;
      seg.length = map.Require<double>("length");
      map.Check(seg.length > 0.0, "length", "must be positive, got " + Num(seg.length));
    } else if (type == "arc") {
      seg.type = SegmentType::kArc;
      seg.radius = map.Require<double>("radius");
      map.Check(seg.radius > half_width, "radius",
                "arc radius " + Num(seg.radius) + " m must exceed half the track width (" +
                    Num(half_width) + " m)");
      seg.angle = map.Require<double>("angle_deg") * kDeg;
      map.Check(seg.angle != 0.0 && std::abs(seg.angle) <= 2.0 * kPi, "angle_deg",
                "must be non-zero and at most 360 in magnitude");
    } else {
      map.Fail("type", "unknown segment type '" + type + "': expected straight or arc");
    }
    seg.bank = map.GetAngleDeg("bank_deg", 0.0);
    map.Check(std::abs(seg.bank) < 0.25 * kPi, "bank_deg", "must be below 45 in magnitude");
    seg.grade = map.Get<double>("grade_pct", 0.0) / 100.0;
    map.Check(std::abs(seg.grade) <= 0.25, "grade_pct", "must be at most 25 in magnitude");

    const SideBlocks seg_both = ParseSideBlocks(map.OptionalMap("roadside"));
    const SideBlocks seg_left = ParseSideBlocks(map.OptionalMap("left"));
    const SideBlocks seg_right = ParseSideBlocks(map.OptionalMap("right"));
    Roadside roadside;
    std::optional<YamlMap> left_barrier, right_barrier;
    roadside.left = Resolve({&both, &left, &seg_both, &seg_left}, &left_barrier);
    roadside.right = Resolve({&both, &right, &seg_both, &seg_right}, &right_barrier);
    for (const auto& [layout, barrier_map] :
         {std::pair{&roadside.left, &left_barrier}, std::pair{&roadside.right, &right_barrier}}) {
      if (layout->barrier.type == BarrierType::kTecpro) {
        const double depth = layout->barrier.rows * (kTecproBlockDepth + 0.02) + 0.02;
        (*barrier_map)
            ->Check(layout->RunoffWidth() >= depth, "rows",
                    "segment " + std::to_string(index) + ": " +
                        std::to_string(layout->barrier.rows) + " rows of TecPro blocks need " +
                        Num(depth) + " m of run-off in front of the wall, the run-off is " +
                        Num(layout->RunoffWidth()) + " m");
      }
    }
    if (seg.type == SegmentType::kArc) {
      const SideLayout& inside = seg.angle > 0.0 ? roadside.left : roadside.right;
      const double extent = half_width + inside.Extent();
      map.Check(extent < seg.radius, "radius",
                "arc radius " + Num(seg.radius) + " m: the roadside on the inside (" +
                    std::string(seg.angle > 0.0 ? "left" : "right") + ") reaches " + Num(extent) +
                    " m from the centreline and would fold over itself");
    }
    segments.push_back(seg);
    scene.roadside.push_back(roadside);
  }

  try {
    scene.track = Track(start, std::move(segments), width, closed, transition_m);
  } catch (const std::invalid_argument& e) {
    root.Fail(closed ? "closed" : "segments", e.what());
  }

  ParseEnvironment(root, scene);
  ParseProps(root, scene.track, scene.props);
  file.Finish();
  return scene;
}

}  // namespace

Scene LoadScene(const std::string& path) {
  YamlFile file = YamlFile::Load(path);
  return ParseScene(file);
}

Scene LoadSceneFromString(const std::string& text, const std::string& name) {
  YamlFile file = YamlFile::FromString(text, name);
  return ParseScene(file);
}

}  // namespace sparksim
