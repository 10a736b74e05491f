// Track scenes: centreline maths with closed-form answers, the YAML scene format and its
// errors, and the triangle geometry of the shipped scenes.
#include "sparksim/scene/track.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <numbers>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "sparksim/core/error.h"
#include "sparksim/scene/track_geometry.h"
#include "test_input_error.h"

namespace sparksim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

const char* const kSceneNames[] = {"yas_marina_straight", "banked_oval", "esses"};

std::string ScenePath(const std::string& name) {
  return std::string(SPARKSIM_SOURCE_DIR) + "/scenes/" + name + ".yaml";
}

// Loads a shipped scene once and builds its geometry once.
const Scene& ShippedScene(const std::string& name) {
  static std::map<std::string, Scene> scenes;
  if (!scenes.count(name)) scenes[name] = LoadScene(ScenePath(name));
  return scenes.at(name);
}
const StaticGeometry& ShippedGeometry(const std::string& name) {
  static std::map<std::string, StaticGeometry> geometry;
  if (!geometry.count(name)) geometry[name] = BuildTrackGeometry(ShippedScene(name));
  return geometry.at(name);
}

TrackSegment Straight(double length, double bank_deg = 0.0, double grade = 0.0) {
  TrackSegment seg;
  seg.type = SegmentType::kStraight;
  seg.length = length;
  seg.bank = bank_deg * kDeg;
  seg.grade = grade;
  return seg;
}

TrackSegment Arc(double radius, double angle_deg, double bank_deg = 0.0) {
  TrackSegment seg;
  seg.type = SegmentType::kArc;
  seg.radius = radius;
  seg.angle = angle_deg * kDeg;
  seg.bank = bank_deg * kDeg;
  return seg;
}

// ---------------------------------------------------------------------------------------------
// Brute-force ray casting over a triangle list, with a coarse grid over x-y.

struct Hit {
  double t = 0.0;
  int triangle = -1;
};

class RayCaster {
 public:
  explicit RayCaster(const StaticGeometry& geometry) : g_(geometry) {
    for (std::size_t i = 0; i < g_.mesh.triangles.size(); ++i) {
      Eigen::AlignedBox2d box;
      for (int k = 0; k < 3; ++k) box.extend(Vertex(i, k).head<2>());
      if (box.sizes().maxCoeff() > 200.0) {
        large_.push_back(static_cast<int>(i));  // the ground plane
        continue;
      }
      for (long x = Cell(box.min().x()); x <= Cell(box.max().x()); ++x) {
        for (long y = Cell(box.min().y()); y <= Cell(box.max().y()); ++y) {
          grid_[{x, y}].push_back(static_cast<int>(i));
        }
      }
    }
  }

  Eigen::Vector3d Vertex(std::size_t triangle, int k) const {
    return g_.mesh.vertices[g_.mesh.triangles[triangle][k]].cast<double>();
  }
  Eigen::Vector3d Normal(int triangle) const {
    return (Vertex(triangle, 1) - Vertex(triangle, 0))
        .cross(Vertex(triangle, 2) - Vertex(triangle, 0))
        .normalized();
  }
  const std::string& MaterialName(int triangle) const {
    return g_.materials[g_.triangle_material[triangle]].name;
  }

  // Nearest hit of the ray origin + t dir, 0 < t < t_max (both faces count).
  std::optional<Hit> Cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                          double t_max) const {
    std::set<int> candidates(large_.begin(), large_.end());
    const Eigen::Vector3d end = origin + t_max * dir;
    Eigen::AlignedBox2d box(origin.head<2>());
    box.extend(end.head<2>());
    for (long x = Cell(box.min().x()); x <= Cell(box.max().x()); ++x) {
      for (long y = Cell(box.min().y()); y <= Cell(box.max().y()); ++y) {
        const auto it = grid_.find({x, y});
        if (it != grid_.end()) candidates.insert(it->second.begin(), it->second.end());
      }
    }
    std::optional<Hit> best;
    for (int i : candidates) {
      // Moller-Trumbore.
      const Eigen::Vector3d a = Vertex(i, 0), b = Vertex(i, 1), c = Vertex(i, 2);
      const Eigen::Vector3d e1 = b - a, e2 = c - a;
      const Eigen::Vector3d p = dir.cross(e2);
      const double det = e1.dot(p);
      if (std::abs(det) < 1e-14) continue;
      const Eigen::Vector3d s = origin - a;
      const double u = s.dot(p) / det;
      if (u < 0.0 || u > 1.0) continue;
      const Eigen::Vector3d q = s.cross(e1);
      const double v = dir.dot(q) / det;
      if (v < 0.0 || u + v > 1.0) continue;
      const double t = e2.dot(q) / det;
      if (t <= 1e-9 || t >= t_max) continue;
      if (!best || t < best->t) best = Hit{t, i};
    }
    return best;
  }

 private:
  static long Cell(double x) { return static_cast<long>(std::floor(x / 10.0)); }
  const StaticGeometry& g_;
  std::map<std::pair<long, long>, std::vector<int>> grid_;
  std::vector<int> large_;
};

