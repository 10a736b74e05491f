// `import sparksim`: the simulator for Python (docs/python.md). Frames come from the same
// libraries as the command line (frames.h), labels as the dict of the labels.json text the
// command line writes, images as numpy arrays that own their buffers (numpy_image.h); options
// are keyword arguments named as the options structs' fields, with their defaults; errors are
// sparksim.Error (errors.h). Rendering releases the GIL.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "errors.h"
#include "frames.h"
#include "numpy_image.h"
#include "sparksim/asset/asset.h"
#include "sparksim/dataset/dataset.h"
#include "sparksim/detector/detection3d.h"
#include "sparksim/detector/eval_input.h"
#include "sparksim/detector/evaluation.h"
#include "sparksim/detector/oracle_keypoints.h"
#include "sparksim/detector/pnp.h"
#include "sparksim/geometry/keypoints.h"
#include "sparksim/harness/detector_config.h"
#include "sparksim/harness/metrics.h"
#include "sparksim/harness/scenario_run.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/io/image_io.h"
#include "sparksim/io/labels_json.h"
#include "sparksim/io/overlay.h"
#include "sparksim/scene/track.h"

namespace sparksim::python {
namespace {

namespace py = pybind11;
using namespace pybind11::literals;

// --- JSON texts and Python objects --------------------------------------------------------

py::object JsonLoads(const std::string& text) {
  return py::module_::import("json").attr("loads")(text);
}

std::string JsonDumps(const py::handle& value) {
  return py::module_::import("json").attr("dumps")(value).cast<std::string>();
}

FrameLabels LabelsFromDict(const py::handle& labels) {
  return FrameLabelsFromJson(JsonDumps(labels));
}

// --- matrices -------------------------------------------------------------------------------

template <typename Matrix>
py::array_t<double> MatrixArray(const Matrix& m) {
  py::array_t<double> out({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
  auto a = out.mutable_unchecked<2>();
  for (py::ssize_t r = 0; r < m.rows(); ++r) {
    for (py::ssize_t c = 0; c < m.cols(); ++c) a(r, c) = m(r, c);
  }
  return out;
}

Eigen::Isometry3d IsometryFromArray(const py::array_t<double>& array, const char* name) {
  const auto contiguous =
      py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(array);
  if (!contiguous || contiguous.ndim() != 2 || contiguous.shape(0) != 4 ||
      contiguous.shape(1) != 4) {
    throw py::value_error(std::string(name) + " must be a 4x4 matrix");
  }
  auto a = contiguous.unchecked<2>();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) t.matrix()(r, c) = a(r, c);
  }
  return t;
}

// --- sparksim.Camera ------------------------------------------------------------------------

CameraConfig MakeCamera(int width, int height, double fx, double fy, double cx, double cy,
                        const std::vector<double>& dist,
                        const std::optional<py::array_t<double>>& vehicle_from_cam,
                        const std::string& name) {
  CameraConfig c;
  c.name = name;
  c.intrinsics = {width, height, fx, fy, cx, cy, dist};
  c.intrinsics.Check();
  if (vehicle_from_cam)
    c.vehicle_from_cam = IsometryFromArray(*vehicle_from_cam, "vehicle_from_cam");
  return c;
}

// The camera of a frame's labels (labels.json's camera and vehicle_from_cam).
CameraConfig CameraFromLabels(const py::handle& labels) {
  const FrameLabels l = LabelsFromDict(labels);
  CameraConfig c;
  c.intrinsics = l.camera;
  c.vehicle_from_cam = l.vehicle_from_cam;
  return c;
}

// Camera-frame points (N, 3) -> pixels (N, 2), in front (N,), inside the lens model (N,).
py::tuple Project(const CameraConfig& config, const py::array_t<double>& points) {
  const auto p = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(points);
  if (!p || p.ndim() != 2 || p.shape(1) != 3) {
    throw py::value_error("points_cam must be an array of shape (N, 3)");
  }
  const Camera camera(config.intrinsics);
  const py::ssize_t n = p.shape(0);
  py::array_t<double> uv({n, py::ssize_t{2}});
  py::array_t<bool> in_front(n), in_model(n);
  auto in = p.unchecked<2>();
  auto out = uv.mutable_unchecked<2>();
  auto front = in_front.mutable_unchecked<1>();
  auto model = in_model.mutable_unchecked<1>();
  for (py::ssize_t i = 0; i < n; ++i) {
    const Projection q = camera.Project({in(i, 0), in(i, 1), in(i, 2)});
    out(i, 0) = q.uv.x();
    out(i, 1) = q.uv.y();
    front(i) = q.in_front;
    model(i) = q.in_model;
  }
  return py::make_tuple(uv, in_front, in_model);
}

// --- sparksim.Frames ------------------------------------------------------------------------

// A made frame for Python: its images as arrays, its labels as a dict and as the text.
struct PyFrame {
  py::object rgb, depth, ids, labels;
  std::string labels_json, image_description;
};

PyFrame ToPython(Frame&& frame) {
  PyFrame f;
  f.labels_json = FrameLabelsToJson(frame.labels);
  f.labels = JsonLoads(f.labels_json);
  f.image_description = std::move(frame.image_description);
  f.rgb = ImageArray(std::move(frame.image.rgb));
  f.depth = ImageArray(std::move(frame.image.depth));
  f.ids = ImageArray(std::move(frame.image.ids));
  return f;
}

// A car or the ego in the command line's words: "s=115,d=1.5" as it is, or a dict
// {"s": 115, "d": 1.5} written so (str() of a float is its shortest exact form).
std::string KeyValues(const py::handle& value) {
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  if (!py::isinstance<py::dict>(value)) {
    throw py::type_error("ego and cars take \"s=M,d=M,...\" strings or dicts");
  }
  std::string text;
  for (const auto& [key, v] : value.cast<py::dict>()) {
    text += (text.empty() ? "" : ",") + py::str(key).cast<std::string>() + "=" +
            py::str(v).cast<std::string>();
  }
  return text;
}

std::unique_ptr<Frames> MakeFrames(const std::optional<std::string>& random,
                                   const std::optional<std::string>& scenario,
                                   const std::optional<std::string>& scene,
                                   const std::string& camera, const py::object& ego,
                                   const py::list& cars, const std::string& asset,
                                   double resolution_scale, int spp, int edge_spp, bool adaptive,
                                   float edge_luminance, float edge_depth, bool shadows,
                                   bool images, std::optional<double> exposure) {
  FramesOptions o;
  o.random = random.value_or("");
  o.scenario = scenario.value_or("");
  o.scene = scene.value_or("");
  o.camera = camera;
  o.ego = KeyValues(ego);
  for (const py::handle& car : cars) o.cars.push_back(KeyValues(car));
  o.asset = asset;
  o.resolution_scale = resolution_scale;
  o.frame.render.spp = spp;
  o.frame.render.edge_spp = edge_spp;
  o.frame.render.adaptive = adaptive;
  o.frame.render.edge_luminance = edge_luminance;
  o.frame.render.edge_depth = edge_depth;
  o.frame.render.shadows = shadows;
  o.frame.images = images;
  o.frame.exposure = exposure;
  py::gil_scoped_release release;
  return std::make_unique<Frames>(o);
}

std::uint64_t SeedOf(const py::int_& seed) {
  if (seed < py::int_(0)) throw py::value_error("seed must be in 0 .. 2**64 - 1");
  return seed.cast<std::uint64_t>();
}

// --- the detector ---------------------------------------------------------------------------

// Keypoint detections from arrays: keypoints (N, 9, 3) of [u, v, vis_score], boxes (N, 4),
// scores (N,) and source ids (N,); a missing box is the bounds of the finite keypoints, a
// missing score 1, a missing source id 0.
std::vector<KeypointDetection> KeypointDetections(
    const py::array_t<double>& keypoints, const std::optional<py::array_t<double>>& boxes,
    const std::optional<py::array_t<double>>& scores,
    const std::optional<py::array_t<int>>& source_ids) {
  using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;
  const auto k = Array::ensure(keypoints);
  if (!k || k.ndim() != 3 || k.shape(1) != kNumKeypoints || k.shape(2) != 3) {
    throw py::value_error("keypoints must be an array of shape (N, 9, 3): u, v, vis_score");
  }
  const py::ssize_t n = k.shape(0);
  Array b, s;
  if (boxes) {
    b = Array::ensure(*boxes);
    if (!b || b.ndim() != 2 || b.shape(0) != n || b.shape(1) != 4) {
      throw py::value_error("boxes must be an array of shape (N, 4): x1, y1, x2, y2");
    }
  }
  if (scores) {
    s = Array::ensure(*scores);
    if (!s || s.ndim() != 1 || s.shape(0) != n) {
      throw py::value_error("scores must be an array of shape (N,)");
    }
  }
  py::array_t<int, py::array::c_style | py::array::forcecast> ids;
  if (source_ids) {
    ids = decltype(ids)::ensure(*source_ids);
    if (!ids || ids.ndim() != 1 || ids.shape(0) != n) {
      throw py::value_error("source_ids must be an array of shape (N,)");
    }
  }
  auto kp = k.unchecked<3>();
  std::vector<KeypointDetection> out(static_cast<std::size_t>(n));
  for (py::ssize_t i = 0; i < n; ++i) {
    KeypointDetection& d = out[static_cast<std::size_t>(i)];
    double x1 = std::numeric_limits<double>::infinity(), y1 = x1, x2 = -x1, y2 = -x1;
    for (int j = 0; j < kNumKeypoints; ++j) {
      d.keypoints[j].uv = {kp(i, j, 0), kp(i, j, 1)};
      d.keypoints[j].vis_score = kp(i, j, 2);
      if (d.keypoints[j].uv.allFinite()) {
        x1 = std::min(x1, kp(i, j, 0));
        x2 = std::max(x2, kp(i, j, 0));
        y1 = std::min(y1, kp(i, j, 1));
        y2 = std::max(y2, kp(i, j, 1));
      }
    }
    if (boxes) {
      auto bb = b.unchecked<2>();
      d.box = {bb(i, 0), bb(i, 1), bb(i, 2), bb(i, 3)};
    } else if (x1 <= x2) {
      d.box = {x1, y1, x2, y2};
    }
    d.score = scores ? s.unchecked<1>()(i) : 1.0;
    d.source_id = source_ids ? ids.unchecked<1>()(i) : 0;
  }
  return out;
}

FrameDetections EstimatePoses(const py::array_t<double>& keypoints, const CameraConfig& camera,
                              const CarAsset& asset,
                              const std::optional<py::array_t<double>>& boxes,
                              const std::optional<py::array_t<double>>& scores,
                              const std::optional<py::array_t<int>>& source_ids,
                              const std::optional<py::object>& labels, const std::string& method,
                              double t_vis, const std::vector<std::string>& subset, int min_points,
                              bool refine_lm, double ransac_reprojection_px, int ransac_iterations,
                              double ransac_confidence, double min_depth_m, double max_below_road_m,
                              double max_road_slope, const std::string& row_time) {
  PnpOptions o;
  const std::optional<PnpMethod> m = ParsePnpMethod(method);
  if (!m) throw py::value_error("method must be sqpnp, epnp, iterative or ransac");
  const std::optional<PnpOptions::RowTime> r = ParseRowTime(row_time);
  if (!r) throw py::value_error("row_time must be off, rotation or full");
  o.method = *m;
  o.t_vis = t_vis;
  o.subset = subset;
  o.min_points = min_points;
  o.refine_lm = refine_lm;
  o.ransac_reprojection_px = ransac_reprojection_px;
  o.ransac_iterations = ransac_iterations;
  o.ransac_confidence = ransac_confidence;
  o.min_depth_m = min_depth_m;
  o.max_below_road_m = max_below_road_m;
  o.max_road_slope = max_road_slope;
  o.row_time = *r;
  const std::vector<KeypointDetection> detections =
      KeypointDetections(keypoints, boxes, scores, source_ids);
  CameraMotion motion;
  FrameDetections out;
  if (labels) {
    const FrameLabels l = LabelsFromDict(*labels);
    motion = l.camera_motion;
    out.frame = l.frame;
    out.seed = l.seed;
  }
  const PnpEstimator estimator(camera.intrinsics, camera.vehicle_from_cam, CarModelFromAsset(asset),
                               o);
  py::gil_scoped_release release;
  FrameDetections all = estimator.EstimateAll(detections, motion);
  all.frame = out.frame;
  all.seed = out.seed;
  all.detector = "python";
  return all;
}

py::dict OracleDetections(const py::handle& labels, const std::string& preset,
                          const py::int_& seed) {
  const OracleKeypoints oracle(LoadOracleOptions(preset));
  const std::vector<KeypointDetection> d = oracle.Detect(LabelsFromDict(labels), SeedOf(seed));
  const auto n = static_cast<py::ssize_t>(d.size());
  py::array_t<double> keypoints({n, py::ssize_t{kNumKeypoints}, py::ssize_t{3}});
  py::array_t<double> boxes({n, py::ssize_t{4}});
  py::array_t<double> scores(n);
  py::array_t<int> source_ids(n);
  auto k = keypoints.mutable_unchecked<3>();
  auto b = boxes.mutable_unchecked<2>();
  auto s = scores.mutable_unchecked<1>();
  auto id = source_ids.mutable_unchecked<1>();
  for (py::ssize_t i = 0; i < n; ++i) {
    const KeypointDetection& det = d[static_cast<std::size_t>(i)];
    for (int j = 0; j < kNumKeypoints; ++j) {
      k(i, j, 0) = det.keypoints[j].uv.x();
      k(i, j, 1) = det.keypoints[j].uv.y();
      k(i, j, 2) = det.keypoints[j].vis_score;
    }
    for (int j = 0; j < 4; ++j) b(i, j) = det.box[static_cast<std::size_t>(j)];
    s(i) = det.score;
    id(i) = det.source_id;
  }
  return py::dict("keypoints"_a = keypoints, "boxes"_a = boxes, "scores"_a = scores,
                  "source_ids"_a = source_ids);
}

// metrics.json of `sparksim detect --eval` without its extras: frames, overall, bins.
py::object EvaluateFrames(const py::list& labels, const py::list& detections) {
  if (labels.size() != detections.size()) {
    throw py::value_error("labels and detections must have one entry per frame");
  }
  std::vector<EvalFrame> frames;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    EvalFrame f = EvalFrameFromLabels(LabelsFromDict(labels[i]),
                                      detections[i].cast<const FrameDetections&>());
    f.name = std::to_string(i);
    frames.push_back(std::move(f));
  }
  nlohmann::ordered_json j;
  {
    py::gil_scoped_release release;
    j["frames"] = frames.size();
    j["overall"] = EvalMetricsJson(Evaluate(frames));
    nlohmann::ordered_json bins = nlohmann::ordered_json::array();
    for (const EvalBin& b : EvaluateBinned(frames)) bins.push_back(EvalBinJson(b));
    j["bins"] = bins;
  }
  return JsonLoads(j.dump());
}

py::array_t<double> CamFromCar(const FrameDetections& d) {
  const auto n = static_cast<py::ssize_t>(d.detections.size());
  py::array_t<double> out({n, py::ssize_t{4}, py::ssize_t{4}});
  auto a = out.mutable_unchecked<3>();
  for (py::ssize_t i = 0; i < n; ++i) {
    const Eigen::Matrix4d m = d.detections[static_cast<std::size_t>(i)].cam_from_car.matrix();
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) a(i, r, c) = m(r, c);
    }
  }
  return out;
}

}  // namespace
}  // namespace sparksim::python

