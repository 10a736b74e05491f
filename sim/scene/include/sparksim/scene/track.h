// Track scenes: the YAML scene format, the centreline with its cross-section, and track
// coordinates (s, d).
//
// Conventions (DESIGN.md): world frame right-handed, z up, metres; radians inside, degrees only
// in YAML keys named `*_deg`.
// - The centreline starts at `start` (default: the world origin, heading along +x). Headings
//   are measured in the x-y plane from +x towards +y (counter-clockwise seen from above).
// - s is the distance along the centreline measured in plan view (its horizontal projection);
//   on a 5 % grade the distance along the surface is 0.12 % longer. Closed tracks wrap s
//   modulo length(); open tracks are defined on [0, length()].
// - d is the offset across the track, positive to the LEFT of the direction of travel.
// - Arcs turn left for a positive `angle_deg` and right for a negative one.
// - Banking `bank_deg` is the roll of the track frame about the tangent with positive values
//   LOWERING the left edge (d > 0) and raising the right edge: in a left-hand turn a positive
//   bank raises the outside, in a right-hand turn a negative one does. The surface normal then
//   tilts towards the lower side by exactly the bank angle (for zero grade).
// - Grade `grade_pct` is the rise of the centreline per metre of s, in percent (positive
//   uphill): z(s) = start.z + integral of grade over s. The frame's pitch is atan(grade).
// - Bank and grade blend linearly between neighbouring segments over `track.transition_m`,
//   centred on the join and shortened to half of the shorter neighbour, so the surface has no
//   steps. The join of a closed track blends too; open tracks keep their end values.
// - The track frame at (s, d), world_from_track: x along the tangent (direction of travel,
//   pitched by the grade), y to the left across the banked surface, z the surface normal;
//   origin on the road surface at (s, d): c(s) + d * y(s), with c the centreline. Within a
//   banking transition the surface twists, and z is the normal at the centreline. A car at
//   (s, d) driving along the track has world_from_car = WorldFromTrack(s, d) (vehicle frame:
//   x forward, y left, z up, origin at the ground contact plane).
//
// Cross-section of one side, from the track edge (|d| = width / 2) outward: an optional kerb,
// run-off bands, then a barrier; beyond it the ground. A side is described by three blocks,
// `kerb`, `runoff` and `barrier`. They are given for both sides (`roadside`), per side (`left`,
// `right`), and overridden per segment (the segment's `roadside`, `left`, `right`); a more
// specific level replaces a whole block: precedence top-level `roadside` < top-level
// `left`/`right` < segment `roadside` < segment `left`/`right`. A block that no level gives
// means none; a block given without a value (`kerb:`, `barrier:`, `runoff: []`) removes it
// at that level. Layout changes happen at segment joins: split a straight to change its
// roadside.
//
// YAML keys. Every key is optional unless marked required; an unknown or unused key is an
// error naming file, line and key (InputError, exit code 2). Colours are strings: a name
// (white black red blue yellow green orange grey light_grey dark_grey asphalt concrete grass
// dry_grass sand gravel steel teal) or a quoted sRGB hex "#rrggbb"; they are stored as linear
// RGB. docs/scenes.md lists the values of the names.
//
//   name:            string           scene name                         default: file stem
//   closed:          bool             the centreline is a loop; it must close within 1 cm
//                                     and 0.01 deg                       default false
//   start:           mapping          where s = 0 lies
//     x, y, z:       m                start of the centreline            default 0
//     heading_deg:   deg              initial heading                    default 0
//   track:           mapping, required
//     width:         m, required      road width between the outer edges of the edge lines
//                                     (> 0; real circuits 12 to 16)
//     edge_line_width: m              white line painted along each edge, inside the width;
//                                     0 for none (< width / 4)           default 0.2
//     transition_m:  m                length over which bank and grade blend (>= 0) default 20
//     color:         colour           asphalt                            default asphalt
//     edge_line_color: colour         edge lines                         default white
//   segments:        list, required (at least one), each:
//     type:          required         straight | arc
//     length:        m                straight: required, > 0
//     radius:        m                arc: required, > width / 2, and larger than the extent of
//                                     the inside roadside (kerb + run-off + barrier)
//     angle_deg:     deg              arc: required, non-zero, |angle| <= 360; > 0 turns left
//     bank_deg:      deg              roll about the tangent, > 0 lowers the left edge
//                                     (|bank| < 45)                      default 0
//     grade_pct:     %                rise per metre of s, > 0 uphill (|grade| <= 25) default 0
//     roadside, left, right: side     overrides for this segment (see precedence above)
//   roadside:        side             default for both sides
//   left, right:     side             default for the left (d > 0) / right (d < 0) side
//   side (a mapping with any of):
//     kerb:          mapping          raised, striped kerb at the track edge
//       width:       m                across, >= 0; 0 for none           default 1.0
//       height:      m                top above the road, 0 to 0.3; the inner 40 % of the width
//                                     is a ramp, the outer edge a step   default 0.05
//       stripe_length: m              along s, > 0; stripes are aligned to s = 0 default 1.0
//       colors:      [colour, colour] alternating stripes                default [red, white]
//     runoff:        list             bands beyond the kerb, inner to outer, each:
//       surface:     required         grass | asphalt | painted_asphalt | gravel
//       width:       m, required      across, > 0
//       color:       colour           default per surface: grass, asphalt, teal, gravel
//     barrier:       mapping          at the outer edge of the run-off; armco and fence
//                                     stand on a 1 m verge of ground behind it
//       type:        required         none | wall | tecpro | armco | fence
//       height:      m                wall, tecpro: concrete wall height (default 1.0);
//                                     armco: top of the top rail (default 0.35 + 0.35 rails);
//                                     fence: debris fence height (default 3.0)
//       thickness:   m                wall, tecpro: wall thickness      default 0.4
//       fence_height: m               wall, tecpro: debris fence on top of the wall (posts
//                                     every 3 m), 0 for none             default 0
//       rows:        int              tecpro: rows of blocks in front of the wall (1 to 4;
//                                     they stand on the run-off, which must be at least
//                                     rows * 0.62 + 0.02 m deep)
//                                                                        default 1
//       colors:      [colour, ...]    tecpro: block colours, alternating default [red, blue]
//       rails:       int              armco: number of W-beam rails, 1 to 3 default 2
//       post_spacing: m               armco, fence: distance between posts default 2.0 / 3.0
//       color:       colour           wall, tecpro: concrete; armco: steel; fence: dark_grey
//   ground:          mapping          the plane beyond the track
//     color:         colour                                              default dry_grass
//     margin:        m                extent beyond the track's bounding box (> 0) default 600
//     clearance:     m                depth below the lowest road or run-off point (> 0);
//                                     embankments (slope 1:2) lead down to it default 0.05
//   sky:             mapping
//     zenith_color:  colour                                              default "#3d6fb6"
//     horizon_color: colour                                              default "#bcd3e6"
//     intensity:     -                radiance scale (>= 0)              default 1.0
//     haze_density:  1/m              extinction for distance haze (>= 0) default 0.0004
//     haze_color:    colour                                              default horizon_color
//     shading:       flat | pbr       the surfaces' shading model (docs/shading.md) default flat
//     model:         gradient | preetham  the sky: the two colours, or Preetham's daylight sky
//                                     (its sun's colour, the sun's intensity kept) default gradient
//     turbidity:     -                the Preetham sky's haze, 2 to 10   default 3
//   surfaces:        mapping          procedural detail on the track's surfaces (docs/shading.md)
//     textures:      bool             asphalt, grass, gravel, concrete and paint textures,
//                                     filtered by the pixel's footprint  default false
//     seed:          integer >= 0     the textures' seed                 default 0
//     strength:      -                every detail's amplitude, 0 to 2   default 1
//     wear:          -                share of worn paint, 0 to 1        default 0.3
//     stain:         -                rain stains on concrete, 0 to 1    default 0.5
//   night:           mapping          night under floodlights (docs/shading.md); present: the sun
//                                     is off, the sky is the night's and every light pole's lamp
//                                     head holds floodlights aimed at the track
//     floodlights:   bool             the lamps lit                      default true
//     lamps:         int              floodlights per lamp head, 1 to 4  default 2
//     intensity:     -                each one's on its axis, per steradian, in the renderer's
//                                     units (the sun gives pi x its intensity) default 600
//     color:         colour           of the floodlights and the lit lamp heads default "#fff1dc"
//     beam_deg:      deg              half-angle of the beam's edge, 10 to 85 default 60
//     aim_deg:       deg              the beam's axis below the horizontal, 0 to 90 default 40
//     zenith_color, horizon_color: colour  the night sky             default "#05070d", "#1c1a1f"
//     rain_lights:   bool             the cars' rain lights lit          default true
//   sun:             mapping
//     elevation_deg: deg              above the horizon, -90 to 90       default 45
//     azimuth_deg:   deg              from +x towards +y (counter-clockwise seen from above)
//                                                                        default 135
//     color:         colour                                              default "#fff3e0"
//     intensity:     -                irradiance scale (>= 0)            default 3.0
//     angular_diameter_deg: deg       0 to 5, 0 for a point light        default 0.53
//   props:           list of background clutter, each with `type` (required):
//     grandstand:    stepped rows with a roof, a straight block aligned with the track at s
//       s:           m, required      centre along the track, in [0, length]
//       side:        required         left | right
//       distance:    m                track edge to the front of the stand (>= 0) default 10
//       length:      m                along the track (> 0)              default 60
//       rows:        int              1 to 60; the first 1.2 m above the track default 12
//       row_depth:   m                (> 0)                              default 0.8
//       row_rise:    m                (> 0)                              default 0.4
//       roof:        bool             3 m above the top row              default true
//       color:       colour           seats                              default blue
//     gantry:        two posts and a beam across the track at s
//       s:           m, required      in [0, length]
//       height:      m                clearance of the 1.5 m beam above the centreline (> 0)
//                                                                        default 6.0
//       post_distance: m              track edge to each post (>= 0)     default 4.0
//       color:       colour                                              default light_grey
//     light_poles:   a row of poles with a lamp on an arm over the track side
//       side:        required         left | right | both
//       from_s, to_s: m               range, 0 <= from_s <= to_s <= length default 0, length
//       spacing:     m                (> 0)                              default 50
//       distance:    m                track edge to the pole (>= 0)      default 6
//       height:      m                top above the centreline (> 0)     default 12
//
// Checks beyond the ranges above: a closed track must close; an arc's inside roadside must
// stay within its radius (it would fold over itself); props must lie on the track. Roadsides
// of different parts of the track are not checked against each other.
#pragma once

