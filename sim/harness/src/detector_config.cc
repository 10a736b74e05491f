#include "sparksim/harness/detector_config.h"

#include <filesystem>
#include <stdexcept>

#include "annotation_presets.h"  // generated from detector/annotation/*.yaml (kAnnotationPresets)
#include "oracle_presets.h"  // generated from detector/presets/*.yaml (kOraclePresets)
#include "sparksim/io/camera_io.h"
#include "sparksim/core/error.h"
#include "sparksim/core/file_util.h"
#include "sparksim/core/yaml_reader.h"
#include "sparksim/geometry/option_error.h"

namespace sparksim {

std::string DetectorSpec::Describe() const {
  return (kind == Kind::kOracle ? "oracle:" : "onnx:") + argument;
}

DetectorSpec ParseDetectorSpec(const std::string& text, const std::string& key) {
  DetectorSpec spec;
  const std::size_t colon = text.find(':');
  const std::string kind = text.substr(0, colon);
  const std::string argument = colon == std::string::npos ? "" : text.substr(colon + 1);
  if (kind == "oracle") {
    spec.kind = DetectorSpec::Kind::kOracle;
    spec.argument = argument.empty() ? "exact" : argument;
  } else if (kind == "onnx") {
    CheckInput(!argument.empty(), "", 0, key, "onnx needs a model: onnx:MODEL.onnx");
    spec.kind = DetectorSpec::Kind::kOnnx;
    spec.argument = argument;
  } else {
    throw InputError("", 0, key,
                     "'" + text + "' is not oracle[:PRESET|:FILE.yaml] or onnx:MODEL.onnx");
  }
  return spec;
}

std::unique_ptr<OnnxYoloPose> LoadNetwork(const std::string& model_path,
                                          const YoloPoseOptions& options) {
  try {
    return std::make_unique<OnnxYoloPose>(model_path, options);
  } catch (const std::invalid_argument& e) {
    throw InputError(model_path, 0, "detector", e.what());
  }
}

std::string NetworkSidecarPath(const std::string& model_path) {
  return std::filesystem::path(model_path).replace_extension(".yaml").string();
}

YoloPoseOptions ResolveNetworkOptions(const std::string& model_path,
                                      const NetworkOverrides& overrides, const std::string& key) {
  YoloPoseOptions o;
  std::error_code ec;
  UltralyticsMetadata metadata;
  if (std::filesystem::is_regular_file(model_path, ec)) {
    try {
      metadata = ReadOnnxMetadata(model_path);
    } catch (const std::invalid_argument& e) {
      throw InputError("", 0, "detector", e.what());  // the message names the file
    }
  }
  // The class is resolved last, once every source has had its say.
  std::string class_name = overrides.class_name;
  std::string class_source = "--class";
  {
    UltralyticsMetadata sizes_only = metadata;
    sizes_only.names.clear();  // names are applied below, with the chosen class
    try {
      o = YoloPoseOptionsFromMetadata(sizes_only, o);
    } catch (const std::invalid_argument& e) {
      throw InputError(model_path, 0, "detector", e.what());
    }
  }
  const std::string sidecar = NetworkSidecarPath(model_path);
  if (std::filesystem::is_regular_file(sidecar, ec)) {
    YamlFile file = YamlFile::Load(sidecar);
    YamlMap map = file.Root();
    const bool has_width = map.Has("input_width"), has_height = map.Has("input_height");
    map.Check(has_width == has_height, has_width ? "input_width" : "input_height",
              "input_width and input_height go together");
    o.input_width = map.Get<int>("input_width", o.input_width);
    o.input_height = map.Get<int>("input_height", o.input_height);
    o.confidence = map.Get<double>("confidence", o.confidence);
    o.nms_iou = map.Get<double>("nms_iou", o.nms_iou);
    if (map.Has("class")) {
      const std::string sidecar_class = map.Get<std::string>("class", "");
      map.Check(!sidecar_class.empty(), "class", "must name the car's class or give its index");
      if (class_name.empty()) {
        class_name = sidecar_class;
        class_source = "class";
      }
      const std::vector<std::string>& names = metadata.names;
      const int nc = names.empty() ? 1 : static_cast<int>(names.size());
      try {
        ClassIndexByName(sidecar_class, names, nc);
      } catch (const std::invalid_argument& e) {
        map.Fail("class", e.what());
      }
    }
    map.Check(o.input_width >= 32 && o.input_width % 32 == 0, "input_width",
              "must be a positive multiple of 32");
    map.Check(o.input_height >= 32 && o.input_height % 32 == 0, "input_height",
              "must be a positive multiple of 32");
    map.Check(o.confidence >= 0.0 && o.confidence <= 1.0, "confidence", "must be in [0, 1]");
    map.Check(o.nms_iou >= 0.0 && o.nms_iou <= 1.0, "nms_iou", "must be in [0, 1]");
    file.Finish();
  }
  if (!metadata.names.empty()) {
    o.num_classes = static_cast<int>(metadata.names.size());
    if (class_name.empty()) {
      UltralyticsMetadata names_only;  // the class named car; the sizes stay the sidecar's
      names_only.names = metadata.names;
      try {
        o.class_index = YoloPoseOptionsFromMetadata(names_only, o).class_index;
      } catch (const std::invalid_argument& e) {
        throw InputError(model_path, 0, "detector", e.what());
      }
    }
  }
  if (!class_name.empty()) {
    try {
      o.class_index = ClassIndexByName(class_name, metadata.names, o.num_classes);
    } catch (const std::invalid_argument& e) {
      throw InputError(class_source == "class" ? sidecar : "", 0, class_source, e.what());
    }
  }
  const std::string& text = overrides.input_size;
  if (!text.empty()) {
    // "S" or "WxH", positive integers.
    const std::size_t x = text.find('x');
    auto number = [&](const std::string& part) {
      CheckInput(!part.empty() && part.find_first_not_of("0123456789") == std::string::npos &&
                     part.size() <= 6,
                 "", 0, key, "'" + text + "' is not S or WxH (pixels, e.g. 640 or 512x288)");
      return std::stoi(part);
    };
    o.input_width = number(text.substr(0, x));
    o.input_height = x == std::string::npos ? o.input_width : number(text.substr(x + 1));
  }
  if (overrides.confidence) o.confidence = *overrides.confidence;
  if (overrides.nms_iou) o.nms_iou = *overrides.nms_iou;
  return o;
}

std::vector<std::string> OraclePresetNames() {
  std::vector<std::string> names;
  for (const auto& [name, text] : kOraclePresets) names.emplace_back(name);
  return names;
}

namespace {

// options.Check(), its error raised at the line of the field's key in `map`.
template <typename Options>
void CheckAtLine(const Options& options, const YamlMap& map) {
  try {
    options.Check();
  } catch (const OptionError& e) {
    map.Fail(e.key(), e.message());
  }
}

}  // namespace

OracleOptions ParseOracleYaml(const std::string& text, const std::string& name) {
  YamlFile file = YamlFile::FromString(text, name);
  YamlMap map = file.Root();
  OracleOptions o;
  o.name = map.Get<std::string>("name", std::filesystem::path(name).stem().string());
  struct Field {
    const char* key;
    double OracleOptions::*value;
  };
  static constexpr Field kFields[] = {
      {"pixel_sigma_px", &OracleOptions::pixel_sigma_px},
      {"pixel_sigma_box_fraction", &OracleOptions::pixel_sigma_box_fraction},
      {"occluded_sigma_scale", &OracleOptions::occluded_sigma_scale},
      {"keypoint_scale_sigma", &OracleOptions::keypoint_scale_sigma},
      {"outlier_probability", &OracleOptions::outlier_probability},
      {"outlier_px", &OracleOptions::outlier_px},
      {"outlier_box_fraction", &OracleOptions::outlier_box_fraction},
      {"p_visible_reported_low", &OracleOptions::p_visible_reported_low},
      {"p_occluded_reported_high", &OracleOptions::p_occluded_reported_high},
      {"vis_margin", &OracleOptions::vis_margin},
      {"min_box_height_px", &OracleOptions::min_box_height_px},
      {"miss_probability", &OracleOptions::miss_probability},
      {"score_half_height_px", &OracleOptions::score_half_height_px},
      {"score_sigma", &OracleOptions::score_sigma},
      {"box_sigma_fraction", &OracleOptions::box_sigma_fraction},
      {"false_positives_per_frame", &OracleOptions::false_positives_per_frame},
      {"false_positive_max_score", &OracleOptions::false_positive_max_score},
  };
  for (const Field& f : kFields) o.*f.value = map.Get<double>(f.key, o.*f.value);
  file.Finish();
  CheckAtLine(o, map);
  return o;
}

namespace {

bool IsConfigFile(const std::string& preset_or_path) {
  return preset_or_path.find('/') != std::string::npos ||
         preset_or_path.find(".yaml") != std::string::npos;
}

// A built-in preset of `presets` by name (parsed as NAME.yaml), else a YAML file; anything else
// is an InputError naming `key` and listing `names`.
template <typename Presets, typename Parse>
auto LoadPresetOrFile(const std::string& preset_or_path, const Presets& presets,
                      const std::vector<std::string>& names, const std::string& what,
                      const std::string& key, Parse parse) {
  for (const auto& [name, text] : presets) {
    if (preset_or_path == name) return parse(std::string(text), std::string(name) + ".yaml");
  }
  if (!IsConfigFile(preset_or_path)) {
    std::string list;
    for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
    throw InputError("", 0, key,
                     "unknown " + what + " preset '" + preset_or_path + "' (presets: " + list +
                         "; or a YAML file)");
  }
  return parse(ReadFile(preset_or_path), preset_or_path);
}

}  // namespace

AnnotationOptions ParseAnnotationYaml(const std::string& text, const std::string& name) {
  YamlFile file = YamlFile::FromString(text, name);
  YamlMap block = file.Root().Map("annotation");
  AnnotationOptions o;
  o.name = block.Get<std::string>("name", std::filesystem::path(name).stem().string());
  for (const AnnotationField& f : AnnotationFields()) o.*f.value = block.Get<double>(f.key, o.*f.value);
  file.Finish();
  CheckAtLine(o, block);
  return o;
}

std::vector<std::string> AnnotationPresetNames() {
  std::vector<std::string> names = {"exact"};
  for (const auto& [name, text] : kAnnotationPresets) names.emplace_back(name);
  return names;
}

AnnotationOptions LoadAnnotationOptions(const std::string& preset_or_path) {
  if (preset_or_path == "exact" || preset_or_path.empty()) return {};
  return LoadPresetOrFile(preset_or_path, kAnnotationPresets, AnnotationPresetNames(),
                          "annotation", "--annotation", ParseAnnotationYaml);
}

std::string ResolveOraclePreset(const std::string& preset_or_path,
                                const std::string& referring_file) {
  return IsConfigFile(preset_or_path) ? ResolveRelativeTo(referring_file, preset_or_path)
                                      : preset_or_path;
}

OracleOptions LoadOracleOptions(const std::string& preset_or_path) {
  return LoadPresetOrFile(preset_or_path, kOraclePresets, OraclePresetNames(), "oracle",
                          "--detector", ParseOracleYaml);
}

CarModel CarModelFromAsset(const CarAsset& asset) {
  CarModel m;
  m.length = asset.dims.length;
  m.width = asset.dims.width;
  m.height = asset.dims.height;
  m.keypoints = asset.keypoints;
  return m;
}

std::vector<std::string> ParseKeypointSubset(const std::string& text, const std::string& key) {
  if (text.empty() || text == "all") return {};
  if (text == "paper") return {kPaperKeypointSubset.begin(), kPaperKeypointSubset.end()};
  std::vector<std::string> names;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string name = text.substr(start, comma - start);
    CheckInput(KeypointIndex(name).has_value(), "", 0, key,
               "unknown keypoint '" + name + "' (names as in labels.json, or 'paper')");
    names.push_back(name);
    start = comma + 1;
  }
  return names;
}

}  // namespace sparksim