PYBIND11_MODULE(sparksim, m) {
  using namespace sparksim;
  using namespace sparksim::python;
  m.doc() =
      "sparksim: exact synthetic frames of the Dallara EAV24 for 3D pose estimation, the SPARK "
      "detector (visibility filter + PnP) and the evaluator (docs/python.md).";
  m.attr("__version__") = SPARKSIM_VERSION;
  RegisterErrors(m);
  py::tuple names(kNumKeypoints), flip(kNumKeypoints);
  for (int i = 0; i < kNumKeypoints; ++i) {
    names[i] = std::string(kKeypointNames[i]);
    flip[i] = kKeypointFlipIndex[i];
  }
  m.attr("KEYPOINT_NAMES") = names;
  m.attr("FLIP_INDEX") = flip;

  const CameraIntrinsics intrinsics;
  py::class_<CameraConfig>(m, "Camera",
                           "A camera: OpenCV pinhole with distortion, and its mount on the ego "
                           "car (docs/camera.md).")
      .def(py::init(&MakeCamera), "width"_a = intrinsics.width, "height"_a = intrinsics.height,
           "fx"_a = intrinsics.fx, "fy"_a = intrinsics.fy, "cx"_a = intrinsics.cx,
           "cy"_a = intrinsics.cy, "dist"_a = intrinsics.dist, "vehicle_from_cam"_a = py::none(),
           "name"_a = CameraConfig().name)
      .def_static("from_labels", &CameraFromLabels, "labels"_a,
                  "The camera of a frame's labels (its camera and vehicle_from_cam).")
      .def_readonly("name", &CameraConfig::name)
      .def_property_readonly("width", [](const CameraConfig& c) { return c.intrinsics.width; })
      .def_property_readonly("height", [](const CameraConfig& c) { return c.intrinsics.height; })
      .def_property_readonly("fx", [](const CameraConfig& c) { return c.intrinsics.fx; })
      .def_property_readonly("fy", [](const CameraConfig& c) { return c.intrinsics.fy; })
      .def_property_readonly("cx", [](const CameraConfig& c) { return c.intrinsics.cx; })
      .def_property_readonly("cy", [](const CameraConfig& c) { return c.intrinsics.cy; })
      .def_property_readonly("dist", [](const CameraConfig& c) { return c.intrinsics.dist; })
      .def_property_readonly("K",
                             [](const CameraConfig& c) { return MatrixArray(c.intrinsics.K()); })
      .def_property_readonly(
          "vehicle_from_cam",
          [](const CameraConfig& c) { return MatrixArray(c.vehicle_from_cam.matrix()); })
      .def("scaled", &ScaledRig, "resolution_scale"_a,
           "The camera with its image size and intrinsics scaled (--resolution-scale).")
      .def("project", &Project, "points_cam"_a,
           "Camera-frame points (N, 3) -> (uv (N, 2), in_front (N,), in_model (N,)), exactly "
           "cv::projectPoints with the camera's distortion; pixel (0, 0) is the centre of the "
           "top-left pixel.")
      .def("__repr__", [](const CameraConfig& c) {
        return "<sparksim.Camera " + c.name + " " + std::to_string(c.intrinsics.width) + "x" +
               std::to_string(c.intrinsics.height) + ">";
      });
  m.def("load_camera", &LoadCameraYaml, "path"_a, "A camera YAML file (assets/cameras/).");

  py::class_<CarAsset, std::shared_ptr<CarAsset>>(m, "Asset",
                                                  "A car asset: mesh, parts, keypoints.")
      .def_readonly("name", &CarAsset::name)
      .def_property_readonly("dims",
                             [](const CarAsset& a) {
                               return py::dict("length"_a = a.dims.length, "width"_a = a.dims.width,
                                               "height"_a = a.dims.height);
                             })
      .def_property_readonly(
          "keypoints",
          [](const CarAsset& a) {
            Eigen::Matrix<double, kNumKeypoints, 3> k;
            for (int i = 0; i < kNumKeypoints; ++i) k.row(i) = a.keypoints[i].transpose();
            return MatrixArray(k);
          },
          "The 9 keypoints in the vehicle frame (9, 3), m, label order.")
      .def(
          "info", [](const CarAsset& a) { return JsonLoads(AssetInfoJson(a)); },
          "`sparksim asset info` as a dict.");
  m.def(
      "load_asset",
      [](const std::string& path, double scale) {
        AssetLoadOptions o;
        o.scale = scale;
        py::gil_scoped_release release;
        return std::make_shared<CarAsset>(LoadCarAsset(path, o));
      },
      "path"_a, "scale"_a = AssetLoadOptions().scale,
      "A car asset: glTF/GLB, or a mesh assimp reads with its keypoints.yaml.");

  py::class_<Scene, std::shared_ptr<Scene>>(m, "Scene", "A track scene (docs/scenes.md).")
      .def_readonly("name", &Scene::name)
      .def_readonly("path", &Scene::path)
      .def_property_readonly("length_m", [](const Scene& s) { return s.track.length(); })
      .def_property_readonly("closed", [](const Scene& s) { return s.track.closed(); });
  m.def(
      "load_scene",
      [](const std::string& path) { return std::make_shared<Scene>(LoadScene(path)); }, "path"_a,
      "A scene YAML file (scenes/), read strictly.");

  py::class_<PyFrame>(m, "Frame",
                      "A made frame: rgb (H, W, 3) uint8 sRGB, depth (H, W) float32 metres "
                      "along the optical axis (inf: nothing hit), ids (H, W) uint16 (0 track "
                      "and sky, 1..N cars), labels (the labels.json dict), labels_json (its "
                      "text), image_description (the images' metadata). Images are None for "
                      "labels-only frames.")
      .def_readonly("rgb", &PyFrame::rgb)
      .def_readonly("depth", &PyFrame::depth)
      .def_readonly("ids", &PyFrame::ids)
      .def_readonly("labels", &PyFrame::labels)
      .def_readonly("labels_json", &PyFrame::labels_json)
      .def_readonly("image_description", &PyFrame::image_description);

  const FrameOptions frame_options;
  const RenderOptions& render = frame_options.render;
  const FramesOptions frames_options;
  py::class_<Frames>(m, "Frames",
                     "The frames of a random dataset configuration (random=) or a scripted "
                     "scenario (scenario=): frame(k, seed) is the frame `sparksim dataset "
                     "--random R --seed S` writes as frame k; or one frame given by hand "
                     "(scene=, camera=, ego=, cars=: `sparksim render --scene`).")
      .def(py::init(&MakeFrames), py::kw_only(), "random"_a = py::none(), "scenario"_a = py::none(),
           "scene"_a = py::none(), "camera"_a = frames_options.camera, "ego"_a = frames_options.ego,
           "cars"_a = py::list(), "asset"_a = frames_options.asset,
           "resolution_scale"_a = frames_options.resolution_scale, "spp"_a = render.spp,
           "edge_spp"_a = render.edge_spp, "adaptive"_a = render.adaptive,
           "edge_luminance"_a = render.edge_luminance, "edge_depth"_a = render.edge_depth,
           "shadows"_a = render.shadows, "images"_a = frame_options.images,
           "exposure"_a = py::none())
      .def(
          "frame",
          [](Frames& frames, std::int64_t index, const py::int_& seed, int threads) {
            if (threads < 0) throw py::value_error("threads must be >= 0 (0: all cores)");
            const std::uint64_t s = SeedOf(seed);
            Frame frame;
            {
              py::gil_scoped_release release;
              frame = frames.Make(index, s, threads);
            }
            return ToPython(std::move(frame));
          },
          "index"_a, "seed"_a = 0, "threads"_a = 0,
          "Frame `index` drawn with `seed`, made on `threads` threads (0: all cores) with the "
          "GIL released.")
      .def_property_readonly(
          "num_frames", [](const Frames& f) { return f.source().num_frames(); },
          "The source's frame count; -1 for a random source (no end).")
      .def_property_readonly(
          "camera", [](const Frames& f) { return f.pipeline().rig(); },
          "The camera the frames are shot through (scaled).")
      .def_property_readonly("asset",
                             [](const Frames& f) { return std::make_shared<CarAsset>(f.car()); })
      .def_property_readonly("source_file", &Frames::source_file);

  m.def(
      "shard_frames",
      [](std::int64_t num_frames, int index, int count, int pack) {
        if (num_frames < 0) throw py::value_error("num_frames must be >= 0");
        if (pack < 1) throw py::value_error("pack must be >= 1");
        Shard shard = ParseShard(std::to_string(index) + "/" + std::to_string(count));
        std::vector<std::int64_t> frames;
        for (std::int64_t k = 0; k < num_frames; ++k) {
          if (shard.Owns(k, pack)) frames.push_back(k);
        }
        return frames;
      },
      "num_frames"_a, "index"_a, "count"_a, "pack"_a = DatasetOptions().pack,
      "The frames of shard index/count of a dataset of num_frames frames, as `sparksim dataset "
      "--shard index/count [--pack N]` makes them.");

  m.def(
      "write_image",
      [](const std::string& path, const py::array_t<std::uint8_t>& image, int jpeg_quality,
         const std::string& description) {
        ImageWriteOptions o;
        o.jpeg_quality = jpeg_quality;
        o.description = description;
        o.Check();
        const Image<std::uint8_t> img = ImageFromArray(image);
        py::gil_scoped_release release;
        WriteImage(path, img, o);
      },
      "path"_a, "image"_a, "jpeg_quality"_a = ImageWriteOptions().jpeg_quality,
      "description"_a = ImageWriteOptions().description,
      "An 8-bit image (PNG or JPEG by the extension) through the writer the command line uses.");
  m.def(
      "read_image",
      [](const std::string& path, const std::string& dtype) -> py::object {
        if (dtype == "uint8") return ImageArray(ReadImageU8(path));
        if (dtype == "uint16") return ImageArray(ReadImageU16(path));
        if (dtype == "float32") return ImageArray(ReadImageF32(path));
        throw py::value_error("dtype must be uint8, uint16 or float32");
      },
      "path"_a, "dtype"_a = "uint8",
      "An image file (PNG, JPEG, EXR) as an array: rgb.png as uint8, ids.png as uint16, "
      "depth.exr as float32.");
  m.def(
      "draw_overlay",
      [](const py::array_t<std::uint8_t>& rgb, const py::object& labels) {
        const Image<std::uint8_t> img = ImageFromArray(rgb);
        const FrameLabels l = LabelsFromDict(labels);
        return ImageArray(DrawOverlay(img, l));
      },
      "rgb"_a, "labels"_a, "The overlay `sparksim render` writes: keypoints, boxes, 3D box.");

  const PnpOptions pnp;
  py::class_<FrameDetections>(m, "Detections", "The 3D detections of one frame.")
      .def("__len__", [](const FrameDetections& d) { return d.detections.size(); })
      .def(
          "to_dict", [](const FrameDetections& d) { return JsonLoads(DetectionsToJson(d)); },
          "The detections file of `sparksim detect` (detections/NNNNNN.json) as a dict.")
      .def_property_readonly("cam_from_car", &CamFromCar, "The poses (M, 4, 4).")
      .def_property_readonly("discarded", [](const FrameDetections& d) {
        return JsonLoads(DiscardCountsToJson(d.discarded));
      });
  m.def("estimate_poses", &EstimatePoses, "keypoints"_a, "camera"_a, "asset"_a, py::kw_only(),
        "boxes"_a = py::none(), "scores"_a = py::none(), "source_ids"_a = py::none(),
        "labels"_a = py::none(), "method"_a = std::string(PnpMethodName(pnp.method)),
        "t_vis"_a = pnp.t_vis, "subset"_a = pnp.subset, "min_points"_a = pnp.min_points,
        "refine_lm"_a = pnp.refine_lm, "ransac_reprojection_px"_a = pnp.ransac_reprojection_px,
        "ransac_iterations"_a = pnp.ransac_iterations,
        "ransac_confidence"_a = pnp.ransac_confidence, "min_depth_m"_a = pnp.min_depth_m,
        "max_below_road_m"_a = pnp.max_below_road_m, "max_road_slope"_a = pnp.max_road_slope,
        "row_time"_a = std::string(RowTimeName(pnp.row_time)),
        "SPARK's visibility filter and PnP on keypoint detections (N, 9, 3) of [u, v, "
        "vis_score]: the poses of the cars (docs/detector.md). `source_ids` (the labels' car "
        "ids, diagnostics only) go into to_dict(); `labels` (a frame's labels) gives the frame "
        "number, seed and the camera's motion for row_time.");
  m.def("oracle_keypoints", &OracleDetections, "labels"_a, "preset"_a = OracleOptions().name,
        "seed"_a = 0,
        "The oracle's keypoint detections of a frame's labels (a preset: exact, paper_like, "
        "harsh, or an oracle YAML): keypoints (N, 9, 3), boxes (N, 4), scores (N,), source_ids "
        "(N,).");
  m.def("evaluate", &EvaluateFrames, "labels"_a, "detections"_a,
        "KITTI BEV AP R40, nuScenes AP, ATE, AOE and the bins of frames' labels against their "
        "detections (lists of equal length): metrics.json of `sparksim detect --eval`.");
}
