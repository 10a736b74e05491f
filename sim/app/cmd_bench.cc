// `sparksim bench render|labels|dataset|pnp|detector|sweep`: Google Benchmark runs of the harness's
// hot paths on the shipped scene and car. Figures go to docs/PERFORMANCE.md.
#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <memory>

#include "bench_detector.h"
#include "commands.h"
#include "sparksim/asset/asset.h"
#include "sparksim/dataset/dataset.h"
#include "sparksim/geometry/random.h"
#include "sparksim/harness/sweep.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/render/frame.h"
#include "sparksim/render/labeler.h"
#include "sparksim/render/sky_light.h"
#include "sparksim/render/stage.h"
#include "sparksim/scene/random_frames.h"
#include "sparksim/shading/lights.h"

namespace sparksim {
namespace {

struct BenchData {
  std::string source_dir = ".";
  std::string models_dir;  // bench detector --models
};

BenchData& Data() {
  static BenchData data;
  return data;
}

std::string Path(const std::string& relative) { return Data().source_dir + "/" + relative; }

// The benchmark frame: yas_marina_straight, the ego at s = 100 m, three cars 15, 45 and 110 m
// ahead of the camera at assorted lateral offsets and headings.
struct RenderFixture {
  CameraConfig cam = LoadCameraYaml(Path("assets/cameras/eav24_front_left.yaml"));
  Camera camera{cam.intrinsics};
  RayTable rays{camera};
  Stage stage{LoadScene(Path("scenes/yas_marina_straight.yaml")),
              LoadCarAsset(Path("assets/eav24/eav24.glb"))};
  Eigen::Isometry3d world_from_cam;