#include <numbers>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace sparksim {

// TecPro block size (one block; FIA-homologated energy-absorbing barrier).
inline constexpr double kTecproBlockLength = 1.5;  // m, along the barrier
inline constexpr double kTecproBlockDepth = 0.6;   // m, across the barrier
inline constexpr double kTecproBlockHeight = 1.0;  // m
// Armco and debris fences stand on a verge of ground this wide behind the run-off.
inline constexpr double kBarrierVergeWidth = 1.0;  // m

// ---------------------------------------------------------------------------------------------
// Centreline and track coordinates.

enum class SegmentType { kStraight, kArc };

struct TrackSegment {
  SegmentType type = SegmentType::kStraight;
  double length = 0.0;  // plan-view length, m (arcs: radius * |angle|, set by Track)
  double radius = 0.0;  // arcs: centreline radius, m
  double angle = 0.0;   // arcs: turn angle, rad, positive turns left
  double bank = 0.0;    // roll about the tangent, rad, positive lowers the left edge
  double grade = 0.0;   // rise per metre of s (0.05 = 5 %), positive uphill

  // Signed curvature, 1/m: positive for left turns, 0 on straights.
  double Curvature() const;

  bool operator==(const TrackSegment&) const = default;
};

struct TrackStart {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // world, m
  double heading = 0.0;                                // rad, from +x towards +y

