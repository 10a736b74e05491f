// Exact labels for every car of a frame, from the geometry and the camera model (never from
// the image): keypoints with visibility and occluder, amodal and visible 2D boxes, truncation,
// occlusion, 3D pose, distance and relative heading.
//
// Visibility (DESIGN.md, docs/labels.md). A keypoint is 0 when it is behind the camera, beyond
// the lens model's valid region, or projects outside the image. Otherwise a ray is cast from
// the camera centre towards it, against everything in the world (the car itself, the other
// cars, the track): the keypoint is 2 (visible) when nothing is hit before
//   distance - tolerance,  tolerance = surface_tolerance_m + surface_tolerance_per_m * distance,
// i.e. the ray reaches the keypoint's own surface neighbourhood, or when the first thing hit
// is the car itself within self_radius_m (15 mm) of the keypoint (a grazing ray: the pixel
// shows the keypoint's own surface, e.g. the top of the camera's dome seen from below), and
// 1 (occluded) otherwise,
// with the first thing hit as its occluder (`self`, `car:<id>` or `track`). Keypoints sit on
// the surface, so the tolerance is part of the definition: it keeps the keypoint's own surface
// from hiding it, and is far below a pixel at every range (9 mm at 20 m, 29 mm at 120 m, while a
// pixel spans 15 and 88 mm there).
//
// Amodal box: the car's projected silhouette, with distortion, clipped to the image. For a
// pinhole camera its extremes are attained at vertices of the mesh's convex hull, which is
// computed once per asset; with distortion, hull edges bend in the image, so they are sampled
// finely enough (steps of at most 5% of their depth) that the bend between samples is far below
// a pixel. The silhouette is clipped at a near plane for cars beside the camera.
// Truncation is the fraction of the (convex) silhouette's area outside the image. For a car
// across the image border the box is that of the silhouette's part inside the image: the
// union over the car's parts of their clipped convex silhouettes (the whole car's hull would
// overreach where it spans empty space, e.g. beside the camera).
#pragma once

#include <optional>
#include <string_view>
#include <vector>

#include <opencv2/core/types.hpp>

#include "sparksim/asset/asset.h"
#include "sparksim/core/image.h"
#include "sparksim/geometry/camera.h"
#include "sparksim/geometry/convex_hull.h"
#include "sparksim/geometry/labels.h"
#include "sparksim/geometry/shutter.h"
#include "sparksim/geometry/trajectory.h"
#include "sparksim/render/world.h"

namespace sparksim {

// The feature model, as an annotator judges a keypoint: it is visible when the exact point is,
// or when at least `min_fraction` of its feature's surface patch (the car's surface within a
// radius of the keypoint, sampled once per asset) faces the camera, lies in the image and is
// reached by its own ray.
struct FeatureVisibilityOptions {
  double wheel_radius_m = 0.45;       // the whole tyre and rim around the hub's outer face
  double top_camera_radius_m = 0.06;  // the lens dome and the housing's top
  double wing_radius_m = 0.15;        // the endplate's corner and the plane's tip
  int samples = 16;                   // surface samples per keypoint
  double min_fraction = 0.15;         // of the samples seen

  void Check() const;  // std::invalid_argument naming the field
  bool operator==(const FeatureVisibilityOptions&) const = default;
};

struct LabelOptions {
  VisibilityModel visibility = VisibilityModel::kPoint;
  FeatureVisibilityOptions feature;       // with VisibilityModel::kFeature
  double surface_tolerance_m = 0.005;     // absolute part of the visibility tolerance, m
  double surface_tolerance_per_m = 2e-4;  // part proportional to the keypoint's distance
  // A ray whose first hit is the car itself within this distance of the keypoint reaches the
  // keypoint's own surface at a grazing angle (visible), m.
  double self_radius_m = 0.015;
  double near_plane_m = 0.05;         // silhouette points closer than this are clipped
  double edge_step_per_depth = 0.05;  // hull-edge sampling step / depth (with distortion)
  bool contour_silhouette = true;     // project the hull's contour only (false: every vertex and
                                      // edge; the same box, slower; for tests)
  bool skip_covered_parts = true;     // across the image border, skip the parts whose image bound
                                      // adds nothing to the box (false: every part; the same box,
                                      // slower; for tests)