  explicit RenderFixture(int num_cars) {
    const double ego_s = 100.0;
    world_from_cam = stage.WorldFromCarOnTrack(ego_s, 0.0, 0.0) * cam.vehicle_from_cam;
    std::vector<CarPlacement> cars;
    const double ranges[3] = {15.0, 45.0, 110.0};
    for (int i = 0; i < num_cars; ++i) {
      const double ahead = i < 3 ? ranges[i] : 12.0 + 9.0 * i;
      const double d = i < 3 ? 1.5 - 2.0 * i : ((i % 5) - 2) * 2.5;
      cars.push_back({stage.WorldFromCarOnTrack(ego_s + 0.62 + ahead, d, 0.1 * (i % 4)), {}});
    }
    stage.SetCars(cars);
  }
};

RenderFixture& Fixture3() {
  static RenderFixture fixture(3);
  return fixture;
}

// The benchmark frame under `lighting`, counting its rays.
void RenderFrameUnder(benchmark::State& state, const Lighting& lighting,
                      const RenderOptions& options = {}) {
  RenderFixture& f = Fixture3();
  RenderStats stats;
  RenderResult r;
  for (auto _ : state) {
    RenderInto(f.stage.world(), f.rays, f.world_from_cam, f.stage.shading(), lighting, options, r);
    stats = r.stats;
    benchmark::DoNotOptimize(r.rgb.data.data());
  }
  const double rays = static_cast<double>(stats.primary_rays + stats.shadow_rays);
  state.counters["rays_per_frame"] = rays;
  state.counters["edge_pixels"] = static_cast<double>(stats.edge_pixels);
  state.counters["rays_per_s"] =
      benchmark::Counter(rays, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_RenderFrame(benchmark::State& state) {
  RenderFrameUnder(state, Fixture3().stage.lighting());
}

// `lighting` under the physically based shading model (docs/shading.md): its sky light built
// once, as a stage does, outside the loop.
Lighting Pbr(Lighting lighting) {
  lighting.shading = ShadingModel::kPbr;
  lighting.sky_light = BuildSkyLight(lighting);
  return lighting;
}

// The same frame with the physically based shading model.
void BM_RenderFramePbr(benchmark::State& state) {
  RenderFrameUnder(state, Pbr(Fixture3().stage.lighting()));
}

// The same frame physically based with ambient occlusion, 4 rays a hit within 2 m (render
// --ao 4).
void BM_RenderFramePbrAo(benchmark::State& state) {
  RenderOptions options;
  options.ao_rays = 4;
  RenderFrameUnder(state, Pbr(Fixture3().stage.lighting()), options);
}

// The same frame at night, physically based: no sun; the scene's 58 floodlights (two on each of
// its 29 light poles' heads) picked through the light hierarchy, RenderOptions::light_samples
// a shading point, each with a shadow ray; the lamp heads lit.
void BM_RenderFrameNight(benchmark::State& state) {
  const Scene& scene = Fixture3().stage.scene();
  const Lighting lighting = Pbr(LightingFromScene(scene, scene.sun, /*night=*/true));
  RenderFrameUnder(state, lighting);
  state.counters["floodlights"] =
      lighting.floodlights ? static_cast<double>(lighting.floodlights->lights().size()) : 0.0;
}

// The benchmark frame in motion through a rolling shutter: the ego at 70 m/s turning at
// 0.5 rad/s, the three cars at 50 m/s drifting left, 30 ms readout and 5 ms exposure. The same
// spatial samples as the still frame (spp 1, edge_spp 16), each at its own time.
struct MovingFixture {
  CameraConfig cam = [] {
    CameraConfig c = LoadCameraYaml(Path("assets/cameras/eav24_front_left.yaml"));
    c.shutter.readout_s = 0.030;
    c.shutter.exposure_s = 0.005;
    return c;
  }();
  Camera camera{cam.intrinsics};
  RayTable rays{camera};
  Stage stage{LoadScene(Path("scenes/yas_marina_straight.yaml")),
              LoadCarAsset(Path("assets/eav24/eav24.glb"))};
  PlacedFrame placed;

  explicit MovingFixture(int num_cars) {
    FramePlan plan;
    plan.ego = {100.0, 0.0, 0.0};
    plan.ego_rate = {70.0, 0.0, 0.5};
    plan.window = {cam.shutter.WindowStart(), cam.shutter.WindowEnd()};
    const double ranges[4] = {15.0, 45.0, 110.0, 70.0};
    for (int i = 0; i < num_cars; ++i) {
      PlannedCar car;
      car.pose = {100.0 + 0.62 + ranges[i % 4], 1.5 - 2.0 * (i % 3), 0.1 * (i % 4)};
      car.rate = {50.0, 1.0, 0.0};
      plan.cars.push_back(car);
    }
    placed = PlaceFrame(stage, plan, cam);
  }
};

// The imx728_like sensor on the moving benchmark frame: its photosites (3840x2160, each at its
// row's time and an instant of its exposure) rendered, and the frame developed.
struct SensorFixture {
  SensorModel sensor;
  PhotositeOptions photosites;
  explicit SensorFixture(const CameraIntrinsics& intrinsics)
      : sensor(SensorPreset("imx728_like"), intrinsics),
        photosites(PhotositesOf(sensor, intrinsics)) {}
};

// The sensor of the benchmark camera (the still and the moving fixtures share it), made once.
SensorFixture& Imx728(const CameraIntrinsics& intrinsics) {
  static SensorFixture s(intrinsics);
  return s;
}

// The still benchmark frame traced at the same photosites (a still camera, no sensor chain):
// the same spatial samples as BM_RenderFrameImx728.
void BM_RenderFramePhotosites(benchmark::State& state) {
  RenderFixture& f = Fixture3();
  SensorFixture& s = Imx728(f.cam.intrinsics);
  RenderOptions options;
  options.photosites = s.photosites;
  RenderResult r;
  for (auto _ : state) {
    RenderInto(f.stage.world(), f.rays, f.world_from_cam, f.stage.shading(), f.stage.lighting(),
               options, r);
    benchmark::DoNotOptimize(r.mosaic.data.data());
  }
}

void BM_RenderFrameImx728(benchmark::State& state) {
  static MovingFixture f(3);
  SensorFixture& s = Imx728(f.cam.intrinsics);
  RenderOptions options;
  options.photosites = s.photosites;
  RenderResult r;
  for (auto _ : state) {
    RenderInto(f.stage.world(), f.rays, f.placed.world_from_cam_motion, f.cam.shutter,
               f.stage.shading(), f.stage.lighting(), options, r);
    s.sensor.Develop(r.mosaic, 7, r.rgb);
    benchmark::DoNotOptimize(r.rgb.data.data());
  }
}

// The sensor chain alone (SensorModel::Develop) on that frame's photosites.
void BM_SensorChain(benchmark::State& state) {
  static MovingFixture f(3);
  SensorFixture& s = Imx728(f.cam.intrinsics);
  RenderOptions options;
  options.photosites = s.photosites;
  RenderResult r;
  RenderInto(f.stage.world(), f.rays, f.placed.world_from_cam_motion, f.cam.shutter,
             f.stage.shading(), f.stage.lighting(), options, r);
  SensorStats stats;
  std::uint64_t seed = 0;
  for (auto _ : state) {
    stats = s.sensor.Develop(r.mosaic, ++seed, r.rgb);
    benchmark::DoNotOptimize(r.rgb.data.data());
  }
  state.counters["ae_gain"] = stats.gain;
}

void BM_RenderFrameRollingShutter(benchmark::State& state) {
  static MovingFixture f(3);
  RenderOptions options;
  RenderResult r;
  for (auto _ : state) {
    RenderInto(f.stage.world(), f.rays, f.placed.world_from_cam_motion, f.cam.shutter,
               f.stage.shading(), f.stage.lighting(), options, r);
    benchmark::DoNotOptimize(r.rgb.data.data());
  }
  state.counters["edge_pixels"] = static_cast<double>(r.stats.edge_pixels);
}

// The same primary rays (every pixel's centre) traced bare, with no shading: Embree's raw
// traversal rate on this frame, for the renderer's overhead ratio.
template <bool kPacket>
void BM_RawPrimaryRays(benchmark::State& state) {
  RenderFixture& f = Fixture3();
  const int w = f.rays.width();
  const int h = f.rays.height();
  const Eigen::Matrix3f rot = f.world_from_cam.linear().cast<float>();
  const Eigen::Vector3f eye = f.world_from_cam.translation().cast<float>();
  std::atomic<std::uint64_t> hits{0};
  for (auto _ : state) {
    tbb::parallel_for(tbb::blocked_range<int>(0, h / 4), [&](const auto& range) {
      std::uint64_t local = 0;
      for (int by = range.begin(); by != range.end(); ++by) {
        for (int bx = 0; bx < w / 4; ++bx) {
          if constexpr (kPacket) {
            RayPacket16 p;
            for (int k = 0; k < 16; ++k) {
              const Eigen::Vector3f d = rot * *f.rays.Ray(bx * 4 + k % 4, by * 4 + k / 4);
              p.ox[k] = eye.x(), p.oy[k] = eye.y(), p.oz[k] = eye.z();
              p.dx[k] = d.x(), p.dy[k] = d.y(), p.dz[k] = d.z();
              p.tnear[k] = 0.0f;
              p.tfar[k] = std::numeric_limits<float>::infinity();
              p.valid[k] = -1;
            }
            HitPacket16 hp;
            f.stage.world().Intersect16(p, hp);
            for (int k = 0; k < 16; ++k) local += hp.car[k] != kNoHit;
          } else {
            for (int k = 0; k < 16; ++k) {
              const Eigen::Vector3f d = rot * *f.rays.Ray(bx * 4 + k % 4, by * 4 + k / 4);
              local += f.stage.world()
                           .Intersect(eye, d, 0.0f, std::numeric_limits<float>::infinity())
                           .has_value();
            }
          }
        }
      }
      hits += local;
    });
  }
  const double rays = static_cast<double>(w / 4 * 4) * (h / 4 * 4);
  state.counters["rays_per_s"] =
      benchmark::Counter(rays, benchmark::Counter::kIsIterationInvariantRate);
}

// Every primary ray of the frame as the renderer traces it: the pixel centres in packets of
// 4x4 pixels, then the stratified samples of each supersampled pixel (the adaptive AA's
// choice, read from RenderResult::samples) in packets of 16. Positions in image coordinates.
struct PrimaryPackets {
  std::vector<std::array<float, 16>> u, v;
  std::vector<int> lanes;
  std::size_t rays = 0;
};

const PrimaryPackets& FramePrimaryPackets() {
  static const PrimaryPackets packets = [] {
    RenderFixture& f = Fixture3();
    const RenderOptions options;
    const RenderResult r = Render(f.stage.world(), f.rays, f.world_from_cam, f.stage.shading(),
                                  f.stage.lighting(), options);
    const int w = f.rays.width(), h = f.rays.height();
    PrimaryPackets p;
    const auto add = [&](const float* u, const float* v, int n) {
      std::array<float, 16> pu{}, pv{};
      std::copy(u, u + n, pu.begin());
      std::copy(v, v + n, pv.begin());
      p.u.push_back(pu);
      p.v.push_back(pv);
      p.lanes.push_back(n);
      p.rays += static_cast<std::size_t>(n);
    };
    for (int by = 0; by < h; by += 4) {
      for (int bx = 0; bx < w; bx += 4) {
        float u[16], v[16];
        int n = 0;
        for (int j = 0; j < 4 && by + j < h; ++j) {
          for (int i = 0; i < 4 && bx + i < w; ++i, ++n) {
            u[n] = static_cast<float>(bx + i);
            v[n] = static_cast<float>(by + j);
          }
        }
        add(u, v, n);
      }
    }
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const int n = r.samples.at(x, y);
        if (n <= 1) continue;
        std::vector<float> u(n), v(n);
        StratifiedSamplePositions(x, y, n, options.seed, static_cast<std::uint64_t>(y) * w + x,
                                  u.data(), v.data());
        for (int start = 0; start < n; start += 16) {
          add(&u[start], &v[start], std::min(16, n - start));
        }
      }
    }
    return p;
  }();
  return packets;
}

// All of the frame's primary rays (FramePrimaryPackets) traced bare: ray generation from the
// ray table and traversal, no shading, no shadow rays, both cores.
template <bool kPacket>
void BM_RawAllPrimaryRays(benchmark::State& state) {
  RenderFixture& f = Fixture3();
  const PrimaryPackets& packets = FramePrimaryPackets();
  const Eigen::Matrix3f rot = f.world_from_cam.linear().cast<float>();
  const Eigen::Vector3f eye = f.world_from_cam.translation().cast<float>();
  std::atomic<std::uint64_t> hits{0};
  for (auto _ : state) {
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, packets.lanes.size()), [&](const auto& range) {
          std::uint64_t local = 0;
          for (std::size_t k = range.begin(); k != range.end(); ++k) {
            const int n = packets.lanes[k];
            float x[16], y[16];
            bool ok[16];
            f.rays.Rays(packets.u[k].data(), packets.v[k].data(), n, x, y, ok);
            if constexpr (kPacket) {
              RayPacket16 p;
              for (int i = 0; i < 16; ++i) {
                const Eigen::Vector3f d = rot * Eigen::Vector3f(x[i % n], y[i % n], 1.0f);
                p.ox[i] = eye.x(), p.oy[i] = eye.y(), p.oz[i] = eye.z();
                p.dx[i] = d.x(), p.dy[i] = d.y(), p.dz[i] = d.z();
                p.tnear[i] = 0.0f;
                p.tfar[i] = std::numeric_limits<float>::infinity();
                p.valid[i] = i < n && ok[i] ? -1 : 0;
              }
              HitPacket16 hp;
              f.stage.world().Intersect16(p, hp);
              for (int i = 0; i < n; ++i) local += hp.car[i] != kNoHit;
            } else {
              for (int i = 0; i < n; ++i) {
                if (!ok[i]) continue;
                const Eigen::Vector3f d = rot * Eigen::Vector3f(x[i], y[i], 1.0f);
                local += f.stage.world()
                             .Intersect(eye, d, 0.0f, std::numeric_limits<float>::infinity())
                             .has_value();
              }
            }
          }
          hits += local;
        });
  }
  state.counters["rays_per_s"] = benchmark::Counter(static_cast<double>(packets.rays),
                                                    benchmark::Counter::kIsIterationInvariantRate);
  state.counters["rays"] = static_cast<double>(packets.rays);
}

