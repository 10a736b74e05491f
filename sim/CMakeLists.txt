# The simulator, as layered libraries (docs/architecture.md). Each folder is one CMake target
# that names its dependencies; a library only includes the headers of what it links.
#
#   core      errors, atomic files, parallel loops, strict YAML, the JSON writer, images
#   geometry  camera model, keypoints, labels, poses over time, random draws, convex hulls
#   sensor    the camera's sensor and ISP after tracing: noise, mosaic, demosaic, tone curve
#   io        labels.json, camera YAML, image files, YOLO/KITTI/COCO text, overlays, frame dirs
#   asset     the car asset: glTF (tinygltf) and assimp loading, glTF writing
#   scene     tracks and their geometry, frame plans, scenarios, random frames
#   shading   physically based shading maths: the glTF BRDF and its sampling, the daylight sky
#   render    the Embree world, stages, the renderer, the labeler, the frame pipeline, export
#   dataset   dataset runs, shards, resume, merge, the dataset formats
#   harness   the detector on frames, scenario runs, sweeps, the ablation (links the detector)
#   app       the `sparksim` command line
add_subdirectory(core)
add_subdirectory(sensor)
add_subdirectory(io)
add_subdirectory(asset)
add_subdirectory(scene)
add_subdirectory(shading)
add_subdirectory(render)
add_subdirectory(dataset)
add_subdirectory(harness)
add_subdirectory(app)
