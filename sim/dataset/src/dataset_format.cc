#include "sparksim/dataset/dataset_format.h"

#include <algorithm>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "sparksim/core/file_util.h"
#include "sparksim/dataset/format_coco.h"
#include "sparksim/dataset/format_images.h"
#include "sparksim/dataset/format_kitti.h"
#include "sparksim/dataset/format_yolo.h"
#include "sparksim/dataset/layout.h"
#include "sparksim/geometry/option_error.h"

namespace sparksim {
namespace {

bool AnyCameraImages(const DatasetSettings& s);

// The registry, in manifest order: one line per output.
std::vector<DatasetOutput>& Registry() {
  static std::vector<DatasetOutput> outputs = {
      DatasetOutputWhen(
          "images", &MakeCameraImagesOutput,
          [](const DatasetSettings& s) { return !s.labels_only && AnyCameraImages(s); }),
      DatasetFormatLine("yolo", &MakeYoloFormat, /*camera_images=*/true),
      DatasetOutputWhen("overlay", &MakeOverlayOutput,
                        [](const DatasetSettings& s) { return s.overlay; }),
      DatasetFormatLine("kitti", &MakeKittiFormat),
      DatasetFormatLine("coco", &MakeCocoFormat, /*camera_images=*/true),
  };
  return outputs;
}

const DatasetOutput* FindFormat(std::string_view name) {
  for (const DatasetOutput& o : Registry()) {
    if (o.is_format() && o.name == name) return &o;
  }
  return nullptr;
}

bool AnyCameraImages(const DatasetSettings& s) {
  for (const std::string& name : s.formats.names()) {
    if (FindFormat(name)->camera_images) return true;
  }
  return false;
}

std::string FormatNames() {
  std::string names;
  for (const DatasetOutput& o : Registry()) {
    if (!o.is_format()) continue;
    names += (names.empty() ? "" : ", ") + o.name;
  }
  return names;
}

}  // namespace

void DatasetFormats::Add(std::string_view name) {
  if (!FindFormat(name)) {
    throw OptionError(
        "formats", "unknown format '" + std::string(name) + "' (expected " + FormatNames() + ")");
  }
  if (Has(name)) return;
  names_.emplace_back(name);
  // Registry order.
  std::vector<std::string> ordered;
  for (const DatasetOutput& o : Registry()) {
    if (o.is_format() && Has(o.name)) ordered.push_back(o.name);
  }
  names_ = std::move(ordered);
}

bool DatasetFormats::Has(std::string_view name) const {
  return std::find(names_.begin(), names_.end(), name) != names_.end();
}

DatasetFormats ParseDatasetFormats(const std::string& text) {
  DatasetFormats f;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) f.Add(item);
  if (f.empty()) throw OptionError("formats", "no format given");
  return f;
}

std::string DatasetSettings::FrameName(std::int64_t frame) const {
  return sparksim::FrameName(frame, num_frames);
}

std::string DatasetSettings::Path(const std::string& relative) const {
  return (std::filesystem::path(out) / relative).string();
}

struct SplitListFiles::List {
  explicit List(const std::string& path) : file(path) {}
  AtomicFile file;
  std::string names;  // not yet written
};

namespace {
constexpr std::size_t kListFlush = 1 << 20;
}  // namespace

SplitListFiles::SplitListFiles(std::string dir) : dir_(std::move(dir)) {}

SplitListFiles::~SplitListFiles() = default;

void SplitListFiles::Add(const std::string& split, std::string_view name) {
  std::unique_ptr<List>& list = lists_[split];
  if (!list)
    list = std::make_unique<List>((std::filesystem::path(dir_) / (split + ".txt")).string());
  list->names += name;
  list->names += '\n';
  if (list->names.size() >= kListFlush) {
    list->file.Append(list->names);
    list->names.clear();
  }
}

void SplitListFiles::Finish() {
  for (auto& [split, list] : lists_) {
    list->file.Append(list->names);
    list->names.clear();
    list->file.Commit();
  }
}

DatasetOutput DatasetFormatLine(std::string name, DatasetOutput::Factory make, bool camera_images) {
  DatasetOutput o;
  o.name = std::move(name);
  o.make = std::move(make);
  o.camera_images = camera_images;
  return o;
}

DatasetOutput DatasetOutputWhen(std::string name, DatasetOutput::Factory make,
                                std::function<bool(const DatasetSettings&)> selected) {
  DatasetOutput o;
  o.name = std::move(name);
  o.make = std::move(make);
  o.selected = std::move(selected);
  return o;
}

const std::vector<DatasetOutput>& DatasetOutputs() { return Registry(); }

void RegisterDatasetFormat(DatasetOutput output) {
  for (const DatasetOutput& o : Registry()) {
    if (o.name == output.name) {
      throw std::invalid_argument("RegisterDatasetFormat: '" + output.name + "' is taken");
    }
  }
  Registry().push_back(std::move(output));
}

std::vector<std::unique_ptr<DatasetFormat>> MakeDatasetOutputs(const DatasetSettings& settings) {
  std::vector<std::unique_ptr<DatasetFormat>> outputs;
  for (const DatasetOutput& o : Registry()) {
    const bool selected = o.is_format() ? settings.formats.Has(o.name) : o.selected(settings);
    if (selected) outputs.push_back(o.make(settings));
  }
  return outputs;
}

}  // namespace sparksim
