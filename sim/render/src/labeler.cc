#include "sparksim/render/labeler.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

#include "sparksim/geometry/random.h"

namespace sparksim {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kInf = std::numeric_limits<double>::infinity();
// Widening of a hull's image bound (Labeler::BoundHullImage), px.
constexpr double kBoundMarginPx = 0.05;
// A part is convex when none of its vertices lies deeper than this inside its convex hull
// (the tessellation's own flat facets stay far below it), m.
constexpr double kConvexToleranceM = 1e-4;
// ... and when its surface equals its hull's to this fraction.
constexpr double kConvexAreaTolerance = 1e-4;

// The lens bends straight lines (some distortion coefficient is not zero).
bool Distorts(const Camera& camera) {
  const std::vector<double>& dist = camera.intrinsics().dist;
  return std::any_of(dist.begin(), dist.end(), [](double d) { return d != 0.0; });
}

// Projects a camera-frame point for the silhouette. Points beyond the lens model's valid
// radius are moved onto its boundary along their own direction (the distortion is monotonic up
// to there), so a folding polynomial can never bring them back into the image.
Eigen::Vector2d ProjectForSilhouette(const Camera& camera, const Eigen::Vector3d& p) {
  const Projection proj = camera.Project(p);
  if (proj.in_model) return proj.uv;
  const Eigen::Vector2d xy(p.x() / p.z(), p.y() / p.z());
  const double r = camera.valid_radius() * (1.0 - 1e-9);
  const Eigen::Vector2d d = camera.Distort(xy.normalized() * r);
  const CameraIntrinsics& in = camera.intrinsics();
  // Far beyond the image along the same azimuth.
  const Eigen::Vector2d edge(in.fx * d.x() + in.cx, in.fy * d.y() + in.cy);
  const Eigen::Vector2d centre(in.cx, in.cy);
  return centre + (edge - centre) * 10.0;
}

double PolygonArea(const std::vector<cv::Point2f>& poly) {
  return poly.size() < 3 ? 0.0 : std::abs(cv::contourArea(poly));
}

}  // namespace

std::vector<std::array<double, 4>> SupersampleBoxes(const FrameLabels& labels,
                                                    double max_height_px) {
  std::vector<std::array<double, 4>> boxes;
  for (const CarLabel& car : labels.cars) {
    if (car.in_view && car.box2d[3] - car.box2d[1] <= max_height_px) boxes.push_back(car.box2d);
  }
  return boxes;
}

void FeatureVisibilityOptions::Check() const {
  for (const auto& [name, r] : {std::pair{"wheel_radius_m", wheel_radius_m},
                                std::pair{"top_camera_radius_m", top_camera_radius_m},
                                std::pair{"wing_radius_m", wing_radius_m}}) {
    if (!(r > 0.0 && r <= 2.0)) {
      throw std::invalid_argument(std::string("feature visibility: ") + name +
                                  " must be in (0, 2] m");
    }
  }
  if (samples < 1 || samples > 256) {
    throw std::invalid_argument("feature visibility: samples must be in 1..256");
  }
  if (!(min_fraction > 0.0 && min_fraction <= 1.0)) {
    throw std::invalid_argument("feature visibility: min_fraction must be in (0, 1]");
  }
}

void LabelOptions::Check() const {
  feature.Check();
  if (!(surface_tolerance_m >= 0.0) || !(surface_tolerance_per_m >= 0.0)) {
    throw std::invalid_argument("LabelOptions: tolerances must be non-negative");
  }
  if (!(self_radius_m >= 0.0))
    throw std::invalid_argument("LabelOptions: self_radius_m must be >= 0");
  if (!(near_plane_m > 0.0)) throw std::invalid_argument("LabelOptions: near_plane_m must be > 0");
  if (!(edge_step_per_depth > 0.0)) {
    throw std::invalid_argument("LabelOptions: edge_step_per_depth must be > 0");
  }
}

Labeler::Labeler(const CarAsset& car, const LabelOptions& options) : car_(car), options_(options) {
  options_.Check();
  std::vector<Eigen::Vector3d> vertices;
  vertices.reserve(car.mesh.vertices.size());
  for (const Eigen::Vector3f& v : car.mesh.vertices) vertices.push_back(v.cast<double>());
  // The whole car's hull and each part's, in parallel (a run's set-up waits for them).
  part_hulls_.resize(car.parts.size());
  part_triangles_.resize(car.parts.size());
  tbb::parallel_for(std::size_t{0}, car.parts.size() + 1, [&](std::size_t i) {
    if (i == car.parts.size()) {
      car_hull_ = MakeHullShape(vertices);
      return;
    }
    const MeshPart& part = car.parts[i];
    std::vector<char> used(vertices.size(), 0);
    std::vector<Eigen::Vector3d> part_vertices;
    for (std::uint32_t t = part.first_triangle; t < part.first_triangle + part.num_triangles; ++t) {
      for (int k = 0; k < 3; ++k) {
        const int v = car.mesh.triangles[t][k];
        if (!used[v]) part_vertices.push_back(vertices[v]);
        used[v] = 1;
      }
    }
    part_hulls_[i] = MakeHullShape(part_vertices);
    double area = 0.0;  // the part's surface
    for (std::uint32_t t = part.first_triangle; t < part.first_triangle + part.num_triangles; ++t) {
      const Eigen::Vector3i& tri = car.mesh.triangles[t];
      area +=
          0.5 *
          (vertices[tri[1]] - vertices[tri[0]]).cross(vertices[tri[2]] - vertices[tri[0]]).norm();
    }
    if (!IsConvex(part_hulls_[i], part_vertices, area)) {
      for (std::uint32_t t = part.first_triangle; t < part.first_triangle + part.num_triangles;
           ++t) {
        const Eigen::Vector3i& tri = car.mesh.triangles[t];
        part_triangles_[i].push_back({vertices[tri[0]], vertices[tri[1]], vertices[tri[2]]});
      }
    }
  });
  if (options_.visibility == VisibilityModel::kFeature) {
    const FeatureVisibilityOptions& f = options_.feature;
    // A car symmetric about its x-z plane gets mirrored patches for the mirrored keypoints, so
    // that left and right are judged alike (independent draws would differ near the threshold).
    std::set<std::array<std::int64_t, 3>> grid;  // vertices on a 10 um grid
    const auto cell = [](const Eigen::Vector3d& p) {
      return std::array<std::int64_t, 3>{std::llround(p.x() * 1e5), std::llround(p.y() * 1e5),
                                         std::llround(p.z() * 1e5)};
    };
    for (const Eigen::Vector3d& v : vertices) grid.insert(cell(v));
    const bool symmetric =
        std::all_of(vertices.begin(), vertices.end(), [&](const Eigen::Vector3d& v) {
          return grid.count(cell(Eigen::Vector3d(v.x(), -v.y(), v.z()))) > 0;
        });
    for (int k = 0; k < kNumKeypoints; ++k) {
      const int partner = kKeypointFlipIndex[k];
      if (symmetric && partner < k &&
          (car.keypoints[k] - Eigen::Vector3d(car.keypoints[partner].x(),
                                              -car.keypoints[partner].y(),
                                              car.keypoints[partner].z()))
                  .norm() < 1e-6) {
        FeaturePatch& patch = feature_patches_[k];
        patch = feature_patches_[partner];
        for (Eigen::Vector3d& p : patch.points) p.y() = -p.y();
        for (Eigen::Vector3d& n : patch.normals) n.y() = -n.y();
        patch_radius_[k] = patch_radius_[partner];
        continue;
      }
      const double radius = k < 4    ? f.wheel_radius_m
                            : k == 4 ? f.top_camera_radius_m
                                     : f.wing_radius_m;
      feature_patches_[k] = MakeFeaturePatch(car.mesh, car.keypoints[k], radius, f.samples,
                                             static_cast<std::uint64_t>(k));
      patch_radius_[k] = radius;
    }
  }
  car_.mesh = TriangleMesh{};  // only the keypoints and dims are needed from here on
}