bool StartsWith(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

// ---------------------------------------------------------------------------------------------
// Centreline maths.

TEST(TrackTest, StraightMatchesClosedForm) {
  TrackStart start;
  start.position = Eigen::Vector3d(10.0, 5.0, 1.0);
  start.heading = 30.0 * kDeg;
  const Track track(start, {Straight(100.0)}, 14.0, false, 20.0);
  EXPECT_DOUBLE_EQ(track.length(), 100.0);
  EXPECT_DOUBLE_EQ(track.half_width(), 7.0);
  const Eigen::Vector3d along(std::cos(start.heading), std::sin(start.heading), 0.0);
  const Eigen::Vector3d left(-std::sin(start.heading), std::cos(start.heading), 0.0);
  for (double s : {0.0, 12.5, 100.0}) {
    for (double d : {-7.0, 0.0, 3.0}) {
      const Eigen::Isometry3d pose = track.WorldFromTrack(s, d);
      const Eigen::Vector3d expected = start.position + s * along + d * left;
      EXPECT_LT((pose.translation() - expected).norm(), 1e-12) << s << " " << d;
      EXPECT_LT((pose.linear().col(0) - along).norm(), 1e-12);
      EXPECT_LT((pose.linear().col(1) - left).norm(), 1e-12);
      EXPECT_LT((pose.linear().col(2) - Eigen::Vector3d::UnitZ()).norm(), 1e-12);
    }
  }
}

TEST(TrackTest, ArcPointsLieOnConcentricCircles) {
  for (double angle_deg : {90.0, -120.0}) {  // left and right turns
    const double radius = 50.0;
    const Track track(TrackStart{}, {Straight(20.0), Arc(radius, angle_deg)}, 12.0, false, 20.0);
    const double sign = angle_deg > 0 ? 1.0 : -1.0;
    // The arc starts at (20, 0) heading +x; its centre is `radius` to the turn's side.
    const Eigen::Vector2d centre(20.0, sign * radius);
    EXPECT_NEAR(track.length(), 20.0 + radius * std::abs(angle_deg) * kDeg, 1e-12);
    for (double t : {0.0, 0.3, 0.7, 1.0}) {
      const double s = 20.0 + t * radius * std::abs(angle_deg) * kDeg;
      EXPECT_NEAR(track.Heading(s), sign * t * std::abs(angle_deg) * kDeg, 1e-12);
      for (double d : {-6.0, 0.0, 4.0}) {
        const Eigen::Vector3d p = track.WorldFromTrack(s, d).translation();
        // d is positive to the left: a left turn's centre is on the left.
        EXPECT_NEAR((p.head<2>() - centre).norm(), radius - sign * d, 1e-9) << s << " " << d;
        EXPECT_NEAR(p.z(), 0.0, 1e-12);
      }
      // The tangent is perpendicular to the radius.
      const Eigen::Isometry3d pose = track.WorldFromTrack(s);
      const Eigen::Vector2d radial = pose.translation().head<2>() - centre;
      EXPECT_NEAR(radial.dot(pose.linear().col(0).head<2>()), 0.0, 1e-9);
      EXPECT_NEAR(track.Curvature(s), t == 0.0 || s > 20.0 ? sign / radius : 0.0, 1e-15);
    }
  }
}

TEST(TrackTest, PoseIsContinuousAtJoins) {
  const Scene& scene = ShippedScene("esses");
  const Track& track = scene.track;
  ASSERT_GT(track.segments().size(), 5u);
  for (std::size_t i = 1; i < track.segments().size(); ++i) {
    const double s = track.StartS(static_cast<int>(i));
    const Eigen::Isometry3d before = track.WorldFromTrack(s - 1e-7, 3.0);
    const Eigen::Isometry3d after = track.WorldFromTrack(s + 1e-7, 3.0);
    EXPECT_LT((before.translation() - after.translation()).norm(), 1e-5) << "join " << i;
    EXPECT_LT((before.linear() - after.linear()).norm(), 1e-5) << "join " << i;
  }
}

TEST(TrackTest, PositiveBankLowersTheLeftEdgeAndTiltsTheNormalThatWay) {
  const double bank = 10.0;
  const double radius = 100.0;
  const Track track(TrackStart{}, {Straight(100.0), Arc(radius, 180.0, bank), Straight(100.0)},
                    14.0, false, 20.0);
  const double s = 100.0 + 0.5 * kPi * radius;  // middle of the left-hand turn
  const Eigen::Isometry3d pose = track.WorldFromTrack(s);
  const Eigen::Vector3d normal = pose.linear().col(2);
  EXPECT_NEAR(std::acos(normal.z()), bank * kDeg, 1e-12);
  // The turn's centre is to the left (d > 0): the normal tilts towards it ...
  const Eigen::Vector3d centre(100.0, radius, 0.0);
  const Eigen::Vector3d to_centre = (centre - pose.translation()).normalized();
  EXPECT_NEAR(normal.dot(to_centre), std::sin(bank * kDeg), 1e-12);
  // ... the left edge is lower and the right (outside) edge higher, by exactly d sin(bank).
  EXPECT_NEAR(track.WorldPoint(s, 7.0).z(), -7.0 * std::sin(bank * kDeg), 1e-12);
  EXPECT_NEAR(track.WorldPoint(s, -7.0).z(), 7.0 * std::sin(bank * kDeg), 1e-12);
  EXPECT_NEAR(track.Bank(s), bank * kDeg, 1e-15);
  // A right-hand turn is banked properly with a negative bank.
  const Track right(TrackStart{}, {Arc(radius, -90.0, -bank)}, 14.0, false, 20.0);
  EXPECT_GT(right.WorldPoint(40.0, 7.0).z(), 1.0);    // outside (left) raised
  EXPECT_LT(right.WorldPoint(40.0, -7.0).z(), -1.0);  // inside (right) lowered
}

TEST(TrackTest, BankBlendsLinearlyAcrossTheJoin) {
  const Track track(TrackStart{}, {Straight(100.0), Arc(200.0, 90.0, 8.0)}, 14.0, false, 40.0);
  EXPECT_NEAR(track.Bank(79.999), 0.0, 1e-12);
  EXPECT_NEAR(track.Bank(90.0), 2.0 * kDeg, 1e-12);
  EXPECT_NEAR(track.Bank(100.0), 4.0 * kDeg, 1e-12);
  EXPECT_NEAR(track.Bank(120.0), 8.0 * kDeg, 1e-12);
  EXPECT_NEAR(track.Bank(track.length()), 8.0 * kDeg, 1e-12);
}

TEST(TrackTest, HeightIsTheIntegralOfTheGrade) {
  // 0 %, then 5 % over 200 m, then 0 %, blended over 20 m at each join.
  const Track track(TrackStart{}, {Straight(100.0), Straight(200.0, 0.0, 0.05), Straight(100.0)},
                    14.0, false, 20.0);
  EXPECT_NEAR(track.Centreline(90.0).z(), 0.0, 1e-12);
  // Inside the first transition the grade ramps linearly from 0 to 5 % over [90, 110].
  EXPECT_NEAR(track.Centreline(100.0).z(), 0.5 * 10.0 * 0.025, 1e-12);
  EXPECT_NEAR(track.Centreline(110.0).z(), 0.5 * 20.0 * 0.05, 1e-12);
  EXPECT_NEAR(track.Centreline(200.0).z(), 0.5 + 90.0 * 0.05, 1e-12);
  EXPECT_NEAR(track.Centreline(310.0).z(), 0.05 * 200.0, 1e-12);
  EXPECT_NEAR(track.Centreline(400.0).z(), 10.0, 1e-12);
  EXPECT_NEAR(track.Grade(200.0), 0.05, 1e-15);
  // The frame pitches up by atan(grade).
  const Eigen::Vector3d tangent = track.WorldFromTrack(200.0).linear().col(0);
  EXPECT_NEAR(std::asin(tangent.z()), std::atan(0.05), 1e-12);
}

TEST(TrackTest, OpenTrackRejectsSOutsideItsLength) {
  const Track track(TrackStart{}, {Straight(100.0)}, 14.0, false, 20.0);
  EXPECT_NO_THROW(track.WorldFromTrack(0.0));
  EXPECT_NO_THROW(track.WorldFromTrack(100.0));
  EXPECT_THROW(track.WorldFromTrack(-0.001), std::out_of_range);
  EXPECT_THROW(track.WorldFromTrack(100.001), std::out_of_range);
}

TEST(TrackTest, ClosedTrackWrapsAndMustClose) {
  const Track circle(TrackStart{}, {Arc(100.0, 360.0, 5.0)}, 14.0, true, 20.0);
  EXPECT_TRUE(circle.closed());
  const double length = circle.length();
  EXPECT_NEAR(length, 2.0 * kPi * 100.0, 1e-9);
  EXPECT_LT((circle.WorldPoint(length + 10.0, 2.0) - circle.WorldPoint(10.0, 2.0)).norm(), 1e-9);
  EXPECT_LT((circle.WorldPoint(-10.0, 2.0) - circle.WorldPoint(length - 10.0, 2.0)).norm(), 1e-9);
  EXPECT_THROW(Track(TrackStart{}, {Arc(100.0, 359.0)}, 14.0, true, 20.0), std::invalid_argument);
}

TEST(TrackTest, ProjectToTrackInvertsWorldPoint) {
  const Track track(
      TrackStart{},
      {Straight(50.0, 0.0, 0.03), Arc(60.0, 120.0, 6.0), Arc(40.0, -90.0, -4.0), Straight(30.0)},
      14.0, false, 20.0);
  std::mt19937 random(7);
  std::uniform_real_distribution<double> s_dist(0.0, track.length());
  std::uniform_real_distribution<double> d_dist(-9.0, 9.0);
  std::uniform_real_distribution<double> h_dist(-0.5, 2.0);
  for (int i = 0; i < 200; ++i) {
    const double s = s_dist(random), d = d_dist(random), h = h_dist(random);
    const TrackCoordinates c = track.ProjectToTrack(track.WorldPoint(s, d, h));
    EXPECT_NEAR(c.s, s, 1e-6) << s << " " << d << " " << h;
    EXPECT_NEAR(c.d, d, 1e-6);
    EXPECT_NEAR(c.h, h, 1e-6);
  }
}

// ---------------------------------------------------------------------------------------------
// Shipped scenes.

TEST(SceneTest, ShippedScenesMatchTheirDescriptions) {
  for (const char* name : kSceneNames) {
    const Scene& scene = ShippedScene(name);
    EXPECT_EQ(scene.name, name);
    EXPECT_GE(scene.track.width(), 12.0) << name;
    EXPECT_LE(scene.track.width(), 16.0) << name;
    EXPECT_EQ(scene.roadside.size(), scene.track.segments().size());
  }
  // A long straight ending in a hairpin of 15-20 m radius, walls and TecPro.
  const Scene& yas = ShippedScene("yas_marina_straight");
  double straight = 0.0;
  const TrackSegment* hairpin = nullptr;
  bool tecpro = false;
  for (std::size_t i = 0; i < yas.track.segments().size(); ++i) {
    const TrackSegment& seg = yas.track.segments()[i];
    if (!hairpin && seg.type == SegmentType::kStraight) straight += seg.length;
    if (!hairpin && seg.type == SegmentType::kArc) hairpin = &seg;
    if (!hairpin) {
      EXPECT_NE(yas.roadside[i].left.barrier.type, BarrierType::kNone);
      EXPECT_NE(yas.roadside[i].right.barrier.type, BarrierType::kNone);
    }
    tecpro |= yas.roadside[i].right.barrier.type == BarrierType::kTecpro;
  }
  EXPECT_NEAR(straight, 1100.0, 50.0);
  ASSERT_NE(hairpin, nullptr);
  EXPECT_GE(hairpin->radius, 15.0);
  EXPECT_LE(hairpin->radius, 20.0);
  EXPECT_NEAR(std::abs(hairpin->angle), kPi, 1e-12);
  EXPECT_TRUE(tecpro);

  // A closed oval banked 9-12 deg in the turns with a wall on the outside (right).
  const Scene& oval = ShippedScene("banked_oval");
  EXPECT_TRUE(oval.track.closed());
  for (std::size_t i = 0; i < oval.track.segments().size(); ++i) {
    const TrackSegment& seg = oval.track.segments()[i];
    EXPECT_EQ(oval.roadside[i].right.barrier.type, BarrierType::kWall);
    if (seg.type != SegmentType::kArc) continue;
    EXPECT_GT(seg.angle, 0.0);
    const double mid = oval.track.StartS(static_cast<int>(i)) + 0.5 * seg.length;
    EXPECT_GE(oval.track.Bank(mid), 9.0 * kDeg);
    EXPECT_LE(oval.track.Bank(mid), 12.0 * kDeg);
  }

  // Tight S-curves with a high wall close to the inside of every corner.
  const Scene& esses = ShippedScene("esses");
  int corners = 0;
  for (std::size_t i = 0; i < esses.track.segments().size(); ++i) {
    const TrackSegment& seg = esses.track.segments()[i];
    if (seg.type != SegmentType::kArc) continue;
    ++corners;
    EXPECT_LE(seg.radius, 45.0);
    const SideLayout& inside = seg.angle > 0 ? esses.roadside[i].left : esses.roadside[i].right;
    EXPECT_EQ(inside.barrier.type, BarrierType::kWall);
    EXPECT_GE(inside.barrier.height, 2.0);
    EXPECT_LE(inside.BarrierOffset(), 2.5);
  }
  EXPECT_GE(corners, 3);
}

TEST(SceneTest, OvalLoopCloses) {
  const Track& track = ShippedScene("banked_oval").track;
  EXPECT_LT(track.ClosureGap().norm(), 1e-9);
  EXPECT_LT(std::abs(track.ClosureHeadingGap()), 1e-12);
  // Approaching the end of the loop reaches the start within 1 cm, at any d.
  for (double d : {-7.0, 0.0, 7.0}) {
    const Eigen::Isometry3d end = track.WorldFromTrack(track.length() - 1e-6, d);
    const Eigen::Isometry3d start = track.WorldFromTrack(0.0, d);
    EXPECT_LT((end.translation() - start.translation()).norm(), 0.01);
    EXPECT_LT((end.linear() - start.linear()).norm(), 1e-4);
  }
  EXPECT_LT((track.WorldPoint(track.length(), 3.0) - track.WorldPoint(0.0, 3.0)).norm(), 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Parsing and errors.

TEST(SceneParseTest, ReadsKeysAndResolvesRoadsidePrecedence) {
  const std::string text = R"(name: test
start: {x: 1, y: 2, z: 3, heading_deg: 90}
track: {width: 12, edge_line_width: 0.15, transition_m: 10, color: "#404040"}
roadside:
  runoff: [{surface: grass, width: 3}]
  barrier: {type: wall, height: 1.5}
left:
  barrier: {type: armco, rails: 3}
segments:
  - {type: straight, length: 100}
  - type: arc
    radius: 30
    angle_deg: -90
    bank_deg: -5
    grade_pct: 2
    roadside:
      kerb: {width: 1.0, colors: [red, "#ffffff"]}
    right:
      barrier:
  - type: straight
    length: 50
    left:
      runoff: []
sun: {elevation_deg: 30, azimuth_deg: 90}
props:
  - {type: gantry, s: 10}
  - {type: light_poles, side: both, spacing: 25}
  - {type: grandstand, s: 60, side: left, rows: 5}
)";
  const Scene scene = LoadSceneFromString(text, "test.yaml");
  EXPECT_EQ(scene.name, "test");
  EXPECT_EQ(scene.track.start().position, Eigen::Vector3d(1, 2, 3));
  EXPECT_NEAR(scene.track.Heading(0.0), 0.5 * kPi, 1e-15);
  EXPECT_DOUBLE_EQ(scene.track.width(), 12.0);
  EXPECT_DOUBLE_EQ(scene.edge_line_width, 0.15);
  EXPECT_DOUBLE_EQ(scene.track.transition_m(), 10.0);
  ASSERT_EQ(scene.roadside.size(), 3u);
  const Roadside& straight = scene.roadside[0];
  EXPECT_EQ(straight.left.barrier.type, BarrierType::kArmco);  // `left` beats `roadside`
  EXPECT_EQ(straight.left.barrier.rails, 3);
  EXPECT_EQ(straight.right.barrier.type, BarrierType::kWall);
  EXPECT_DOUBLE_EQ(straight.right.barrier.height, 1.5);
  EXPECT_DOUBLE_EQ(straight.left.kerb.width, 0.0);
  ASSERT_EQ(straight.left.runoff.size(), 1u);
  const Roadside& arc = scene.roadside[1];
  EXPECT_DOUBLE_EQ(arc.left.kerb.width, 1.0);  // segment `roadside` applies to both sides
  EXPECT_DOUBLE_EQ(arc.right.kerb.width, 1.0);
  EXPECT_EQ(arc.left.kerb.color_b, ParseColor("#ffffff"));
  EXPECT_EQ(arc.left.barrier.type, BarrierType::kArmco);
  EXPECT_EQ(arc.right.barrier.type, BarrierType::kNone);  // `barrier:` without a value
  EXPECT_TRUE(scene.roadside[2].left.runoff.empty());
  EXPECT_EQ(scene.roadside[2].right.runoff.size(), 1u);
  EXPECT_NEAR(scene.track.segments()[1].bank, -5.0 * kDeg, 1e-15);
  EXPECT_NEAR(scene.track.segments()[1].grade, 0.02, 1e-15);
  EXPECT_NEAR(scene.sun.elevation, 30.0 * kDeg, 1e-15);
  EXPECT_LT((scene.sun.DirectionToSun() -
             Eigen::Vector3d(0.0, std::cos(30.0 * kDeg), std::sin(30.0 * kDeg)))
                .norm(),
            1e-12);
  ASSERT_EQ(scene.props.gantries.size(), 1u);
  ASSERT_EQ(scene.props.light_poles.size(), 1u);
  EXPECT_TRUE(scene.props.light_poles[0].left && scene.props.light_poles[0].right);
  EXPECT_DOUBLE_EQ(scene.props.light_poles[0].to_s, scene.track.length());
  ASSERT_EQ(scene.props.grandstands.size(), 1u);
  EXPECT_EQ(scene.props.grandstands[0].side, 1);
  EXPECT_NO_THROW(BuildTrackGeometry(scene));
}

TEST(SceneParseTest, ColoursAreLinear) {
  EXPECT_LT((ParseColor("#ffffff") - Eigen::Vector3f::Ones()).norm(), 1e-6f);
  EXPECT_NEAR(ParseColor("#808080").x(), 0.2158605, 1e-6);  // sRGB 0.502 -> linear
  EXPECT_THROW(ParseColor("mauve"), std::invalid_argument);
  EXPECT_THROW(ParseColor("#12345"), std::invalid_argument);
}

constexpr char kMinimal[] = "track: {width: 14}\nsegments:\n  - {type: straight, length: 100}\n";

TEST(SceneParseTest, UnknownKeyNamesFileLineAndKey) {
  ExpectInputError([] { LoadSceneFromString(std::string(kMinimal) + "sunn: {}\n", "a.yaml"); },
                   "a.yaml", 4, "sunn");
  ExpectInputError(
      [] {
        LoadSceneFromString(
            "track: {width: 14}\nsegments:\n  - type: straight\n    length: 100\n"
            "    lenght: 200\n",
            "b.yaml");
      },
      "b.yaml", 5, "segments[0].lenght");
  // A key that belongs to another barrier type is unused, hence an error too.
  ExpectInputError(
      [] {
        LoadSceneFromString(std::string(kMinimal) + "left:\n  barrier: {type: wall, rails: 2}\n",
                            "c.yaml");
      },
      "c.yaml", 5, "left.barrier.rails");
}

TEST(SceneParseTest, NegativeWidthIsAnError) {
  ExpectInputError(
      [] {
        LoadSceneFromString(
            "# scene\ntrack:\n  width: -14\nsegments:\n"
            "  - {type: straight, length: 100}\n",
            "w.yaml");
      },
      "w.yaml", 3, "track.width");
  ExpectInputError(
      [] {
        LoadSceneFromString(
            std::string(kMinimal) + "right:\n  runoff:\n    - {surface: grass, width: -2}\n",
            "r.yaml");
      },
      "r.yaml", 6, "right.runoff[0].width");
}

TEST(SceneParseTest, ArcRadiusBelowHalfTheTrackWidthIsAnError) {
  const std::string text =
      "track: {width: 14}\nsegments:\n  - {type: straight, length: 100}\n"
      "  - type: arc\n    radius: 6.5\n    angle_deg: 90\n";
  ExpectInputError([&] { LoadSceneFromString(text, "arc.yaml"); }, "arc.yaml", 5,
                   "segments[1].radius");
  // Wide enough for the road, but the roadside on the inside (left) would fold over itself.
  const std::string inside =
      "track: {width: 14}\nleft:\n  runoff: [{surface: grass, width: 10}]\n"
      "segments:\n  - type: arc\n    radius: 15\n    angle_deg: 90\n";
  ExpectInputError([&] { LoadSceneFromString(inside, "in.yaml"); }, "in.yaml", 6,
                   "segments[0].radius");
  // The same roadside on the outside is fine.
  EXPECT_NO_THROW(
      LoadSceneFromString("track: {width: 14}\nright:\n  runoff: [{surface: grass, width: 10}]\n"
                          "segments:\n  - type: arc\n    radius: 15\n    angle_deg: 90\n",
                          "out.yaml"));
}

TEST(SceneParseTest, ShadingAndSkyModel) {
  const std::string track = "track: {width: 14}\nsegments:\n  - {type: straight, length: 100}\n";
  const Scene plain = LoadSceneFromString(track, "plain.yaml");
  EXPECT_FALSE(plain.sky.pbr);
  EXPECT_FALSE(plain.sky.preetham);
  EXPECT_EQ(plain.sky.turbidity, 3.0f);
  const Scene pbr = LoadSceneFromString(
      track + "sky: {shading: pbr, model: preetham, turbidity: 4.5}\n", "pbr.yaml");
  EXPECT_TRUE(pbr.sky.pbr);
  EXPECT_TRUE(pbr.sky.preetham);
  EXPECT_EQ(pbr.sky.turbidity, 4.5f);
  ExpectInputError([&] { LoadSceneFromString(track + "sky:\n  shading: pretty\n", "s.yaml"); },
                   "s.yaml", 5, "sky.shading");
  ExpectInputError([&] { LoadSceneFromString(track + "sky:\n  model: hosek\n", "m.yaml"); },
                   "m.yaml", 5, "sky.model");
  ExpectInputError([&] { LoadSceneFromString(track + "sky:\n  turbidity: 1\n", "t.yaml"); },
                   "t.yaml", 5, "sky.turbidity");
}

TEST(SceneParseTest, SurfaceTextures) {
  const std::string track = "track: {width: 14}\nsegments:\n  - {type: straight, length: 100}\n";
  const Scene plain = LoadSceneFromString(track, "plain.yaml");
  EXPECT_FALSE(plain.surfaces.textures);
  const Scene textured = LoadSceneFromString(
      track + "surfaces: {textures: true, seed: 9, strength: 1.5, wear: 0.8, stain: 0}\n",
      "textured.yaml");
  EXPECT_TRUE(textured.surfaces.textures);
  EXPECT_EQ(textured.surfaces.seed, 9u);
  EXPECT_EQ(textured.surfaces.strength, 1.5);
  EXPECT_EQ(textured.surfaces.wear, 0.8);
  EXPECT_EQ(textured.surfaces.stain, 0.0);
  ExpectInputError([&] { LoadSceneFromString(track + "surfaces:\n  wear: 2\n", "w.yaml"); },
                   "w.yaml", 5, "surfaces.wear");
  ExpectInputError([&] { LoadSceneFromString(track + "surfaces:\n  seed: -1\n", "s.yaml"); },
                   "s.yaml", 5, "surfaces.seed");
  ExpectInputError([&] { LoadSceneFromString(track + "surfaces:\n  texture: true\n", "k.yaml"); },
                   "k.yaml", 5, "surfaces.texture");
}

TEST(SceneParseTest, NightUnderFloodlights) {
  const std::string track = "track: {width: 14}\nsegments:\n  - {type: straight, length: 100}\n";
  const Scene day = LoadSceneFromString(track, "day.yaml");
  EXPECT_FALSE(day.night.on);
  const Scene night = LoadSceneFromString(
      track +
          "night: {lamps: 3, intensity: 900, beam_deg: 45, aim_deg: 30, color: \"#ffffff\",\n"
          "        rain_lights: false}\n",
      "night.yaml");
  EXPECT_TRUE(night.night.on);
  EXPECT_TRUE(night.night.floodlights);
  EXPECT_EQ(night.night.lamps, 3);
  EXPECT_EQ(night.night.intensity, 900.0f);
  EXPECT_NEAR(night.night.beam, 45.0 * std::numbers::pi / 180.0, 1e-12);
  EXPECT_NEAR(night.night.aim, 30.0 * std::numbers::pi / 180.0, 1e-12);
  EXPECT_LT((night.night.color - Eigen::Vector3f::Ones()).norm(), 1e-6f);
  EXPECT_FALSE(night.night.rain_lights);
  // The defaults: a block without keys is a night.
  const Scene plain_night = LoadSceneFromString(track + "night: {}\n", "n.yaml");
  EXPECT_TRUE(plain_night.night.on);
  EXPECT_EQ(plain_night.night.lamps, 2);
  ExpectInputError([&] { LoadSceneFromString(track + "night:\n  lamps: 5\n", "l.yaml"); }, "l.yaml",
                   5, "night.lamps");
  ExpectInputError([&] { LoadSceneFromString(track + "night:\n  beam_deg: 5\n", "b.yaml"); },
                   "b.yaml", 5, "night.beam_deg");
  ExpectInputError([&] { LoadSceneFromString(track + "night:\n  flood: true\n", "k.yaml"); },
                   "k.yaml", 5, "night.flood");
}

// Each lamp head holds Night::lamps floodlights, 2 cm under its bottom face, aimed at the track
// Night::aim down; none with the floodlights off.
TEST(SceneParseTest, FloodlightsStandUnderTheLampHeads) {
  const std::string scene =
      "track: {width: 14}\nsegments:\n  - {type: straight, length: 200}\n"
      "props:\n  - {type: light_poles, side: both, from_s: 20, to_s: 180, spacing: 40,\n"
      "     distance: 5, height: 12}\n";
  Scene s = LoadSceneFromString(scene + "night: {lamps: 1, aim_deg: 35}\n", "n.yaml");
  const std::vector<Floodlight> lights = SceneFloodlights(s);
  ASSERT_EQ(lights.size(), 10u);  // 5 poles a side
  for (std::size_t k = 0; k < lights.size(); ++k) {
    const Floodlight& f = lights[k];
    const double side = f.position.y() > 0.0 ? 1.0 : -1.0;
    EXPECT_NEAR(f.position.x(), 20.0 + 40.0 * static_cast<double>(k / 2), 1e-9);
    EXPECT_NEAR(std::abs(f.position.y()), 7.0 + 5.0 - 1.95, 1e-9);  // the head's middle
    EXPECT_NEAR(f.position.z(), 12.0 - 0.3 - 0.02, 1e-9);
    const double aim = 35.0 * std::numbers::pi / 180.0;
    EXPECT_LT((f.axis - Eigen::Vector3d(0.0, -side * std::cos(aim), -std::sin(aim))).norm(), 1e-9);
  }
  // The scene's geometry has a lamp-head box whose bottom face is 2 cm above each light.
  const StaticGeometry g = BuildTrackGeometry(s);
  int lamp = -1;
  for (std::size_t m = 0; m < g.materials.size(); ++m) {
    if (g.materials[m].name.rfind("lamp_", 0) == 0) lamp = static_cast<int>(m);
  }
  ASSERT_GE(lamp, 0);
  double lowest = 1e9;
  for (std::size_t t = 0; t < g.mesh.triangles.size(); ++t) {
    if (g.triangle_material[t] != lamp) continue;
    for (int c = 0; c < 3; ++c) {
      lowest = std::min(lowest, static_cast<double>(g.mesh.vertices[g.mesh.triangles[t][c]].z()));
    }
  }
  EXPECT_NEAR(lowest, lights[0].position.z() + 0.02, 1e-5);  // float vertices
  s.night.lamps = 3;
  EXPECT_EQ(SceneFloodlights(s).size(), 30u);
  s.night.floodlights = false;
  EXPECT_TRUE(SceneFloodlights(s).empty());
}

TEST(SceneParseTest, MissingFileIsAnError) {
  ExpectInputError([] { LoadScene("/nonexistent/scene.yaml"); }, "/nonexistent/scene.yaml", 0, "");
}

TEST(SceneParseTest, OtherBadValuesAreErrors) {
  // Unquoted hex colours read as YAML comments.
  ExpectInputError(
      [] {
        LoadSceneFromString(
            "track: {width: 14}\nsky:\n  zenith_color: #3d6fb6\n"
            "segments:\n  - {type: straight, length: 100}\n",
            "hex.yaml");
      },
      "hex.yaml", 3, "sky.zenith_color");
  // A closed track that does not close.
  ExpectInputError(
      [] {
        LoadSceneFromString(
            "closed: true\ntrack: {width: 14}\nsegments:\n"
            "  - {type: straight, length: 100}\n  - {type: arc, radius: 50, "
            "angle_deg: 180}\n",
            "open.yaml");
      },
      "open.yaml", 1, "closed");
  // Props must lie on the track.
  ExpectInputError(
      [] {
        LoadSceneFromString(std::string(kMinimal) + "props:\n  - {type: gantry, s: 120}\n",
                            "p.yaml");
      },
      "p.yaml", 5, "props[0].s");
  // TecPro needs run-off to stand on.
  ExpectInputError(
      [] {
        LoadSceneFromString(
            std::string(kMinimal) + "left:\n  barrier:\n    type: tecpro\n    rows: 2\n", "t.yaml");
      },
      "t.yaml", 7, "left.barrier.rows");
  ExpectInputError(
      [] {
        LoadSceneFromString("track: {width: 14}\nsegments:\n  - {type: spiral, length: 1}\n",
                            "s.yaml");
      },
      "s.yaml", 3, "segments[0].type");
  ExpectInputError([] { LoadSceneFromString("track: {width: 14}\n", "e.yaml"); }, "e.yaml", 1,
                   "segments");
}

// ---------------------------------------------------------------------------------------------
// Geometry.

TEST(TrackGeometryTest, ShippedScenesBuildValidMeshes) {
  for (const char* name : kSceneNames) {
    const StaticGeometry& g = ShippedGeometry(name);
    const std::size_t n = g.mesh.triangles.size();
    EXPECT_GT(n, 10000u) << name;
    EXPECT_LT(n, 400000u) << name;
    ASSERT_EQ(g.triangle_material.size(), n);
    ASSERT_FALSE(g.materials.empty());
    for (const Eigen::Vector3f& v : g.mesh.vertices) ASSERT_TRUE(v.allFinite()) << name;
    std::size_t degenerate = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3i& t = g.mesh.triangles[i];
      for (int k = 0; k < 3; ++k) {
        ASSERT_GE(t[k], 0);
        ASSERT_LT(t[k], static_cast<int>(g.mesh.vertices.size()));
      }
      ASSERT_LT(g.triangle_material[i], g.materials.size());
      const Eigen::Vector3d a = g.mesh.vertices[t[0]].cast<double>();
      const Eigen::Vector3d b = g.mesh.vertices[t[1]].cast<double>();
      const Eigen::Vector3d c = g.mesh.vertices[t[2]].cast<double>();
      if ((b - a).cross(c - a).norm() < 1e-8) ++degenerate;
    }
    EXPECT_EQ(degenerate, 0u) << name;
    for (const SceneMaterial& m : g.materials) {
      EXPECT_TRUE((m.base_color.array() >= 0.0f).all() && (m.base_color.array() <= 1.0f).all());
      EXPECT_GE(m.roughness, 0.0f);
      EXPECT_LE(m.roughness, 1.0f);
    }
    // Everything stands on or above the ground plane (walls and curtains reach 2 cm below).
    for (const Eigen::Vector3f& v : g.mesh.vertices) ASSERT_GE(v.z(), g.ground_z - 0.021);
  }
}

TEST(TrackGeometryTest, RoadSurfacePointsLieOnRoadTriangles) {
  for (const char* name : kSceneNames) {
    const Scene& scene = ShippedScene(name);
    const RayCaster caster(ShippedGeometry(name));
    std::mt19937 random(11);
    std::uniform_real_distribution<double> s_dist(0.0, scene.track.length());
    const double hw = scene.track.half_width();
    std::uniform_real_distribution<double> d_dist(-hw + 0.01, hw - 0.01);
    for (int i = 0; i < 300; ++i) {
      const double s = s_dist(random), d = d_dist(random);
      const Eigen::Vector3d p = scene.track.WorldPoint(s, d);
      const std::optional<Hit> hit =
          caster.Cast(p + Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ(), 10.0);
      ASSERT_TRUE(hit) << name << " s " << s << " d " << d;
      EXPECT_NEAR(hit->t, 1.0, 0.02) << name << " s " << s << " d " << d;
      const std::string& material = caster.MaterialName(hit->triangle);
      EXPECT_TRUE(StartsWith(material, "asphalt") || StartsWith(material, "edge_line"))
          << name << " s " << s << " d " << d << ": " << material;
      // Seen from above, counter-clockwise: the normal points up.
      EXPECT_GT(caster.Normal(hit->triangle).z(), 0.9) << name;
    }
  }
}

TEST(TrackGeometryTest, ArcsAreTessellatedWithinTheChordTolerance) {
  // A left-hand hairpin without kerbs (which would force 1 m steps); the outside (right) has
  // 8 m of run-off and a wall.
  const Scene scene = LoadSceneFromString(
      "track: {width: 12}\nright:\n  runoff: [{surface: grass, width: 8}]\n"
      "  barrier: {type: wall}\nsegments:\n  - {type: arc, radius: 25, angle_deg: 180}\n",
      "hairpin.yaml");
  const TrackGeometryOptions options;
  const StaticGeometry geometry = BuildTrackGeometry(scene, options);
  const RayCaster caster(geometry);
  const double hw = scene.track.half_width();
  const double wall = hw + scene.roadside[0].right.BarrierOffset();
  std::mt19937 random(3);
  std::uniform_real_distribution<double> s_dist(0.0, scene.track.length());
  for (int i = 0; i < 200; ++i) {
    const double s = s_dist(random);
    // Chords cut inside the outer edge: a point just inside the true edge is still road.
    const Eigen::Vector3d edge = scene.track.WorldPoint(s, -(hw - options.max_chord_error_m));
    const std::optional<Hit> down =
        caster.Cast(edge + Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ(), 10.0);
    ASSERT_TRUE(down);
    EXPECT_TRUE(StartsWith(caster.MaterialName(down->triangle), "edge_line")) << s;
    // The wall face is within the tolerance of its true distance.
    const Eigen::Isometry3d pose = scene.track.WorldFromTrack(s);
    const std::optional<Hit> out =
        caster.Cast(pose.translation() + 0.5 * pose.linear().col(2), -pose.linear().col(1), 100.0);
    ASSERT_TRUE(out);
    EXPECT_LE(out->t, wall + 1e-6) << s;
    EXPECT_GE(out->t, wall - options.max_chord_error_m) << s;
  }
}

TEST(TrackGeometryTest, KerbStripesAlternateAndStandAtTheirHeight) {
  const Scene& scene = ShippedScene("yas_marina_straight");
  const RayCaster caster(ShippedGeometry("yas_marina_straight"));
  const double hw = scene.track.half_width();
  const Kerb& kerb = scene.roadside[0].left.kerb;
  ASSERT_GT(kerb.width, 0.0);
  std::set<std::string> seen;
  std::vector<std::string> materials;
  for (double s : {10.5, 11.5, 12.5}) {
    const double d = hw + 0.8 * kerb.width;  // on the flat top
    const Eigen::Vector3d p = scene.track.WorldPoint(s, d);
    const std::optional<Hit> hit =
        caster.Cast(p + Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ(), 10.0);
    ASSERT_TRUE(hit);
    EXPECT_NEAR(1.0 - hit->t, kerb.height, 1e-4);
    const std::string& material = caster.MaterialName(hit->triangle);
    EXPECT_TRUE(StartsWith(material, "kerb")) << material;
    seen.insert(material);
    materials.push_back(material);
  }
  EXPECT_NE(materials[0], materials[1]);
  EXPECT_EQ(materials[0], materials[2]);
  EXPECT_EQ(seen.size(), 2u);  // 10.5 and 12.5 one colour, 11.5 the other
}

TEST(TrackGeometryTest, WallFacesTheTrackAtItsOffset) {
  const Scene& scene = ShippedScene("yas_marina_straight");
  const RayCaster caster(ShippedGeometry("yas_marina_straight"));
  const double s = 500.0;
  const SideLayout& left = scene.roadside[scene.track.SegmentAt(s)].left;
  ASSERT_EQ(left.barrier.type, BarrierType::kWall);
  const Eigen::Isometry3d pose = scene.track.WorldFromTrack(s);
  const Eigen::Vector3d origin = pose.translation() + 0.5 * pose.linear().col(2);
  const Eigen::Vector3d dir = pose.linear().col(1);  // to the left
  const std::optional<Hit> hit = caster.Cast(origin, dir, 100.0);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->t, scene.track.half_width() + left.BarrierOffset(), 1e-3);
  EXPECT_TRUE(StartsWith(caster.MaterialName(hit->triangle), "wall"));
  EXPECT_LT(caster.Normal(hit->triangle).dot(dir), -0.99);  // front face, towards the track
  // Over the wall: the debris fence, then nothing but sky... or a light pole.
  EXPECT_GE(left.barrier.fence_height, 2.0);
}

