// The labels agree with the image: over 210 randomised frames on the three shipped scenes
// (1-3 cars at 5-120 m, every heading, lateral offsets across the track), each keypoint's
// visibility is checked against the renderer's instance ids and depth at its pixel, and the
// labels-only amodal box against the rendered mask of unoccluded cars.
//
// A visible keypoint's car must cover its pixel or one of the 8 around it (the 1 px border).
// The id image samples pixel centres, which miss parts thinner than a pixel: wing endplates
// (2 cm: 0.1 px at 100 m), the front wing seen edge-on, the top-camera dome. So coverage is
// decided at 16 x 16 samples per pixel, by the renderer's own rays (the ray table at sub-pixel
// positions); the centre-sampled id image alone is held to it within 60 m.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "sparksim/geometry/random.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/render/labeler.h"
#include "sparksim/render/stage.h"

namespace sparksim {
namespace {

std::string Source(const std::string& relative) {
  return std::string(SPARKSIM_SOURCE_DIR) + "/" + relative;
}

// Within this range every part a keypoint lies on is wide enough for the centre-sampled id
// image: the check holds on it alone.
constexpr double kResolvableRange = 60.0;

// Whether car `id` is the first thing hit by any of the renderer's rays at 16 x 16 sub-pixel
// positions in the 3 x 3 pixels around (x, y).
bool CarCoversNeighbourhood(const World& world, const RayTable& rays,
                            const Eigen::Isometry3d& world_from_cam, int x, int y, int id) {
  constexpr int kSub = 16;
  const Eigen::Vector3f eye = world_from_cam.translation().cast<float>();
  const Eigen::Matrix3f rotation = world_from_cam.linear().cast<float>();
  for (int py = y - 1; py <= y + 1; ++py) {
    for (int px = x - 1; px <= x + 1; ++px) {
      for (int j = 0; j < kSub; ++j) {
        for (int i = 0; i < kSub; ++i) {
          const std::optional<Eigen::Vector3f> ray =
              rays.Ray(px - 0.5 + (i + 0.5) / kSub, py - 0.5 + (j + 0.5) / kSub);
          if (!ray) continue;
          const std::optional<RayHit> hit = world.Intersect(
              eye, (rotation * *ray).normalized(), 0.0f, std::numeric_limits<float>::infinity());
          if (hit && hit->car + 1 == id) return true;
        }
      }
    }
  }
  return false;
}

struct Tally {
  int visible = 0, visible_ok = 0, visible_covered = 0;
  int visible_near = 0, visible_near_ok = 0;
  int hidden_by_others = 0, hidden_by_others_ok = 0;
  int hidden_by_self = 0, hidden_by_self_ok = 0;
  int boxes = 0, boxes_ok = 0;
};

void RunScene(const std::string& scene_file, int frames, Tally& tally) {
  const CameraConfig cam = LoadCameraYaml(Source("assets/cameras/eav24_front_left.yaml"));
  const Camera camera(cam.intrinsics);
  const RayTable rays(camera);
  Stage stage(LoadScene(Source(scene_file)), LoadCarAsset(Source("assets/eav24/eav24.glb")));
  const Labeler labeler(stage.car());
  const Track& track = stage.scene().track;
  const double half_width = track.half_width();
  RenderOptions options;  // the centre samples decide ids and depth; no need for more
  options.adaptive = false;
  options.edge_spp = 1;
  options.shadows = false;
  RenderResult render;
  for (int frame = 0; frame < frames; ++frame) {
    CounterRng rng(2024, frame, scene_file);
    const double length = track.length();
    const double ego_s =
        track.closed() ? rng.Uniform(0.0, length) : rng.Uniform(5.0, length - 130.0);
    const Eigen::Isometry3d world_from_cam =
        stage.WorldFromCarOnTrack(ego_s, rng.Uniform(-0.5, 0.5) * half_width, 0.0) *
        cam.vehicle_from_cam;
    std::vector<CarPlacement> cars;
    const int n = 1 + static_cast<int>(rng.Below(3));
    for (int i = 0; i < n; ++i) {
      const double range = 5.0 + (i == 0 ? rng.Uniform(0.0, 115.0) : rng.Uniform(10.0, 115.0));
      double s = ego_s + range;
      if (!track.closed() && s > length - 3.0) s = length - 3.0;
      const double d = rng.Uniform(-1.0, 1.0) * (half_width - 1.2);
      cars.push_back(
          {stage.WorldFromCarOnTrack(s, d, rng.Uniform(0.0, 2.0 * std::numbers::pi)), {}});
    }
    // Skip placements where cars overlap (they would intersect each other).
    bool overlap = false;
    for (std::size_t a = 0; a < cars.size(); ++a)
      for (std::size_t b = a + 1; b < cars.size(); ++b)
        overlap |=
            (cars[a].world_from_car.translation() - cars[b].world_from_car.translation()).norm() <
            6.0;
    if (overlap) cars.resize(1);
    stage.SetCars(cars);
    RenderInto(stage.world(), rays, world_from_cam, stage.shading(), stage.lighting(), options,
               render);
    FrameLabels labels = labeler.Label(stage.world(), camera, world_from_cam);
    labeler.AddImageMeasurements(stage.world(), rays, world_from_cam, render.ids, labels);
    for (const CarLabel& car : labels.cars) {
      for (const KeypointLabel& kp : car.keypoints) {
        if (kp.vis == kOutside) continue;
        const int x = std::clamp(static_cast<int>(std::lround(kp.uv.x())), 0, camera.width() - 1);
        const int y = std::clamp(static_cast<int>(std::lround(kp.uv.y())), 0, camera.height() - 1);
        // Within a 1 px border: any pixel of the 3x3 neighbourhood.
        bool car_here = false, nearer_here = false;
        const double tolerance = labeler.SurfaceTolerance(kp.depth_m) + 0.02;
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = std::clamp(x + dx, 0, camera.width() - 1);
            const int yy = std::clamp(y + dy, 0, camera.height() - 1);
            car_here |= render.ids.at(xx, yy) == car.id;
            nearer_here |= render.depth.at(xx, yy) < kp.depth_m - tolerance;
          }
        }
        const bool centre_is_car = render.ids.at(x, y) == car.id;
        const bool centre_nearer = render.depth.at(x, y) < kp.depth_m - tolerance;
        if (kp.vis == kVisible) {
          ++tally.visible;
          tally.visible_ok += car_here;
          if (kp.depth_m < kResolvableRange) {
            ++tally.visible_near;
            tally.visible_near_ok += car_here;
          }
          // Where the pixel centres see no part of the car, the finer samples decide.
          const bool covered =
              car_here || CarCoversNeighbourhood(stage.world(), rays, world_from_cam, x, y, car.id);
          tally.visible_covered += covered;
          if (!car_here) {
            std::cout << "visible keypoint without its car at the 3x3 pixel centres: " << scene_file
                      << " frame " << frame << " car " << car.id << " "
                      << kKeypointNames[&kp - car.keypoints.data()] << " at " << kp.depth_m
                      << " m; at 16x16 samples per pixel: " << (covered ? "covered" : "NOT covered")
                      << "\n";
          }
        } else if (kp.occluder == Occluder::kSelf) {
          ++tally.hidden_by_self;
          tally.hidden_by_self_ok += centre_is_car && centre_nearer;
        } else {
          ++tally.hidden_by_others;
          tally.hidden_by_others_ok += !centre_is_car && nearer_here;
        }
      }
      // Unoccluded, untruncated cars: the labels-only amodal box equals the rendered box.
      if (car.in_view && car.truncation == 0.0 && car.occlusion_from_pixels &&
          car.occlusion == 0.0 && car.box2d_visible) {
        ++tally.boxes;
        const auto& a = car.box2d;
        const auto& v = *car.box2d_visible;
        bool ok = true;
        for (int k = 0; k < 4; ++k) ok &= std::abs(a[k] - v[k]) <= 1.0;
        tally.boxes_ok += ok;
        EXPECT_TRUE(ok) << scene_file << " frame " << frame << " car " << car.id << ": amodal ["
                        << a[0] << ", " << a[1] << ", " << a[2] << ", " << a[3] << "] rendered ["
                        << v[0] << ", " << v[1] << ", " << v[2] << ", " << v[3] << "]";
      }
    }
  }
}