  bool operator==(const TrackStart&) const = default;
};

// A point in track coordinates: s along, d across (left positive), h above the surface.
struct TrackCoordinates {
  double s = 0.0;  // m
  double d = 0.0;  // m
  double h = 0.0;  // m, along the surface normal
};

// The centreline (straights and arcs with banking and grade) and the road width.
class Track {
 public:
  // Largest gap between the end and the start of a closed track.
  static constexpr double kClosureTolerance = 0.01;             // m
  static constexpr double kClosureHeadingTolerance = 1.745e-4;  // rad (0.01 deg)

  Track() = default;  // empty; only for assignment
  // Computes the segments' start poses and the bank and grade profiles. Arc lengths are set
  // from radius and angle. Throws std::invalid_argument on inconsistent input: no segments, a
  // non-positive width, transition or length, an arc radius at or below width / 2, or a
  // closed track that does not close (see kClosureTolerance).
  Track(const TrackStart& start, std::vector<TrackSegment> segments, double width, bool closed,
        double transition_m);

  double length() const { return length_; }  // total s, m
  bool closed() const { return closed_; }
  double width() const { return width_; }  // m
  double half_width() const { return 0.5 * width_; }
  double transition_m() const { return transition_m_; }
  const TrackStart& start() const { return start_; }
  const std::vector<TrackSegment>& segments() const { return segments_; }
  // s at the start of segment `index`; StartS(segments().size()) is length().
  double StartS(int index) const;

