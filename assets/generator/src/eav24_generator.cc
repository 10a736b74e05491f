// The EAV24 (Dallara SF23 based) built from primitives in the vehicle frame.
//
// The main numbers come from Eav24Dimensions. The body shapes (sections of the nose,
// monocoque, engine cover and sidepods, wing sections, suspension pick-up points) are drawn on
// the default car in the tables below; their x coordinates are mapped onto the actual car by
// Layout::X, piecewise linearly through the front, the axles and the rear, so a new wheelbase
// or overhang stretches the body with it. Heights and widths of the body are absolute.
//
// Left-right pairs are built on the left (+y) and mirrored; centre parts are built from
// mirror-symmetric sections, so the car is symmetric to rounding.
#include "sparksim/eav24_generator.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "mesh_builder.h"

namespace sparksim {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// ---------------------------------------------------------------------------------------------
// Secondary shape constants (metres unless stated).

// Tyres and wheels.
constexpr double kTyreInnerRadiusRatio = 0.20 / 0.31;  // rim seat radius / tyre radius
constexpr double kTyreShoulderRadius = 0.03;           // rounding of tread into sidewall
constexpr double kRimRecess = 0.015;                   // rim face below the tyre's sidewall plane
constexpr double kRimOverlap = 0.003;                  // rim radius beyond the tyre's inner radius
constexpr double kHubNutRadius = 0.045;  // centre-lock nut; its face is flush with the tyre
constexpr double kHubNutDepth = 0.025;   // nut length (10 mm into the rim)
constexpr int kNumSpokes = 5;
constexpr double kSpokeHalfWidth = 0.018;
constexpr double kSpokeProud = 0.006;  // spoke faces stand this far off the rim face
// Suspension: pick-up point inboard of the tyre's inner sidewall (inside the rim).
constexpr double kUprightInset = 0.045;
constexpr double kArmRadius = 0.013;
constexpr int kArmSides = 8;

// Body sections.
constexpr int kBodyRingPoints = 40;  // points around every body cross-section (even)
constexpr double kFloorThickness = 0.015;
constexpr double kFinThickness = 0.008;

// Wings.
constexpr double kEndplateThickness = 0.012;
constexpr int kAerofoilPointsPerSide = 14;
constexpr double kFrontWingEndplateTopFront = 0.22;  // z of the endplate's top front corner
constexpr double kFrontFlapInnerY = 0.24;            // flaps run from here to the endplates
constexpr double kRearWingPylonHalfThickness = 0.012;

// Halo, cockpit and roll hoop.
constexpr double kHaloRadius = 0.032;
constexpr int kHaloSides = 12;
constexpr double kCockpitRimRadius = 0.022;
constexpr double kCameraHousingHeight = 0.05;      // the housing's top is dims.height
constexpr double kCameraHousingHalfLength = 0.08;  // along x
constexpr double kCameraHousingHalfWidth = 0.06;   // along y
constexpr double kRollHoopIntoHousing = 0.008;     // the hoop's top inside the housing
constexpr double kCameraDomeRadius = 0.03;         // sphere of the lens dome on the housing
constexpr double kCameraDomeBaseLatitude = 1.22;   // rad from the pole: the dome's foot
constexpr double kCameraDomeTopLatitude = 0.17;    // rad: the flat top (5 mm radius) at height

// ---------------------------------------------------------------------------------------------
// Materials.

enum MaterialId : int {
  kLiveryPrimary = 0,
  kLiverySecondary,
  kCarbon,
  kTyreRubber,
  kRimMetal,
  kHaloTitanium,
  kCockpitBlack,
  kCameraHousing,
  kRainLight,
  kSpokePaint,
};

std::vector<Material> MakeMaterials(const Eav24Options& options) {
  auto make = [](const char* name, const Eigen::Vector3f& color, float metallic, float roughness) {
    Material m;
    m.name = name;
    m.base_color = color;
    m.metallic = metallic;
    m.roughness = roughness;
    return m;
  };
  return {
      make("livery_primary", options.livery_primary, 0.0f, 0.4f),
      make("livery_secondary", options.livery_secondary, 0.0f, 0.4f),
      make("carbon", Eigen::Vector3f::Constant(0.03f), 0.0f, 0.35f),
      make("tyre", Eigen::Vector3f::Constant(0.02f), 0.0f, 0.9f),
      make("rim", Eigen::Vector3f::Constant(0.55f), 1.0f, 0.35f),
      make("halo", Eigen::Vector3f(0.45f, 0.45f, 0.47f), 1.0f, 0.4f),
      make("cockpit", Eigen::Vector3f::Constant(0.01f), 0.0f, 0.8f),
      make("camera_housing", Eigen::Vector3f::Constant(0.08f), 0.0f, 0.5f),
      make("rain_light", Eigen::Vector3f(0.8f, 0.02f, 0.02f), 0.0f, 0.3f),
      // Dark spokes on the bright rim: the wheel's turn shows (and blurs) in the image.
      make("spoke", Eigen::Vector3f::Constant(0.04f), 0.0f, 0.5f),
  };
}

// ---------------------------------------------------------------------------------------------
// Layout: the dimension table turned into positions.

struct Layout {
  explicit Layout(const Eav24Dimensions& d) : dims(d) {
    x_front = 0.5 * d.length;
    x_rear = -0.5 * d.length;
    x_front_axle = x_front - d.front_overhang;
    x_rear_axle = x_front_axle - d.wheelbase;
    const Eav24Dimensions nominal;
    nominal_front = 0.5 * nominal.length;
    nominal_front_axle = nominal_front - nominal.front_overhang;
    nominal_rear_axle = nominal_front_axle - nominal.wheelbase;
    nominal_rear = -0.5 * nominal.length;
  }

  // Maps an x drawn on the default car to this car.
  double X(double x_default) const {
    auto map = [x_default](double n0, double n1, double a0, double a1) {
      return a0 + (x_default - n0) * ((a1 - a0) / (n1 - n0));
    };
    if (x_default >= nominal_front_axle) {
      return map(nominal_front_axle, nominal_front, x_front_axle, x_front);
    }
    if (x_default >= nominal_rear_axle) {
      return map(nominal_rear_axle, nominal_front_axle, x_rear_axle, x_front_axle);
    }
    return map(nominal_rear, nominal_rear_axle, x_rear, x_rear_axle);
  }

  // Floor underside height at x (linear rake through the two ride heights).
  double FloorZ(double x) const {
    const double t = (x - x_front_axle) / (x_rear_axle - x_front_axle);
    return dims.ride_height_front + t * (dims.ride_height_rear - dims.ride_height_front);
  }