std::size_t PeakRssBytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<std::size_t>(usage.ru_maxrss) * 1024;
}

// Peak memory of the whole process with 20 cars placed and one frame rendered.
void BM_Render20Cars(benchmark::State& state) {
  static RenderFixture f(20);
  for (auto _ : state) {
    const RenderResult r = Render(f.stage.world(), f.rays, f.world_from_cam, f.stage.shading(),
                                  f.stage.lighting(), {});
    benchmark::DoNotOptimize(r.rgb.data.data());
  }
  state.counters["peak_rss_MB"] = static_cast<double>(PeakRssBytes()) / (1024.0 * 1024.0);
}

// Labels-only throughput: cars labelled per second (9 projections, 9 occlusion rays, the
// silhouette box and truncation each), 4 cars per frame at random ranges 5-120 m and headings,
// frames labelled in parallel; under `model` (the feature model adds a packet of rays per
// keypoint the point ray finds hidden).
void BM_Labels(benchmark::State& state, VisibilityModel model) {
  static RenderFixture f(4);
  LabelOptions options;
  options.visibility = model;
  const Labeler labeler(f.stage.car(), options);
  constexpr int kFrames = 256;
  // Labelling only reads the world, so the frames share it; poses vary per frame by moving
  // the camera instead of the cars.
  std::vector<Eigen::Isometry3d> cams;
  for (int i = 0; i < kFrames; ++i) {
    CounterRng rng(7, i, "bench.labels");
    const double back = rng.Uniform(0.0, 100.0);
    cams.push_back(
        f.stage.WorldFromCarOnTrack(100.0 - back, rng.Uniform(-4.0, 4.0), rng.Uniform(-0.3, 0.3)) *
        f.cam.vehicle_from_cam);
  }
  std::atomic<std::uint64_t> labelled{0};
  for (auto _ : state) {
    tbb::parallel_for(tbb::blocked_range<int>(0, kFrames), [&](const auto& range) {
      for (int i = range.begin(); i != range.end(); ++i) {
        const FrameLabels labels = labeler.Label(f.stage.world(), f.camera, cams[i]);
        labelled += labels.cars.size();
      }
    });
  }
  state.counters["car_labels_per_s"] =
      benchmark::Counter(static_cast<double>(labelled.load()), benchmark::Counter::kIsRate);
}