  // Maps s into the domain: modulo length() for closed tracks; for open tracks s must lie in
  // [0, length()], otherwise std::out_of_range is thrown.
  double WrapS(double s) const;
  // Index of the segment containing s (after WrapS); s on a join belongs to the later one,
  // s = length() of an open track to the last one.
  int SegmentAt(double s) const;

  // Along the centreline at s.
  double Heading(double s) const;    // rad, plan view: start heading plus the turns up to s
  double Curvature(double s) const;  // 1/m, positive turning left
  double Bank(double s) const;       // rad, blended
  double Grade(double s) const;      // rise per metre, blended
  Eigen::Vector3d Centreline(double s) const;

  // Pose of the track frame at (s, d); see the conventions above.
  Eigen::Isometry3d WorldFromTrack(double s, double d = 0.0) const;
  // World position of the point (s, d) raised by h along the surface normal.
  Eigen::Vector3d WorldPoint(double s, double d, double h = 0.0) const;

  // The track coordinates of the surface point nearest to `point_in_world` in plan view
  // (searched over every segment, refined by Gauss-Newton so that WorldPoint(s, d, h)
  // reproduces the point); exact inverse of WorldPoint within the segment's domain.
  TrackCoordinates ProjectToTrack(const Eigen::Vector3d& point_in_world) const;

  // End pose minus start pose of the integrated centreline (closed tracks: ~0).
  Eigen::Vector3d ClosureGap() const;
  double ClosureHeadingGap() const;  // rad, wrapped to [-pi, pi]

 private:
  // A piecewise linear function of s (knots strictly increasing or equal for a step) and its
  // integral.
  struct Profile {
    std::vector<double> s;
    std::vector<double> value;
    std::vector<double> integral;  // of value from 0 to s[k]
    double Value(double at) const;
    double Integral(double at) const;
  };
  Profile BuildProfile(const std::vector<double>& values) const;
  Eigen::Vector2d PlanPoint(int index, double s) const;  // s already wrapped

  TrackStart start_;
  std::vector<TrackSegment> segments_;
  std::vector<double> start_s_;            // per segment, plus length at the end
  std::vector<Eigen::Vector2d> start_xy_;  // per segment, plus the end point
  std::vector<double> start_heading_;      // per segment, plus the end heading
  double width_ = 0.0;
  double length_ = 0.0;
  double transition_m_ = 0.0;
  bool closed_ = false;
  Profile bank_;
  Profile grade_;
};

