// The EAV24 digital twin, built procedurally from one table of dimensions.
//
// P = published for the Dallara SF19/SF23 chassis the EAV24 is built on, E = estimate.
// A better measurement is one edit in Eav24Dimensions. Where two table entries contradict
// each other, the derived value is documented at the field and in docs/asset.md.
#pragma once

#include <array>
#include <string>

#include "sparksim/asset/asset.h"

namespace sparksim {

struct Eav24Dimensions {
  double length = 5.233;              // m (P), front-wing leading edge to rear-most point
  double width = 1.90;                // m (P), over the rear tyres
  double height = 0.96;               // m (P), top of the roll hoop / top-camera housing
  double wheelbase = 3.115;           // m (P)
  double front_tyre_diameter = 0.62;  // m (P)
  double front_tyre_width = 0.27;     // m (P)
  double rear_tyre_diameter = 0.62;   // m (P)
  double rear_tyre_width = 0.36;      // m (P)
  double front_track = 1.52;          // m (E), tyre centre to tyre centre
  // m, derived: width (P) - rear tyre width (P). The 1.52 m estimate would make the car
  // 1.88 m wide, 2 cm short of the published width.
  double rear_track = 1.54;
  double front_overhang = 0.90;  // m (E), front axle to front-wing leading edge
  // Rear overhang, m, derived: length - wheelbase - front overhang (the 1.22 m estimate
  // would make the car 2 mm longer than published).
  double rear_overhang() const { return length - wheelbase - front_overhang; }
  double front_wing_span = 1.80;     // m (E), over the endplates' outer faces
  double rear_wing_span = 0.95;      // m (E), over the endplates' outer faces
  double rear_wing_top = 0.95;       // m (E), top of the rear-wing endplates above ground
  double ride_height_front = 0.025;  // m (E), floor above ground at the front axle
  double ride_height_rear = 0.045;   // m (E), floor above ground at the rear axle

  void Check() const;
};

struct Eav24Options {
  Eav24Dimensions dims;
  int wheel_segments = 64;  // around each tyre and rim; 64 stays round at 5 m
  // Livery (linear RGB).
  Eigen::Vector3f livery_primary = Eigen::Vector3f(0.70f, 0.04f, 0.04f);
  Eigen::Vector3f livery_secondary = Eigen::Vector3f(0.85f, 0.85f, 0.85f);

  void Check() const;
};

// Builds the car in the vehicle frame with keypoints, parts and materials.
CarAsset BuildEav24(const Eav24Options& options = {});

// For each keypoint (label order), the name of the part whose surface it lies on.
const std::array<std::string, kNumKeypoints>& Eav24KeypointParts();

}  // namespace sparksim
