// The COCO keypoints dataset format, an adapter of dataset_format.h: at the merge,
//   annotations/keypoints_{split}.json   one file per split (sparksim/io/coco_format.h), image
//                                        ids frame + 1, file names images/{split}/NNNNNN.jpg
// with the camera images in images/{split}/. It writes nothing per frame.
#pragma once

#include <memory>

#include "sparksim/dataset/dataset_format.h"

namespace sparksim {

std::unique_ptr<DatasetFormat> MakeCocoFormat(const DatasetSettings& settings);

}  // namespace sparksim