// ---------------------------------------------------------------------------------------------
// Cross-section.

enum class RunoffSurface { kGrass, kAsphalt, kPaintedAsphalt, kGravel };
enum class BarrierType { kNone, kWall, kTecpro, kArmco, kFence };

struct Kerb {
  double width = 0.0;                                  // m, 0: no kerb
  double height = 0.05;                                // m, top above the road
  double stripe_length = 1.0;                          // m, along s
  Eigen::Vector3f color_a{0.5776f, 0.0080f, 0.0130f};  // linear RGB (red), stripes from s = 0
  Eigen::Vector3f color_b{0.8714f, 0.8714f, 0.8714f};  // linear RGB (white), the others

  bool operator==(const Kerb&) const = default;
};

struct RunoffBand {
  RunoffSurface surface = RunoffSurface::kGrass;
  double width = 0.0;                                // m, across
  Eigen::Vector3f color{0.0782f, 0.1946f, 0.0252f};  // linear RGB (grass)

  bool operator==(const RunoffBand&) const = default;
};

struct Barrier {
  BarrierType type = BarrierType::kNone;
  double height = 0.0;                               // m: wall / tecpro wall, armco top rail, fence
  double thickness = 0.4;                            // m, wall and tecpro
  double fence_height = 0.0;                         // m, debris fence on top of the wall, 0: none
  int rows = 1;                                      // tecpro rows of blocks
  int rails = 2;                                     // armco rails
  double post_spacing = 2.0;                         // m, armco and fence
  Eigen::Vector3f color{0.4851f, 0.4621f, 0.4072f};  // linear RGB (concrete)
  std::vector<Eigen::Vector3f> block_colors;         // tecpro, linear RGB, alternating

  // Distance from the run-off's outer edge to the back of the barrier, m.
  double Depth() const;

  bool operator==(const Barrier&) const = default;
};

// One side of the track at one segment.
struct SideLayout {
  Kerb kerb;
  std::vector<RunoffBand> runoff;
  Barrier barrier;

  double RunoffWidth() const;  // sum of the run-off bands, m
  // Distance from the track edge to the barrier face (kerb + run-off), m.
  double BarrierOffset() const;
  // Distance from the track edge to the back of the barrier, m.
  double Extent() const;

  bool operator==(const SideLayout&) const = default;
};

// The roadside of one segment.
struct Roadside {
  SideLayout left;   // d > 0
  SideLayout right;  // d < 0

  bool operator==(const Roadside&) const = default;
};

// ---------------------------------------------------------------------------------------------
// Environment and props.

struct Sun {
  double elevation = 0.25 * std::numbers::pi;     // rad above the horizon
  double azimuth = 0.75 * std::numbers::pi;       // rad, from +x towards +y
  Eigen::Vector3f color{1.0f, 0.8963f, 0.7454f};  // linear RGB ("#fff3e0")
  float intensity = 3.0f;                         // irradiance scale
  double angular_diameter = 0.00925;              // rad (0.53 deg)

  // Unit vector from the scene towards the sun, world frame.
  Eigen::Vector3d DirectionToSun() const;
};

struct Sky {
  Eigen::Vector3f zenith_color{0.0467f, 0.1590f, 0.4678f};   // linear RGB ("#3d6fb6")
  Eigen::Vector3f horizon_color{0.5029f, 0.6514f, 0.7913f};  // linear RGB ("#bcd3e6")
  float intensity = 1.0f;                                    // radiance scale
  float haze_density = 0.0004f;                              // extinction, 1/m
  Eigen::Vector3f haze_color{0.5029f, 0.6514f, 0.7913f};     // linear RGB
  // The surfaces' shading model (docs/shading.md): false the flat one, true physically based.
  bool pbr = false;
  bool preetham = false;   // Preetham's daylight sky in place of the gradient
  float turbidity = 3.0f;  // the Preetham sky's, 2 .. 10
};