// The same through the rolling shutter of MovingFixture, the cars moving: each keypoint's row
// time solved, the silhouette sheared. The camera's poses vary per frame as above (the ego's
// trajectory moved rigidly).
void BM_LabelsRollingShutter(benchmark::State& state) {
  static MovingFixture f(4);
  static const Labeler labeler(f.stage.car());
  constexpr int kFrames = 256;
  std::vector<PoseTrajectory> cams;
  const Eigen::Isometry3d ego_at_100 = f.stage.WorldFromCarOnTrack(100.0, 0.0, 0.0);
  for (int i = 0; i < kFrames; ++i) {
    CounterRng rng(7, i, "bench.labels");
    const double back = rng.Uniform(0.0, 100.0);
    const Eigen::Isometry3d moved =
        f.stage.WorldFromCarOnTrack(100.0 - back, rng.Uniform(-4.0, 4.0), rng.Uniform(-0.3, 0.3)) *
        ego_at_100.inverse();
    std::vector<Eigen::Isometry3d> poses;
    for (const Eigen::Isometry3d& p : f.placed.world_from_cam_motion.poses())
      poses.push_back(moved * p);
    cams.emplace_back(f.placed.world_from_cam_motion.times(), poses);
  }
  std::atomic<std::uint64_t> labelled{0};
  for (auto _ : state) {
    tbb::parallel_for(tbb::blocked_range<int>(0, kFrames), [&](const auto& range) {
      for (int i = range.begin(); i != range.end(); ++i) {
        const FrameLabels labels = labeler.Label(f.stage.world(), f.camera, cams[i], f.cam.shutter);
        labelled += labels.cars.size();
      }
    });
  }
  state.counters["car_labels_per_s"] =
      benchmark::Counter(static_cast<double>(labelled.load()), benchmark::Counter::kIsRate);
}

