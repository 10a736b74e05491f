// The YOLO-pose dataset format (Ultralytics), an adapter of dataset_format.h:
//   labels/{split}/NNNNNN.txt   one line per car in view (sparksim/io/yolo_format.h)
//   data.yaml                   the dataset file, at the merge
// with the camera images in images/{split}/.
#pragma once

#include <memory>

#include "sparksim/dataset/dataset_format.h"

namespace sparksim {

std::unique_ptr<DatasetFormat> MakeYoloFormat(const DatasetSettings& settings);

}  // namespace sparksim