// Procedural detail on the track's surfaces (sparksim/shading/texture.h).
struct Surfaces {
  bool textures = false;
  std::uint64_t seed = 0;
  double strength = 1.0;
  double wear = 0.3;
  double stain = 0.5;
};

// Night under floodlights (`night:`); `on` false: day.
struct Night {
  bool on = false;
  bool floodlights = true;
  int lamps = 2;                                             // per lamp head
  float intensity = 600.0f;                                  // per floodlight, on its axis
  Eigen::Vector3f color{1.0f, 0.8796f, 0.7157f};             // linear RGB ("#fff1dc")
  double beam = 60.0 * std::numbers::pi / 180.0;             // rad, the edge's half-angle
  double aim = 40.0 * std::numbers::pi / 180.0;              // rad below the horizontal
  Eigen::Vector3f zenith_color{0.0015f, 0.0021f, 0.0040f};   // linear RGB ("#05070d")
  Eigen::Vector3f horizon_color{0.0116f, 0.0103f, 0.0137f};  // linear RGB ("#1c1a1f")
  bool rain_lights = true;
};

struct Ground {
  Eigen::Vector3f color{0.3515f, 0.3231f, 0.1221f};  // linear RGB (dry_grass)
  double margin = 600.0;                             // m beyond the track's bounding box
  double clearance = 0.05;                           // m below the lowest road/run-off point
};

struct Grandstand {
  double s = 0.0;          // m, centre along the track
  int side = -1;           // +1 left, -1 right
  double distance = 10.0;  // m, track edge to the front
  double length = 60.0;    // m, along the track
  int rows = 12;           // rows of seats, the first 1.2 m above the track
  double row_depth = 0.8;  // m
  double row_rise = 0.4;   // m
  bool roof = true;        // a roof 3 m above the top row
  Eigen::Vector3f color{0.0137f, 0.0782f, 0.4564f};  // seats, linear RGB (blue)
};

struct Gantry {
  double s = 0.0;                                    // m
  double height = 6.0;                               // m, beam clearance above the centreline
  double post_distance = 4.0;                        // m, track edge to each post
  Eigen::Vector3f color{0.4793f, 0.4793f, 0.4793f};  // linear RGB (light_grey)
};

struct LightPoles {
  bool left = false;      // a row on the left side
  bool right = false;     // a row on the right side
  double from_s = 0.0;    // m
  double to_s = 0.0;      // m
  double spacing = 50.0;  // m
  double distance = 6.0;  // m, track edge to the pole
  double height = 12.0;   // m, top above the centreline
};

// Background clutter, by kind, in file order.
struct Props {
  std::vector<Grandstand> grandstands;
  std::vector<Gantry> gantries;
  std::vector<LightPoles> light_poles;
};

// A whole scene file.
struct Scene {
  std::string name;
  std::string path;  // the file it was loaded from ("" when built in code)
  Track track;
  std::vector<Roadside> roadside;                              // one per track segment
  Eigen::Vector3f asphalt_color{0.0802f, 0.0802f, 0.0844f};    // linear RGB
  double edge_line_width = 0.2;                                // m, 0: none
  Eigen::Vector3f edge_line_color{0.8714f, 0.8714f, 0.8714f};  // linear RGB
  Ground ground;
  Sky sky;
  Sun sun;
  Surfaces surfaces;
  Night night;
  Props props;
};

// Loads a scene file strictly (see the keys above). Throws InputError naming file, line and
// key on bad input, including a missing file.
Scene LoadScene(const std::string& path);
// The same from YAML text; `name` stands in for the file name in messages.
Scene LoadSceneFromString(const std::string& text, const std::string& name);

// Linear RGB of a colour value: a name from the list above or "#rrggbb" (sRGB). Throws
// std::invalid_argument for an unknown name or a malformed hex value.
Eigen::Vector3f ParseColor(const std::string& value);

}  // namespace sparksim