  void Check() const;
};

// Boxes of the cars in view whose amodal box is at most `max_height_px` tall (distant cars:
// 48 px is about 25 m with the default camera), for RenderOptions::supersample_boxes.
std::vector<std::array<double, 4>> SupersampleBoxes(const FrameLabels& labels,
                                                    double max_height_px = 48.0);

class Labeler {
 public:
  explicit Labeler(const CarAsset& car, const LabelOptions& options = {});

  // Labels the cars of `world` (ids 1..N in World::SetCars order) as they are at `time`
  // (seconds from the frame's timestamp; World::WorldFromCar), seen from the camera at
  // `world_from_cam` (its pose at that time); visibility rays are traced at that time.
  FrameLabels Label(const World& world, const Camera& camera,
                    const Eigen::Isometry3d& world_from_cam, double time = 0.0) const;

  // Labels through a camera moving along `world_from_cam` (its poses over the frame's window)
  // with `shutter`: each keypoint where the sensor images it, i.e. at the image row v whose
  // time MidExposureAt(v) puts the keypoint (car and camera at that time) on row v, solved per
  // keypoint; its visibility is traced at that time. Each car's label time is that of its box
  // centre (CarLabel::label_time_s); cam_from_car, range and heading are at that time, and
  // the silhouette's points are each moved to their own row's time (to first order in the
  // car's image motion around the label time: the box is exact to far below a pixel for any
  // motion a camera frame sees). world_from_car stays the pose at the timestamp and
  // FrameLabels::world_from_cam the camera's then. A still shutter gives Label(world, camera,
  // world_from_cam.At(0)) exactly.
  FrameLabels Label(const World& world, const Camera& camera, const PoseTrajectory& world_from_cam,
                    const Shutter& shutter) const;

  // With a rendered instance-id image: visible boxes, and occlusion from pixels (visible id
  // pixels / amodal pixels, the latter traced against each car alone at `time`).
  void AddImageMeasurements(const World& world, const RayTable& rays,
                            const Eigen::Isometry3d& world_from_cam,
                            const Image<std::uint16_t>& ids, FrameLabels& labels,
                            double time = 0.0) const;
  // The same for an image taken through `shutter` along `world_from_cam`: each row's amodal
  // rays at the row's mid-exposure time, from the camera where it is then.
  void AddImageMeasurements(const World& world, const RayTable& rays,
                            const PoseTrajectory& world_from_cam, const Shutter& shutter,
                            const Image<std::uint16_t>& ids, FrameLabels& labels) const;

  const LabelOptions& options() const { return options_; }
  // The visibility tolerance at `distance_m`.
  double SurfaceTolerance(double distance_m) const;

 private:
  // The camera and car `index` (0-based) at the row time of the car-frame point `p_car`: the t
  // with t = MidExposureAt(v(t)), v(t) the image row of the point (car and camera at t).
  // Secant steps on t - MidExposureAt(v(t)) from `start` (default: the middle row's time),
  // to 1e-8 s; nullopt where the point leaves the lens model or the steps do not settle (an
  // image speed near height / readout). `known`: the poses at one time (the start's), to save
  // interpolating them again.
  struct Seen {
    double t = 0.0;
    Eigen::Isometry3d world_from_cam, world_from_car;
    Eigen::Isometry3d cam_from_car;  // set by SeenAtRowTime
  };
  std::optional<Seen> SeenAtRowTime(const World& world, const Camera& camera,
                                    const PoseTrajectory& world_from_cam, const Shutter& shutter,
                                    int index, const Eigen::Vector3d& p_car,
                                    std::optional<double> start = std::nullopt,
                                    const Seen* known = nullptr) const;

