// The camera images and the overlays of a dataset, as outputs of the registry
// (dataset_format.h):
//   images/{split}/NNNNNN.jpg    the rig camera's image, for every format that includes it
//                                (YOLO, COCO), unless labels only
//   overlays/{split}/NNNNNN.jpg  the image with its labels drawn (--overlay)
// Both JPEG at the dataset's quality, with the frame's description in their metadata.
#pragma once

#include <memory>

#include "sparksim/dataset/dataset_format.h"

namespace sparksim {

std::unique_ptr<DatasetFormat> MakeCameraImagesOutput(const DatasetSettings& settings);
std::unique_ptr<DatasetFormat> MakeOverlayOutput(const DatasetSettings& settings);

}  // namespace sparksim