Labeler::FeaturePatch Labeler::MakeFeaturePatch(const TriangleMesh& mesh,
                                                const Eigen::Vector3d& centre, double radius,
                                                int samples, std::uint64_t stream) {
  // The triangles reaching into the ball, drawn by area; points outside the ball rejected.
  std::vector<int> near;
  std::vector<double> cumulative;
  double total = 0.0;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    const Eigen::Vector3d a = mesh.vertices[tri[0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[tri[1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[tri[2]].cast<double>();
    const Eigen::Vector3d mid = (a + b + c) / 3.0;
    const double reach =
        std::max({(a - mid).norm(), (b - mid).norm(), (c - mid).norm()});  // bounding sphere
    if ((mid - centre).norm() > radius + reach) continue;
    near.push_back(static_cast<int>(t));
    total += 0.5 * (b - a).cross(c - a).norm();
    cumulative.push_back(total);
  }
  FeaturePatch patch;
  if (near.empty() || !(total > 0.0)) return patch;
  CounterRng rng(0, stream, "feature_patch");
  for (int attempt = 0; attempt < 1000 * samples && patch.points.size() < std::size_t(samples);
       ++attempt) {
    const double pick = rng.Uniform() * total;
    const std::size_t i = std::min<std::size_t>(
        std::upper_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin(),
        near.size() - 1);
    const Eigen::Vector3i& tri = mesh.triangles[near[i]];
    const Eigen::Vector3d a = mesh.vertices[tri[0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[tri[1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[tri[2]].cast<double>();
    const double r1 = std::sqrt(rng.Uniform()), r2 = rng.Uniform();  // uniform on the triangle
    const Eigen::Vector3d p = a * (1.0 - r1) + b * (r1 * (1.0 - r2)) + c * (r1 * r2);
    const Eigen::Vector3d normal = (b - a).cross(c - a);
    if ((p - centre).norm() > radius || !(normal.norm() > 0.0)) continue;
    patch.points.push_back(p);
    patch.normals.push_back(normal.normalized());
  }
  return patch;
}

Labeler::HullShape Labeler::MakeHullShape(const std::vector<Eigen::Vector3d>& vertices) {
  const ConvexHull hull = ComputeConvexHull(vertices);
  HullShape shape;
  std::vector<int> remap(vertices.size(), -1);
  for (int v : hull.vertices) {
    remap[v] = static_cast<int>(shape.points.size());
    shape.points.push_back(vertices[v]);
  }
  for (const auto& e : hull.edges) shape.edges.push_back({remap[e[0]], remap[e[1]]});
  Eigen::AlignedBox3d& bounds = shape.bounds;
  for (const Eigen::Vector3d& p : shape.points) bounds.extend(p);
  shape.centre = bounds.center();
  for (const Eigen::Vector3d& p : shape.points) {
    shape.radius = std::max(shape.radius, (p - shape.centre).norm());
  }
  if (!hull.exact || hull.faces.empty()) return shape;
  // Face planes, and the faces on either side of each edge.
  std::map<std::array<int, 2>, std::array<int, 2>> faces_of_edge;
  for (std::size_t f = 0; f < hull.faces.size(); ++f) {
    const auto& face = hull.faces[f];
    const Eigen::Vector3d a = vertices[face[0]], b = vertices[face[1]], c = vertices[face[2]];
    const Eigen::Vector3d normal = (b - a).cross(c - a);
    shape.area += 0.5 * normal.norm();
    const Eigen::Vector3d n = normal.normalized();
    for (int k = 0; k < 3; ++k) shape.planes[k].push_back(n[k]);
    shape.planes[3].push_back(n.dot(a));
    for (int k = 0; k < 3; ++k) {
      std::array<int, 2> e = {remap[face[k]], remap[face[(k + 1) % 3]]};
      if (e[0] > e[1]) std::swap(e[0], e[1]);
      auto [it, inserted] = faces_of_edge.try_emplace(e, std::array<int, 2>{-1, -1});
      (it->second[0] < 0 ? it->second[0] : it->second[1]) = static_cast<int>(f);
    }
  }
  for (const auto& e : shape.edges) {
    const auto it = faces_of_edge.find(e[0] < e[1] ? e : std::array<int, 2>{e[1], e[0]});
    if (it == faces_of_edge.end() || it->second[1] < 0) {  // not a closed hull: no contours
      shape.planes = {};
      shape.edge_faces = {};
      return shape;
    }
    shape.edge_faces[0].push_back(it->second[0]);
    shape.edge_faces[1].push_back(it->second[1]);
  }
  return shape;
}

bool Labeler::IsConvex(const HullShape& hull, const std::vector<Eigen::Vector3d>& vertices,
                       double area) {
  const std::array<std::vector<double>, 4>& planes = hull.planes;
  if (planes[0].empty()) return false;  // no exact hull: treated as not convex
  // A part whose vertices all lie on its hull's faces can still leave parts of them bare (a
  // flat plate with a notch in its outline): its surface then falls short of the hull's.
  if (!(std::abs(area - hull.area) <= kConvexAreaTolerance * hull.area)) return false;
  for (const Eigen::Vector3d& p : vertices) {
    // The depth of p inside the hull: its distance to the nearest face plane.
    double depth = kInf;
    for (std::size_t f = 0; f < planes[0].size(); ++f) {
      depth = std::min(depth, planes[3][f] - (planes[0][f] * p.x() + planes[1][f] * p.y() +
                                              planes[2][f] * p.z()));
    }
    if (depth > kConvexToleranceM) return false;
  }
  return true;
}

namespace {

// Which side of each face's plane `eye` is on: 1 in front, -1 behind, 0 within 1e-9 m.
__attribute__((target_clones("avx2", "default"))) void ClassifyFaces(
    const std::array<std::vector<double>, 4>& planes, const Eigen::Vector3d& eye, int* side) {
  const double* const px = planes[0].data();
  const double* const py = planes[1].data();
  const double* const pz = planes[2].data();
  const double* const pw = planes[3].data();
  const std::size_t n = planes[0].size();
  const double ex = eye.x(), ey = eye.y(), ez = eye.z();
  for (std::size_t f = 0; f < n; ++f) {
    const double d = px[f] * ex + py[f] * ey + pz[f] * ez - pw[f];
    side[f] = (d > 1e-9) - (d < -1e-9);
  }
}

// The indices of the contour edges (between faces on opposite sides, or along an edge-on face)
// into `contour`, without a branch per edge; returns their number (about one edge in ten).
std::size_t GatherContourEdges(const std::array<std::vector<int>, 2>& edge_faces, const int* side,
                               int* contour) {
  const int* const f0 = edge_faces[0].data();
  const int* const f1 = edge_faces[1].data();
  const std::size_t n = edge_faces[0].size();
  std::size_t count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const int a = side[f0[i]], b = side[f1[i]];
    contour[count] = static_cast<int>(i);
    count += static_cast<std::size_t>((a != b) | (a == 0));
  }
  return count;
}

}  // namespace

std::vector<Eigen::Vector2d> Labeler::ProjectHull(const HullShape& shape, const Camera& camera,
                                                  const Eigen::Isometry3d& cam_from_car,
                                                  std::vector<Eigen::Vector3d>* points_cam) const {
  const double near = options_.near_plane_m;
  std::vector<Eigen::Vector2d> image_points;
  if (points_cam) points_cam->clear();
  const auto keep = [points_cam](const Eigen::Vector3d& p) {
    if (points_cam) points_cam->push_back(p);
  };
  const bool distorted = Distorts(camera);

  // The contour, when the hull's bounding sphere is in front of the near plane: the edges
  // whose faces turn opposite ways (or one edge-on) to the camera centre. Only their vertices
  // are transformed and projected.
  if (options_.contour_silhouette && !shape.edge_faces[0].empty() &&
      (cam_from_car * shape.centre).z() - shape.radius >= near) {
    const Eigen::Vector3d eye = cam_from_car.inverse().translation();
    // Scratch reused per thread (referenced once: each thread_local access costs a lookup).
    struct Scratch {
      std::vector<int> side, contour_edges, contour, vertex_slot;
      std::vector<Eigen::Vector3d> cam;
    };
    thread_local Scratch scratch;
    std::vector<int>& side = scratch.side;
    std::vector<int>& contour_edges = scratch.contour_edges;
    std::vector<int>& contour = scratch.contour;
    std::vector<int>& vertex_slot = scratch.vertex_slot;
    std::vector<Eigen::Vector3d>& cam = scratch.cam;
    const std::size_t num_faces = shape.planes[0].size(), num_edges = shape.edges.size();
    side.resize(num_faces);
    contour_edges.resize(num_edges);
    ClassifyFaces(shape.planes, eye, side.data());
    int* const gathered = contour_edges.data();
    const std::size_t num_contour = GatherContourEdges(shape.edge_faces, side.data(), gathered);
    contour.clear();
    cam.clear();
    image_points.reserve(256);
    vertex_slot.assign(shape.points.size(), -1);
    bool in_model = true;
    const auto slot = [&](int v) {
      if (vertex_slot[v] < 0) {
        vertex_slot[v] = static_cast<int>(cam.size());
        cam.push_back(cam_from_car * shape.points[v]);
        const Projection proj = camera.Project(cam.back());
        in_model = in_model && proj.in_model;
        image_points.push_back(proj.uv);
        keep(cam.back());
      }
      return vertex_slot[v];
    };
    for (std::size_t c = 0; c < num_contour; ++c) {
      const std::array<int, 2>& e = shape.edges[static_cast<std::size_t>(gathered[c])];
      contour.push_back(slot(e[0]));
      contour.push_back(slot(e[1]));
    }
    if (in_model && !contour.empty()) {
      if (distorted) {
        for (std::size_t i = 0; i < contour.size(); i += 2) {
          SampleEdge(cam[contour[i]], cam[contour[i + 1]], camera, image_points, points_cam);
        }
      }
      return image_points;
    }
    image_points.clear();  // beyond the lens model: every vertex and edge, below
    if (points_cam) points_cam->clear();
  }

  thread_local std::vector<Eigen::Vector3d> cam;
  cam.resize(shape.points.size());
  for (std::size_t i = 0; i < shape.points.size(); ++i) cam[i] = cam_from_car * shape.points[i];
  ProjectEdges(cam, shape.edges, camera, distorted, image_points, points_cam);
  return image_points;
}

void Labeler::ProjectEdges(const std::vector<Eigen::Vector3d>& cam,
                           const std::vector<std::array<int, 2>>& edges, const Camera& camera,
                           bool distorted, std::vector<Eigen::Vector2d>& image_points,
                           std::vector<Eigen::Vector3d>* points_cam) const {
  const double near = options_.near_plane_m;
  const auto keep = [points_cam](const Eigen::Vector3d& p) {
    if (points_cam) points_cam->push_back(p);
  };
  double max_z = -std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& p : cam) max_z = std::max(max_z, p.z());
  if (max_z < near) return;  // entirely behind the camera
  image_points.reserve(image_points.size() + cam.size() * 2);
  for (const Eigen::Vector3d& p : cam) {
    if (p.z() >= near) {
      image_points.push_back(ProjectForSilhouette(camera, p));
      keep(p);
    }
  }
  for (const auto& e : edges) {
    Eigen::Vector3d a = cam[e[0]];
    Eigen::Vector3d b = cam[e[1]];
    if (a.z() < near && b.z() < near) continue;
    if (a.z() < near || b.z() < near) {  // clip at the near plane
      const Eigen::Vector3d cut = a + (b - a) * ((near - a.z()) / (b.z() - a.z()));
      image_points.push_back(ProjectForSilhouette(camera, cut));
      keep(cut);
      (a.z() < near ? a : b) = cut;
    }
    if (distorted) SampleEdge(a, b, camera, image_points, points_cam);
  }
}

void Labeler::SampleEdge(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Camera& camera,
                         std::vector<Eigen::Vector2d>& image_points,
                         std::vector<Eigen::Vector3d>* points_cam) const {
  const double step = options_.edge_step_per_depth * std::min(a.z(), b.z());
  const int pieces = static_cast<int>(std::ceil((b - a).norm() / step));
  for (int s = 1; s < pieces; ++s) {
    const Eigen::Vector3d p = a + (b - a) * (double(s) / pieces);
    image_points.push_back(ProjectForSilhouette(camera, p));
    if (points_cam) points_cam->push_back(p);
  }
}

std::optional<Eigen::AlignedBox2d> Labeler::BoundHullImage(
    const HullShape& shape, const Camera& camera, const Eigen::Isometry3d& cam_from_car) const {
  // Every point ProjectHull projects (vertices, edge samples) lies in the bounding box. With
  // the box in front of the near plane, no point is clipped, and the pinhole image of the box
  // is the convex hull of its corners' images.
  Eigen::AlignedBox2d xy;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d p =
        cam_from_car * shape.bounds.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c));
    if (!(p.z() >= options_.near_plane_m)) return std::nullopt;
    xy.extend(Eigen::Vector2d(p.x() / p.z(), p.y() / p.z()));
  }
  // The margin covers rounding, the points' conversion to float and the clipping's arithmetic.
  return camera.BoundProjection(xy, kBoundMarginPx);
}

double Labeler::SurfaceTolerance(double distance_m) const {
  return options_.surface_tolerance_m + options_.surface_tolerance_per_m * distance_m;
}

FrameLabels Labeler::Label(const World& world, const Camera& camera,
                           const Eigen::Isometry3d& world_from_cam, double time) const {
  FrameLabels labels;
  labels.camera = camera.intrinsics();
  labels.visibility = options_.visibility;
  labels.world_from_cam = world_from_cam;
  const Eigen::Isometry3d cam_from_world = world_from_cam.inverse();
  for (int i = 0; i < world.num_cars(); ++i) {
    CarLabel& label = labels.cars.emplace_back();
    label.id = i + 1;
    label.world_from_car = world.WorldFromCar(i, time);
    label.cam_from_car = cam_from_world * label.world_from_car;
    label.length = car_.dims.length;
    label.width = car_.dims.width;
    label.height = car_.dims.height;
    const int hidden_by_others = LabelKeypoints(world, camera, world_from_cam, time, label);
    LabelRangeAndHeading(world_from_cam, label);
    if (!LabelSilhouette(camera, label)) continue;  // entirely behind the camera
    // Occlusion estimate without an image: keypoints hidden by other cars or the track among
    // those in the image.
    label.occlusion = label.num_in_image > 0 ? double(hidden_by_others) / label.num_in_image : 0.0;
    label.occlusion_from_pixels = false;
    label.kitti_occluded = KittiOccludedLevel(label.occlusion);
  }
  return labels;
}

namespace {

// The visible box and the occlusion from a car's counted pixels.
void SetImageMeasurements(std::size_t visible, std::size_t amodal, const Eigen::AlignedBox2d& box,
                          CarLabel& car) {
  if (visible > 0) {
    car.box2d_visible = std::array<double, 4>{box.min().x() - 0.5, box.min().y() - 0.5,
                                              box.max().x() + 0.5, box.max().y() + 0.5};
  }
  if (amodal > 0) {
    car.occlusion = std::clamp(1.0 - double(visible) / double(amodal), 0.0, 1.0);
    car.occlusion_from_pixels = true;
    car.kitti_occluded = KittiOccludedLevel(car.occlusion);
  }
}

}  // namespace

std::optional<Labeler::Seen> Labeler::SeenAtRowTime(const World& world, const Camera& camera,
                                                    const PoseTrajectory& world_from_cam,
                                                    const Shutter& shutter, int index,
                                                    const Eigen::Vector3d& p_car,
                                                    std::optional<double> start,
                                                    const Seen* known) const {
  const int height = camera.intrinsics().height;
  constexpr int kMaxIterations = 50;
  constexpr double kSettled = 1e-8;  // s: 3e-5 px at 3,000 px/s, an image speed few cars reach
  // g(t) = MidExposureAt(v(t)) - t, zero at the row time; secant steps (a fixed-point step
  // where the secant is flat), each evaluation one projection at one time.
  Seen seen;
  const auto g = [&](double t) -> std::optional<double> {
    if (known && known->t == t) {  // the poses at the start are known
      seen = *known;
    } else {
      seen.t = t;
      seen.world_from_cam = world_from_cam.At(t);
      seen.world_from_car = world.WorldFromCar(index, t);
      seen.cam_from_car = seen.world_from_cam.inverse() * seen.world_from_car;
    }
    const Eigen::Vector3d p_cam = seen.cam_from_car * p_car;
    const Projection proj = camera.Project(p_cam);
    if (!proj.in_front || !proj.in_model) return std::nullopt;
    return shutter.MidExposureAt(proj.uv.y(), height) - t;
  };
  double t = start ? *start : shutter.MidExposureAt(0.5 * height - 0.5, height);
  std::optional<double> gt = g(t);
  if (!gt) return std::nullopt;
  if (std::abs(*gt) < kSettled) return seen;  // a good first guess
  double t_prev = t, g_prev = *gt;
  t += *gt;  // a fixed-point step first
  for (int i = 0; i < kMaxIterations; ++i) {
    gt = g(t);
    if (!gt) return std::nullopt;
    if (std::abs(*gt) < kSettled) return seen;  // settled
    const double slope = (*gt - g_prev) / (t - t_prev);
    const double step = slope < -0.05 && std::isfinite(slope) ? -*gt / slope : *gt;
    t_prev = t;
    g_prev = *gt;
    t += step;
  }
  return std::nullopt;
}

FrameLabels Labeler::Label(const World& world, const Camera& camera,
                           const PoseTrajectory& world_from_cam, const Shutter& shutter) const {
  if (shutter.still()) return Label(world, camera, world_from_cam.At(0.0), 0.0);
  const int height = camera.intrinsics().height;
  FrameLabels labels;
  labels.camera = camera.intrinsics();
  labels.visibility = options_.visibility;
  labels.world_from_cam = world_from_cam.At(0.0);
  // Where a point has no row time (behind the camera, beyond the lens model), the middle
  // row's: it is not in the image at any time near it.
  const double middle = shutter.MidExposureAt(0.5 * height - 0.5, height);
  for (int i = 0; i < world.num_cars(); ++i) {
    CarLabel& label = labels.cars.emplace_back();
    label.id = i + 1;
    label.length = car_.dims.length;
    label.width = car_.dims.width;
    label.height = car_.dims.height;
    const std::optional<Seen> centre = SeenAtRowTime(world, camera, world_from_cam, shutter, i,
                                                     Eigen::Vector3d(0, 0, 0.5 * label.height));
    const double t_car = centre ? centre->t : middle;
    label.label_time_s = t_car;
    const Eigen::Isometry3d world_from_cam_then =
        centre ? centre->world_from_cam : world_from_cam.At(t_car);
    label.world_from_car = centre ? centre->world_from_car : world.WorldFromCar(i, t_car);
    label.cam_from_car = world_from_cam_then.inverse() * label.world_from_car;
    // The car's image motion over 1 ms from the label time: the silhouette's shear, and each
    // keypoint's first guess of its row time.
    Shear shear;
    shear.dt = 1e-3;
    shear.offset = shutter.MidExposureOffset(height);
    shear.slope = shutter.MidExposureSlope(height);
    shear.label_time = t_car;
    shear.cam_from_car_later =
        world_from_cam.At(t_car + shear.dt).inverse() * world.WorldFromCar(i, t_car + shear.dt);
    const Seen at_car{t_car, world_from_cam_then, label.world_from_car, label.cam_from_car};
    int hidden_by_others = 0;
    for (int k = 0; k < kNumKeypoints; ++k) {
      const Projection now = camera.Project(label.cam_from_car * car_.keypoints[k]);
      const Projection later = camera.Project(shear.cam_from_car_later * car_.keypoints[k]);
      double start = t_car;
      if (now.in_front && now.in_model && later.in_front && later.in_model) {
        start = shear.RowTimeOf(now.uv.y(), (later.uv.y() - now.uv.y()) / shear.dt).value_or(t_car);
      }
      std::optional<Seen> seen = SeenAtRowTime(world, camera, world_from_cam, shutter, i,
                                               car_.keypoints[k], start, &at_car);
      if (!seen) seen = at_car;
      hidden_by_others +=
          LabelKeypoint(world, camera, seen->world_from_cam.translation(), seen->cam_from_car,
                        seen->world_from_car, seen->t, k, label);
    }
    LabelRangeAndHeading(world_from_cam_then, label);
    label.world_from_car = world.WorldFromCar(i, 0.0);      // where it was at the timestamp
    if (!LabelSilhouette(camera, label, &shear)) continue;  // entirely behind the camera
    label.occlusion = label.num_in_image > 0 ? double(hidden_by_others) / label.num_in_image : 0.0;
    label.occlusion_from_pixels = false;
    label.kitti_occluded = KittiOccludedLevel(label.occlusion);
  }
  return labels;
}

int Labeler::LabelKeypoints(const World& world, const Camera& camera,
                            const Eigen::Isometry3d& world_from_cam, double time,
                            CarLabel& label) const {
  int hidden_by_others = 0;
  for (int k = 0; k < kNumKeypoints; ++k) {
    hidden_by_others += LabelKeypoint(world, camera, world_from_cam.translation(),
                                      label.cam_from_car, label.world_from_car, time, k, label);
  }
  return hidden_by_others;
}

int Labeler::LabelKeypoint(const World& world, const Camera& camera, const Eigen::Vector3d& eye,
                           const Eigen::Isometry3d& cam_from_car,
                           const Eigen::Isometry3d& world_from_car, double time, int k,
                           CarLabel& label) const {
  const int index = label.id - 1;
  const Eigen::Vector3f eye_f = eye.cast<float>();
  const float ray_time = static_cast<float>(time);
  KeypointLabel& kp = label.keypoints[k];
  const Eigen::Vector3d p_cam = cam_from_car * car_.keypoints[k];
  const Projection proj = camera.Project(p_cam);
  kp.uv = proj.uv;
  kp.depth_m = p_cam.z();
  if (!proj.in_front || !proj.in_model || !camera.InImage(proj.uv)) return 0;
  ++label.num_in_image;
  const Eigen::Vector3d p_world = world_from_car * car_.keypoints[k];
  const Eigen::Vector3d to_kp = p_world - eye;
  const double dist = to_kp.norm();
  const double reach = dist - SurfaceTolerance(dist);
  const std::optional<RayHit> hit = reach > 0.0
                                        ? world.Intersect(eye_f, (to_kp / dist).cast<float>(), 0.0f,
                                                          static_cast<float>(reach), ray_time)
                                        : std::nullopt;
  if (!hit) {
    kp.vis = kVisible;
    ++label.num_visible;
    return 0;
  }
  // The car's own surface within self_radius_m of the keypoint: the keypoint's pixel shows
  // its own neighbourhood, reached at a grazing angle (the dome's top from below).
  if (hit->car == index && (eye + (to_kp / dist) * static_cast<double>(hit->t) - p_world).norm() <=
                               options_.self_radius_m) {
    kp.vis = kVisible;
    ++label.num_visible;
    return 0;
  }
  if (options_.visibility == VisibilityModel::kFeature &&
      FeatureSeen(world, camera, eye, cam_from_car, world_from_car, time, k)) {
    kp.vis = kVisible;
    ++label.num_visible;
    return 0;
  }
  kp.vis = kOccluded;
  if (hit->car == index) {
    kp.occluder = Occluder::kSelf;
    return 0;
  }
  if (hit->car >= 0) {
    kp.occluder = Occluder::kCar;
    kp.occluder_id = hit->car + 1;
  } else {
    kp.occluder = Occluder::kTrack;
  }
  return 1;
}

bool Labeler::FeatureSeen(const World& world, const Camera& camera, const Eigen::Vector3d& eye,
                          const Eigen::Isometry3d& cam_from_car,
                          const Eigen::Isometry3d& world_from_car, double time, int k) const {
  const FeaturePatch& patch = feature_patches_[k];
  const int total = static_cast<int>(patch.points.size());
  if (total == 0) return false;
  const int needed =
      std::max(1, static_cast<int>(std::ceil(options_.feature.min_fraction * total - 1e-9)));
  // The patch lies within its radius of the keypoint: when that ball's image (a generous
  // bound: the radius at the ball's nearest depth, magnified by 2 for the lens) is inside the
  // image, every sample is, and none needs projecting.
  const CameraIntrinsics& in = camera.intrinsics();
  const Eigen::Vector3d kp_cam = cam_from_car * car_.keypoints[k];
  const double radius = patch_radius_[k];
  bool all_in_image = false;
  if (kp_cam.z() - radius > options_.near_plane_m) {
    const Projection centre = camera.Project(kp_cam);
    const double r_px = 2.0 * std::max(in.fx, in.fy) * radius / (kp_cam.z() - radius) + 1.0;
    all_in_image = centre.in_model && centre.uv.x() - r_px > -0.5 &&
                   centre.uv.x() + r_px < in.width - 0.5 && centre.uv.y() - r_px > -0.5 &&
                   centre.uv.y() + r_px < in.height - 0.5;
  }
  // The samples that face the camera and lie in the image, then their rays until enough are
  // seen or too few are left.
  thread_local std::vector<Eigen::Vector3d> candidates;
  candidates.clear();
  const Eigen::Matrix3d world_rotation = world_from_car.linear();
  for (int i = 0; i < total; ++i) {
    const Eigen::Vector3d to = world_from_car * patch.points[i] - eye;
    if (!((world_rotation * patch.normals[i]).dot(to) < 0.0)) continue;  // faces away
    if (!all_in_image) {
      const Projection proj = camera.Project(cam_from_car * patch.points[i]);
      if (!proj.in_front || !proj.in_model || !camera.InImage(proj.uv)) continue;
    }
    candidates.push_back(to);
  }
  const int n = static_cast<int>(candidates.size());
  const Eigen::Vector3f eye_f = eye.cast<float>();
  int seen = 0;
  for (int i = 0; i < n; ++i) {
    if (seen + (n - i) < needed) return false;  // cannot reach it any more
    const Eigen::Vector3d& to = candidates[i];
    const double dist = to.norm();
    const double reach = dist - SurfaceTolerance(dist);
    if (reach > 0.0 && world.Occluded(eye_f, (to / dist).cast<float>(), 0.0f,
                                      static_cast<float>(reach), static_cast<float>(time))) {
      continue;
    }
    if (++seen >= needed) return true;
  }
  return false;
}

void Labeler::LabelRangeAndHeading(const Eigen::Isometry3d& world_from_cam, CarLabel& label) {
  const Eigen::Vector3d eye = world_from_cam.translation();
  const Eigen::Vector3d centre_world =
      label.world_from_car * Eigen::Vector3d(0, 0, label.height / 2);
  const Eigen::Vector3d to_centre = centre_world - eye;
  label.distance_m = to_centre.norm();
  Eigen::Vector3d forward = world_from_cam.linear() * Eigen::Vector3d::UnitZ();
  forward.z() = 0.0;
  if (forward.norm() < 1e-9) forward = world_from_cam.linear() * -Eigen::Vector3d::UnitY();
  forward.z() = 0.0;
  forward.normalize();
  const Eigen::Vector3d left = Eigen::Vector3d::UnitZ().cross(forward);
  const Eigen::Vector3d car_forward = label.world_from_car.linear() * Eigen::Vector3d::UnitX();
  double heading = std::atan2(car_forward.dot(left), car_forward.dot(forward));
  if (heading < 0.0) heading += kTwoPi;
  label.heading = heading >= kTwoPi ? 0.0 : heading;
  label.azimuth = std::atan2(to_centre.dot(left), to_centre.dot(forward));
}

std::vector<Eigen::Vector2d> Labeler::SilhouettePoints(const HullShape& shape, const Camera& camera,
                                                       const CarLabel& label,
                                                       const Shear* shear) const {
  if (!shear) return ProjectHull(shape, camera, label.cam_from_car);
  thread_local std::vector<Eigen::Vector3d> points_cam;
  std::vector<Eigen::Vector2d> points = ProjectHull(shape, camera, label.cam_from_car, &points_cam);
  ShearPoints(camera, label, *shear, points_cam, points);
  return points;
}

void Labeler::ShearPoints(const Camera& camera, const CarLabel& label, const Shear& shear,
                          const std::vector<Eigen::Vector3d>& points_cam,
                          std::vector<Eigen::Vector2d>& points) const {
  // The silhouette's points at the label time, and the same points dt later; each point then
  // moves along its image velocity to the time of the row it lands on (Shear::RowTimeOf).
  const Eigen::Isometry3d later_from_now = shear.cam_from_car_later * label.cam_from_car.inverse();
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d p_later = later_from_now * points_cam[i];
    if (!(p_later.z() >= options_.near_plane_m)) continue;
    const Eigen::Vector2d later = ProjectForSilhouette(camera, p_later);
    const Eigen::Vector2d velocity = (later - points[i]) / shear.dt;  // px/s
    if (!velocity.allFinite()) continue;
    const std::optional<double> t = shear.RowTimeOf(points[i].y(), velocity.y());
    if (t) points[i] += velocity * (*t - shear.label_time);
  }
}

bool Labeler::LabelSilhouette(const Camera& camera, CarLabel& label, const Shear* shear) const {
  // Silhouette candidates in the camera frame, clipped at the near plane.
  const std::vector<Eigen::Vector2d> image_points =
      SilhouettePoints(car_hull_, camera, label, shear);
  if (image_points.empty()) {  // entirely behind the camera
    label.truncation = 1.0;
    return false;
  }
  Eigen::AlignedBox2d box;
  for (const Eigen::Vector2d& p : image_points) box.extend(p);
  const CameraIntrinsics& in = camera.intrinsics();
  const Eigen::AlignedBox2d image(Eigen::Vector2d(-0.5, -0.5),
                                  Eigen::Vector2d(in.width - 0.5, in.height - 0.5));
  if (image.contains(box)) {
    label.in_view = true;
    label.truncation = 0.0;
    label.box2d = {box.min().x(), box.min().y(), box.max().x(), box.max().y()};
  } else if (box.intersection(image).isEmpty()) {
    label.truncation = 1.0;
  } else {
    LabelAcrossBorder(camera, image_points, image, label, shear);
  }
  return true;
}

namespace {

// The convex hull of `points` clipped to the convex polygon `rect`: its area (returned), the
// hull's own area (in `total_area`, when given), and the clipped part's box added to
// `box_inside`.
float ClipToImage(const std::vector<Eigen::Vector2d>& points, const std::vector<cv::Point2f>& rect,
                  double* total_area, Eigen::AlignedBox2d& box_inside) {
  std::vector<cv::Point2f> pts;
  pts.reserve(points.size());
  for (const Eigen::Vector2d& p : points) {
    pts.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  }
  std::vector<cv::Point2f> hull, inside;
  cv::convexHull(pts, hull);
  if (total_area) *total_area = PolygonArea(hull);
  if (hull.size() < 3) return 0.0f;
  const float area = cv::intersectConvexConvex(hull, rect, inside, true);
  if (area > 0.0f) {
    for (const cv::Point2f& p : inside) box_inside.extend(Eigen::Vector2d(p.x, p.y));
  }
  return area;
}

}  // namespace

void Labeler::LabelAcrossBorder(const Camera& camera,
                                const std::vector<Eigen::Vector2d>& image_points,
                                const Eigen::AlignedBox2d& image, CarLabel& label,
                                const Shear* shear) const {
  // Truncation: the share of the car's convex silhouette outside the image. Box: the union of
  // the parts' convex silhouettes clipped to the image.
  const CameraIntrinsics& in = camera.intrinsics();
  const std::vector<cv::Point2f> rect = {{-0.5f, -0.5f},
                                         {in.width - 0.5f, -0.5f},
                                         {in.width - 0.5f, in.height - 0.5f},
                                         {-0.5f, in.height - 0.5f}};
  double total = 0.0;
  Eigen::AlignedBox2d whole_inside;
  const float inside_area = ClipToImage(image_points, rect, &total, whole_inside);
  label.truncation =
      inside_area > 0.0f && total > 0.0 ? std::clamp(1.0 - inside_area / total, 0.0, 1.0) : 1.0;
  // The parts' boxes are a union: a part whose bound within the image lies inside the union
  // so far changes nothing, nor does one whose bound misses the image. Parts without a bound
  // come first, then the others by the size of their bound, so most small ones are skipped.
  struct PartBound {
    const HullShape* part;
    const std::vector<Triangle>* triangles;    // of a part that is not convex, else empty
    std::optional<Eigen::AlignedBox2d> bound;  // inside the image
    double area;
  };
  thread_local std::vector<PartBound> parts;
  parts.clear();
  for (std::size_t i = 0; i < part_hulls_.size(); ++i) {
    const HullShape& part = part_hulls_[i];
    std::optional<Eigen::AlignedBox2d> bound;
    // (A sheared silhouette leaves the bound of one pose: every part is projected.)
    if (options_.skip_covered_parts && !shear) {
      bound = BoundHullImage(part, camera, label.cam_from_car);
    }
    if (bound) {
      *bound = bound->intersection(image);
      if (bound->isEmpty()) continue;
    }
    parts.push_back({&part, &part_triangles_[i], bound, bound ? bound->volume() : kInf});
  }
  std::stable_sort(parts.begin(), parts.end(),
                   [](const PartBound& a, const PartBound& b) { return a.area > b.area; });
  Eigen::AlignedBox2d clipped;
  for (const PartBound& candidate : parts) {
    if (candidate.bound && clipped.contains(*candidate.bound)) continue;
    const std::vector<Eigen::Vector2d> part_points =
        SilhouettePoints(*candidate.part, camera, label, shear);
    Eigen::AlignedBox2d part_box;
    for (const Eigen::Vector2d& p : part_points) part_box.extend(p);
    if (part_box.isEmpty() || part_box.intersection(image).isEmpty()) continue;  // outside
    if (image.contains(part_box)) {  // inside: its silhouette's box, unclipped
      clipped.extend(part_box);
      continue;
    }
    if (candidate.triangles->empty()) {
      ClipToImage(part_points, rect, nullptr, clipped);
    } else {  // not convex: its hull would bridge gaps across the border; its triangles
      ClipTrianglesToImage(*candidate.triangles, camera, label, shear, image, rect, clipped);
    }
  }
  clipped = clipped.intersection(image);
  label.in_view = !clipped.isEmpty() && clipped.volume() > 0.0;
  if (label.in_view) {
    label.box2d = {clipped.min().x(), clipped.min().y(), clipped.max().x(), clipped.max().y()};
  } else {
    label.truncation = 1.0;
  }
}

void Labeler::ClipTrianglesToImage(const std::vector<Triangle>& triangles, const Camera& camera,
                                   const CarLabel& label, const Shear* shear,
                                   const Eigen::AlignedBox2d& image,
                                   const std::vector<cv::Point2f>& rect,
                                   Eigen::AlignedBox2d& box_inside) const {
  static const std::vector<std::array<int, 2>> kEdges = {{0, 1}, {1, 2}, {2, 0}};
  const bool distorted = Distorts(camera);
  thread_local std::vector<Eigen::Vector3d> cam(3), points_cam;
  thread_local std::vector<Eigen::Vector2d> points;
  for (const Triangle& triangle : triangles) {
    for (int k = 0; k < 3; ++k) cam[k] = label.cam_from_car * triangle[k];
    points.clear();
    points_cam.clear();
    ProjectEdges(cam, kEdges, camera, distorted, points, shear ? &points_cam : nullptr);
    if (points.empty()) continue;  // behind the camera
    if (shear) ShearPoints(camera, label, *shear, points_cam, points);
    Eigen::AlignedBox2d triangle_box;
    for (const Eigen::Vector2d& p : points) triangle_box.extend(p);
    if (box_inside.contains(triangle_box)) continue;  // adds nothing
    if (image.contains(triangle_box)) {
      box_inside.extend(triangle_box);
    } else if (!triangle_box.intersection(image).isEmpty()) {
      ClipToImage(points, rect, nullptr, box_inside);
    }
  }
}

namespace {

// The camera of one image row: rotation, centre and the time its rays carry.
struct RowCamera {
  Eigen::Matrix3f rotation;
  Eigen::Vector3f eye;
  float time = 0.0f;
};

// A car's visible pixels (its box from them) and amodal pixels (traced against it alone) over
// its amodal box, each row from the camera `row_camera(y)` gives.
template <typename RowCameraOf>
void MeasureCar(const World& world, const RayTable& rays, const Image<std::uint16_t>& ids,
                const RowCameraOf& row_camera, CarLabel& car) {
  const int x0 = std::max(0, static_cast<int>(std::floor(car.box2d[0])));
  const int y0 = std::max(0, static_cast<int>(std::floor(car.box2d[1])));
  const int x1 = std::min(ids.width - 1, static_cast<int>(std::ceil(car.box2d[2])));
  const int y1 = std::min(ids.height - 1, static_cast<int>(std::ceil(car.box2d[3])));
  std::size_t visible = 0, amodal = 0;
  Eigen::AlignedBox2d box;
  for (int y = y0; y <= y1; ++y) {
    const RowCamera camera = row_camera(y);
    for (int x = x0; x <= x1; ++x) {
      if (ids.at(x, y) == car.id) {
        ++visible;
        box.extend(Eigen::Vector2d(x, y));
      }
      const std::optional<Eigen::Vector3f> ray = rays.Ray(x, y);
      if (ray && world.HitsCarAlone(car.id - 1, camera.eye, camera.rotation * *ray, 0.0f,
                                    std::numeric_limits<float>::infinity(), camera.time)) {
        ++amodal;
      }
    }
  }
  SetImageMeasurements(visible, amodal, box, car);
}

}  // namespace

void Labeler::AddImageMeasurements(const World& world, const RayTable& rays,
                                   const PoseTrajectory& world_from_cam, const Shutter& shutter,
                                   const Image<std::uint16_t>& ids, FrameLabels& labels) const {
  if (shutter.still()) {
    AddImageMeasurements(world, rays, world_from_cam.At(0.0), ids, labels, 0.0);
    return;
  }
  const auto row_camera = [&](int y) {
    const double t = shutter.MidExposureAt(y, ids.height);
    const Eigen::Isometry3d pose = world_from_cam.At(t);
    return RowCamera{pose.linear().cast<float>(), pose.translation().cast<float>(),
                     static_cast<float>(t)};
  };
  for (CarLabel& car : labels.cars) {
    if (car.in_view) MeasureCar(world, rays, ids, row_camera, car);
  }
}

void Labeler::AddImageMeasurements(const World& world, const RayTable& rays,
                                   const Eigen::Isometry3d& world_from_cam,
                                   const Image<std::uint16_t>& ids, FrameLabels& labels,
                                   double time) const {
  const RowCamera camera{world_from_cam.linear().cast<float>(),
                         world_from_cam.translation().cast<float>(), static_cast<float>(time)};
  for (CarLabel& car : labels.cars) {
    if (car.in_view)
      MeasureCar(
          world, rays, ids, [&](int) { return camera; }, car);
  }
}

}  // namespace sparksim