  // The steps of labelling one car whose id and poses are set: keypoints with visibility
  // (returns how many other cars or the track hide); distance, heading and azimuth; the
  // silhouette's box and truncation (false when it is entirely behind the camera), across the
  // image border from the parts' clipped silhouettes.
  int LabelKeypoints(const World& world, const Camera& camera,
                     const Eigen::Isometry3d& world_from_cam, double time, CarLabel& label) const;
  // Keypoint k of the car seen from the camera centre `eye` (world frame), with the car at
  // `cam_from_car` and `world_from_car`, all at `time`: uv, depth and visibility. Returns 1
  // when another car or the track hides it.
  int LabelKeypoint(const World& world, const Camera& camera, const Eigen::Vector3d& eye,
                    const Eigen::Isometry3d& cam_from_car, const Eigen::Isometry3d& world_from_car,
                    double time, int k, CarLabel& label) const;
  // Whether enough of keypoint k's feature patch is seen (VisibilityModel::kFeature), the car
  // at `cam_from_car` / `world_from_car` at `time`, the camera centre at `eye`.
  bool FeatureSeen(const World& world, const Camera& camera, const Eigen::Vector3d& eye,
                   const Eigen::Isometry3d& cam_from_car, const Eigen::Isometry3d& world_from_car,
                   double time, int k) const;
  static void LabelRangeAndHeading(const Eigen::Isometry3d& world_from_cam, CarLabel& label);
  // The car's image motion around its label time under a rolling shutter: the silhouette's
  // points are moved to their own rows' times (each of ProjectHull's points seen dt later
  // gives its image velocity). The contour is the one seen from the camera at the label time.
  struct Shear {
    Eigen::Isometry3d cam_from_car_later;  // at label time + dt
    double dt = 0.0;                       // s
    double offset = 0.0, slope = 0.0;      // MidExposureAt(v) = offset + slope * v
    double label_time = 0.0;
    // The row time of a point at row v0 at the label time moving down the image at
    // `v_speed` px/s: v = v0 + v_speed (t - label_time) on the row of time
    // t = offset + slope v, so v = (v0 + v_speed (offset - label_time)) / (1 - v_speed slope);
    // nullopt where the speed comes near height / readout (the denominator below 0.05).
    std::optional<double> RowTimeOf(double v0, double v_speed) const {
      const double denominator = 1.0 - v_speed * slope;
      if (!(denominator > 0.05)) return std::nullopt;
      const double v = (v0 + v_speed * (offset - label_time)) / denominator;
      return offset + slope * v;
    }
  };
  // Moves each image point of the silhouette (its camera-frame point in `points_cam`) to the
  // time of the row it lands on.
  void ShearPoints(const Camera& camera, const CarLabel& label, const Shear& shear,
                   const std::vector<Eigen::Vector3d>& points_cam,
                   std::vector<Eigen::Vector2d>& points) const;
  bool LabelSilhouette(const Camera& camera, CarLabel& label, const Shear* shear = nullptr) const;
  void LabelAcrossBorder(const Camera& camera, const std::vector<Eigen::Vector2d>& image_points,
                         const Eigen::AlignedBox2d& image, CarLabel& label,
                         const Shear* shear) const;

  using Triangle = std::array<Eigen::Vector3d, 3>;  // car frame
  // Adds to `box_inside` the box of the triangles' images clipped to `image` (`rect`: its
  // corners), each sheared when `shear` is given.
  void ClipTrianglesToImage(const std::vector<Triangle>& triangles, const Camera& camera,
                            const CarLabel& label, const Shear* shear,
                            const Eigen::AlignedBox2d& image, const std::vector<cv::Point2f>& rect,
                            Eigen::AlignedBox2d& box_inside) const;