TEST(TrackGeometryTest, EssesInsideWallHidesACarAroundTheCorner) {
  const Scene& scene = ShippedScene("esses");
  const RayCaster caster(ShippedGeometry("esses"));
  const Track& track = scene.track;
  // From the entry of the first corner to 60 m further round it, at car height.
  int corner = -1;
  for (std::size_t i = 0; i < track.segments().size() && corner < 0; ++i) {
    if (track.segments()[i].type == SegmentType::kArc) corner = static_cast<int>(i);
  }
  ASSERT_GE(corner, 0);
  const double s0 = track.StartS(corner);
  const auto sight = [&](double sa, double sb) {
    const Eigen::Vector3d a = track.WorldPoint(sa, 0.0, 0.7);
    const Eigen::Vector3d b = track.WorldPoint(sb, 0.0, 0.7);
    return caster.Cast(a, (b - a).normalized(), (b - a).norm());
  };
  const std::optional<Hit> blocked = sight(s0, s0 + 60.0);
  ASSERT_TRUE(blocked);
  EXPECT_TRUE(StartsWith(caster.MaterialName(blocked->triangle), "wall"));
  // Along the straight before it the view is clear.
  EXPECT_FALSE(sight(s0 - 150.0, s0 - 10.0));
}

TEST(TrackGeometryTest, TecproBlocksAreClosedAndConsistentlyOriented) {
  const StaticGeometry& g = ShippedGeometry("yas_marina_straight");
  // Every directed edge (by vertex position) of a closed, consistently oriented surface is
  // matched by exactly one edge in the opposite direction.
  std::map<std::pair<std::array<float, 3>, std::array<float, 3>>, int> edges;
  auto key = [](const Eigen::Vector3f& v) { return std::array<float, 3>{v.x(), v.y(), v.z()}; };
  int blocks = 0;
  for (std::size_t i = 0; i < g.mesh.triangles.size(); ++i) {
    if (!StartsWith(g.materials[g.triangle_material[i]].name, "tecpro")) continue;
    ++blocks;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3f& a = g.mesh.vertices[g.mesh.triangles[i][k]];
      const Eigen::Vector3f& b = g.mesh.vertices[g.mesh.triangles[i][(k + 1) % 3]];
      ++edges[{key(a), key(b)}];
    }
  }
  ASSERT_GT(blocks, 1000);
  for (const auto& [edge, count] : edges) {
    EXPECT_EQ(count, 1);
    const auto reverse = edges.find({edge.second, edge.first});
    ASSERT_NE(reverse, edges.end());
    EXPECT_EQ(reverse->second, 1);
  }
}