  Eav24Dimensions dims;
  double x_front = 0.0;  // front-wing endplates' leading edge, the box front
  double x_rear = 0.0;   // rear-wing endplates' trailing edge, the box rear
  double x_front_axle = 0.0;
  double x_rear_axle = 0.0;
  double nominal_front = 0.0, nominal_front_axle = 0.0, nominal_rear_axle = 0.0, nominal_rear = 0.0;
};

// ---------------------------------------------------------------------------------------------
// Body sections.

// Monotone piecewise-cubic interpolation (Fritsch and Carlson 1980): smooth, and no overshoot
// between the table's values.
class MonotoneCubic {
 public:
  MonotoneCubic(std::vector<double> xs, std::vector<double> ys)
      : xs_(std::move(xs)), ys_(std::move(ys)), slopes_(xs_.size(), 0.0) {
    const size_t n = xs_.size();
    std::vector<double> secant(n - 1);
    for (size_t k = 0; k + 1 < n; ++k) secant[k] = (ys_[k + 1] - ys_[k]) / (xs_[k + 1] - xs_[k]);
    slopes_[0] = secant[0];
    slopes_[n - 1] = secant[n - 2];
    for (size_t k = 1; k + 1 < n; ++k) {
      if (secant[k - 1] * secant[k] <= 0.0) continue;
      const double h0 = xs_[k] - xs_[k - 1];
      const double h1 = xs_[k + 1] - xs_[k];
      const double w0 = 2.0 * h1 + h0;
      const double w1 = h1 + 2.0 * h0;
      slopes_[k] = (w0 + w1) / (w0 / secant[k - 1] + w1 / secant[k]);
    }
  }

  double operator()(double x) const {
    const size_t n = xs_.size();
    if (x <= xs_[0]) return ys_[0];
    if (x >= xs_[n - 1]) return ys_[n - 1];
    const size_t k = std::upper_bound(xs_.begin(), xs_.end(), x) - xs_.begin() - 1;
    const double h = xs_[k + 1] - xs_[k];
    const double t = (x - xs_[k]) / h;
    const double t2 = t * t;
    const double t3 = t2 * t;
    return (2 * t3 - 3 * t2 + 1) * ys_[k] + (t3 - 2 * t2 + t) * h * slopes_[k] +
           (-2 * t3 + 3 * t2) * ys_[k + 1] + (t3 - t2) * h * slopes_[k + 1];
  }

 private:
  std::vector<double> xs_, ys_, slopes_;
};

// One cross-section of a lofted body, on the default car.
struct BodyStation {
  double x;  // m, default car
  double a;  // lateral: half-width (centre bodies) or inner y (sidepods)
  double b;  // outer y (sidepods); unused for centre bodies
  double z_bottom;
  double z_top;
};

// The stations interpolated smoothly along x.
class BodyProfile {
 public:
  explicit BodyProfile(std::span<const BodyStation> stations) : BodyProfile(Sorted(stations)) {}

  BodyStation At(double x) const { return {x, a_(x), b_(x), z_bottom_(x), z_top_(x)}; }

 private:
  explicit BodyProfile(const std::vector<BodyStation>& sorted)
      : a_(Column(sorted, &BodyStation::x), Column(sorted, &BodyStation::a)),
        b_(Column(sorted, &BodyStation::x), Column(sorted, &BodyStation::b)),
        z_bottom_(Column(sorted, &BodyStation::x), Column(sorted, &BodyStation::z_bottom)),
        z_top_(Column(sorted, &BodyStation::x), Column(sorted, &BodyStation::z_top)) {}

  static std::vector<BodyStation> Sorted(std::span<const BodyStation> stations) {
    std::vector<BodyStation> sorted(stations.begin(), stations.end());
    std::sort(sorted.begin(), sorted.end(),
              [](const BodyStation& l, const BodyStation& r) { return l.x < r.x; });
    return sorted;
  }
  static std::vector<double> Column(const std::vector<BodyStation>& stations,
                                    double BodyStation::*field) {
    std::vector<double> column;
    for (const BodyStation& s : stations) column.push_back(s.*field);
    return column;
  }