  // A convex hull's vertices and edges in the car frame.
  struct HullShape {
    std::vector<Eigen::Vector3d> points;
    std::vector<std::array<int, 2>> edges;  // into points
    // With an exact hull: each face's outward plane (n, d: n.x = d on the face), and the two
    // faces of each edge, in structure-of-arrays form (the contour tests run on SIMD
    // registers). Empty otherwise.
    std::array<std::vector<double>, 4> planes;  // n.x, n.y, n.z, d of each face
    std::array<std::vector<int>, 2> edge_faces;
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // a sphere holding every point
    double radius = 0.0;
    Eigen::AlignedBox3d bounds;  // the points' bounding box
    double area = 0.0;           // of the faces, with an exact hull
  };
  static HullShape MakeHullShape(const std::vector<Eigen::Vector3d>& vertices);
  // Whether the shape of `vertices` (its surface `area`) is its hull `hull`: every vertex on
  // a hull face (within 0.1 mm) and the areas equal (within 1e-4). A clipped convex hull is then
  // the clipped shape.
  static bool IsConvex(const HullShape& hull, const std::vector<Eigen::Vector3d>& vertices,
                       double area);
  // A pixel box holding every image point ProjectHull gives for `shape`, or nullopt when a
  // corner of its bounding box is behind the near plane or the box leaves the lens model.
  std::optional<Eigen::AlignedBox2d> BoundHullImage(const HullShape& shape, const Camera& camera,
                                                    const Eigen::Isometry3d& cam_from_car) const;
  // Image points bounding the projection of `shape` (near-plane clipped, edges sampled under
  // distortion); empty when the shape is entirely behind the camera. When the whole hull is
  // in front of the near plane (its bounding sphere is) and within the lens model, only its
  // contour as seen from the
  // camera centre is projected (the edges between a face turned towards the camera and one
  // turned away): the silhouette's boundary is the image of the contour, the distortion maps
  // the pinhole silhouette one to one, so the boundary bounds the box and the convex hull of
  // the silhouette alike.
  // `points_cam`: the camera-frame point of each image point, when given.
  std::vector<Eigen::Vector2d> ProjectHull(
      const HullShape& shape, const Camera& camera, const Eigen::Isometry3d& cam_from_car,
      std::vector<Eigen::Vector3d>* points_cam = nullptr) const;
  // The image points of a polyhedron's camera-frame vertices `cam` and `edges`: the vertices
  // in front of the near plane, the edges' crossings of it and, when `distorted`, samples
  // along the edges (steps of edge_step_per_depth); appended, with their camera-frame points.
  void ProjectEdges(const std::vector<Eigen::Vector3d>& cam,
                    const std::vector<std::array<int, 2>>& edges, const Camera& camera,
                    bool distorted, std::vector<Eigen::Vector2d>& image_points,
                    std::vector<Eigen::Vector3d>* points_cam) const;
  void SampleEdge(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Camera& camera,
                  std::vector<Eigen::Vector2d>& image_points,
                  std::vector<Eigen::Vector3d>* points_cam) const;
  // ProjectHull of the car as labelled, sheared when `shear` is given.
  std::vector<Eigen::Vector2d> SilhouettePoints(const HullShape& shape, const Camera& camera,
                                                const CarLabel& label, const Shear* shear) const;

  // A keypoint's feature patch: surface samples (car frame) and their outward normals.
  struct FeaturePatch {
    std::vector<Eigen::Vector3d> points, normals;
  };
  static FeaturePatch MakeFeaturePatch(const TriangleMesh& mesh, const Eigen::Vector3d& centre,
                                       double radius, int samples, std::uint64_t stream);

  CarAsset car_;  // keypoints, dims
  LabelOptions options_;
  HullShape car_hull_;                 // the whole car: boxes inside the image, truncation
  std::vector<HullShape> part_hulls_;  // each part: boxes of cars across the image border
  // Each part's triangles when it is not convex (empty when it is): across the border its
  // clipped hull would reach into the gaps (the halo's arch), its clipped triangles do not.
  std::vector<std::vector<Triangle>> part_triangles_;
  std::array<FeaturePatch, kNumKeypoints> feature_patches_;  // with VisibilityModel::kFeature
  std::array<double, kNumKeypoints> patch_radius_{};         // m
};

}  // namespace sparksim
