// The frame pipeline (sparksim/render/frame.h) and the time it carries: a still frame is the
// steps it names and nothing else (the same bytes as labelling and rendering by hand), motion
// over a zero window changes nothing, and over a window the cars stand where their rates put
// them at each sample, the labels at time t are those of the cars at rest where they are at t.
#include "sparksim/render/frame.h"

#include <gtest/gtest.h>

#include "sparksim/asset/asset.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/geometry/option_error.h"
#include "sparksim/io/labels_json.h"
#include "sparksim/scene/scenario.h"

namespace sparksim {
namespace {

std::string Source(const std::string& relative) {
  return std::string(SPARKSIM_SOURCE_DIR) + "/" + relative;
}

struct Fixture {
  CarAsset car = LoadCarAsset(Source("assets/eav24/eav24.glb"));
  std::unique_ptr<Scenario> scenario =
      LoadScenario(Source("scenarios/car_train.yaml"), ScenarioLoadOptions::ForCar(car.dims));
  CameraConfig rig = [&] {
    CameraConfig r = scenario->camera();
    r.intrinsics = ScaleIntrinsics(r.intrinsics, 0.25);
    return r;
  }();
  Stage stage{scenario->scenes().front(), car};
};

Fixture& Shared() {
  static Fixture f;
  return f;
}

// The car_train scenario's frame 30: three opponents and the ego all moving.
FramePlan MovingPlan() {
  const FramePlan plan = Shared().scenario->Plan(30, 0);
  EXPECT_GT(plan.ego_rate.s, 50.0);  // 55 m/s
  for (const PlannedCar& car : plan.cars) EXPECT_FALSE(car.rate.at_rest());
  return plan;
}

TEST(FramePipelineTest, AStillFrameIsLabelThenRenderThenMeasure) {
  Fixture& f = Shared();
  FrameOptions options;
  options.render.edge_spp = 4;
  const FramePipeline pipeline(f.car, f.rig, options);
  const FramePlan plan = MovingPlan();
  Frame frame;
  pipeline.Make(f.stage, plan, 7, frame);

  // By hand, as the commands did before there was a pipeline.
  const PlacedFrame placed = PlaceFrame(f.stage, plan, f.rig);
  const Labeler labeler(f.car);
  const Camera camera(f.rig.intrinsics);
  const RayTable rays(camera);
  FrameLabels labels = labeler.Label(f.stage.world(), camera, placed.world_from_cam);
  RenderOptions render = options.render;
  render.seed = FrameRenderSeed(7, plan.frame);
  render.exposure = static_cast<float>(plan.exposure);
  render.supersample_boxes = SupersampleBoxes(labels);
  const RenderResult image = Render(f.stage.world(), rays, placed.world_from_cam, f.stage.shading(),
                                    placed.lighting, render);
  labeler.AddImageMeasurements(f.stage.world(), rays, placed.world_from_cam, image.ids, labels);
  labels.seed = 7;
  labels.frame = 30;
  labels.time_s = plan.time_s;
  labels.scene = f.stage.scene().name;
  labels.vehicle_from_cam = f.rig.vehicle_from_cam;

  EXPECT_EQ(FrameLabelsToJson(frame.labels), FrameLabelsToJson(labels));
  EXPECT_EQ(frame.image.rgb.data, image.rgb.data);
  EXPECT_EQ(frame.image.ids.data, image.ids.data);
  EXPECT_EQ(frame.image.depth.data, image.depth.data);
  EXPECT_EQ(frame.image_description, FrameImageDescription(labels.scene, 7, 30, f.rig.intrinsics));
  EXPECT_TRUE(frame.labels.split.empty());
  int in_view = 0;
  for (const CarLabel& c : frame.labels.cars) in_view += c.in_view;
  EXPECT_GE(in_view, 2);
}

// The sensor is the image's alone: an ideal one is the film's frame byte for byte; through
// imx728_like the labels, depth and ids are the same and the image is the chain's (the
// developed photosites, seeded per frame: the same frame twice is the same bytes).
TEST(FramePipelineTest, TheSensorChangesTheImageOnly) {
  Fixture& f = Shared();
  FrameOptions options;
  options.render.edge_spp = 4;
  const FramePlan plan = MovingPlan();
  Frame film, ideal, imx, again;
  FramePipeline(f.car, f.rig, options).Make(f.stage, plan, 7, film);
  CameraConfig rig = f.rig;
  rig.sensor = SensorPreset("ideal");
  FramePipeline(f.car, rig, options).Make(f.stage, plan, 7, ideal);
  rig.sensor = SensorPreset("imx728_like");
  const FramePipeline pipeline(f.car, rig, options);
  pipeline.Make(f.stage, plan, 7, imx);
  pipeline.Make(f.stage, plan, 7, again);
  EXPECT_EQ(film.image.rgb.data, ideal.image.rgb.data);
  EXPECT_EQ(FrameLabelsToJson(film.labels), FrameLabelsToJson(imx.labels));
  EXPECT_EQ(film.image.ids.data, imx.image.ids.data);
  EXPECT_EQ(film.image.depth.data, imx.image.depth.data);
  ASSERT_EQ(imx.image.rgb.width, film.image.rgb.width);
  ASSERT_EQ(imx.image.rgb.height, film.image.rgb.height);
  EXPECT_EQ(imx.image.mosaic.width, 2 * film.image.rgb.width);
  EXPECT_NE(imx.image.rgb.data, film.image.rgb.data);
  EXPECT_EQ(imx.image.rgb.data, again.image.rgb.data);
  // The same scene: the developed image is close to the film's on average (the exposure
  // differs by auto-exposure's gain, within a few codes), not another picture.
  double difference = 0.0;
  for (std::size_t i = 0; i < film.image.rgb.data.size(); ++i) {
    difference += std::abs(film.image.rgb.data[i] - imx.image.rgb.data[i]);
  }
  EXPECT_LT(difference / film.image.rgb.data.size(), 12.0);
}

TEST(FramePipelineTest, RatesChangeNothingInAStill) {
  Fixture& f = Shared();
  FrameOptions options;
  options.render.edge_spp = 4;
  const FramePipeline pipeline(f.car, f.rig, options);
  const FramePlan moving = MovingPlan();
  FramePlan at_rest = moving;
  at_rest.ego_rate = {};
  for (PlannedCar& car : at_rest.cars) car.rate = {};
  Frame a, b;
  pipeline.Make(f.stage, moving, 3, a);
  const PlacedFrame placed = pipeline.Place(f.stage, moving);
  EXPECT_FALSE(placed.world_from_cam_motion.moving());
  for (const CarPlacement& car : placed.cars) EXPECT_FALSE(car.motion.has_value());
  pipeline.Make(f.stage, at_rest, 3, b);
  EXPECT_EQ(FrameLabelsToJson(a.labels), FrameLabelsToJson(b.labels));
  EXPECT_EQ(a.image.rgb.data, b.image.rgb.data);
}

TEST(FramePipelineTest, OverAWindowCarsMoveAtTheirRatesOnTheTrack) {
  Fixture& f = Shared();
  FramePlan plan = MovingPlan();
  plan.window = {-0.01, 0.02};
  const PlacedFrame placed = PlaceFrame(f.stage, plan, f.rig);
  ASSERT_TRUE(placed.world_from_cam_motion.moving());
  const std::vector<double>& times = placed.world_from_cam_motion.times();
  ASSERT_EQ(static_cast<int>(times.size()), kMotionSamples);
  EXPECT_EQ(times.front(), -0.01);
  EXPECT_EQ(times.back(), 0.02);
  for (std::size_t i = 0; i < plan.cars.size(); ++i) {
    const PlannedCar& car = plan.cars[i];
    ASSERT_TRUE(placed.cars[i].motion.has_value());
    const PoseTrajectory& motion = *placed.cars[i].motion;
    for (std::size_t k = 0; k < times.size(); ++k) {
      const double t = times[k];
      const Eigen::Isometry3d expected =
          f.stage.WorldFromCarOnTrack(car.pose.s + car.rate.s * t, car.pose.d + car.rate.d * t,
                                      car.pose.yaw + car.rate.yaw * t);
      EXPECT_EQ(motion.poses()[k].matrix(), expected.matrix()) << i << " " << k;
    }
    // At the end of the window the car is rate * 20 ms further along the track.
    const Eigen::Vector3d moved =
        f.stage.world().WorldFromCar(static_cast<int>(i), 0.02).translation() -
        f.stage.world().WorldFromCar(static_cast<int>(i), 0.0).translation();
    EXPECT_NEAR(moved.norm(), std::hypot(car.rate.s, car.rate.d) * 0.02, 0.02 * 0.5)
        << i;  // on a straight: |ds, dd| * t, to the track's banking and yaw
  }
  // The camera rides on the ego.
  const Eigen::Isometry3d ego_end = f.stage.WorldFromCarOnTrack(
      plan.ego.s + plan.ego_rate.s * 0.02, plan.ego.d + plan.ego_rate.d * 0.02,
      plan.ego.yaw + plan.ego_rate.yaw * 0.02);
  EXPECT_TRUE(
      placed.world_from_cam_motion.At(0.02).isApprox(ego_end * f.rig.vehicle_from_cam, 1e-12));
}

// Labels at time t of moving cars are the labels of the same cars at rest where they are at t,
// to the last bit: the visibility rays meet each car at its pose at the ray's time.
TEST(FramePipelineTest, LabelsAtATimeAreThoseOfTheCarsWhereTheyAreThen) {
  Fixture& f = Shared();
  FramePlan plan = MovingPlan();
  plan.window = {0.0, 0.03};
  const PlacedFrame placed = PlaceFrame(f.stage, plan, f.rig);
  const Labeler labeler(f.car);
  const Camera camera(f.rig.intrinsics);
  const double t = 0.021;
  const Eigen::Isometry3d world_from_cam = placed.world_from_cam_motion.At(t);
  const std::string moving =
      FrameLabelsToJson(labeler.Label(f.stage.world(), camera, world_from_cam, t));
  std::vector<CarPlacement> at_t;
  for (int i = 0; i < f.stage.world().num_cars(); ++i) {
    at_t.push_back({f.stage.world().WorldFromCar(i, t), std::nullopt, std::nullopt});
  }
  Stage still(f.stage, Stage::ShareGeometry{});
  still.SetCars(at_t);
  const std::string at_rest =
      FrameLabelsToJson(labeler.Label(still.world(), camera, world_from_cam));
  EXPECT_EQ(moving, at_rest);
  // And they differ from the labels at the timestamp (the cars have moved).
  EXPECT_NE(moving, FrameLabelsToJson(labeler.Label(f.stage.world(), camera, world_from_cam, 0.0)));
}

// A frame rendered at time t shows the cars where they are then: its instance ids agree with
// a render of the cars at rest at those poses (packets trace moving cars by Embree's motion
// blur, in float; the poses at rest come from the exact trajectory).
TEST(FramePipelineTest, ARenderAtATimeShowsTheCarsWhereTheyAreThen) {
  Fixture& f = Shared();
  FramePlan plan = MovingPlan();
  plan.window = {0.0, 0.04};
  const PlacedFrame placed = PlaceFrame(f.stage, plan, f.rig);
  const Camera camera(f.rig.intrinsics);
  const RayTable rays(camera);
  RenderOptions options;
  options.edge_spp = 1;
  options.time_s = 0.03;
  const Eigen::Isometry3d world_from_cam = placed.world_from_cam_motion.At(0.03);
  const RenderResult moving =
      Render(f.stage.world(), rays, world_from_cam, f.stage.shading(), placed.lighting, options);
  std::vector<CarPlacement> at_t;
  for (int i = 0; i < f.stage.world().num_cars(); ++i) {
    at_t.push_back({f.stage.world().WorldFromCar(i, 0.03), std::nullopt, std::nullopt});
  }
  Stage still(f.stage, Stage::ShareGeometry{});
  still.SetCars(at_t);
  options.time_s = 0.0;
  const RenderResult at_rest =
      Render(still.world(), rays, world_from_cam, still.shading(), placed.lighting, options);
  const RenderResult at_start = Render(still.world(), rays, placed.world_from_cam_motion.At(0.0),
                                       still.shading(), placed.lighting, options);
  std::size_t car_pixels = 0, differ = 0, differ_from_start = 0;
  for (std::size_t p = 0; p < moving.ids.data.size(); ++p) {
    car_pixels += at_rest.ids.data[p] != 0;
    differ += moving.ids.data[p] != at_rest.ids.data[p];
    differ_from_start += at_start.ids.data[p] != at_rest.ids.data[p];
  }
  ASSERT_GT(car_pixels, 500u);
  EXPECT_LE(differ, car_pixels / 500);              // float rounding at silhouette edges
  EXPECT_GT(differ_from_start, 20 * (differ + 1));  // 30 ms of motion moves the silhouettes
}

}  // namespace
}  // namespace sparksim