// End-to-end dataset generation from scenarios/random_default.yaml into a scratch directory:
// sampling, placing, labelling, rendering (unless labels-only), encoding, writing every file
// atomically and the final manifest and split files. Frames per second over the whole run,
// setup (stages, ray tables) included. `pack` > 1: labels files of that many frames, COCO
// alone as the format (YOLO's and KITTI's are a file per frame by definition).
void BM_Dataset(benchmark::State& state, bool labels_only, std::int64_t frames, int pack) {
  const std::string config = Path("scenarios/random_default.yaml");
  const std::string asset = Path("assets/eav24/eav24.glb");
  const CarAsset car = LoadCarAsset(asset);
  const std::unique_ptr<RandomFrames> source =
      LoadRandomFrames(config, RandomFramesLoadOptions::ForCar(car.dims));
  DatasetOptions o;
  o.out = (std::filesystem::temp_directory_path() /
           ("sparksim_bench_dataset." + std::to_string(::getpid())))
              .string();
  o.num_frames = frames;
  o.seed = 1;
  if (pack == 1) o.formats.Add("yolo");
  o.formats.Add("coco");
  o.pack = pack;
  o.labels_only = labels_only;
  o.jpeg_quality = 95;
  o.existing = ExistingOutput::kForce;
  std::int64_t written = 0, cars = 0;
  // What earlier benchmarks wrote is flushed first, so its writeback does not land in this one.
  ::sync();
  for (auto _ : state) {
    const DatasetRunStats stats = RunDataset(*source, config, asset, o);
    written += stats.frames_written;
    cars += stats.cars_labelled;
  }
  std::filesystem::remove_all(o.out);
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(written), benchmark::Counter::kIsRate);
  state.counters["cars_per_frame"] = static_cast<double>(cars) / static_cast<double>(written);
}

