// One frame given by hand: a scene, a camera and the ego and the cars in track coordinates, as
// `sparksim render --scene S.yaml --ego ... --car ...` and the Python module's
// `Frames(scene=...)` give it. Every index names the same poses; the index is the frame's
// number (labels.frame) and, with the seed, picks the anti-aliasing jitter (FrameRenderSeed).
//
// The ego and the cars in the command line's words (rates matter under a camera shutter):
//   ego  s=M,d=M[,yaw_deg=D][,speed_mps=V][,yaw_rate_deg_s=W]                default s=0,d=0
//   car  s=M,d=M[,yaw_deg=D][,livery=COLOUR][,speed_mps=V][,lateral_mps=V][,yaw_rate_deg_s=W]
//        (s required; COLOUR as ParseColor takes it); ids 1..N in order
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sparksim/io/camera_io.h"
#include "sparksim/scene/frame_plan.h"
#include "sparksim/scene/track.h"

namespace sparksim {

// The plan of the ego `ego` and the cars `cars` written as above. Errors are InputErrors
// without a file whose key is `ego_key` or `car_key` and the offending key ("--car speed").
FramePlan ParsePlannedFrame(const std::string& ego, const std::vector<std::string>& cars,
                            const std::string& ego_key, const std::string& car_key);

class PlannedFrames : public FrameSource {
 public:
  PlannedFrames(Scene scene, CameraConfig camera, FramePlan plan);

  const std::vector<Scene>& scenes() const override { return scenes_; }
  const CameraConfig& camera() const override { return camera_; }
  std::int64_t num_frames() const override { return -1; }
  FramePlan Plan(std::int64_t frame, std::uint64_t seed) const override;
  std::string ConfigJson() const override { return "{}"; }

 private:
  std::vector<Scene> scenes_;
  CameraConfig camera_;
  FramePlan plan_;
};

}  // namespace sparksim