  MonotoneCubic a_, b_, z_bottom_, z_top_;
};

// Shape of a rounded cross-section: a superellipse per half, narrowed towards the top.
struct SectionShape {
  double exponent_bottom;  // 2 = ellipse; larger is boxier
  double exponent_top;
  double taper;  // the top is (1 - taper) times the bottom's width
};

double SignedPow(double v, double e) { return std::copysign(std::pow(std::abs(v), e), v); }

// `n` (even) points of a section with half extents (hu, hv) around the origin, u across and v
// up. The ring starts at the bottom centre and runs towards +u; it is mirror-symmetric in u
// exactly.
std::vector<Vector2d> SectionPoints(double hu, double hv, const SectionShape& shape, int n) {
  std::vector<Vector2d> points(n);
  const int half = n / 2;
  for (int k = 0; k <= half; ++k) {
    const double t = std::numbers::pi * k / half;
    const double c = -std::cos(t);
    const double exponent = c < 0.0 ? shape.exponent_bottom : shape.exponent_top;
    const double v = hv * SignedPow(c, 2.0 / exponent);
    double u = (k == 0 || k == half) ? 0.0 : hu * SignedPow(std::sin(t), 2.0 / exponent);
    u *= 1.0 - shape.taper * (v + hv) / (2.0 * hv);
    points[k] = Vector2d(u, v);
  }
  for (int k = half + 1; k < n; ++k) points[k] = Vector2d(-points[n - k].x(), points[n - k].y());
  return points;
}

// A section in the plane x = const: u along y, v along z.
Ring SectionRingYZ(double x, double y_center, double z_center, double hu, double hv,
                   const SectionShape& shape) {
  Ring ring;
  for (const Vector2d& p : SectionPoints(hu, hv, shape, kBodyRingPoints)) {
    ring.emplace_back(x, y_center + p.x(), z_center + p.y());
  }
  return ring;
}

// `n` values from x0 to x1, closer together near both ends.
std::vector<double> ClusteredSamples(double x0, double x1, int n) {
  std::vector<double> xs(n);
  for (int i = 0; i < n; ++i) {
    const double s = 0.5 * (1.0 - std::cos(std::numbers::pi * i / (n - 1)));
    xs[i] = x0 + s * (x1 - x0);
  }
  xs.front() = x0;
  xs.back() = x1;
  return xs;
}

// Lofts a centre body (symmetric about y = 0) through `profile` between two default-car x.
void AddCentreBody(MeshBuilder& builder, const Layout& layout, const BodyProfile& profile,
                   const SectionShape& shape, double x0, double x1, int num_rings) {
  std::vector<Ring> rings;
  for (double x : ClusteredSamples(x0, x1, num_rings)) {
    const BodyStation s = profile.At(x);
    rings.push_back(SectionRingYZ(layout.X(x), 0.0, 0.5 * (s.z_bottom + s.z_top), s.a,
                                  0.5 * (s.z_top - s.z_bottom), shape));
  }
  builder.AddLoft(rings);
}

// Extrusion of an (x, z) profile along y from y0 to y1.
void AddProfileAlongY(MeshBuilder& builder, const std::vector<Vector2d>& xz, double y0, double y1) {
  builder.AddExtrudedProfile(xz, Vector3d::Zero(), Vector3d::UnitX(), Vector3d::UnitZ(),
                             Vector3d::UnitY(), y0, y1);
}

// Extrusion of an (x, y) profile along z from z0 to z1.
void AddProfileAlongZ(MeshBuilder& builder, const std::vector<Vector2d>& xy, double z0, double z1) {
  builder.AddExtrudedProfile(xy, Vector3d::Zero(), Vector3d::UnitX(), Vector3d::UnitY(),
                             Vector3d::UnitZ(), z0, z1);
}

// A plan-view (x, y) outline: superellipse with half-length hx and half-width hy.
std::vector<Vector2d> PlanOutline(double x_center, double hx, double hy, double exponent,
                                  double taper, int n) {
  std::vector<Vector2d> outline;
  // Section u across (y), v along -x so the taper narrows the rear.
  for (const Vector2d& p : SectionPoints(hy, hx, {exponent, exponent, taper}, n)) {
    outline.emplace_back(x_center - p.y(), p.x());
  }
  return outline;
}

// ---------------------------------------------------------------------------------------------
// Wings.

// A wing element on the default car: an inverted (downforce) cambered NACA-style section.
struct WingElement {
  double x_le;       // leading edge, default car x
  double z_le;       // leading edge height (front wing absolute, rear wing below its top)
  double chord;      // m
  double angle_deg;  // chord line rises rearwards by this angle
  double thickness;  // max thickness / chord
  double camber;     // max camber / chord (bulging downwards)
};

// The element's closed (x, z) outline: upper surface from the trailing to the leading edge,
// then the lower surface back to the trailing edge.
std::vector<Vector2d> AerofoilOutline(double x_le, double z_le, const WingElement& e) {
  constexpr double kCamberPosition = 0.4;
  constexpr double kMinTrailingEdge = 0.001;  // m, total trailing-edge thickness
  const double te_extra = std::max(0.0, 0.5 * kMinTrailingEdge / e.chord - 0.0105 * e.thickness);
  auto half_thickness = [&](double s) {
    return 5.0 * e.thickness *
               (0.2969 * std::sqrt(s) - 0.1260 * s - 0.3516 * s * s + 0.2843 * s * s * s -
                0.1015 * s * s * s * s) +
           te_extra * s;
  };
  auto camber = [&](double s) {
    const double p = kCamberPosition;
    return s < p ? e.camber / (p * p) * (2 * p * s - s * s)
                 : e.camber / ((1 - p) * (1 - p)) * (1 - 2 * p + 2 * p * s - s * s);
  };
  const double angle = e.angle_deg * std::numbers::pi / 180.0;
  const Vector2d along(-std::cos(angle), std::sin(angle));  // leading to trailing edge
  const Vector2d up(std::sin(angle), std::cos(angle));
  const Vector2d le(x_le, z_le);
  auto point = [&](double s, double h) { return Vector2d(le + e.chord * (s * along + h * up)); };

  const int n = kAerofoilPointsPerSide;
  std::vector<Vector2d> outline;
  for (int i = n; i >= 1; --i) {  // upper (car up) surface, trailing to leading edge
    const double s = 0.5 * (1.0 - std::cos(std::numbers::pi * i / n));
    outline.push_back(point(s, half_thickness(s) - camber(s)));
  }
  outline.push_back(le);
  for (int i = 1; i <= n; ++i) {  // lower surface, leading to trailing edge
    const double s = 0.5 * (1.0 - std::cos(std::numbers::pi * i / n));
    outline.push_back(point(s, -half_thickness(s) - camber(s)));
  }
  return outline;
}

void AddFrontWing(MeshBuilder& builder, const Layout& layout) {
  const double half_span = 0.5 * layout.dims.front_wing_span;
  const double inner_face = half_span - kEndplateThickness;
  const double element_end = half_span - 0.5 * kEndplateThickness;  // inside the endplate
  constexpr WingElement kMainPlane = {2.60, 0.070, 0.34, 5.0, 0.06, 0.05};
  constexpr WingElement kFlaps[] = {
      {2.30, 0.118, 0.21, 20.0, 0.08, 0.06},
      {2.16, 0.190, 0.12, 38.0, 0.09, 0.05},
  };

  builder.BeginPart("front_wing_main_plane", kCarbon);
  AddProfileAlongY(builder, AerofoilOutline(layout.X(kMainPlane.x_le), kMainPlane.z_le, kMainPlane),
                   -element_end, element_end);

  builder.BeginPart("front_wing_flap_left", kLiverySecondary);
  for (const WingElement& flap : kFlaps) {
    AddProfileAlongY(builder, AerofoilOutline(layout.X(flap.x_le), flap.z_le, flap),
                     kFrontFlapInnerY, element_end);
  }
  builder.MirrorPartY("front_wing_flap_left", "front_wing_flap_right");

  // Side view of the endplate; its top front corner is the keypoint.
  const std::vector<Vector2d> endplate = {
      {layout.x_front, kFrontWingEndplateTopFront},
      {layout.X(2.30), 0.255},
      {layout.X(2.045), 0.300},
      {layout.X(2.04), 0.200},
      {layout.X(2.06), 0.035},
      {layout.X(2.58), 0.032},
      {layout.x_front - 0.008, 0.060},
  };
  builder.BeginPart("front_wing_endplate_left", kLiveryPrimary);
  AddProfileAlongY(builder, endplate, inner_face, half_span);
  builder.MirrorPartY("front_wing_endplate_left", "front_wing_endplate_right");
}

void AddRearWing(MeshBuilder& builder, const Layout& layout) {
  const double top = layout.dims.rear_wing_top;
  const double half_span = 0.5 * layout.dims.rear_wing_span;
  const double inner_face = half_span - kEndplateThickness;
  const double element_end = half_span - 0.5 * kEndplateThickness;
  // z_le below the endplates' top.
  constexpr WingElement kMainPlane = {-2.17, -0.215, 0.30, 10.0, 0.12, 0.06};
  constexpr WingElement kFlap = {-2.42, -0.158, 0.19, 40.0, 0.10, 0.05};

  builder.BeginPart("rear_wing_main_plane", kCarbon);
  AddProfileAlongY(builder,
                   AerofoilOutline(layout.X(kMainPlane.x_le), top + kMainPlane.z_le, kMainPlane),
                   -element_end, element_end);
  builder.BeginPart("rear_wing_flap", kLiverySecondary);
  AddProfileAlongY(builder, AerofoilOutline(layout.X(kFlap.x_le), top + kFlap.z_le, kFlap),
                   -element_end, element_end);

  // Side view of the endplate; its top rear corner is the keypoint.
  const std::vector<Vector2d> endplate = {
      {layout.x_rear, top},          {layout.X(-2.11), top - 0.03}, {layout.X(-2.09), top - 0.26},
      {layout.X(-2.13), top - 0.38}, {layout.X(-2.42), top - 0.47}, {layout.x_rear, top - 0.42},
  };
  builder.BeginPart("rear_wing_endplate_left", kLiveryPrimary);
  AddProfileAlongY(builder, endplate, inner_face, half_span);
  builder.MirrorPartY("rear_wing_endplate_left", "rear_wing_endplate_right");

  // Central pylon from the crash structure up into the main plane.
  builder.BeginPart("rear_wing_pylon", kCarbon);
  AddProfileAlongY(builder,
                   {{layout.X(-2.10), 0.28},
                    {layout.X(-2.23), top - 0.212},
                    {layout.X(-2.32), top - 0.205},
                    {layout.X(-2.25), 0.28}},
                   -kRearWingPylonHalfThickness, kRearWingPylonHalfThickness);
}

// ---------------------------------------------------------------------------------------------
// Wheels and suspension.

// A solid cylinder around an axle (along y) through (x, z), from y0 to y1.
void AddAxleCylinder(MeshBuilder& builder, double x, double z, double y0, double y1, double radius,
                     int segments) {
  builder.AddCylinder(Vector3d(x, 0.5 * (y0 + y1), z), Vector3d::UnitY(), radius, 0.5 * (y1 - y0),
                      segments);
}

struct Corner {
  const char* name;  // "front" / "rear"
  double x_axle;
  double track;
  double tyre_diameter;
  double tyre_width;
};

// The left wheel of `corner`: tyre and rim (disc, spokes and hub nut).
void AddLeftWheel(MeshBuilder& builder, const Corner& corner, int segments) {
  const double radius = 0.5 * corner.tyre_diameter;
  const double inner_radius = kTyreInnerRadiusRatio * radius;
  const double half_width = 0.5 * corner.tyre_width;
  const double y_center = 0.5 * corner.track;
  const double y_outer = y_center + half_width;
  const Vector3d center(corner.x_axle, y_center, radius);

  // Tyre profile (radius, offset along +y from the centre plane), with rounded shoulders.
  std::vector<Vector2d> profile;
  const double rs = kTyreShoulderRadius;
  profile.emplace_back(inner_radius, half_width);
  // Shoulder arc point i of 0..3 from the sidewall (i = 0) to the tread (i = 3); the end points
  // are set exactly so the tread touches z = 0 and the sidewall lies at the tyre's width.
  auto shoulder = [&](int i, double side) {
    const double psi = 0.5 * std::numbers::pi * i / 3;
    const double r = i == 3 ? radius : radius - rs + rs * std::sin(psi);
    const double a = i == 0 ? half_width : half_width - rs + rs * std::cos(psi);
    return Vector2d(r, side * a);
  };
  for (int i = 0; i <= 3; ++i) profile.push_back(shoulder(i, 1.0));
  for (int i = 3; i >= 0; --i) profile.push_back(shoulder(i, -1.0));
  profile.emplace_back(inner_radius, -half_width);
  builder.BeginPart(std::string("tyre_") + corner.name + "_left", kTyreRubber);
  builder.AddRevolved(center, Vector3d::UnitY(), profile, segments);

  builder.BeginPart(std::string("rim_") + corner.name + "_left", kRimMetal);
  const double rim_face = y_outer - kRimRecess;
  AddAxleCylinder(builder, corner.x_axle, radius, y_center - half_width + kRimRecess, rim_face,
                  inner_radius + kRimOverlap, segments);
  builder.BeginPart(std::string("spokes_") + corner.name + "_left", kSpokePaint);
  for (int j = 0; j < kNumSpokes; ++j) {
    const double psi = 2.0 * std::numbers::pi * (j + 0.5) / kNumSpokes;
    const Vector3d radial(std::sin(psi), 0.0, -std::cos(psi));
    const Vector3d tangential = Vector3d::UnitY().cross(radial);
    const double r0 = kHubNutRadius;
    const double r1 = inner_radius;
    Eigen::Matrix3d axes;
    axes << radial, tangential, Vector3d::UnitY();
    const Vector3d spoke_center =
        Vector3d(corner.x_axle, rim_face, radius) + 0.5 * (r0 + r1) * radial;
    builder.AddBox(spoke_center, axes, Vector3d(0.5 * (r1 - r0), kSpokeHalfWidth, kSpokeProud));
  }
  builder.BeginPart(std::string("hub_") + corner.name + "_left", kRimMetal);
  AddAxleCylinder(builder, corner.x_axle, radius, y_outer - kHubNutDepth, y_outer, kHubNutRadius,
                  std::max(16, segments / 4));
}

// Wishbones, push rod and steering or toe link of the left corner: tubes from the chassis
// pick-ups to the upright inside the rim.
void AddLeftSuspension(MeshBuilder& builder, const Corner& corner, bool front) {
  // The upright pick-ups are drawn for a 0.62 m tyre and scale with the tyre's radius.
  constexpr double kDefaultTyreRadius = 0.31;
  const double radius = 0.5 * corner.tyre_diameter;
  const double scale = radius / kDefaultTyreRadius;
  const double y_upright = 0.5 * corner.track - 0.5 * corner.tyre_width + kUprightInset;
  struct Arm {
    double chassis[3];  // dx from the axle, y, z
    double upright[3];  // dx from the axle, dy from y_upright, dz from the wheel centre
  };
  static constexpr Arm kFrontArms[] = {
      {{0.26, 0.10, 0.37}, {0.0, 0.0, 0.12}},       // upper wishbone, front leg
      {{-0.24, 0.13, 0.43}, {0.0, 0.0, 0.12}},      // upper wishbone, rear leg
      {{0.30, 0.09, 0.18}, {0.0, 0.0, -0.12}},      // lower wishbone, front leg
      {{-0.26, 0.13, 0.17}, {0.0, 0.0, -0.12}},     // lower wishbone, rear leg
      {{-0.08, 0.12, 0.42}, {0.01, -0.02, -0.11}},  // push rod
      {{0.12, 0.09, 0.29}, {0.12, 0.0, -0.01}},     // track rod
  };
  static constexpr Arm kRearArms[] = {
      {{0.30, 0.14, 0.40}, {0.0, 0.0, 0.13}},      // upper wishbone, front leg
      {{-0.14, 0.12, 0.38}, {0.0, 0.0, 0.13}},     // upper wishbone, rear leg
      {{0.36, 0.15, 0.13}, {0.0, 0.0, -0.14}},     // lower wishbone, front leg
      {{-0.16, 0.11, 0.17}, {0.0, 0.0, -0.14}},    // lower wishbone, rear leg
      {{0.10, 0.13, 0.38}, {0.02, -0.02, -0.12}},  // push rod
      {{-0.15, 0.11, 0.27}, {-0.13, 0.0, -0.03}},  // toe link
  };
  builder.BeginPart(std::string("suspension_") + corner.name + "_left", kCarbon);
  TubeOptions tube;
  tube.sides = kArmSides;
  const double x = corner.x_axle;
  for (const Arm& arm :
       front ? std::span<const Arm>(kFrontArms) : std::span<const Arm>(kRearArms)) {
    const Vector3d a(x + arm.chassis[0], arm.chassis[1], arm.chassis[2]);
    const Vector3d b(x + scale * arm.upright[0], y_upright + arm.upright[1],
                     radius + scale * arm.upright[2]);
    builder.AddTube({a, b}, kArmRadius, tube);
  }
}

void AddWheelsAndSuspension(MeshBuilder& builder, const Layout& layout, int segments) {
  const Eav24Dimensions& d = layout.dims;
  const Corner front = {"front", layout.x_front_axle, d.front_track, d.front_tyre_diameter,
                        d.front_tyre_width};
  const Corner rear = {"rear", layout.x_rear_axle, d.rear_track, d.rear_tyre_diameter,
                       d.rear_tyre_width};
  for (const Corner* corner : {&front, &rear}) {
    const std::string side = std::string("suspension_") + corner->name;
    AddLeftSuspension(builder, *corner, corner == &front);
    builder.MirrorPartY(side + "_left", side + "_right");
  }
  for (const Corner* corner : {&front, &rear}) {
    AddLeftWheel(builder, *corner, segments);
    for (const char* part : {"tyre_", "rim_", "spokes_", "hub_"}) {
      const std::string name = std::string(part) + corner->name;
      builder.MirrorPartY(name + "_left", name + "_right");
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Body.

// Nose and monocoque: half-width, bottom and top of the tub from the nose tip to behind the
// cockpit (default car x).
constexpr BodyStation kTubStations[] = {
    {2.545, 0.016, 0, 0.068, 0.128}, {2.53, 0.035, 0, 0.060, 0.150},
    {2.50, 0.070, 0, 0.058, 0.195},  {2.40, 0.095, 0, 0.068, 0.250},
    {2.20, 0.120, 0, 0.095, 0.320},  {2.00, 0.140, 0, 0.120, 0.385},
    {1.80, 0.160, 0, 0.140, 0.440},  {1.55, 0.190, 0, 0.145, 0.495},
    {1.30, 0.225, 0, 0.130, 0.540},  {1.00, 0.275, 0, 0.090, 0.585},
    {0.75, 0.320, 0, 0.055, 0.615},  {0.40, 0.370, 0, 0.045, 0.630},
    {0.00, 0.385, 0, 0.045, 0.635},  {-0.25, 0.365, 0, 0.045, 0.640},
    {-0.45, 0.300, 0, 0.045, 0.640},
};
constexpr double kNoseTipX = 2.545;
constexpr double kNoseEndX = 1.55;  // the nose part ends at the front bulkhead
constexpr double kTubEndX = -0.45;
constexpr SectionShape kTubShape = {4.0, 3.2, 0.25};

// Engine cover from behind the cockpit to the gearbox.
constexpr BodyStation kEngineCoverStations[] = {
    {-0.02, 0.280, 0, 0.050, 0.620}, {-0.30, 0.310, 0, 0.050, 0.760},
    {-0.55, 0.290, 0, 0.050, 0.740}, {-0.85, 0.240, 0, 0.060, 0.640},
    {-1.15, 0.180, 0, 0.080, 0.530}, {-1.45, 0.140, 0, 0.110, 0.450},
    {-1.75, 0.110, 0, 0.140, 0.390}, {-1.90, 0.090, 0, 0.160, 0.360},
};
constexpr SectionShape kEngineCoverShape = {4.0, 2.2, 0.55};

// Sidepods (left): inner y, outer y, bottom, top. The first two stations undercut the inlet.
constexpr BodyStation kSidepodStations[] = {
    {0.56, 0.30, 0.655, 0.240, 0.500},  {0.52, 0.30, 0.675, 0.045, 0.510},
    {0.30, 0.30, 0.700, 0.045, 0.520},  {0.00, 0.30, 0.690, 0.045, 0.500},
    {-0.35, 0.29, 0.630, 0.045, 0.450}, {-0.70, 0.27, 0.530, 0.045, 0.360},
    {-0.95, 0.25, 0.440, 0.045, 0.270}, {-1.10, 0.23, 0.380, 0.045, 0.200},
};
constexpr SectionShape kSidepodShape = {6.0, 2.8, 0.2};

// Gearbox and rear crash structure.
constexpr BodyStation kGearboxStations[] = {
    {-0.95, 0.170, 0, 0.100, 0.400},
    {-1.40, 0.155, 0, 0.120, 0.390},
    {-1.90, 0.120, 0, 0.150, 0.360},
};
constexpr BodyStation kCrashStructureStations[] = {
    {-1.88, 0.100, 0, 0.170, 0.360},
    {-2.10, 0.080, 0, 0.210, 0.340},
    {-2.36, 0.050, 0, 0.245, 0.315},
};
constexpr SectionShape kBoxyShape = {5.0, 5.0, 0.1};

void AddTub(MeshBuilder& builder, const Layout& layout) {
  const BodyProfile tub(kTubStations);
  builder.BeginPart("nose", kLiveryPrimary);
  AddCentreBody(builder, layout, tub, kTubShape, kNoseTipX, kNoseEndX, 16);
  builder.BeginPart("monocoque", kLiveryPrimary);
  AddCentreBody(builder, layout, tub, kTubShape, kNoseEndX, kTubEndX, 18);
}

// Cockpit opening (a dark insert), its padded rim and the halo.
void AddCockpitAndHalo(MeshBuilder& builder, const Layout& layout) {
  constexpr double kFront = 0.66, kRear = -0.10;  // opening, default car x
  constexpr double kHalfWidth = 0.235;
  constexpr double kBottom = 0.50, kTop = 0.636;
  const double x_front = layout.X(kFront);
  const double x_rear = layout.X(kRear);
  const double x_center = 0.5 * (x_front + x_rear);
  const double half_length = 0.5 * (x_front - x_rear);

  builder.BeginPart("cockpit", kCockpitBlack);
  AddProfileAlongZ(builder, PlanOutline(x_center, half_length, kHalfWidth, 3.0, 0.0, 32), kBottom,
                   kTop);

  builder.BeginPart("cockpit_rim", kCarbon);
  std::vector<Vector3d> rim_path;
  for (const Vector2d& p :
       PlanOutline(x_center, half_length + 0.01, kHalfWidth + 0.01, 3.0, 0.0, 48)) {
    rim_path.emplace_back(p.x(), p.y(), kTop - 0.01);
  }
  TubeOptions rim;
  rim.sides = 8;
  rim.closed_loop = true;
  rim.up = Vector3d::UnitZ();
  builder.AddTube(rim_path, kCockpitRimRadius, rim);

  // Halo: the left half of the hoop from its rear mount up and around to the front apex, then
  // mirrored, and the centre pillar down to the tub ahead of the cockpit.
  constexpr double kMountX = -0.12, kMountY = 0.26;
  constexpr double kMountZ = 0.58, kHoopZ = 0.805, kApexZ = 0.790;
  constexpr double kApexX = 0.44;
  constexpr double kPillarFootX = 0.78, kPillarFootZ = 0.56;
  constexpr double kHoopExponent = 2.5;
  // The rear legs lean back from the hoop down to the mounts.
  std::vector<Vector3d> path = {
      {layout.X(kMountX - 0.10), kMountY + 0.01, kMountZ},
      {layout.X(kMountX - 0.05), kMountY + 0.005, 0.5 * (kMountZ + kHoopZ)},
  };
  constexpr int kHoopPoints = 10;
  for (int j = 0; j <= kHoopPoints; ++j) {
    const double phi = 0.5 * std::numbers::pi * (1.0 - static_cast<double>(j) / kHoopPoints);
    const double x = kMountX + (kApexX - kMountX) * std::pow(std::cos(phi), 2.0 / kHoopExponent);
    const double y =
        j == kHoopPoints ? 0.0 : kMountY * std::pow(std::sin(phi), 2.0 / kHoopExponent);
    const double z = kHoopZ + (kApexZ - kHoopZ) * (x - kMountX) / (kApexX - kMountX);
    path.emplace_back(layout.X(x), y, z);
  }
  // Chaikin corner cutting, keeping both ends, rounds the bend from the mount into the hoop.
  for (int iteration = 0; iteration < 3; ++iteration) {
    std::vector<Vector3d> smooth = {path.front()};
    for (size_t i = 0; i + 1 < path.size(); ++i) {
      smooth.push_back(0.75 * path[i] + 0.25 * path[i + 1]);
      smooth.push_back(0.25 * path[i] + 0.75 * path[i + 1]);
    }
    smooth.push_back(path.back());
    path = smooth;
  }
  path.back().y() = 0.0;
  builder.BeginPart("halo", kHaloTitanium);
  const MeshBuilder::Mark half = builder.CurrentMark();
  TubeOptions tube;
  tube.sides = kHaloSides;
  builder.AddTube(path, kHaloRadius, tube);
  builder.AddMirrorY(half);
  builder.AddTube(
      {{layout.X(kApexX - 0.02), 0.0, kApexZ + 0.005},
       {layout.X(0.5 * (kApexX + kPillarFootX)), 0.0, 0.5 * (kApexZ + kPillarFootZ) + 0.03},
       {layout.X(kPillarFootX), 0.0, kPillarFootZ}},
      kHaloRadius * 0.9, tube);
}

// Engine cover with its fin, roll hoop with the intake, and the top-camera housing.
// Returns the x of the camera housing's centre.
double AddEngineCoverAndRollHoop(MeshBuilder& builder, const Layout& layout) {
  const BodyProfile cover(kEngineCoverStations);
  builder.BeginPart("engine_cover", kLiveryPrimary);
  AddCentreBody(builder, layout, cover, kEngineCoverShape, -0.02, -1.90, 24);

  // Fin: a thin plate on the cover's spine from the roll hoop back.
  builder.BeginPart("engine_fin", kLiverySecondary);
  {
    constexpr double kFinFront = -0.42, kFinRear = -1.50;
    constexpr double kTopFront = 0.84, kTopRear = 0.50;
    constexpr int kN = 8;
    std::vector<Vector2d> outline;
    for (int i = 0; i <= kN; ++i) {
      const double t = static_cast<double>(i) / kN;
      const double x = kFinFront + t * (kFinRear - kFinFront);
      outline.emplace_back(layout.X(x), kTopFront + t * (kTopRear - kTopFront));
    }
    for (int i = kN; i >= 0; --i) {
      const double x = kFinFront + (kFinRear - kFinFront) * i / kN;
      outline.emplace_back(layout.X(x), cover.At(x).z_top - 0.03);
    }
    AddProfileAlongY(builder, outline, -0.5 * kFinThickness, 0.5 * kFinThickness);
  }

  // Roll hoop: horizontal teardrop sections rising out of the tub and cover, leaning back.
  const double z_top = layout.dims.height - kCameraHousingHeight + kRollHoopIntoHousing;
  constexpr double kBottomZ = 0.60;
  constexpr double kCenterX = -0.36, kLean = 0.04;
  constexpr double kHalfLengthBottom = 0.17, kHalfLengthTop = 0.085;
  constexpr double kHalfWidthBottom = 0.14, kHalfWidthTop = 0.075;
  constexpr SectionShape kHoopShape = {2.2, 2.2, 0.45};
  auto hoop_at = [&](double z, double& x_center, double& half_length, double& half_width) {
    const double t = (z - kBottomZ) / (z_top - kBottomZ);
    x_center = layout.X(kCenterX) - kLean * t;
    half_length = kHalfLengthBottom + t * (kHalfLengthTop - kHalfLengthBottom);
    half_width = kHalfWidthBottom + t * (kHalfWidthTop - kHalfWidthBottom);
  };
  builder.BeginPart("roll_hoop", kLiveryPrimary);
  std::vector<Ring> rings;
  for (double z : ClusteredSamples(kBottomZ, z_top, 8)) {
    double xc, hl, hw;
    hoop_at(z, xc, hl, hw);
    Ring ring;
    for (const Vector2d& p : SectionPoints(hw, hl, kHoopShape, kBodyRingPoints)) {
      ring.emplace_back(xc - p.y(), p.x(), z);
    }
    rings.push_back(ring);
  }
  builder.AddLoft(rings);

  // Intake: a dark oval standing proud of the hoop's front face.
  builder.BeginPart("roll_hoop_intake", kCockpitBlack);
  {
    constexpr double kIntakeZ = 0.835, kIntakeHalfHeight = 0.045, kIntakeHalfWidth = 0.055;
    double xc, hl, hw;
    hoop_at(kIntakeZ, xc, hl, hw);
    const double x_face = xc + hl + 0.008;
    std::vector<Ring> intake;
    for (double x : {x_face - 0.05, x_face}) {
      intake.push_back(
          SectionRingYZ(x, 0.0, kIntakeZ, kIntakeHalfWidth, kIntakeHalfHeight, {3.0, 3.0, 0.0}));
    }
    builder.AddLoft(intake);
  }

  // Top-camera housing on the hoop: a rounded block carrying the camera's lens dome. The
  // keypoint is the centre of the dome's small flat top, at the car's height. A dome, not a
  // flat lid: from a camera a little lower than the housing (the usual case, 0.66 m vs
  // 0.96 m) the top of a rounded housing is seen at a grazing angle, the top face of a flat
  // one not at all (see docs/labels.md).
  double x_camera, hl, hw;
  hoop_at(z_top, x_camera, hl, hw);
  builder.BeginPart("top_camera_housing", kCameraHousing);
  const double top = layout.dims.height;
  const double dome_centre_z = top - kCameraDomeRadius * std::cos(kCameraDomeTopLatitude);
  const double dome_base_z = dome_centre_z + kCameraDomeRadius * std::cos(kCameraDomeBaseLatitude);
  AddProfileAlongZ(
      builder,
      PlanOutline(x_camera, kCameraHousingHalfLength, kCameraHousingHalfWidth, 5.0, 0.0, 32),
      top - kCameraHousingHeight, dome_base_z + 0.002);
  std::vector<Ring> dome;
  constexpr int kDomeRings = 6;
  for (int r = 0; r < kDomeRings; ++r) {
    const double latitude =
        kCameraDomeBaseLatitude +
        (kCameraDomeTopLatitude - kCameraDomeBaseLatitude) * r / (kDomeRings - 1);
    Ring ring;
    for (int k = 0; k < 24; ++k) {
      const double phi = 2.0 * std::numbers::pi * k / 24;
      const double radius = kCameraDomeRadius * std::sin(latitude);
      ring.emplace_back(x_camera + radius * std::cos(phi), radius * std::sin(phi),
                        dome_centre_z + kCameraDomeRadius * std::cos(latitude));
    }
    dome.push_back(std::move(ring));
  }
  builder.AddLoft(dome);
  return x_camera;
}

void AddSidepodsAndMirrors(MeshBuilder& builder, const Layout& layout) {
  const BodyProfile pod(kSidepodStations);
  builder.BeginPart("sidepod_left", kLiveryPrimary);
  std::vector<Ring> rings;
  for (double x : ClusteredSamples(0.56, -1.10, 18)) {
    const BodyStation s = pod.At(x);
    rings.push_back(SectionRingYZ(layout.X(x), 0.5 * (s.a + s.b), 0.5 * (s.z_bottom + s.z_top),
                                  0.5 * (s.b - s.a), 0.5 * (s.z_top - s.z_bottom), kSidepodShape));
  }
  builder.AddLoft(rings);
  builder.MirrorPartY("sidepod_left", "sidepod_right");

  // Inlet: a dark panel just proud of the sidepod's front face.
  builder.BeginPart("sidepod_inlet_left", kCockpitBlack);
  {
    const BodyStation s = pod.At(0.56);
    const double x = layout.X(0.56);
    std::vector<Ring> inlet;
    for (double xi : {x - 0.02, x + 0.005}) {
      inlet.push_back(SectionRingYZ(xi, 0.5 * (s.a + s.b), 0.5 * (s.z_bottom + s.z_top),
                                    0.5 * (s.b - s.a) - 0.02, 0.5 * (s.z_top - s.z_bottom) - 0.02,
                                    kSidepodShape));
    }
    builder.AddLoft(inlet);
  }
  builder.MirrorPartY("sidepod_inlet_left", "sidepod_inlet_right");

  // Mirror: a housing on a stalk from the sidepod's top.
  builder.BeginPart("mirror_left", kLiveryPrimary);
  TubeOptions stalk;
  stalk.sides = 8;
  builder.AddTube({{layout.X(0.46), 0.44, 0.48}, {layout.X(0.52), 0.50, 0.60}}, 0.012, stalk);
  builder.AddAlignedBox(Vector3d(layout.X(0.52) - 0.025, 0.44, 0.585),
                        Vector3d(layout.X(0.52) + 0.025, 0.56, 0.645));
  builder.MirrorPartY("mirror_left", "mirror_right");
}

// Floor between the axles (raked), diffuser, gearbox, crash structure and rain light.
void AddFloorAndRear(MeshBuilder& builder, const Layout& layout) {
  // Plan outline of the floor's left half, front to rear (default car x, y).
  constexpr double kFloorOutline[][2] = {
      {1.36, 0.18}, {1.26, 0.42},  {1.12, 0.64},  {0.95, 0.71},
      {0.40, 0.73}, {-0.40, 0.71}, {-0.80, 0.62}, {-1.00, 0.56},
  };
  std::vector<Vector2d> left = {{layout.x_front_axle, 0.16}};
  for (const auto& p : kFloorOutline) left.emplace_back(layout.X(p[0]), p[1]);
  left.emplace_back(layout.x_rear_axle, 0.55);
  std::vector<Vector2d> outline = left;
  for (auto it = left.rbegin(); it != left.rend(); ++it) outline.emplace_back(it->x(), -it->y());
  std::vector<Ring> rings(2);
  for (const Vector2d& p : outline) {
    const double z = layout.FloorZ(p.x());
    rings[0].emplace_back(p.x(), p.y(), z);
    rings[1].emplace_back(p.x(), p.y(), z + kFloorThickness);
  }
  builder.BeginPart("floor", kCarbon);
  builder.AddLoft(rings);

  // Diffuser: a ramp rising behind the rear axle with four fences.
  const double x0 = layout.x_rear_axle + 0.02;
  const double x1 = layout.X(-1.85);
  const double z0 = layout.dims.ride_height_rear;
  constexpr double kExitZ = 0.20, kHalfWidth = 0.52;
  builder.BeginPart("diffuser", kCarbon);
  AddProfileAlongY(
      builder, {{x0, z0}, {x1, kExitZ}, {x1, kExitZ + kFloorThickness}, {x0, z0 + kFloorThickness}},
      -kHalfWidth, kHalfWidth);
  for (double y : {-0.50, -0.26, 0.26, 0.50}) {
    AddProfileAlongY(builder,
                     {{x0 + 0.02, z0}, {x1, kExitZ}, {x1, kExitZ + 0.10}, {x0 - 0.15, z0 + 0.06}},
                     y - 0.004, y + 0.004);
  }

  builder.BeginPart("gearbox", kCarbon);
  AddCentreBody(builder, layout, BodyProfile(kGearboxStations), kBoxyShape, -0.95, -1.90, 8);
  builder.BeginPart("rear_crash_structure", kCarbon);
  AddCentreBody(builder, layout, BodyProfile(kCrashStructureStations), kBoxyShape, -1.88, -2.36, 8);
  builder.BeginPart("rain_light", kRainLight);
  const double x_light = layout.X(-2.36);
  builder.AddAlignedBox(Vector3d(x_light - 0.025, -0.035, 0.255),
                        Vector3d(x_light + 0.005, 0.035, 0.305));
}

void Require(bool condition, const std::string& what, const char* message) {
  if (!condition) throw std::invalid_argument(what + ": " + message);
}

}  // namespace

void Eav24Dimensions::Check() const {
  const std::string what = "Eav24Dimensions";
  for (double v :
       {length, width, height, wheelbase, front_tyre_diameter, front_tyre_width, rear_tyre_diameter,
        rear_tyre_width, front_track, rear_track, front_overhang, front_wing_span, rear_wing_span,
        rear_wing_top, ride_height_front, ride_height_rear}) {
    Require(std::isfinite(v) && v > 0.0, what, "every dimension must be positive and finite");
  }
  Require(length <= 10.0 && width <= 4.0 && height <= 2.0, what,
          "length, width or height implausibly large (metres expected)");
  Require(front_track > front_tyre_width, what, "front_track must exceed front_tyre_width");
  Require(rear_track > rear_tyre_width, what, "rear_track must exceed rear_tyre_width");
  // The floor and body between the wheels are up to 1.10 m wide.
  Require(front_track - front_tyre_width >= 1.12 && rear_track - rear_tyre_width >= 1.12, what,
          "the tyres' inner faces must be at least 1.12 m apart (the body sits between them)");
  Require(std::abs(rear_track + rear_tyre_width - width) <= 1e-3, what,
          "width must equal rear_track + rear_tyre_width (the car is widest over the rear tyres)");
  Require(front_track + front_tyre_width <= width, what,
          "the front tyres must not stick out beyond width");
  Require(front_wing_span <= width && rear_wing_span <= width, what,
          "the wing spans must not exceed width");
  Require(front_wing_span >= 0.8 && rear_wing_span >= 0.6, what,
          "the wings must span the nose (0.8 m) and the rear body (0.6 m)");
  Require(front_tyre_diameter < height && rear_tyre_diameter < height, what,
          "the tyres must be lower than height");
  Require(height >= 0.9, what, "height (top of the roll hoop housing) must be at least 0.9 m");
  Require(rear_wing_top <= height && rear_wing_top >= 0.8, what,
          "rear_wing_top must lie between 0.8 m and height");
  Require(ride_height_front < 0.1 && ride_height_rear < 0.1, what,
          "ride heights must be below 0.1 m");
  Require(front_overhang >= 0.5 * front_tyre_diameter + 0.3, what,
          "front_overhang must leave room for the front wing ahead of the tyres");
  Require(wheelbase >= 0.5 * (front_tyre_diameter + rear_tyre_diameter) + 1.5, what,
          "wheelbase too short for the cockpit and sidepods");
  Require(rear_overhang() >= 0.5 * rear_tyre_diameter + 0.5, what,
          "rear overhang (length - wheelbase - front_overhang) too short for the rear wing");
}

void Eav24Options::Check() const {
  dims.Check();
  if (wheel_segments < 16 || wheel_segments > 1024) {
    throw std::invalid_argument("Eav24Options: wheel_segments must be in [16, 1024]");
  }
  for (const Eigen::Vector3f& color : {livery_primary, livery_secondary}) {
    if (!color.allFinite() || color.minCoeff() < 0.0f || color.maxCoeff() > 1.0f) {
      throw std::invalid_argument("Eav24Options: livery colours must be linear RGB in [0, 1]");
    }
  }
}

CarAsset BuildEav24(const Eav24Options& options) {
  options.Check();
  const Layout layout(options.dims);
  const Eav24Dimensions& d = options.dims;

  MeshBuilder builder;
  AddTub(builder, layout);
  AddCockpitAndHalo(builder, layout);
  const double x_camera = AddEngineCoverAndRollHoop(builder, layout);
  AddSidepodsAndMirrors(builder, layout);
  AddFloorAndRear(builder, layout);
  AddFrontWing(builder, layout);
  AddRearWing(builder, layout);
  AddWheelsAndSuspension(builder, layout, options.wheel_segments);
  BuiltMesh built = builder.Finish();

  CarAsset asset;
  asset.name = "eav24";
  asset.mesh = std::move(built.mesh);
  asset.parts = std::move(built.parts);
  asset.materials = MakeMaterials(options);

  auto wheel = [](double x, double track, double tyre_diameter, double tyre_width) {
    return Vector3d(x, 0.5 * track + 0.5 * tyre_width, 0.5 * tyre_diameter);
  };
  auto mirrored = [](const Vector3d& p) { return Vector3d(p.x(), -p.y(), p.z()); };
  const Vector3d front_left =
      wheel(layout.x_front_axle, d.front_track, d.front_tyre_diameter, d.front_tyre_width);
  const Vector3d rear_left =
      wheel(layout.x_rear_axle, d.rear_track, d.rear_tyre_diameter, d.rear_tyre_width);
  const Vector3d front_wing_left(layout.x_front, 0.5 * d.front_wing_span,
                                 kFrontWingEndplateTopFront);
  const Vector3d rear_wing_left(layout.x_rear, 0.5 * d.rear_wing_span, d.rear_wing_top);
  asset.keypoints = {front_left,
                     mirrored(front_left),
                     rear_left,
                     mirrored(rear_left),
                     Vector3d(x_camera, 0.0, d.height),
                     front_wing_left,
                     mirrored(front_wing_left),
                     rear_wing_left,
                     mirrored(rear_wing_left)};

  const Eigen::AlignedBox3d box = MeshBounds(asset.mesh);
  const Vector3d size = box.sizes();
  asset.dims = {size.x(), size.y(), size.z()};
  return asset;
}

const std::array<std::string, kNumKeypoints>& Eav24KeypointParts() {
  static const std::array<std::string, kNumKeypoints> kParts = {"hub_front_left",
                                                                "hub_front_right",
                                                                "hub_rear_left",
                                                                "hub_rear_right",
                                                                "top_camera_housing",
                                                                "front_wing_endplate_left",
                                                                "front_wing_endplate_right",
                                                                "rear_wing_endplate_left",
                                                                "rear_wing_endplate_right"};
  return kParts;
}

}  // namespace sparksim
