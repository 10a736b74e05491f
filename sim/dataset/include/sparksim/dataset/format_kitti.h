// The KITTI object-detection dataset format, an adapter of dataset_format.h. Each frame is
// labelled, and unless labels only rendered, a second time through the rectified pinhole
// camera KittiCamera(camera, options) (sparksim/io/kitti_format.h), so that labels, image and
// P2 agree exactly:
//   kitti/image_2/NNNNNN.png   the rectified image, optionally cropped (unless labels only)
//   kitti/label_2/NNNNNN.txt   one line per car in view
//   kitti/calib/NNNNNN.txt     P0..P3, R0_rect, Tr_velo_to_cam (the camera's mount)
//   kitti/gt/NNNNNN.json       labels.json of the rectified camera (packed like gt/)
//   kitti/ImageSets/{split}.txt  at the merge
#pragma once

#include <memory>

#include "sparksim/dataset/dataset_format.h"

namespace sparksim {

std::unique_ptr<DatasetFormat> MakeKittiFormat(const DatasetSettings& settings);

}  // namespace sparksim
