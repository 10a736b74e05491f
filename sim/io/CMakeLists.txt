# sparksim_io: files in and out. labels.json, camera YAML, image files (OpenImageIO), the
# YOLO-pose, KITTI and COCO text formats, overlays, and finding the frames of a directory.
add_library(sparksim_io
  src/camera_io.cc
  src/coco_format.cc
  src/frame_dir.cc
  src/image_io.cc
  src/kitti_format.cc
  src/labels_json.cc
  src/overlay.cc
  src/yolo_format.cc
)
target_include_directories(sparksim_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sparksim_io PUBLIC sparksim_core sparksim_geometry sparksim_sensor sparksim_kitti
                                  PRIVATE opencv_imgproc OpenImageIO::OpenImageIO)