namespace sparksim {
namespace {

// The memory check before a render: the estimate grows with pixels and frames at once, and a
// frame that cannot fit is an OptionError naming the size, the amounts and what to lower.
TEST(FrameMemoryTest, AFrameThatCannotFitIsRefusedUpFront) {
  CameraIntrinsics small;
  small.width = 640;
  small.height = 360;
  CameraIntrinsics large = small;
  large.width = 16384;
  large.height = 2441;
  const std::uint64_t per_pixel = RenderBytesPerPixel() + 12;
  EXPECT_GE(RenderBytesPerPixel(), 40u);  // float colour, depth, edge keys, the 8-bit images
  const std::uint64_t table = 641ull * 361 * 9;
  EXPECT_EQ(ImageMemoryEstimate({small}, 1), table + 640ull * 360 * per_pixel);
  EXPECT_EQ(ImageMemoryEstimate({small}, 4), table + 4 * 640ull * 360 * per_pixel);
  EXPECT_EQ(ImageMemoryEstimate({small, small}, 2), 2 * (table + 2 * 640ull * 360 * per_pixel));

  EXPECT_NO_THROW(CheckImageMemory({small}, 2, 1ull << 30, "resolution_scale"));
  try {
    CheckImageMemory({large}, 64, 24ull << 30, "resolution_scale");
    ADD_FAILURE() << "64 frames of 40 Mpx fit in 24 GiB";
  } catch (const OptionError& e) {
    EXPECT_EQ(e.key(), "resolution_scale");
    EXPECT_NE(e.message().find("16384 x 2441 px, 64 frame(s) at once"), std::string::npos)
        << e.message();
    EXPECT_NE(e.message().find("26 GB of memory is available"), std::string::npos) << e.message();
    EXPECT_NE(e.message().find("--threads"), std::string::npos);
  }
}

}  // namespace
}  // namespace sparksim
