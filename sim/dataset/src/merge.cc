#include "merge.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <opencv2/core/version.hpp>

#include "journal.h"
#include "sparksim/core/error.h"
#include "sparksim/core/file_lock.h"
#include "sparksim/dataset/dataset.h"
#include "sparksim/dataset/layout.h"
#include "sparksim/geometry/option_error.h"
#include "sparksim/io/frame_dir.h"
#include "sparksim/io/image_io.h"
#include "sparksim/io/labels_json.h"
#include "sparksim/render/world.h"

namespace sparksim {
namespace internal {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

void ForEachUnit(std::int64_t num_frames, std::int64_t unit_frames,
                 const std::function<void(Unit&)>& make, const std::function<void(Unit&)>& take) {
  std::int64_t next = 0;
  const auto source = [&](tbb::flow_control& fc) -> std::shared_ptr<Unit> {
    if (next >= num_frames) {
      fc.stop();
      return nullptr;
    }
    auto u = std::make_shared<Unit>();
    u->first = next;
    u->count = std::min(unit_frames, num_frames - next);
    next += u->count;
    return u;
  };
  const auto work = [&](std::shared_ptr<Unit> u) {
    try {
      make(*u);
    } catch (...) {
      u->error = std::current_exception();
    }
    return u;
  };
  const auto sink = [&](std::shared_ptr<Unit> u) {
    if (u->error) std::rethrow_exception(u->error);
    take(*u);
  };
  tbb::parallel_pipeline(
      static_cast<std::size_t>(2 * tbb::this_task_arena::max_concurrency() + 2),
      tbb::make_filter<void, std::shared_ptr<Unit>>(tbb::filter_mode::serial_in_order, source) &
          tbb::make_filter<std::shared_ptr<Unit>, std::shared_ptr<Unit>>(tbb::filter_mode::parallel,
                                                                         work) &
          tbb::make_filter<std::shared_ptr<Unit>, void>(tbb::filter_mode::serial_in_order, sink));
}

DatasetSettings SettingsFromConfig(const std::string& out, const Json& config,
                                   const std::string& config_path) {
  const auto get = [&](const char* key) -> const Json& {
    CheckInput(config.contains(key), config_path, 0, key, "missing");
    return config.at(key);
  };
  DatasetSettings s;
  s.out = out;
  try {
    s.num_frames = get("num_frames").get<std::int64_t>();
    for (const Json& f : get("formats")) s.formats.Add(f.get<std::string>());
    s.labels_only = get("labels_only").get<bool>();
    s.overlay = get("overlay").get<bool>();
    s.pack = config.value("pack", 1);  // absent in datasets written before packs
    s.jpeg_quality = config.value("jpeg_quality", 95);
    s.seed = config.value("seed", std::uint64_t{0});
    if (config.contains("kitti")) {
      const Json& k = config.at("kitti");
      s.kitti.crop = k.value("crop", s.kitti.crop);
      s.kitti.crop_width = k.value("crop_width", s.kitti.crop_width);
      s.kitti.crop_height = k.value("crop_height", s.kitti.crop_height);
      s.kitti.box = ParseKittiBox(k.value("box", std::string("amodal")));
    }
  } catch (const Json::exception& e) {
    throw InputError(config_path, 0, "", std::string("malformed: ") + e.what());
  } catch (const OptionError& e) {
    throw InputError(config_path, 0, e.key(), e.message());
  }
  CheckInput(s.pack >= 1, config_path, 0, "pack", "must be >= 1");
  return s;
}

namespace {

DatasetSettings ReadSettings(const std::string& out, Json& config) {
  const std::string config_path = (fs::path(out) / "dataset.json").string();
  CheckInput(fs::exists(config_path), out, 0, "dataset.json",
             "not a dataset directory (no dataset.json)");
  try {
    config = Json::parse(ReadFile(config_path));
  } catch (const Json::exception& e) {
    throw InputError(config_path, 0, "", std::string("malformed JSON: ") + e.what());
  }
  return SettingsFromConfig(out, config, config_path);
}

}  // namespace

MergeWriter::MergeWriter(std::string out)
    : out_(std::move(out)),
      settings_(ReadSettings(out_, config_)),
      outputs_(MakeDatasetOutputs(settings_)),
      splits_(settings_.Path("splits")) {
  for (const auto& output : outputs_) merges_.push_back(output->StartMerge());
  // manifest.json: the header, then the frames as they come; the split counts at the end.
  manifest_ = std::make_unique<AtomicFile>(settings_.Path("manifest.json"));
  Json header;
  header["format"] = "sparksim-dataset-manifest";
  header["version"] = 1;
  header["versions"] = {{"sparksim", SPARKSIM_VERSION},
                        {"embree", EmbreeVersion()},
                        {"opencv", CV_VERSION},
                        {"openimageio", OpenImageIoVersion()}};
  header["config"] = config_;
  JsonWriter& w = manifest_text_;
  w.BeginObject();
  for (auto it = header.begin(); it != header.end(); ++it) {
    w.Key(it.key());
    WriteJsonValue(w, it.value());
  }
  w.Key("frames");
  w.BeginArray();
}

MergeWriter::~MergeWriter() = default;

std::int64_t MergeWriter::unit_frames() const { return UnitFrames(settings_.pack); }

MergeFrame MergeWriter::Prepare(std::int64_t frame, const FrameLabels& labels) const {
  MergeFrame f;
  f.index = frame;
  f.split = labels.split;
  f.scene = labels.scene;
  f.time_s = labels.time_s;
  f.cars = labels.cars.size();
  for (const CarLabel& c : labels.cars) f.in_view += c.in_view ? 1 : 0;
  f.data.reserve(outputs_.size());
  for (const auto& output : outputs_) f.data.push_back(output->MergeData(frame, labels));
  return f;
}

void MergeWriter::WriteRecord(const MergeFrame& f) {
  const std::int64_t k = f.index;
  const LabelsLocation gt = FrameLabelsLocation(k, settings_.num_frames, settings_.pack);
  JsonWriter& w = manifest_text_;
  w.BeginObject();
  w.Key("frame");
  w.Integer(k);
  w.Key("name");
  w.PlainString(settings_.FrameName(k));
  w.Key("split");
  w.String(f.split);
  w.Key("scene");
  w.String(f.scene);
  w.Key("time_s");
  w.Double(f.time_s);
  w.Key("cars");
  w.Integer(f.cars);
  w.Key("cars_in_view");
  w.Integer(f.in_view);
  w.Key("files");
  w.BeginArray();
  files_.clear();
  files_.push_back(gt.file);
  for (const auto& output : outputs_) output->ManifestFiles(k, f.split, files_);
  for (const std::string& file : files_) w.String(file);
  w.EndArray();
  if (gt.line > 0) {  // the frame's line in its gt pack
    w.Key("gt_line");
    w.Integer(gt.line);
  }
  w.EndObject();
  if (w.size() >= kFlush) manifest_->Append(w.Drain());
}

void MergeWriter::Add(Unit& u) {
  if (u.first != next_ || static_cast<std::int64_t>(u.frames.size()) != u.count) {
    throw std::logic_error("MergeWriter: frames out of order");
  }
  for (const MergeFrame& f : u.frames) {
    ++split_counts_[f.split];
    splits_.Add(f.split, settings_.FrameName(f.index));
    for (std::size_t i = 0; i < merges_.size(); ++i) {
      if (merges_[i]) merges_[i]->Add(f, f.data[i]);
    }
    WriteRecord(f);
  }
  next_ += u.count;
  u.frames = {};
}

void MergeWriter::Finish() {
  if (next_ != settings_.num_frames) throw std::logic_error("MergeWriter: frames missing");
  splits_.Finish();
  for (const auto& merge : merges_) {
    if (merge) merge->Finish(split_counts_);
  }
  JsonWriter& w = manifest_text_;
  w.EndArray();
  w.Key("split_counts");
  w.BeginObject();
  for (const auto& [split, count] : split_counts_) {
    w.Key(split);
    w.Integer(count);
  }
  w.EndObject();
  w.EndObject();
  manifest_->Append(w.Drain());
  manifest_->Append("\n");
  manifest_->Commit();
}

namespace {

// InputError for the frames of the unit starting at `frame` that are not there.
InputError MissingFrames(const std::string& gt, std::int64_t frame, int pack,
                         std::int64_t num_frames) {
  return InputError(gt, 0, "",
                    (pack > 1 ? "the pack of frames " + std::to_string(frame) + ".." +
                                    std::to_string(std::min(frame + pack, num_frames) - 1)
                              : "frame " + std::to_string(frame)) +
                        " is missing: run the remaining shards, or the run again with --resume");
}

}  // namespace

void ReadFrames(const MergeWriter& merge, const std::vector<char>& have, Unit& u) {
  const DatasetSettings& s = merge.settings();
  u.frames.resize(static_cast<std::size_t>(u.count));
  const auto wanted = [&](std::int64_t i) {
    return have.empty() || !have[static_cast<std::size_t>(i)];
  };
  bool any = false;
  for (std::int64_t i = 0; i < u.count; ++i) any = any || wanted(i);
  if (!any) return;
  const auto take = [&](std::int64_t i, const FrameLabels& labels) {
    u.frames[static_cast<std::size_t>(i)] = merge.Prepare(u.first + i, labels);
  };
  if (s.pack == 1) {
    for (std::int64_t i = 0; i < u.count; ++i) {
      if (!wanted(i)) continue;
      const std::string gt = s.Path(FrameLabelsLocation(u.first + i, s.num_frames, 1).file);
      if (!fs::exists(gt)) throw MissingFrames(gt, u.first + i, s.pack, s.num_frames);
      try {
        take(i, FrameLabelsFromJson(ReadFile(gt)));
      } catch (const std::invalid_argument& e) {
        throw InputError(gt, 0, "", e.what());
      }
    }
    return;
  }
  const std::string gt = s.Path(FrameLabelsLocation(u.first, s.num_frames, s.pack).file);
  if (!fs::exists(gt)) throw MissingFrames(gt, u.first, s.pack, s.num_frames);
  const std::string text = ReadFile(gt);
  const std::vector<std::string_view> lines = PackLines(text);
  if (static_cast<std::int64_t>(lines.size()) < u.count) {
    throw InputError(gt, static_cast<int>(lines.size()) + 1, "",
                     "the pack ends after " + std::to_string(lines.size()) + " of its " +
                         std::to_string(u.count) + " frames");
  }
  const bool torn_tail = !text.empty() && text.back() != '\n';
  CheckInput(static_cast<std::int64_t>(lines.size()) == u.count && !torn_tail, gt,
             static_cast<int>(u.count) + 1, "",
             "the pack holds more than its " + std::to_string(u.count) + " frames");
  for (std::int64_t i = 0; i < u.count; ++i) {
    if (!wanted(i)) continue;
    const int line = static_cast<int>(i) + 1;
    FrameLabels labels;
    try {
      labels = FrameLabelsFromJson(std::string(lines[static_cast<std::size_t>(i)]));
      if (labels.frame != u.first + i) {
        throw InputError(
            gt, line, "frame",
            "is " + std::to_string(labels.frame) + ", expected " + std::to_string(u.first + i));
      }
      take(i, labels);
    } catch (const std::invalid_argument& e) {
      throw InputError(gt, line, "", e.what());
    }
  }
}

}  // namespace internal

namespace {

// Every unit of completion (a pack, or a frame) of the dataset recorded in a journal and
// verified (sizes and checksums); InputError naming the first few that are not.
void VerifyDataset(const std::string& out, const DatasetSettings& s) {
  const std::map<std::int64_t, internal::JournalEntry> journal = internal::ReadJournals(out);
  const std::int64_t num_units = (s.num_frames + s.pack - 1) / s.pack;
  std::vector<std::string> problems(static_cast<std::size_t>(num_units));
  tbb::parallel_for(std::int64_t{0}, num_units, [&](std::int64_t p) {
    const std::int64_t first = p * s.pack;
    const std::int64_t size = std::min<std::int64_t>(s.pack, s.num_frames - first);
    std::string& problem = problems[static_cast<std::size_t>(p)];
    problem = internal::VerifyUnit(out, journal, first, size).value_or("not complete");
    if (!problem.empty()) {
      problem =
          (s.pack > 1 ? "the pack at frame " : "frame ") + std::to_string(first) + ": " + problem;
    }
  });
  std::int64_t bad = 0;
  std::string listed;
  for (const std::string& problem : problems) {
    if (problem.empty()) continue;
    if (++bad <= 5) listed += "\n  " + problem;
  }
  CheckInput(bad == 0, out, 0, "",
             std::to_string(bad) + " of " + std::to_string(num_units) +
                 (s.pack > 1 ? " packs" : " frames") + " are missing or damaged:" + listed +
                 "\nrun the shards that own them again with --resume, then merge");
}

}  // namespace

std::int64_t MergeDataset(const std::string& out) {
  namespace fs = std::filesystem;
  internal::MergeWriter merge(out);
  const std::string lock_path = (fs::path(internal::RunStateDir(out)) / "lock").string();
  FileLock lock;
  CheckInput(fs::is_directory(internal::RunStateDir(out)) &&
                 lock.TryLock(lock_path, FileLock::Mode::kExclusive),
             out, 0, "",
             fs::is_directory(internal::RunStateDir(out))
                 ? "is being written by a sparksim run (it holds " + lock_path +
                       "): merge after the last shard ends"
                 : "holds no run records (.sparksim/): not a dataset made by this version");
  VerifyDataset(out, merge.settings());
  internal::ForEachUnit(
      merge.settings().num_frames, merge.unit_frames(),
      [&](internal::Unit& u) { internal::ReadFrames(merge, {}, u); },
      [&](internal::Unit& u) { merge.Add(u); });
  merge.Finish();
  return merge.settings().num_frames;
}

}  // namespace sparksim
