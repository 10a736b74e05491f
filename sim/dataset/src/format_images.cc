#include "sparksim/dataset/format_images.h"

#include "sparksim/io/image_io.h"
#include "sparksim/io/overlay.h"

namespace sparksim {
namespace {

ImageWriteOptions JpegOptions(const DatasetSettings& s, const Frame& frame) {
  ImageWriteOptions write;
  write.jpeg_quality = s.jpeg_quality;
  write.description = frame.image_description;
  return write;
}

std::string InSplit(const char* dir, const std::string& split, const std::string& name) {
  return std::string(dir) + "/" + split + "/" + name + ".jpg";
}

class CameraImages : public DatasetFormat {
 public:
  std::vector<std::string> Entries() const override { return {"images"}; }
  using DatasetFormat::DatasetFormat;
  bool ReadsCameraImages() const override { return true; }
  void WriteFrame(const DatasetFrame& f, std::vector<std::string>&) const override {
    WriteImage(settings().Path(InSplit("images", f.split, f.name)), f.camera->image.rgb,
               JpegOptions(settings(), *f.camera));
  }
  void ManifestFiles(std::int64_t frame, const std::string& split,
                     std::vector<std::string>& files) const override {
    files.push_back(InSplit("images", split, settings().FrameName(frame)));
  }
};

class Overlays : public DatasetFormat {
 public:
  std::vector<std::string> Entries() const override { return {"overlays"}; }
  using DatasetFormat::DatasetFormat;
  bool ReadsCameraImages() const override { return true; }
  void WriteFrame(const DatasetFrame& f, std::vector<std::string>&) const override {
    WriteImage(settings().Path(InSplit("overlays", f.split, f.name)),
               DrawOverlay(f.camera->image.rgb, f.camera->labels),
               JpegOptions(settings(), *f.camera));
  }
  void ManifestFiles(std::int64_t frame, const std::string& split,
                     std::vector<std::string>& files) const override {
    files.push_back(InSplit("overlays", split, settings().FrameName(frame)));
  }
};

}  // namespace

std::unique_ptr<DatasetFormat> MakeCameraImagesOutput(const DatasetSettings& settings) {
  return std::make_unique<CameraImages>(settings);
}

std::unique_ptr<DatasetFormat> MakeOverlayOutput(const DatasetSettings& settings) {
  return std::make_unique<Overlays>(settings);
}

}  // namespace sparksim
