#include "sparksim/scene/random_frames.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <utility>

#include <nlohmann/json.hpp>

#include "sparksim/core/error.h"
#include "sparksim/core/file_util.h"
#include "sparksim/core/hex.h"
#include "sparksim/geometry/random.h"

namespace sparksim {
namespace {

using Json = nlohmann::ordered_json;

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr int kMaxCars = 8;
constexpr int kMaxAttempts = 10000;
constexpr double kSplitTolerance = 1e-9;
// Root finding along the track: the smallest scan step and the root finder's final bracket.
constexpr double kMinScanStep = 0.01;    // m
constexpr double kRootTolerance = 1e-9;  // m of s
// The walk's second-order skips keep f this far from zero (against the interpolation's error).
constexpr double kSkipMargin = 1e-6;  // m
// Footprint corners mapped to within this of the road edge by ProjectNear are mapped again with
// Track::ProjectToTrack.
constexpr double kRoadBand = 1e-7;  // m

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// A {min, max} key as read, so that checks can name the right sub-key.
struct RangeField {
  UniformRange value;
  YamlMap parent;
  std::string key;
  std::optional<YamlMap> map;  // set when given as a mapping
  double scale = 1.0;          // SI units per YAML unit

  [[noreturn]] void Fail(const std::string& sub, const std::string& message) const {
    if (map) map->Fail(sub, message);
    parent.Fail(key, message);
  }
  void Check(bool condition, const std::string& sub, const std::string& message) const {
    if (!condition) Fail(sub, message);
  }
  double MinYaml() const { return value.min / scale; }
  double MaxYaml() const { return value.max / scale; }
};

// Reads `key` as {min, max} (either may be left out) or as one number (min = max). `def` and
// the result are in SI units; the YAML value is multiplied by `scale`.
RangeField ParseRange(const YamlMap& parent, const std::string& key, UniformRange def,
                      double scale = 1.0) {
  RangeField field{def, parent, key, std::nullopt, scale};
  if (parent.IsMap(key)) {
    field.map = parent.Map(key);
    if (const std::optional<double> v = field.map->GetOptional<double>("min")) {
      field.value.min = *v * scale;
    }
    if (const std::optional<double> v = field.map->GetOptional<double>("max")) {
      field.value.max = *v * scale;
    }
    field.Check(
        field.value.min <= field.value.max, "min",
        "min (" + Num(field.MinYaml()) + ") must not exceed max (" + Num(field.MaxYaml()) + ")");
  } else if (const std::optional<double> v = parent.GetOptional<double>(key)) {
    field.value = {*v * scale, *v * scale};
  }
  return field;
}

Json RangeJson(const UniformRange& r) { return Json{{"min", r.min}, {"max", r.max}}; }

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

Eigen::Isometry3d WorldFromCarOnTrack(const Track& track, double s, double d, double yaw) {
  Eigen::Isometry3d pose = track.WorldFromTrack(s, d);
  pose.linear() =
      pose.linear() * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return pose;
}

// The camera of one frame and its ground frame, exactly as labeler.cc defines it.
struct View {
  Eigen::Isometry3d world_from_cam;
  Eigen::Isometry3d cam_from_world;
  Eigen::Vector3d eye;
  Eigen::Vector3d forward;  // optical axis projected on the world x-y plane, unit
  Eigen::Vector3d left;     // z cross forward
};

View MakeView(const Eigen::Isometry3d& world_from_cam) {
  View v;
  v.world_from_cam = world_from_cam;
  v.cam_from_world = world_from_cam.inverse();
  v.eye = world_from_cam.translation();
  Eigen::Vector3d forward = world_from_cam.linear() * Eigen::Vector3d::UnitZ();
  forward.z() = 0.0;
  if (forward.norm() < 1e-9) forward = world_from_cam.linear() * -Eigen::Vector3d::UnitY();
  forward.z() = 0.0;
  v.forward = forward.normalized();
  v.left = Eigen::Vector3d::UnitZ().cross(v.forward);
  return v;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The box centre along the track.

namespace internal {

// P(s, d) = A(s) + d Y(s) is the centre of the 3D box of a car at (s, d) on the track whatever
// its yaw (the yaw turns the box about its own z axis): A is the centreline point raised by half
// the box height along the surface normal and Y the track frame's y axis, both from
// Track::WorldFromTrack; Z, its z axis, serves to map footprint corners to the track. A, Y and Z
// are interpolated in cells of at most kCellLength that never straddle a segment join or a knot
// of the bank and grade profiles (between two knots, a piece, the track frame is smooth), by
// polynomials of degree kDegree through the Chebyshev-Lobatto points (so exact at the cell
// ends). At load time every cell is compared with WorldFromTrack at kChecks points between
// those; a cell that misses by more than kFitTolerance (a kink this code does not know of) is
// not fitted and is evaluated with WorldFromTrack instead.
struct CentrePath {
  static constexpr int kDegree = 5;
  static constexpr int kTerms = kDegree + 1;
  static constexpr double kCellLength = 1.0;  // m
  static constexpr double kBucket = 0.5;      // m, run lookup
  static constexpr int kChecks = 10;
  static constexpr double kFitTolerance = 1e-10;  // m for A, 1/10 of it for Y and Z

  // Cell i is [s0, s1] of nodes[i], in piece `piece`; A and Y at s0 and their derivatives
  // along s from the right (fitted cells; zero otherwise).
  struct Node {
    double s0 = 0.0, s1 = 0.0;
    int piece = 0;
    Eigen::Vector3d a, y;
    Eigen::Vector3d da = Eigen::Vector3d::Zero(), dy = Eigen::Vector3d::Zero();
  };
  struct Fit {
    double mid = 0.0, inv_half = 0.0;  // u = (s - mid) * inv_half lies in [-1, 1]
    // Coefficients of u^k, k = 0 .. kDegree, of {A.x, A.y, A.z, Y.x, Y.y, Y.z} and of Z.
    std::array<std::array<double, 6>, kTerms> coeffs{};
    std::array<std::array<double, 3>, kTerms> z_coeffs{};
    bool fitted = false;  // false: evaluated with Track::WorldFromTrack
    // Bounds over the cell on |dA/ds| and |dY/ds| (of the polynomials; of the track, sampled
    // with a safety factor, when not fitted), and on |d2A/ds2| and |d2Y/ds2| (infinite when not
    // fitted).
    double la = 0.0, ly = 0.0;
    double ma = 0.0, my = 0.0;
  };
  // A stretch of track without kinks (knots where nothing changes merged): where it ends and
  // the maxima of its cells' bounds.
  struct Piece {
    double end = 0.0;
    double la = 0.0, ly = 0.0, ma = 0.0, my = 0.0;
  };
  // The cells between two knots, of equal length: cell first + i starts at CellStart(i).
  struct Run {
    double from = 0.0, to = 0.0;
    int count = 0, first = 0;
    double scale = 0.0;  // count / (to - from)
    double CellStart(int i) const { return i == 0 ? from : from + (to - from) * i / count; }
  };

  // The cells cover [0, length]; nodes has one more entry, at length (on a closed track the
  // limit from below; the next lap starts at nodes[0] again).
  std::vector<Node> nodes;
  std::vector<Fit> fits;  // per cell
  std::vector<Piece> pieces;
  std::vector<Run> runs;
  std::vector<int> bucket;  // the run containing s = i * kBucket
  // {s0, s1} of each node, apart: CellAt reads only these (a node is 120 bytes).
  std::vector<std::array<double, 2>> cell_bounds;
  double length = 0.0;
  bool closed = false;
  double raise = 0.0;         // half the box height, m
  double la = 0.0, ly = 0.0;  // maxima of the cells' la and ly

  int num_cells() const { return static_cast<int>(fits.size()); }

  // The cell containing t in [0, length] (the later one on a boundary, the last one at length).
  int CellAt(double t) const {
    const int b = std::clamp(static_cast<int>(t / kBucket), 0, static_cast<int>(bucket.size()) - 1);
    int r = bucket[b];
    while (r + 1 < static_cast<int>(runs.size()) && runs[r].to <= t) ++r;
    const Run& run = runs[r];
    int i = run.first + std::clamp(static_cast<int>((t - run.from) * run.scale), 0, run.count - 1);
    while (i > run.first && t < cell_bounds[i][0]) --i;
    while (i + 1 < run.first + run.count && t >= cell_bounds[i][1]) ++i;
    return i;
  }

  // CellAt(t), trying `hint` first (the cell of a nearby t): the cells tile [0, length), so the
  // one holding t is the answer.
  int CellAt(double t, int hint) const {
    if (hint >= 0 && hint < num_cells() && cell_bounds[hint][0] <= t && t < cell_bounds[hint][1]) {
      return hint;
    }
    return CellAt(t);
  }

  // P(t, d) for t in [s0, s1) of cell `cell` (and s1 for fitted cells).
  Eigen::Vector3d Centre(const Track& track, int cell, double t, double d) const {
    const Fit& fit = fits[cell];
    if (!fit.fitted) {
      return track.WorldFromTrack(track.WrapS(t), d) * Eigen::Vector3d(0, 0, raise);
    }
    const double u = (t - fit.mid) * fit.inv_half;
    std::array<double, 6> v = fit.coeffs[kDegree];
    for (int k = kDegree - 1; k >= 0; --k) {
      for (int j = 0; j < 6; ++j) v[j] = v[j] * u + fit.coeffs[k][j];
    }
    return {v[0] + d * v[3], v[1] + d * v[4], v[2] + d * v[5]};
  }
  // P(t, d) and dP/ds at t in fitted cell `cell`.
  void CentreAndSlope(int cell, double t, double d, Eigen::Vector3d* centre,
                      Eigen::Vector3d* slope) const {
    const Fit& fit = fits[cell];
    const double u = (t - fit.mid) * fit.inv_half;
    std::array<double, 6> v = fit.coeffs[kDegree], dv{};
    for (int k = kDegree - 1; k >= 0; --k) {
      for (int j = 0; j < 6; ++j) {
        dv[j] = dv[j] * u + v[j];
        v[j] = v[j] * u + fit.coeffs[k][j];
      }
    }
    *centre = {v[0] + d * v[3], v[1] + d * v[4], v[2] + d * v[5]};
    *slope =
        Eigen::Vector3d(dv[0] + d * dv[3], dv[1] + d * dv[4], dv[2] + d * dv[5]) * fit.inv_half;
  }
  Eigen::Vector3d NodeCentre(int node, double d) const { return nodes[node].a + d * nodes[node].y; }

  // {A, Y, Z} at t in fitted cell `cell` and their derivatives along s.
  void Axes(int cell, double t, std::array<double, 9>* values,
            std::array<double, 9>* derivatives) const {
    const Fit& fit = fits[cell];
    const double u = (t - fit.mid) * fit.inv_half;
    std::array<double, 9>& v = *values;
    std::array<double, 9>& dv = *derivatives;
    for (int j = 0; j < 6; ++j) v[j] = fit.coeffs[kDegree][j];
    for (int j = 0; j < 3; ++j) v[6 + j] = fit.z_coeffs[kDegree][j];
    dv.fill(0.0);
    for (int k = kDegree - 1; k >= 0; --k) {
      for (int j = 0; j < 9; ++j) {
        dv[j] = dv[j] * u + v[j];
        v[j] = v[j] * u + (j < 6 ? fit.coeffs[k][j] : fit.z_coeffs[k][j - 6]);
      }
    }
    for (double& x : dv) x *= fit.inv_half;
  }
};

}  // namespace internal

namespace {

using internal::CentrePath;

// A, Y and Z (CentrePath) from Track::WorldFromTrack; at the end of a closed track the limit
// from below (WorldFromTrack wraps length() to 0).
struct CentreAxes {
  Eigen::Vector3d a, y, z;
};
CentreAxes ExactCentreAxes(const Track& track, double s, double raise) {
  if (track.closed() && s >= track.length()) s = std::nextafter(track.length(), 0.0);
  const Eigen::Isometry3d pose = track.WorldFromTrack(s);
  return {pose * Eigen::Vector3d(0, 0, raise), pose.linear().col(1), pose.linear().col(2)};
}

// Where the track frame may not be smooth: the segment joins and the ends of the bank and
// grade blends (track.h: over transition_m centred on each join, shortened to half of the
// shorter neighbour; the join of a closed track blends too), sorted, from 0 to length.
std::vector<double> TrackKnots(const Track& track) {
  const std::vector<TrackSegment>& segments = track.segments();
  const int n = static_cast<int>(segments.size());
  const auto half_blend = [&](int a, int b) {
    return std::min(
        {0.5 * track.transition_m(), 0.5 * segments[a].length, 0.5 * segments[b].length});
  };
  std::vector<double> knots = {0.0, track.length()};
  for (int j = 1; j < n; ++j) {
    const double w = half_blend(j - 1, j);
    knots.insert(knots.end(), {track.StartS(j) - w, track.StartS(j), track.StartS(j) + w});
  }
  if (track.closed()) {
    const double w = half_blend(n - 1, 0);
    knots.insert(knots.end(), {w, track.length() - w});
  }
  std::sort(knots.begin(), knots.end());
  std::vector<double> out;
  for (const double k : knots) {
    if (k < 0.0 || k > track.length()) continue;
    if (out.empty() || k - out.back() > 1e-9) out.push_back(k);
  }
  out.back() = track.length();
  return out;
}

// Interpolation at the Chebyshev-Lobatto points u_k = -cos(pi k / degree): coefficients =
// inverse Vandermonde * values.
struct ChebyshevLobatto {
  using Path = CentrePath;
  Eigen::Matrix<double, Path::kTerms, 1> nodes;
  Eigen::Matrix<double, Path::kTerms, Path::kTerms> inverse;

  ChebyshevLobatto() {
    constexpr int kDeg = Path::kDegree;
    Eigen::Matrix<double, Path::kTerms, Path::kTerms> vandermonde;
    for (int k = 0; k < Path::kTerms; ++k) {
      nodes(k) = k == 0 ? -1.0 : k == kDeg ? 1.0 : -std::cos(kPi * k / kDeg);
      for (int j = 0; j < Path::kTerms; ++j) vandermonde(k, j) = std::pow(nodes(k), j);
    }
    inverse = vandermonde.inverse();
  }
};

// The cell [s0, s1]'s parameter u in [-1, 1] as an s (the ends exact).
double CellS(const CentrePath::Fit& fit, double s0, double s1, double u) {
  return u <= -1.0 ? s0 : u >= 1.0 ? s1 : fit.mid + (0.5 * (s1 - s0)) * u;
}

// The polynomial fit of the centreline's axes over the cell [s0, s1]; `start` gets A and Y at
// s0.
CentrePath::Fit FitCell(const Track& track, double raise, const ChebyshevLobatto& cheb, double s0,
                        double s1, Eigen::Matrix<double, 1, 6>& start) {
  using Path = CentrePath;
  Path::Fit fit;
  fit.mid = 0.5 * (s0 + s1);
  fit.inv_half = 1.0 / (0.5 * (s1 - s0));
  Eigen::Matrix<double, Path::kTerms, 9> values;
  for (int k = 0; k < Path::kTerms; ++k) {
    const CentreAxes e = ExactCentreAxes(track, CellS(fit, s0, s1, cheb.nodes(k)), raise);
    values.row(k) << e.a.transpose(), e.y.transpose(), e.z.transpose();
  }
  // A relative to its value at s0, for precision.
  Eigen::Matrix<double, 1, 9> base = Eigen::Matrix<double, 1, 9>::Zero();
  base.head<3>() = values.row(0).head<3>();
  start = values.row(0).head<6>();
  values.rowwise() -= base;
  Eigen::Matrix<double, Path::kTerms, 9> coeffs = cheb.inverse * values;
  coeffs.row(0) += base;
  for (int k = 0; k < Path::kTerms; ++k) {
    for (int j = 0; j < 6; ++j) fit.coeffs[k][j] = coeffs(k, j);
    for (int j = 0; j < 3; ++j) fit.z_coeffs[k][j] = coeffs(k, 6 + j);
  }
  fit.fitted = true;
  return fit;
}

// Whether cell `cell` of `path` (its fit the last one added) meets the exact axes within the
// fit tolerances at kChecks points.
bool FitHolds(const CentrePath& path, int cell, const Track& track, double raise, double s0,
              double s1) {
  using Path = CentrePath;
  const Path::Fit& fit = path.fits.back();
  for (int j = 0; j < Path::kChecks; ++j) {
    const double s = CellS(fit, s0, s1, -1.0 + (2.0 * j + 1.0) / Path::kChecks);
    const CentreAxes e = ExactCentreAxes(track, s, raise);
    std::array<double, 9> v, unused;
    path.Axes(cell, s, &v, &unused);
    const bool fits =
        (Eigen::Vector3d(v[0], v[1], v[2]) - e.a).norm() <= Path::kFitTolerance &&
        (Eigen::Vector3d(v[3], v[4], v[5]) - e.y).norm() <= 0.1 * Path::kFitTolerance &&
        (Eigen::Vector3d(v[6], v[7], v[8]) - e.z).norm() <= 0.1 * Path::kFitTolerance;
    if (!fits) return false;
  }
  return true;
}

// The derivative bounds of a cell: from the fit's coefficients (and the node's derivative at
// s0), or, where the fit does not hold, sampled with a safety factor.
void BoundCell(const Track& track, double raise, bool fits, double s0, double s1,
               CentrePath::Fit& f, CentrePath::Node& node) {
  using Path = CentrePath;
  if (fits) {
    // |d^n/ds^n sum c_k u^k| <= inv_half^n sum k!/(k-n)! |c_k| on |u| <= 1.
    for (int k = 1; k < Path::kTerms; ++k) {
      const Eigen::Map<const Eigen::Vector3d> ca(f.coeffs[k].data());
      const Eigen::Map<const Eigen::Vector3d> cy(f.coeffs[k].data() + 3);
      f.la += k * ca.norm() * f.inv_half;
      f.ly += k * cy.norm() * f.inv_half;
      f.ma += k * (k - 1) * ca.norm() * f.inv_half * f.inv_half;
      f.my += k * (k - 1) * cy.norm() * f.inv_half * f.inv_half;
      // The derivative at u = -1.
      const double sign = k % 2 == 1 ? 1.0 : -1.0;
      node.da += sign * k * f.inv_half * ca;
      node.dy += sign * k * f.inv_half * cy;
    }
    return;
  }
  // Sampled, with the safety factor of a plain estimate; no second-order bounds.
  f.fitted = false;
  constexpr int kSamples = 32;
  CentreAxes prev = ExactCentreAxes(track, s0, raise);
  double worst_a = 0.0, worst_y = 0.0;
  for (int j = 1; j <= kSamples; ++j) {
    const double step = (s1 - s0) / kSamples;
    const CentreAxes e = ExactCentreAxes(track, s0 + step * j, raise);
    worst_a = std::max(worst_a, (e.a - prev.a).norm() / step);
    worst_y = std::max(worst_y, (e.y - prev.y).norm() / step);
    prev = e;
  }
  f.la = 1.25 * worst_a + 0.05;
  f.ly = 1.25 * worst_y + 0.01;
  f.ma = f.my = std::numeric_limits<double>::infinity();
}

// The cells of the run between two knots, fitted and bounded, into `path`.
void AddRun(const Track& track, double raise, const ChebyshevLobatto& cheb, double from, double to,
            CentrePath& path) {
  using Path = CentrePath;
  Path::Run run;
  run.from = from;
  run.to = to;
  run.count = std::max(1, static_cast<int>(std::ceil((run.to - run.from) / Path::kCellLength)));
  run.first = path.num_cells();
  run.scale = run.count / (run.to - run.from);
  path.runs.push_back(run);
  Path::Piece bounds;
  bounds.end = run.to;
  for (int i = 0; i < run.count; ++i) {
    const double s0 = run.CellStart(i);
    const double s1 = i + 1 == run.count ? run.to : run.CellStart(i + 1);
    Eigen::Matrix<double, 1, 6> start;
    path.fits.push_back(FitCell(track, raise, cheb, s0, s1, start));
    const bool fits = FitHolds(path, path.num_cells() - 1, track, raise, s0, s1);
    Path::Fit& f = path.fits.back();
    Path::Node node;
    node.s0 = s0;
    node.s1 = s1;
    node.piece = static_cast<int>(path.pieces.size());
    node.a = start.head<3>().transpose();
    node.y = start.tail<3>().transpose();
    BoundCell(track, raise, fits, s0, s1, f, node);
    path.nodes.push_back(node);
    path.la = std::max(path.la, f.la);
    path.ly = std::max(path.ly, f.ly);
    bounds.la = std::max(bounds.la, f.la);
    bounds.ly = std::max(bounds.ly, f.ly);
    bounds.ma = std::max(bounds.ma, f.ma);
    bounds.my = std::max(bounds.my, f.my);
  }
  path.pieces.push_back(bounds);
}

// Merges pieces across knots where nothing changes (the derivatives of A and Y agree on both
// sides, e.g. between two straights): only kinks need to stop the walk's second-order skips.
void MergeSmoothPieces(CentrePath& path) {
  using Path = CentrePath;
  std::vector<Path::Piece> merged;
  std::vector<int> merged_index;
  for (std::size_t piece = 0; piece < path.pieces.size(); ++piece) {
    bool smooth = false;
    if (piece > 0) {
      const int cell = path.runs[piece].first;
      const Path::Fit& left = path.fits[cell - 1];
      if (left.fitted && path.fits[cell].fitted) {
        Eigen::Vector3d da = Eigen::Vector3d::Zero(), dy = Eigen::Vector3d::Zero();
        for (int k = 1; k < Path::kTerms; ++k) {
          da += k * left.inv_half * Eigen::Map<const Eigen::Vector3d>(left.coeffs[k].data());
          dy += k * left.inv_half * Eigen::Map<const Eigen::Vector3d>(left.coeffs[k].data() + 3);
        }
        smooth = (da - path.nodes[cell].da).norm() <= 1e-10 &&
                 (dy - path.nodes[cell].dy).norm() <= 1e-11;
      }
    }
    const Path::Piece& p = path.pieces[piece];
    if (smooth) {
      Path::Piece& m = merged.back();
      m.end = p.end;
      m.la = std::max(m.la, p.la);
      m.ly = std::max(m.ly, p.ly);
      m.ma = std::max(m.ma, p.ma);
      m.my = std::max(m.my, p.my);
    } else {
      merged.push_back(p);
    }
    merged_index.push_back(static_cast<int>(merged.size()) - 1);
  }
  path.pieces = merged;
  for (Path::Node& node : path.nodes) node.piece = merged_index[node.piece];
}

std::shared_ptr<const CentrePath> BuildCentrePath(const Track& track, double raise) {
  using Path = CentrePath;
  auto path = std::make_shared<Path>();
  path->length = track.length();
  path->closed = track.closed();
  path->raise = raise;
  static const ChebyshevLobatto cheb;
  const std::vector<double> knots = TrackKnots(track);
  for (std::size_t piece = 0; piece + 1 < knots.size(); ++piece) {
    AddRun(track, raise, cheb, knots[piece], knots[piece + 1], *path);
  }
  MergeSmoothPieces(*path);

  const CentreAxes end = ExactCentreAxes(track, track.length(), raise);
  Path::Node last;
  last.s0 = last.s1 = track.length();
  last.piece = path->nodes.back().piece;
  last.a = end.a;
  last.y = end.y;
  path->nodes.push_back(last);
  for (const Path::Node& node : path->nodes) path->cell_bounds.push_back({node.s0, node.s1});
  const int buckets = static_cast<int>(track.length() / Path::kBucket) + 1;
  path->bucket.resize(buckets);
  int r = 0;
  for (int b = 0; b < buckets; ++b) {
    while (r + 1 < static_cast<int>(path->runs.size()) && path->runs[r].to <= b * Path::kBucket) {
      ++r;
    }
    path->bucket[b] = r;
  }
  return path;
}

// The track coordinates (s, d) of `point`, by Newton's method on point = A(s) + d Y(s) + h Z(s)
// (CentrePath) from (s, d, h) = guess; nullopt when it leaves the fitted cells (or an open
// track) or does not converge. `cell_hint`: a cell near the guess (-1: none).
std::optional<Eigen::Vector2d> ProjectNear(const CentrePath& path, const Eigen::Vector3d& point,
                                           Eigen::Vector3d guess, int cell_hint) {
  for (int iteration = 0; iteration < 10; ++iteration) {
    double& s = guess.x();
    if (path.closed) {
      s = std::fmod(s, path.length);
      if (s < 0.0) s += path.length;
    } else if (!(s >= 0.0 && s <= path.length)) {
      return std::nullopt;
    }
    const int cell = cell_hint = path.CellAt(s, cell_hint);
    if (!path.fits[cell].fitted) return std::nullopt;
    std::array<double, 9> v, dv;
    path.Axes(cell, s, &v, &dv);
    const double d = guess.y(), h = guess.z();
    Eigen::Matrix3d jacobian;
    Eigen::Vector3d residual;
    for (int j = 0; j < 3; ++j) {
      residual(j) = v[j] + d * v[3 + j] + h * v[6 + j] - point(j);
      jacobian(j, 0) = dv[j] + d * dv[3 + j] + h * dv[6 + j];
      jacobian(j, 1) = v[3 + j];
      jacobian(j, 2) = v[6 + j];
    }
    if (residual.norm() < 1e-11) return guess.head<2>();
    // Cramer's rule.
    const Eigen::Vector3d yz = jacobian.col(1).cross(jacobian.col(2));
    const double det = jacobian.col(0).dot(yz);
    const Eigen::Vector3d step =
        Eigen::Vector3d(residual.dot(yz), jacobian.col(0).dot(residual.cross(jacobian.col(2))),
                        jacobian.col(0).dot(jacobian.col(1).cross(residual))) /
        det;
    if (!step.allFinite()) return std::nullopt;
    guess -= step;
    // Quadratic convergence: after a step this short the error is far below 1e-12 m.
    if (step.norm() < 1e-7) return guess.head<2>();
  }
  return std::nullopt;
}

// Everything the placement of one car needs.
struct PlaceContext {
  const Track* track;
  const CentrePath* path;
  const Camera* lens;
  const View* view;
  const Eigen::Isometry3d* placed;  // ego first, then the placed cars
  int num_placed;
  double length, width, height;  // car box, m
  double min_gap, image_margin;
  double edge_margin;
};

// The yaw relative to the track at (s, d) that gives relative heading `heading`.
double SolveYaw(const PlaceContext& c, const Eigen::Matrix3d& world_from_track, double heading) {
  const Eigen::Vector3d t = world_from_track.col(0), n = world_from_track.col(1);
  const Eigen::Vector2d a(t.dot(c.view->forward), t.dot(c.view->left));
  const Eigen::Vector2d b(n.dot(c.view->forward), n.dot(c.view->left));
  const Eigen::Vector2d u(std::cos(heading), std::sin(heading));
  // The car's x axis in the ground frame is cos(yaw) a + sin(yaw) b; make it parallel to u.
  double yaw = std::atan2(-Cross(u, a), Cross(u, b));
  if ((std::cos(yaw) * a + std::sin(yaw) * b).dot(u) < 0.0) yaw += kPi;
  return std::remainder(yaw, kTwoPi);
}

// Whether a point is in front of the camera, inside the lens model and projects inside the
// image grown by the margin.
bool InView(const PlaceContext& c, const Eigen::Vector3d& point_in_world) {
  const Projection proj = c.lens->Project(c.view->cam_from_world * point_in_world);
  if (!proj.in_front || !proj.in_model) return false;
  const double m = c.image_margin;
  return proj.uv.x() >= -0.5 - m && proj.uv.x() < c.lens->width() - 0.5 + m &&
         proj.uv.y() >= -0.5 - m && proj.uv.y() < c.lens->height() - 0.5 + m;
}

// The pose of a car on the track frame `world_from_track` with relative heading `heading`, and
// its yaw relative to the track.
Eigen::Isometry3d CarPose(const PlaceContext& c, const Eigen::Isometry3d& world_from_track,
                          double heading, double* yaw) {
  *yaw = SolveYaw(c, world_from_track.linear(), heading);
  Eigen::Isometry3d world_from_car = world_from_track;
  world_from_car.linear() = world_from_track.linear() *
                            Eigen::AngleAxisd(*yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return world_from_car;
}

// Whether the footprint comes closer than min_gap to the ego's or a placed car's.
bool Overlaps(const PlaceContext& c, const Eigen::Isometry3d& world_from_car) {
  for (int i = 0; i < c.num_placed; ++i) {
    if (FootprintsOverlap(world_from_car, c.placed[i], c.length, c.width, 0.5 * c.min_gap)) {
      return true;
    }
  }
  return false;
}

// Whether the whole footprint of the car at (s, d) with yaw `yaw` lies on the road: a quick
// bound, then every corner, mapped to the track near the car (ProjectNear) and, unless that
// finds it clearly on the road, with Track::ProjectToTrack. `cell` holds s.
bool OnRoad(const PlaceContext& c, double s, int cell, double d, double yaw,
            const Eigen::Isometry3d& world_from_car) {
  const double half = c.track->half_width();
  const double cos_yaw = std::cos(yaw), sin_yaw = std::sin(yaw);
  const double across = 0.5 * c.length * std::abs(sin_yaw) + 0.5 * c.width * std::abs(cos_yaw);
  if (std::abs(d) + across > half + 0.5) return false;
  for (const double x : {-0.5 * c.length, 0.5 * c.length}) {
    for (const double y : {-0.5 * c.width, 0.5 * c.width}) {
      const Eigen::Vector3d corner = world_from_car * Eigen::Vector3d(x, y, 0);
      const Eigen::Vector3d guess(s + x * cos_yaw - y * sin_yaw, d + x * sin_yaw + y * cos_yaw,
                                  -c.path->raise);
      const std::optional<Eigen::Vector2d> near = ProjectNear(*c.path, corner, guess, cell);
      if (near && std::abs(near->y()) <= half - kRoadBand) continue;
      if (!(std::abs(c.track->ProjectToTrack(corner).d) <= half)) return false;
    }
  }
  return true;
}

// Checks a candidate at (s, d) whose box centre is `centre` (CentrePath): range, view, overlap,
// road. Sets `pose` when accepted.
bool Accept(const PlaceContext& c, double s, double d, double heading, double range,
            const Eigen::Vector3d& centre, CarOnTrack* pose) {
  // First on the interpolated track frame, which rejects most candidates: in view, clear of the
  // other cars, on the road.
  if (!InView(c, centre)) return false;
  const CentrePath& path = *c.path;
  const int cell = path.CellAt(s);
  const bool fitted = path.fits[cell].fitted;
  double yaw = 0.0;
  if (fitted) {
    std::array<double, 9> v, unused;
    path.Axes(cell, s, &v, &unused);
    const Eigen::Vector3d y(v[3], v[4], v[5]), z(v[6], v[7], v[8]);
    Eigen::Isometry3d world_from_track = Eigen::Isometry3d::Identity();
    world_from_track.linear() << y.cross(z), y, z;
    world_from_track.translation() = Eigen::Vector3d(v[0], v[1], v[2]) + d * y - path.raise * z;
    const Eigen::Isometry3d world_from_car = CarPose(c, world_from_track, heading, &yaw);
    if (Overlaps(c, world_from_car) || !OnRoad(c, s, cell, d, yaw, world_from_car)) return false;
  }
  // Then on the exact pose: at the range, in view, clear of the other cars and, when the
  // interpolation did not check it (it is within 1e-10 m of the exact pose, well inside
  // kRoadBand), on the road.
  const Eigen::Isometry3d world_from_car = CarPose(c, c.track->WorldFromTrack(s, d), heading, &yaw);
  const Eigen::Vector3d exact_centre = world_from_car * Eigen::Vector3d(0, 0, 0.5 * c.height);
  if (!(std::abs((exact_centre - c.view->eye).norm() - range) < 1e-6)) return false;
  if (!InView(c, exact_centre) || Overlaps(c, world_from_car)) return false;
  if (!fitted && !OnRoad(c, s, cell, d, yaw, world_from_car)) return false;
  *pose = {c.track->WrapS(s), d, yaw};
  return true;
}

// A root of f in [a, b], f(a) and f(b) of opposite signs: the Illinois variant of regula
// falsi, which keeps the bracket and converges superlinearly; stops when the bracket is below
// kRootTolerance or |f| below 1e-12.
template <typename F>
double FindRoot(const F& f, double a, double fa, double b, double fb) {
  int side = 0;
  for (int iteration = 0; iteration < 200 && b - a > kRootTolerance; ++iteration) {
    double x = (a * fb - b * fa) / (fb - fa);
    if (!(x > a && x < b)) x = 0.5 * (a + b);
    const double fx = f(x);
    if (std::abs(fx) < 1e-12) return x;
    if ((fx < 0.0) == (fa < 0.0)) {
      a = x;
      fa = fx;
      if (side == -1) fb *= 0.5;
      side = -1;
    } else {
      b = x;
      fb = fx;
      if (side == 1) fa *= 0.5;
      side = 1;
    }
  }
  return std::abs(fa) < std::abs(fb) ? a : b;
}

// The crossings, in order of s, of f(s) = |P(s, d) - eye| - range (P: CentrePath) on
// [s_begin, s_end] (s_begin in [0, length); s_end < s_begin + length on closed tracks, which
// wrap), each passed to `visit(s, P(s, d))` until it returns true.
//
// With Q = P - eye: |f'| <= |Q'| <= L, the cells' la + |d| ly (over the whole track, or over
// the piece of smooth track, CentrePath::Piece, p lies in); on a piece, f'' >= -|Q''| (also
// where Q = 0: a convex kink) and f'' <= |Q'|^2 / |Q| + |Q''|, with |Q''| <= M, the cells'
// ma + |d| my. From a point p the walk skips to p + |f(p)| / L (no crossing can come sooner)
// or, from a cell boundary, as far as the second-order bound (f(p) + f'(p) t - M t^2 / 2 > 0
// when f(p) > 0; f(p) + f'(p) t + K t^2 / 2 < 0 when f(p) < 0, K = 2 L^2 / |Q(p)| + M while
// |Q| >= |Q(p)| / 2), with a margin of kSkipMargin, keeps the sign of f(p), not beyond the
// piece. A cell it cannot skip is examined: a stretch [a, b] of it has no crossing when f(a)
// and f(b) have the same sign and |f(a)| + |f(b)| > L (b - a), or the second-order bound keeps
// the sign (min(|f(a)|, |f(b)|) > M (b - a)^2 / 8, with K for negative ends), and exactly one
// when the signs differ and |f(b) - f(a)| > K (b - a)^2 (f is monotonic), solved by NewtonRoot
// (FindRoot in cells that are not fitted). Other stretches are halved, down to kMinScanStep:
// one that short is taken to hold one crossing when the signs differ and none otherwise.
template <typename Visit>
class CrossingWalk {
 public:
  CrossingWalk(const Track& track, const CentrePath& path, const Eigen::Vector3d& eye, double d,
               double range, const Visit& visit)
      : track_(track),
        path_(path),
        eye_(eye),
        d_(d),
        abs_d_(std::abs(d)),
        range_(range),
        visit_(visit) {}

  // True when `visit` accepted a crossing.
  bool Run(double s_begin, double s_end) const {
    const int n = path_.num_cells();
    const double inv_lipschitz = 1.0 / (path_.la + abs_d_ * path_.ly);
    int ci = path_.CellAt(s_begin);
    double offset = 0.0;  // s of the walk minus s on the track (closed tracks: lap * length)
    double p = s_begin;
    Eigen::Vector3d centre = path_.Centre(track_, ci, s_begin, d_);
    double fp = F(centre);
    bool at_node = false;  // p is the start of cell ci
    PieceBounds piece;
    while (true) {
      const CentrePath::Node& node = path_.nodes[ci];
      const double cell_end = node.s1 + offset;
      const bool last = cell_end >= s_end;
      const double q = last ? s_end : cell_end;
      if (node.piece != piece.index) piece = Bounds(node.piece);
      double reach = std::max(p + std::abs(fp) * inv_lipschitz,
                              std::min(p + std::abs(fp) * piece.inv_lipschitz, piece.end + offset));
      if (reach < q && at_node) {
        reach = std::max(reach, p + SignKept(node, piece, fp, centre));
      }
      if (reach >= q) {
        // No crossing before `reach`: go on at the start of the cell that contains it.
        if (last) return false;
        const double target = std::min(reach, s_end);
        int next = 0;
        double next_offset = offset;
        if (ci + 1 == n || target - offset >= path_.length) {
          if (!path_.closed) return false;
          next_offset = offset + path_.length;  // the next lap (beyond the closure gap)
        } else {
          next = std::max(ci + 1, path_.CellAt(target - offset, ci + 1));  // ahead despite rounding
        }
        const double next_p = path_.nodes[next].s0 + next_offset;
        const Eigen::Vector3d next_centre = path_.NodeCentre(next, d_);
        const double next_f = F(next_centre);
        // Only when next_p == reach and f(next_p) == 0 (within rounding): a crossing there.
        if ((fp < 0.0) != (next_f < 0.0) && visit_(next_p, next_centre)) return true;
        ci = next;
        offset = next_offset;
        p = next_p;
        centre = next_centre;
        fp = next_f;
        at_node = true;
        continue;
      }
      const double fq = q < cell_end ? F(path_.Centre(track_, ci, q - offset, d_))
                                     : F(path_.NodeCentre(ci + 1, d_));
      if (Examine(ci, offset, p, fp, q, fq)) return true;
      if (last) return false;
      if (ci + 1 < n) {
        ++ci;
      } else {
        if (!path_.closed) return false;
        ci = 0;  // the next lap; a jump across the closure gap is no crossing
        offset += path_.length;
      }
      p = path_.nodes[ci].s0 + offset;
      centre = path_.NodeCentre(ci, d_);
      fp = F(centre);
      at_node = true;
    }
  }

 private:
  double F(const Eigen::Vector3d& centre) const { return (centre - eye_).norm() - range_; }

  // A piece's bounds at this d.
  struct PieceBounds {
    int index = -1;
    double end = 0.0;        // where the piece ends, track s
    double lipschitz = 0.0;  // >= |Q'|
    double inv_lipschitz = 0.0;
    double second = 0.0;  // >= |Q''|
  };
  PieceBounds Bounds(int index) const {
    const CentrePath::Piece& piece = path_.pieces[index];
    PieceBounds b;
    b.index = index;
    b.end = piece.end;
    b.lipschitz = piece.la + abs_d_ * piece.ly;
    b.inv_lipschitz = 1.0 / b.lipschitz;
    b.second = piece.ma + abs_d_ * piece.my;
    return b;
  }

  // How far from the start of cell `node` (f = fp, P = centre) f keeps its sign by the
  // second-order bound, within the piece; 0 when not at all.
  double SignKept(const CentrePath::Node& node, const PieceBounds& piece, double fp,
                  const Eigen::Vector3d& centre) const {
    const double margin = std::abs(fp) - kSkipMargin;
    if (!(margin > 0.0)) return 0.0;
    const double distance = fp + range_;  // |Q|
    const double inv_distance = 1.0 / distance;
    const double slope = (centre - eye_).dot(node.da + d_ * node.dy) * inv_distance;  // f'
    double room = piece.end - node.s0;
    double curvature = piece.second;  // f'' >= -|Q''|
    if (fp < 0.0) {
      // Up to where |Q| >= distance / 2.
      room = std::min(room, 0.5 * distance * piece.inv_lipschitz);
      curvature += 2.0 * piece.lipschitz * piece.lipschitz * inv_distance;
    }
    // The first t > 0 with margin + away t - curvature t^2 / 2 = 0, `away` the slope away from
    // zero.
    const double away = fp >= 0.0 ? slope : -slope;
    const double t = curvature > 0.0
                         ? (away + std::sqrt(away * away + 2.0 * curvature * margin)) / curvature
                     : away >= 0.0 ? std::numeric_limits<double>::infinity()
                                   : margin / -away;
    return t > 0.0 ? std::min(t, room) : 0.0;
  }

  // A root of f in [a, b] of fitted cell `cell`, f(a) and f(b) of opposite signs: Newton's
  // method from the secant, kept inside the bracket (bisection when a step leaves it); stops
  // when |f| < 1e-12, a step is below kRootTolerance / 10 or the bracket below kRootTolerance.
  // Sets `centre` to P there.
  double NewtonRoot(int cell, double offset, double a, double fa, double b, double fb,
                    Eigen::Vector3d* centre) const {
    double x = (a * fb - b * fa) / (fb - fa);
    if (!(x > a && x < b)) x = 0.5 * (a + b);
    Eigen::Vector3d slope;
    for (int iteration = 0;; ++iteration) {
      path_.CentreAndSlope(cell, x - offset, d_, centre, &slope);
      const Eigen::Vector3d q = *centre - eye_;
      const double distance = q.norm();
      const double fx = distance - range_;
      if (std::abs(fx) < 1e-12 || iteration == 100) return x;
      if ((fx < 0.0) == (fa < 0.0)) {
        a = x;
        fa = fx;
      } else {
        b = x;
        fb = fx;
      }
      if (b - a <= kRootTolerance) return x;
      double next = x - fx * distance / q.dot(slope);
      if (!(next > a && next < b)) next = 0.5 * (a + b);
      if (std::abs(next - x) < 0.1 * kRootTolerance) {
        *centre = path_.Centre(track_, cell, next - offset, d_);
        return next;
      }
      x = next;
    }
  }

  // Visits the crossings in (a, b] of cell `cell` (walk s = track s + offset).
  bool Examine(int cell, double offset, double a, double fa, double b, double fb) const {
    const CentrePath::Fit& fit = path_.fits[cell];
    const double length = b - a;
    const bool change = (fa < 0.0) != (fb < 0.0);
    const double lipschitz = fit.la + abs_d_ * fit.ly;
    // Bounds on -f'' (`second`) and on |f''|.
    const double second = fit.ma + abs_d_ * fit.my;
    double curvature = std::numeric_limits<double>::infinity();
    const double nearest = range_ + std::min(fa, fb) - 0.5 * lipschitz * length;  // <= |Q|
    if (fit.fitted && nearest > 0.0) curvature = lipschitz * lipschitz / nearest + second;
    if (!change) {
      if (std::abs(fa) + std::abs(fb) > lipschitz * length) return false;
      const double bend = fa >= 0.0 ? second : curvature;
      if (std::min(std::abs(fa), std::abs(fb)) > 0.125 * bend * length * length) return false;
      if (length < kMinScanStep) return false;
    } else if (length < kMinScanStep || std::abs(fb - fa) > curvature * length * length) {
      if (!fit.fitted) {
        const auto f = [&](double s) { return F(path_.Centre(track_, cell, s - offset, d_)); };
        const double root = FindRoot(f, a, fa, b, fb);
        return visit_(root, path_.Centre(track_, cell, root - offset, d_));
      }
      Eigen::Vector3d centre;
      const double root = NewtonRoot(cell, offset, a, fa, b, fb, &centre);
      return visit_(root, centre);
    }
    const double m = 0.5 * (a + b);
    const double fm = F(path_.Centre(track_, cell, m - offset, d_));
    return Examine(cell, offset, a, fa, m, fm) || Examine(cell, offset, m, fm, b, fb);
  }

  const Track& track_;
  const CentrePath& path_;
  const Eigen::Vector3d eye_;
  const double d_, abs_d_, range_;
  const Visit& visit_;
};

// Walks forward from the ego's s at lateral offset d and tries every crossing of the range in
// order. Returns the first accepted pose.
std::optional<CarOnTrack> PlaceCar(const PlaceContext& c, double ego_s, double range,
                                   double heading, double d) {
  const Track& track = *c.track;
  const double window = 2.0 * range + c.length;
  const double s_end = track.closed() ? ego_s + std::min(window, track.length())
                                      : std::min(ego_s + window, track.length() - c.edge_margin);
  if (!(s_end > ego_s)) return std::nullopt;
  CarOnTrack pose;
  const auto visit = [&](double s, const Eigen::Vector3d& centre) {
    return Accept(c, track.WrapS(s), d, heading, range, centre, &pose);
  };
  const CrossingWalk walk(track, *c.path, c.view->eye, d, range, visit);
  if (walk.Run(ego_s, s_end)) return pose;
  return std::nullopt;
}

}  // namespace

void RandomFramesLoadOptions::Check() const {
  for (const double v : {car_length, car_width, car_height}) {
    if (!(std::isfinite(v) && v > 0.0)) {
      throw std::invalid_argument("RandomFramesLoadOptions: car dimensions must be positive");
    }
  }
}

namespace {

// The `scenes` list: the files must exist; they are loaded after the configuration is complete.
std::vector<YamlMap> ParseSceneEntries(const YamlMap& root, RandomFramesConfig& c) {
  std::vector<YamlMap> scene_maps = root.MapList("scenes");
  root.Check(!scene_maps.empty(), "scenes", "needs at least one scene ({file: path, weight: w})");
  // Every entry is built (its track geometry and BVH, about 10 MB) once per thread.
  constexpr std::size_t kMaxScenes = 64;
  root.Check(scene_maps.size() <= kMaxScenes, "scenes",
             "at most " + std::to_string(kMaxScenes) + " scenes, got " +
                 std::to_string(scene_maps.size()) + " (give a scene once, with a weight)");
  for (const YamlMap& entry : scene_maps) {
    RandomFramesConfig::SceneEntry scene;
    scene.file = entry.Require<std::string>("file");
    scene.path = ResolveRelativeTo(entry.file(), scene.file);
    std::error_code error;
    entry.Check(std::filesystem::is_regular_file(scene.path, error), "file",
                "scene file not found: " + scene.path);
    scene.weight = entry.Get<double>("weight", 1.0);
    entry.Check(scene.weight > 0.0, "weight", "must be positive");
    c.scenes.push_back(scene);
  }
  return scene_maps;
}

// The distributions and the run's keys into `c`; the `ego.d_m` range, when given, for messages
// about it. `in`: the camera, for the image margin.
std::optional<RangeField> ParseDistributions(const YamlMap& root, const CameraIntrinsics& in,
                                             RandomFramesConfig& c) {
  // Distributions.
  {
    RangeField cars = ParseRange(root, "cars", {double(c.cars_min), double(c.cars_max)});
    const auto is_int = [](double v) { return v == std::floor(v); };
    cars.Check(is_int(cars.value.min), "min", "expected an integer");
    cars.Check(is_int(cars.value.max), "max", "expected an integer");
    cars.Check(cars.value.min >= 0, "min", "must be >= 0");
    cars.Check(cars.value.max <= kMaxCars, "max", "must be <= " + std::to_string(kMaxCars));
    c.cars_min = static_cast<int>(cars.value.min);
    c.cars_max = static_cast<int>(cars.value.max);
  }
  const RangeField range = ParseRange(root, "range_m", c.range_m);
  range.Check(range.value.min > 0.0, "min", "must be positive");
  c.range_m = range.value;
  const RangeField heading = ParseRange(root, "heading_deg", c.heading, kDegToRad);
  heading.Check(heading.value.max - heading.value.min <= kTwoPi * (1 + 1e-12), "max",
                "max - min must not exceed 360");
  c.heading = heading.value;
  c.lateral_m = ParseRange(root, "lateral_m", c.lateral_m).value;
  std::optional<RangeField> ego_d;
  if (const std::optional<YamlMap> ego = root.OptionalMap("ego")) {
    ego_d = ParseRange(*ego, "d_m", c.ego_d_m);
    c.ego_d_m = ego_d->value;
    c.ego_max_attempts = ego->Get<int>("max_attempts", c.ego_max_attempts);
    ego->Check(c.ego_max_attempts >= 1 && c.ego_max_attempts <= kMaxAttempts, "max_attempts",
               "must be in 1.." + std::to_string(kMaxAttempts));
  }
  if (const std::optional<YamlMap> sun = root.OptionalMap("sun")) {
    const RangeField elevation = ParseRange(*sun, "elevation_deg", c.sun_elevation, kDegToRad);
    elevation.Check(elevation.value.min >= -0.5 * kPi * (1 + 1e-12), "min", "must be >= -90");
    elevation.Check(elevation.value.max <= 0.5 * kPi * (1 + 1e-12), "max", "must be <= 90");
    c.sun_elevation = elevation.value;
    const RangeField azimuth = ParseRange(*sun, "azimuth_deg", c.sun_azimuth, kDegToRad);
    azimuth.Check(azimuth.value.max - azimuth.value.min <= kTwoPi * (1 + 1e-12), "max",
                  "max - min must not exceed 360");
    c.sun_azimuth = azimuth.value;
  }
  if (const std::optional<YamlMap> night = root.OptionalMap("night")) {
    c.night_probability = night->Get<double>("probability", 0.0);
    night->Check(c.night_probability >= 0.0 && c.night_probability <= 1.0, "probability",
                 "must be within [0, 1]");
  }
  if (const std::optional<YamlMap> look = root.OptionalMap("appearance")) {
    c.appearance = true;
    c.pbr_probability = look->Get<double>("pbr", 0.0);
    look->Check(c.pbr_probability >= 0.0 && c.pbr_probability <= 1.0, "pbr",
                "must be within [0, 1]");
    const RangeField turbidity = ParseRange(*look, "turbidity", c.turbidity);
    turbidity.Check(turbidity.value.min >= 2.0, "min", "must be >= 2");
    turbidity.Check(turbidity.value.max <= 10.0, "max", "must be <= 10");
    c.turbidity = turbidity.value;
    c.textures_probability = look->Get<double>("textures", 0.0);
    look->Check(c.textures_probability >= 0.0 && c.textures_probability <= 1.0, "textures",
                "must be within [0, 1]");
  }
  c.livery_names = root.Get<std::vector<std::string>>("livery", {});
  for (const std::string& name : c.livery_names) {
    try {
      c.liveries.push_back(ParseColor(name));
    } catch (const std::invalid_argument& e) {
      root.Fail("livery", "'" + name + "': " + e.what());
    }
  }
  const RangeField exposure = ParseRange(root, "exposure", c.exposure);
  exposure.Check(exposure.value.min > 0.0, "min", "must be positive");
  c.exposure = exposure.value;
  if (const std::optional<YamlMap> split = root.OptionalMap("split")) {
    c.split_train = split->Get<double>("train", 0.0);
    c.split_val = split->Get<double>("val", 0.0);
    c.split_test = split->Get<double>("test", 0.0);
    for (const char* key : {"train", "val", "test"}) {
      split->Check(split->Get<double>(key, 0.0) >= 0.0, key, "must be >= 0");
    }
    const double sum = c.split_train + c.split_val + c.split_test;
    root.Check(std::abs(sum - 1.0) <= kSplitTolerance, "split",
               "train + val + test must sum to 1, got " + Num(sum));
  }
  if (const std::optional<YamlMap> motion = root.OptionalMap("motion")) {
    RandomFramesConfig::Motion m;
    const auto range = [&](const char* key, double scale, double lo, double hi, const char* bound) {
      const RangeField f = ParseRange(*motion, key, {0.0, 0.0}, scale);
      f.Check(f.value.min >= lo * scale * (1 + 1e-12) - 1e-12, "min", bound);
      f.Check(f.value.max <= hi * scale * (1 + 1e-12) + 1e-12, "max", bound);
      return f.value;
    };
    m.ego_speed_mps = range("ego_speed_mps", 1.0, 0.0, 150.0, "must be within [0, 150] m/s");
    m.ego_yaw_rate =
        range("ego_yaw_rate_deg_s", kDegToRad, -180.0, 180.0, "must be within [-180, 180] deg/s");
    m.relative_speed_mps =
        range("relative_speed_mps", 1.0, -100.0, 100.0, "must be within [-100, 100] m/s");
    m.lateral_speed_mps =
        range("lateral_speed_mps", 1.0, -20.0, 20.0, "must be within [-20, 20] m/s");
    c.motion = m;
  }
  if (const std::optional<YamlMap> sensor = root.OptionalMap("sensor")) {
    RandomFramesConfig::Sensor v;
    const auto range = [&](const char* key, double lo, double hi, const char* bound) {
      std::optional<UniformRange> out;
      if (!sensor->Has(key)) return out;
      const RangeField f = ParseRange(*sensor, key, {lo, lo});
      f.Check(f.value.min >= lo, "min", bound);
      f.Check(f.value.max <= hi, "max", bound);
      out = f.value;
      return out;
    };
    v.read_noise_e = range("read_noise_e", 0.0, 1000.0, "must be within [0, 1000] e-");
    v.ae_target = range("ae_target", 1e-4, 1e3, "must be within [1e-4, 1000]");
    v.white_balance_scale = range("white_balance_scale", 0.5, 2.0, "must be within [0.5, 2]");
    c.sensor = v;
  }
  c.min_gap_m = root.Get<double>("min_gap_m", c.min_gap_m);
  root.Check(c.min_gap_m >= 0.0, "min_gap_m", "must be >= 0");
  c.max_attempts = root.Get<int>("max_attempts", c.max_attempts);
  root.Check(c.max_attempts >= 1 && c.max_attempts <= kMaxAttempts, "max_attempts",
             "must be in 1.." + std::to_string(kMaxAttempts));
  c.image_margin_px = root.Get<double>("image_margin_px", c.image_margin_px);
  root.Check(c.image_margin_px > -0.5 * std::min(in.width, in.height), "image_margin_px",
             "must be more than minus half the smaller image side");
  return ego_d;
}

}  // namespace

std::unique_ptr<RandomFrames> RandomFrames::FromYaml(YamlFile& file,
                                                     const RandomFramesLoadOptions& options) {
  options.Check();
  std::unique_ptr<RandomFrames> out(new RandomFrames());
  out->options_ = options;
  RandomFramesConfig& c = out->config_;
  const YamlMap root = file.Root();
  const std::vector<YamlMap> scene_maps = ParseSceneEntries(root, c);
  out->camera_ = ParseCameraRig(root, "camera");
  out->visibility_ = ParseVisibilityModel(root);
  const CameraIntrinsics& in = out->camera_.intrinsics;
  const std::optional<RangeField> ego_d = ParseDistributions(root, in, c);
  root.Check(!c.sensor || !out->camera_.sensor.ideal, "sensor",
             "the camera's sensor is ideal: nothing to vary (give the camera a sensor, e.g. "
             "sensor: imx728_like)");
  file.Finish();

  // Scenes and what the sampler needs of each.
  out->lens_.emplace(in);
  const double half_diagonal = 0.5 * std::hypot(options.car_length, options.car_width);
  const double camera_ahead = std::max(0.0, out->camera_.vehicle_from_cam.translation().x());
  double total_weight = 0.0;
  for (std::size_t i = 0; i < c.scenes.size(); ++i) {
    const RandomFramesConfig::SceneEntry& entry = c.scenes[i];
    out->scenes_.push_back(LoadScene(entry.path));
    out->scene_hashes_.push_back(PurposeId(ReadFile(entry.path)));
    const Track& track = out->scenes_.back().track;
    const std::string scene_name = "scene '" + out->scenes_.back().name + "'";
    SceneBounds b;
    const double band = track.half_width() - 0.5 * options.car_width;
    const auto within_road = [&](const UniformRange& r) {
      return UniformRange{std::max(r.min, -band), std::min(r.max, band)};
    };
    b.lateral = within_road(c.lateral_m);
    const std::string off_road =
        "does not meet the road band |d| <= " + Num(band) + " m of " + scene_name;
    if (!(b.lateral.min <= b.lateral.max)) root.Fail("lateral_m", off_road);
    b.ego_d = within_road(c.ego_d_m);
    if (!(b.ego_d.min <= b.ego_d.max)) {
      if (ego_d) ego_d->parent.Fail("d_m", off_road);
      root.Fail("ego", off_road);
    }
    b.edge_margin = half_diagonal;
    if (track.closed()) {
      b.ego_s = {0.0, track.length()};
    } else {
      b.ego_s = {half_diagonal, track.length() - half_diagonal - camera_ahead - c.range_m.max};
      if (!(b.ego_s.min < b.ego_s.max)) {
        scene_maps[i].Fail("file", "the open track of " + scene_name + " (" + Num(track.length()) +
                                       " m) is too short for range_m.max " + Num(c.range_m.max) +
                                       " m ahead of the ego");
      }
    }
    b.path = BuildCentrePath(track, 0.5 * options.car_height);
    out->bounds_.push_back(b);
    total_weight += entry.weight;
    out->cumulative_weight_.push_back(total_weight);
  }
  for (double& w : out->cumulative_weight_) w /= total_weight;
  out->cumulative_weight_.back() = 1.0;
  return out;
}

FramePlan RandomFrames::Plan(std::int64_t frame, std::uint64_t seed) const {
  return Sample(frame, seed).plan;
}

RandomFrame RandomFrames::Sample(std::int64_t frame, std::uint64_t seed) const {
  if (frame < 0) throw std::out_of_range("RandomFrames::Sample: negative frame");
  const std::uint64_t k = static_cast<std::uint64_t>(frame);
  const RandomFramesConfig& c = config_;
  RandomFrame out;
  FramePlan& plan = out.plan;
  plan.frame = frame;
  plan.time_s = 0.0;

  CounterRng scene_rng(seed, k, "scene");
  const double u_scene = scene_rng.Uniform();
  plan.scene = static_cast<int>(
      std::upper_bound(cumulative_weight_.begin(), cumulative_weight_.end() - 1, u_scene) -
      cumulative_weight_.begin());
  const Scene& scene = scenes_[plan.scene];
  const Track& track = scene.track;
  const SceneBounds& b = bounds_[plan.scene];

  // The opponents' targets, fixed over the ego's attempts.
  CounterRng count_rng(seed, k, "cars");
  const int n = c.cars_min + static_cast<int>(count_rng.Below(c.cars_max - c.cars_min + 1));
  std::vector<SampledCar> targets(n);
  std::vector<std::optional<Eigen::Vector3f>> liveries(n);
  for (int i = 0; i < n; ++i) {
    CounterRng rng(seed, k, HashCombine(PurposeId("car"), static_cast<std::uint64_t>(i)));
    targets[i].range_m = rng.Uniform(c.range_m.min, c.range_m.max);
    const double h = std::fmod(rng.Uniform(c.heading.min, c.heading.max), kTwoPi);
    targets[i].heading = h < 0.0 ? h + kTwoPi : h;
    if (targets[i].heading >= kTwoPi) targets[i].heading = 0.0;
    if (!c.liveries.empty()) liveries[i] = c.liveries[rng.Below(c.liveries.size())];
  }

  // Ego attempts: the first that places every opponent, else the one that places the most
  // (the earliest among equals).
  CounterRng ego_rng(seed, k, "ego");
  int best_placed = -1;
  std::vector<SampledCar> cars;  // of the current attempt
  std::vector<PlannedCar> planned;
  planned.reserve(n);
  for (int a = 0; a < c.ego_max_attempts && best_placed < n; ++a) {
    CarOnTrack ego;
    ego.s = track.WrapS(ego_rng.Uniform(b.ego_s.min, b.ego_s.max));
    ego.d = ego_rng.Uniform(b.ego_d.min, b.ego_d.max);
    ego.yaw = 0.0;
    const Eigen::Isometry3d world_from_ego = WorldFromCarOnTrack(track, ego.s, ego.d, ego.yaw);
    const View view = MakeView(world_from_ego * camera_.vehicle_from_cam);
    std::array<Eigen::Isometry3d, kMaxCars + 1> placed;
    placed[0] = world_from_ego;
    PlaceContext context{&track,
                         b.path.get(),
                         &*lens_,
                         &view,
                         placed.data(),
                         1,
                         options_.car_length,
                         options_.car_width,
                         options_.car_height,
                         c.min_gap_m,
                         c.image_margin_px,
                         b.edge_margin};
    cars = targets;
    planned.clear();
    bool abandoned = false;
    for (int i = 0; i < n; ++i) {
      if (static_cast<int>(planned.size()) + (n - i) <= best_placed) {
        abandoned = true;  // cannot beat the best attempt any more
        break;
      }
      CounterRng rng(seed, k,
                     HashCombine(HashCombine(PurposeId("lateral"), static_cast<std::uint64_t>(i)),
                                 static_cast<std::uint64_t>(a)));
      SampledCar& car = cars[i];
      for (int attempt = 0; attempt < c.max_attempts; ++attempt) {
        car.lateral_m = rng.Uniform(b.lateral.min, b.lateral.max);
        car.attempts = attempt + 1;
        if (const std::optional<CarOnTrack> pose =
                PlaceCar(context, ego.s, car.range_m, car.heading, car.lateral_m)) {
          car.plan_index = static_cast<int>(planned.size());
          planned.push_back({*pose, liveries[i], CarOnTrackRate{}});
          placed[context.num_placed++] = WorldFromCarOnTrack(track, pose->s, pose->d, pose->yaw);
          break;
        }
      }
    }
    if (abandoned || static_cast<int>(planned.size()) <= best_placed) continue;
    best_placed = static_cast<int>(planned.size());
    plan.ego = ego;
    plan.cars = planned;
    out.cars = cars;
    out.ego_attempt = a + 1;
  }

  CounterRng sun_rng(seed, k, "sun");
  Sun sun = scene.sun;
  sun.elevation = sun_rng.Uniform(c.sun_elevation.min, c.sun_elevation.max);
  sun.azimuth = sun_rng.Uniform(c.sun_azimuth.min, c.sun_azimuth.max);
  plan.sun = sun;
  if (c.night_probability > 0.0) {
    CounterRng night_rng(seed, k, "night");
    plan.night = night_rng.Uniform() < c.night_probability;
  }
  if (c.appearance) {
    CounterRng look_rng(seed, k, "appearance");
    Appearance a;
    a.pbr = look_rng.Uniform() < c.pbr_probability;
    a.turbidity = static_cast<float>(look_rng.Uniform(c.turbidity.min, c.turbidity.max));
    a.textures = look_rng.Uniform() < c.textures_probability;
    a.texture_seed = look_rng.Bits() >> 33;  // what a scene's surfaces.seed can hold
    plan.appearance = a;
  }
  CounterRng exposure_rng(seed, k, "exposure");
  plan.exposure = exposure_rng.Uniform(c.exposure.min, c.exposure.max);
  CounterRng split_rng(seed, k, "split");
  const double u_split = split_rng.Uniform();
  plan.split = u_split < c.split_train                 ? "train"
               : u_split < c.split_train + c.split_val ? "val"
                                                       : "test";
  if (c.sensor) {
    const RandomFramesConfig::Sensor& v = *c.sensor;
    CounterRng sensor_rng(seed, k, "sensor");
    if (v.read_noise_e) {
      plan.sensor.read_noise_e = sensor_rng.Uniform(v.read_noise_e->min, v.read_noise_e->max);
    }
    if (v.ae_target) plan.sensor.ae_target = sensor_rng.Uniform(v.ae_target->min, v.ae_target->max);
    if (v.white_balance_scale) {
      for (double& scale : plan.sensor.white_balance_scale) {
        scale = sensor_rng.Uniform(v.white_balance_scale->min, v.white_balance_scale->max);
      }
    }
  }
  if (c.motion) {
    const RandomFramesConfig::Motion& m = *c.motion;
    CounterRng motion_rng(seed, k, "motion");
    plan.ego_rate.s = motion_rng.Uniform(m.ego_speed_mps.min, m.ego_speed_mps.max);
    plan.ego_rate.yaw = motion_rng.Uniform(m.ego_yaw_rate.min, m.ego_yaw_rate.max);
    for (std::size_t i = 0; i < plan.cars.size(); ++i) {
      CounterRng car_rng(seed, k, HashCombine(PurposeId("motion"), static_cast<std::uint64_t>(i)));
      plan.cars[i].rate.s =
          plan.ego_rate.s + car_rng.Uniform(m.relative_speed_mps.min, m.relative_speed_mps.max);
      plan.cars[i].rate.d = car_rng.Uniform(m.lateral_speed_mps.min, m.lateral_speed_mps.max);
    }
  }
  return out;
}

std::string RandomFrames::ConfigJson() const {
  const RandomFramesConfig& c = config_;
  Json out;
  out["type"] = "random";
  Json scenes = Json::array();
  for (std::size_t i = 0; i < c.scenes.size(); ++i) {
    scenes.push_back({{"file", c.scenes[i].file},
                      {"name", scenes_[i].name},
                      {"weight", c.scenes[i].weight},
                      {"fnv1a64", Hex(scene_hashes_[i], 16)}});
  }
  out["scenes"] = scenes;
  out["camera"] = CameraConfigJson(camera_);
  out["visibility"] = VisibilityModelName(visibility_);
  out["car"] = {{"length_m", options_.car_length},
                {"width_m", options_.car_width},
                {"height_m", options_.car_height}};
  out["cars"] = {{"min", c.cars_min}, {"max", c.cars_max}};
  out["range_m"] = RangeJson(c.range_m);
  out["heading"] = RangeJson(c.heading);
  out["lateral_m"] = RangeJson(c.lateral_m);
  out["ego"] = {{"d_m", RangeJson(c.ego_d_m)}, {"max_attempts", c.ego_max_attempts}};
  out["sun"] = {{"elevation", RangeJson(c.sun_elevation)}, {"azimuth", RangeJson(c.sun_azimuth)}};
  if (c.night_probability > 0.0) out["night"] = {{"probability", c.night_probability}};
  if (c.appearance) {
    out["appearance"] = {{"pbr", c.pbr_probability},
                         {"turbidity", RangeJson(c.turbidity)},
                         {"textures", c.textures_probability}};
  }
  Json liveries = Json::array();
  for (std::size_t i = 0; i < c.liveries.size(); ++i) {
    const Eigen::Vector3f& rgb = c.liveries[i];
    liveries.push_back({{"name", c.livery_names[i]}, {"linear_rgb", {rgb.x(), rgb.y(), rgb.z()}}});
  }
  out["livery"] = liveries;
  out["exposure"] = RangeJson(c.exposure);
  out["split"] = {{"train", c.split_train}, {"val", c.split_val}, {"test", c.split_test}};
  out["min_gap_m"] = c.min_gap_m;
  out["max_attempts"] = c.max_attempts;
  out["image_margin_px"] = c.image_margin_px;
  if (c.sensor) {  // only when given, as motion below
    Json sensor = Json::object();
    if (c.sensor->read_noise_e) sensor["read_noise_e"] = RangeJson(*c.sensor->read_noise_e);
    if (c.sensor->ae_target) sensor["ae_target"] = RangeJson(*c.sensor->ae_target);
    if (c.sensor->white_balance_scale) {
      sensor["white_balance_scale"] = RangeJson(*c.sensor->white_balance_scale);
    }
    out["sensor"] = sensor;
  }
  if (c.motion) {  // only when given: the records of configurations without it are unchanged
    out["motion"] = {{"ego_speed_mps", RangeJson(c.motion->ego_speed_mps)},
                     {"ego_yaw_rate", RangeJson(c.motion->ego_yaw_rate)},
                     {"relative_speed_mps", RangeJson(c.motion->relative_speed_mps)},
                     {"lateral_speed_mps", RangeJson(c.motion->lateral_speed_mps)}};
  }
  return out.dump();
}

std::unique_ptr<RandomFrames> LoadRandomFrames(const std::string& path,
                                               const RandomFramesLoadOptions& options) {
  YamlFile file = YamlFile::Load(path);
  return RandomFrames::FromYaml(file, options);
}

std::unique_ptr<RandomFrames> LoadRandomFramesFromString(const std::string& text,
                                                         const std::string& name,
                                                         const RandomFramesLoadOptions& options) {
  YamlFile file = YamlFile::FromString(text, name);
  return RandomFrames::FromYaml(file, options);
}

}  // namespace sparksim