// Footprint of one segment (road and roadside) in plan view, in its own coordinates.
bool InFootprint(const Scene& scene, int index, const Eigen::Vector2d& p, double margin) {
  const Track& track = scene.track;
  const TrackSegment& seg = track.segments()[index];
  const double s0 = track.StartS(index);
  const Eigen::Isometry3d start = track.WorldFromTrack(s0);
  const Eigen::Vector2d origin = start.translation().head<2>();
  const double h0 = track.Heading(s0);
  const Eigen::Vector2d along(std::cos(h0), std::sin(h0)), left(-std::sin(h0), std::cos(h0));
  double t = 0.0, d = 0.0;
  if (seg.type == SegmentType::kStraight) {
    t = (p - origin).dot(along);
    d = (p - origin).dot(left);
  } else {
    const double sign = seg.angle > 0 ? 1.0 : -1.0;
    const Eigen::Vector2d centre = origin + sign * seg.radius * left;
    const Eigen::Vector2d r0 = origin - centre, v = p - centre;
    double phi = sign * std::atan2(r0.x() * v.y() - r0.y() * v.x(), r0.dot(v));
    if (phi < -0.5 * kPi) phi += 2.0 * kPi;
    t = phi * seg.radius;
    d = sign * (seg.radius - v.norm());
  }
  const Roadside& r = scene.roadside[index];
  const double hw = track.half_width();
  return t > margin && t < seg.length - margin && d < hw + r.left.Extent() &&
         d > -(hw + r.right.Extent());
}

