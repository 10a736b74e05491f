// A dataset format is a DatasetFormat adapter and a registry line: a toy format, registered
// here as an outside user of the library would, writes a file per frame, is listed in the
// manifest, contributes its merge file, and shards and merges like the built-in ones.
#include "sparksim/dataset/dataset_format.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "sparksim/asset/asset.h"
#include "sparksim/core/file_util.h"
#include "sparksim/dataset/dataset.h"
#include "sparksim/geometry/option_error.h"
#include "sparksim/scene/random_frames.h"

namespace sparksim {
namespace {

namespace fs = std::filesystem;

// toy/NNNNNN.txt: the number of cars in view; at the merge, toy/splits.txt: frames per split.
class ToyFormat : public DatasetFormat {
 public:
  using DatasetFormat::DatasetFormat;
  std::vector<std::string> Entries() const override { return {"toy"}; }
  void WriteFrame(const DatasetFrame& f, std::vector<std::string>&) const override {
    int in_view = 0;
    for (const CarLabel& c : f.camera->labels.cars) in_view += c.in_view;
    WriteTextAtomically(settings().Path("toy/" + f.name + ".txt"), std::to_string(in_view) + "\n");
  }
  void ManifestFiles(std::int64_t frame, const std::string&,
                     std::vector<std::string>& files) const override {
    files.push_back("toy/" + settings().FrameName(frame) + ".txt");
  }
  class Counts : public Merge {
   public:
    explicit Counts(std::string path) : path_(std::move(path)) {}
    void Add(const MergeFrame& f, const std::any& data) override {
      cars_in_view_ += std::any_cast<int>(data);
    }
    void Finish(const std::map<std::string, std::int64_t>& split_counts) override {
      std::string text;
      for (const auto& [split, n] : split_counts) text += split + " " + std::to_string(n) + "\n";
      WriteTextAtomically(path_, text + "cars " + std::to_string(cars_in_view_) + "\n");
    }

   private:
    std::string path_;
    int cars_in_view_ = 0;
  };
  std::any MergeData(std::int64_t, const FrameLabels& labels) const override {
    int in_view = 0;
    for (const CarLabel& c : labels.cars) in_view += c.in_view;
    return in_view;
  }
  std::unique_ptr<Merge> StartMerge() const override {
    return std::make_unique<Counts>(settings().Path("toy/splits.txt"));
  }
};

std::unique_ptr<DatasetFormat> MakeToyFormat(const DatasetSettings& settings) {
  return std::make_unique<ToyFormat>(settings);
}

TEST(DatasetFormatTest, AToyFormatIsOneClassAndOneRegistryLine) {
  EXPECT_THROW(ParseDatasetFormats("coco,toy"), OptionError);
  RegisterDatasetFormat(DatasetFormatLine("toy", &MakeToyFormat));  // the registry line
  EXPECT_THROW(RegisterDatasetFormat(DatasetFormatLine("toy", &MakeToyFormat)),
               std::invalid_argument);
  const DatasetFormats formats = ParseDatasetFormats("toy,coco");
  EXPECT_EQ(formats.names(), (std::vector<std::string>{"coco", "toy"}));  // registry order

  const std::string source_dir = SPARKSIM_SOURCE_DIR;
  const std::string config = source_dir + "/scenarios/random_default.yaml";
  const std::string asset = source_dir + "/assets/eav24/eav24.glb";
  const std::unique_ptr<RandomFrames> source =
      LoadRandomFrames(config, RandomFramesLoadOptions::ForCar(LoadCarAsset(asset).dims));
  const fs::path root =
      fs::temp_directory_path() / ("sparksim_dataset_format_test." + std::to_string(::getpid()));
  fs::remove_all(root);
  DatasetOptions o;
  o.num_frames = 12;
  o.seed = 2;
  o.formats = formats;
  o.labels_only = true;
  o.out = (root / "whole").string();
  RunDataset(*source, config, asset, o);
  // Two shards, then the merge: the same files.
  DatasetOptions shard = o;
  shard.out = (root / "sharded").string();
  for (int i = 0; i < 2; ++i) {
    shard.shard = {i, 2};
    RunDataset(*source, config, asset, shard);
  }
  EXPECT_FALSE(fs::exists(root / "sharded/toy/splits.txt"));
  MergeDataset(shard.out);

  int cars = 0;
  for (int k = 0; k < 12; ++k) {
    const std::string name =
        "toy/" + std::string(k < 10 ? "00000" : "0000") + std::to_string(k) + ".txt";
    const std::string text = ReadFile((root / "whole" / name).string());
    cars += std::stoi(text);
    EXPECT_EQ(ReadFile((root / "sharded" / name).string()), text);
  }
  const std::string splits = ReadFile((root / "whole/toy/splits.txt").string());
  EXPECT_NE(splits.find("cars " + std::to_string(cars) + "\n"), std::string::npos) << splits;
  EXPECT_EQ(ReadFile((root / "sharded/toy/splits.txt").string()), splits);
  const nlohmann::json manifest =
      nlohmann::json::parse(ReadFile((root / "whole/manifest.json").string()));
  EXPECT_EQ(manifest["config"]["formats"], (nlohmann::json{"coco", "toy"}));
  EXPECT_EQ(manifest["frames"][3]["files"].back(), "toy/000003.txt");
  EXPECT_EQ(ReadFile((root / "sharded/manifest.json").string()),
            ReadFile((root / "whole/manifest.json").string()));
  fs::remove_all(root);
}

}  // namespace
}  // namespace sparksim
