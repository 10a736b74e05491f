// The car's wheels: which of the mesh's triangles turn together about an axle, and how they
// turn as the car rolls.
//
// A wheel is found by the names of the asset's parts: every part named `tyre_<w>`, `tire_<w>`,
// `rim_<w>`, `spokes_<w>`, `hub_<w>` or `wheel_<w>` belongs to wheel `<w>` (the EAV24's
// `tyre_front_left`, `rim_front_left`, `spokes_front_left` and `hub_front_left` make wheel
// `front_left`). The axle is parallel to the vehicle's y axis
// (wheels not steered, no camber); the hub is the centre of the wheel's bounding box and the
// rolling radius its half height. A group whose side view (x-z) is not round, or that does not
// reach the ground (z = 0), is not a wheel and is left out.
//
// Rolling without slip: a car that travels a distance s along its own x axis turns each wheel by
// theta = s / r about +y (the top of the wheel moves forward). Over a frame's window the pose of
// wheel w is
//   world_from_wheel(t) = world_from_car(t) * [R_y(theta(t)) | hub],
// a frame at the hub with the wheel's turn; the wheel's vertices in that frame are
// vertex - hub. s(t) is accumulated along the car's trajectory (each interval's displacement
// projected on the car's mean heading over it), zero at the frame's timestamp t = 0.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "sparksim/asset/asset.h"
#include "sparksim/geometry/trajectory.h"

namespace sparksim {

struct Wheel {
  std::string name;                      // "front_left"
  std::vector<std::uint32_t> triangles;  // indices into the car mesh's triangles, increasing
  Eigen::Vector3d hub = Eigen::Vector3d::Zero();  // vehicle frame, m
  double radius = 0.0;                            // rolling radius, m

  bool operator==(const Wheel&) const = default;
};

// The wheels of `asset` (see above), ordered by name.
std::vector<Wheel> FindWheels(const CarAsset& asset);

// The distance the car has rolled at each sample of `world_from_car` since the frame's timestamp
// (negative before it), m: each interval's displacement along the car's mean heading over it,
// linear in time between samples. One zero for a car at rest.
std::vector<double> DistanceRolled(const PoseTrajectory& world_from_car);

// Wheel `wheel`'s pose over the window of `world_from_car` (see above): the car's sample times
// refined so that the wheel turns at most `max_step_rad` between two samples (the ray tracer
// interpolates rotations by slerp, which needs steps well under pi), equally spaced when the
// car's samples are. A car at rest gives one pose: the hub without a turn.
PoseTrajectory WorldFromWheel(const PoseTrajectory& world_from_car, const Wheel& wheel,
                              double max_step_rad = 0.5);

}  // namespace sparksim