TEST(RenderLabelConsistencyTest, KeypointVisibilityAndBoxesAgreeWithTheImage) {
  Tally tally;
  RunScene("scenes/yas_marina_straight.yaml", 70, tally);
  RunScene("scenes/banked_oval.yaml", 70, tally);
  RunScene("scenes/esses.yaml", 70, tally);
  std::cout << "visible: covered " << tally.visible_covered << "/" << tally.visible
            << ", at pixel centres " << tally.visible_ok << "/" << tally.visible << " (within "
            << kResolvableRange << " m: " << tally.visible_near_ok << "/" << tally.visible_near
            << "), hidden by others " << tally.hidden_by_others_ok << "/" << tally.hidden_by_others
            << ", hidden by self " << tally.hidden_by_self_ok << "/" << tally.hidden_by_self
            << ", boxes " << tally.boxes_ok << "/" << tally.boxes << "\n";
  ASSERT_GT(tally.visible, 500);
  ASSERT_GT(tally.hidden_by_self, 200);
  ASSERT_GT(tally.hidden_by_others, 20);
  ASSERT_GT(tally.boxes, 50);
  // Every visible keypoint's car covers its pixel (1 px border), at every range; the
  // centre-sampled id image shows it too where the car's parts are at least a pixel wide.
  EXPECT_EQ(tally.visible_covered, tally.visible);
  EXPECT_EQ(tally.visible_near_ok, tally.visible_near);
  EXPECT_GE(tally.visible_ok, 0.995 * tally.visible);
  // Occluded keypoints: something nearer covers their pixel, in at least 95% of cases.
  EXPECT_GE(tally.hidden_by_others_ok, 0.95 * tally.hidden_by_others);
  EXPECT_GE(tally.hidden_by_self_ok, 0.95 * tally.hidden_by_self);
}

}  // namespace
}  // namespace sparksim