// The shipped range x heading sweep (2,304 cells, 8 repeats): labels, oracle and PnP per pose
// evaluation, on every core.
void BM_Sweep(benchmark::State& state) {
  SweepConfig config = LoadSweep(Path("scenarios/sweep_range_heading.yaml"));
  SweepOptions options;
  options.asset = Path("assets/eav24/eav24.glb");
  std::int64_t evaluations = 0;
  for (auto _ : state) {
    const SweepResult r = RunSweep(config, options);
    evaluations += r.pose_evaluations;
    benchmark::DoNotOptimize(r.cells.data());
  }
  state.counters["pose_evaluations_per_s"] =
      benchmark::Counter(static_cast<double>(evaluations), benchmark::Counter::kIsRate);
  state.counters["pose_evaluations_per_min"] =
      benchmark::Counter(60.0 * static_cast<double>(evaluations), benchmark::Counter::kIsRate);
}

}  // namespace

void RegisterBenchCommand(CLI::App& app, int& exit_code) {
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks (Google Benchmark)");
  bench->require_subcommand(1);
  bench->allow_extras();  // Google Benchmark flags (--benchmark_filter=..., ...)
  auto source = std::make_shared<std::string>(".");
  bench->add_option("--source-dir", *source, "Repository root (scenes/, assets/)")
      ->capture_default_str();
  auto models = std::make_shared<std::string>();
  bench
      ->add_option("--models", *models,
                   "bench detector: also every .onnx YOLO-pose export in this directory")
      ->check(CLI::ExistingDirectory);
  auto run = [source, models, &exit_code](const std::vector<std::string>& extra,
                                          const std::function<void()>& reg) {
    Data().source_dir = *source;
    Data().models_dir = *models;
    reg();
    std::vector<std::string> args = {"sparksim-bench"};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    int argc = static_cast<int>(argv.size());
    benchmark::Initialize(&argc, argv.data());
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    exit_code = 0;
  };
  // A bench subcommand: Google Benchmark flags may follow it (or precede it, after `bench`).
  auto add = [bench, run](const char* name, const char* description,
                          std::function<void()> register_benchmarks) {
    CLI::App* sub = bench->add_subcommand(name, description);
    sub->allow_extras();
    sub->fallthrough();
    sub->callback([sub, run, register_benchmarks] {
      std::vector<std::string> extra = sub->remaining();
      for (const std::string& e : sub->get_parent()->remaining()) extra.push_back(e);
      run(extra, register_benchmarks);
    });
  };
  add("render", "Render 1920x1080 yas_marina_straight with 3 cars; raw Embree rate; 20-car memory",
      [] {
        benchmark::RegisterBenchmark("render/frame_3_cars", BM_RenderFrame)
            ->Unit(benchmark::kMillisecond)
            ->MinTime(3.0)
            ->UseRealTime();
        benchmark::RegisterBenchmark("render/frame_3_cars_pbr_ao", BM_RenderFramePbrAo)
            ->Unit(benchmark::kMillisecond)
            ->MinTime(3.0)
            ->UseRealTime();
        benchmark::RegisterBenchmark("render/frame_3_cars_night", BM_RenderFrameNight)
            ->Unit(benchmark::kMillisecond)
            ->MinTime(3.0)
            ->UseRealTime();
        benchmark::RegisterBenchmark("render/frame_3_cars_pbr", BM_RenderFramePbr)
            ->Unit(benchmark::kMillisecond)
            ->MinTime(3.0)
            ->UseRealTime();
        benchmark::RegisterBenchmark("render/frame_3_cars_rolling_shutter_blur",
                                     BM_RenderFrameRollingShutter)
            ->Unit(benchmark::kMillisecond)
            ->MinTime(3.0)
            ->UseRealTime();
        benchmark::RegisterBenchmark("render/frame_3_cars_photosites", BM_RenderFramePhotosites)
            ->Unit(benchmark::kMillisecond)
            ->MinTime(3.0)
            ->UseRealTime();
        benchmark::RegisterBenchmark("render/frame_3_cars_imx728_rolling_shutter_blur",
                                     BM_RenderFrameImx728)
            ->Unit(benchmark::kMillisecond)
            ->MinTime(3.0)
            ->UseRealTime();
        benchmark::RegisterBenchmark("render/sensor_chain_imx728", BM_SensorChain)
            ->Unit(benchmark::kMillisecond)
            ->MinTime(3.0)
            ->UseRealTime();
        benchmark::RegisterBenchmark("render/raw_primary_rtcIntersect1", BM_RawPrimaryRays<false>)
            ->Unit(benchmark::kMillisecond)
            ->MinTime(2.0)
            ->UseRealTime();
        benchmark::RegisterBenchmark("render/raw_primary_rtcIntersect16", BM_RawPrimaryRays<true>)
            ->Unit(benchmark::kMillisecond)
            ->MinTime(2.0)
            ->UseRealTime();
        benchmark::RegisterBenchmark("render/raw_all_primary_rtcIntersect1",
                                     BM_RawAllPrimaryRays<false>)
            ->Unit(benchmark::kMillisecond)
            ->MinTime(2.0)
            ->UseRealTime();
        benchmark::RegisterBenchmark("render/raw_all_primary_rtcIntersect16",
                                     BM_RawAllPrimaryRays<true>)
            ->Unit(benchmark::kMillisecond)
            ->MinTime(2.0)
            ->UseRealTime();
        benchmark::RegisterBenchmark("render/frame_20_cars", BM_Render20Cars)
            ->Unit(benchmark::kMillisecond)
            ->Iterations(3)
            ->UseRealTime();
      });
  add("dataset", "Dataset frames per second end to end: 1920x1080 JPEG q95 images, and labels only",
      [] {
        benchmark::RegisterBenchmark("dataset/images_1080p_jpeg95", BM_Dataset, false, 120, 1)
            ->Unit(benchmark::kSecond)
            ->Iterations(1)
            ->UseRealTime();
        benchmark::RegisterBenchmark("dataset/labels_only_files_per_frame", BM_Dataset, true, 40000,
                                     1)
            ->Unit(benchmark::kSecond)
            ->Iterations(1)
            ->UseRealTime();
        benchmark::RegisterBenchmark("dataset/labels_only_packed_1000", BM_Dataset, true, 200000,
                                     1000)
            ->Unit(benchmark::kSecond)
            ->Iterations(1)
            ->UseRealTime();
      });
  add("pnp", "PnP latency per detection (median, p99) beside a bare cv::solvePnP",
      [] { RegisterPnpBenchmarks(Data().source_dir); });
  add("detector",
      "ONNX keypoint sources (fixture at 640, shipped model at 512x288, stock Ultralytics "
      "exports, --models DIR): preprocess, network, decode + NMS, PnP",
      [] { RegisterDetectorBenchmarks(Data().source_dir, Data().models_dir); });
  add("sweep",
      "Sweep pose evaluations per second, labels only (scenarios/sweep_range_heading.yaml)", [] {
        benchmark::RegisterBenchmark("sweep/range_heading_labels_only", BM_Sweep)
            ->Unit(benchmark::kSecond)
            ->Iterations(3)
            ->UseRealTime();
      });
  add("labels", "Labels-only car labels per second", [] {
    benchmark::RegisterBenchmark("labels/car_labels_rolling_shutter", BM_LabelsRollingShutter)
        ->Unit(benchmark::kMillisecond)
        ->MinTime(3.0)
        ->UseRealTime();
    benchmark::RegisterBenchmark("labels/car_labels", BM_Labels, VisibilityModel::kPoint)
        ->Unit(benchmark::kMillisecond)
        ->MinTime(3.0)
        ->UseRealTime();
    benchmark::RegisterBenchmark("labels/car_labels_feature_visibility", BM_Labels,
                                 VisibilityModel::kFeature)
        ->Unit(benchmark::kMillisecond)
        ->MinTime(3.0)
        ->UseRealTime();
  });
}

}  // namespace sparksim