TEST(TrackGeometryTest, ShippedScenesRoadsidesDoNotOverlap) {
  for (const char* name : kSceneNames) {
    const Scene& scene = ShippedScene(name);
    const Track& track = scene.track;
    const int n = static_cast<int>(track.segments().size());
    for (int i = 0; i < n; ++i) {
      const Roadside& r = scene.roadside[i];
      const double hw = track.half_width();
      for (double s = track.StartS(i) + 1.0; s < track.StartS(i + 1) - 1.0; s += 2.0) {
        for (double d = -(hw + r.right.Extent()); d <= hw + r.left.Extent(); d += 0.5) {
          const Eigen::Vector2d p = track.WorldPoint(s, d).head<2>();
          for (int j = 0; j < n; ++j) {
            if (j == i) continue;
            ASSERT_FALSE(InFootprint(scene, j, p, 0.5))
                << name << ": segment " << i << " at s " << s << " d " << d << " overlaps segment "
                << j;
          }
        }
      }
    }
  }
}

TEST(TrackGeometryTest, OptionsAreChecked) {
  TrackGeometryOptions options;
  EXPECT_NO_THROW(options.Check());
  options.max_chord_error_m = 0.0;
  EXPECT_THROW(options.Check(), std::invalid_argument);
  options = {};
  options.pole_sides = 2;
  EXPECT_THROW(BuildTrackGeometry(ShippedScene("esses"), options), std::invalid_argument);
}

}  // namespace
}  // namespace sparksim

namespace sparksim {
namespace {

// Sizes that set how many pieces a scene is made of have lower bounds, checked at parse time
// (before any triangle is made), naming the key.
TEST(SceneParseTest, PieceCountsAreBoundedBeforeAnythingIsBuilt) {
  ExpectInputError(
      [] {
        LoadSceneFromString(std::string(kMinimal) +
                                "left:\n  kerb: {width: 1, height: 0.05, stripe_length: 0.001}\n",
                            "d.yaml");
      },
      "d.yaml", 5, "left.kerb.stripe_length");
  ExpectInputError(
      [] {
        LoadSceneFromString(
            std::string(kMinimal) + "props:\n  - {type: light_poles, side: left, spacing: 0.01}\n",
            "e.yaml");
      },
      "e.yaml", 5, "props[0].spacing");
  std::string many = std::string(kMinimal) + "props:\n";
  for (int i = 0; i < 1001; ++i) many += "  - {type: gantry, s: 10}\n";
  ExpectInputError([&] { LoadSceneFromString(many, "f.yaml"); }, "f.yaml", 4, "props",
                   "at most 1000 entries");
}

}  // namespace
}  // namespace sparksim
