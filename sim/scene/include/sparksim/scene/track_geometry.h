// Static triangle geometry of a track scene (Scene, track.h), in the world frame.
//
// The cross-section of each segment is one continuous polyline from the outermost point on
// the right to the outermost point on the left, swept along s: embankment or barrier, run-off
// bands, kerb (ramp, striped top, outer step), edge line, asphalt, edge line, and the same
// mirrored on the left. Neighbouring bands share their edges exactly (bit-identical
// vertices), so the surface is watertight and no two faces overlap in the same plane; edge
// lines and stripes are separate triangles, not decals. A wall is part of the polyline: its
// face, top and back, the back reaching below the ground. Without a wall the polyline ends
// with an embankment (slope 1:TrackGeometryOptions::embankment_run) down to the ground plane.
// Where the cross-section changes at a segment join, and at the ends of an open track,
// vertical curtains close the surface down to the ground.
//
// Separate closed solids: TecPro blocks (kTecproBlockLength x kTecproBlockDepth x
// kTecproBlockHeight, 2 cm apart, 2 cm in front of their wall, sunk 3 cm into the run-off),
// Armco rails on posts, debris fences (posts, cables and a top rail), and the props:
// grandstands (stepped rows, a cantilevered roof on posts), gantries (two posts and a beam)
// and light poles (a polygonal pole, an arm towards the track and a lamp box). Props stand
// vertically on the ground plane. Solids sitting on a surface are sunk into it, so no face
// lies in the plane of another.
//
// The ground is a flat plane (4 x 4 quads) at StaticGeometry::ground_z, Ground::clearance
// below the lowest point of the road, kerbs and run-off, extending Ground::margin beyond the
// bounding box of everything else.
//
// Triangles are counter-clockwise seen from outside (normals point out of solids and up from
// surfaces). Along s the sweep is sampled at every segment join, every kerb stripe boundary,
// every TrackGeometryOptions::transition_step_m inside bank and grade transitions, and
// otherwise often enough that the chord error at the outermost roadside point stays below
// TrackGeometryOptions::max_chord_error_m.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sparksim/asset/asset.h"
#include "sparksim/scene/track.h"

namespace sparksim {

// A material of the static scene: base colour, no textures.
struct SceneMaterial {
  std::string name;  // role and sRGB hex of the colour, e.g. "asphalt_505052", "kerb_c8161e"
  Eigen::Vector3f base_color = Eigen::Vector3f(0.8f, 0.8f, 0.8f);  // linear RGB, 0..1
  float roughness = 0.8f;                                          // GGX roughness, 0 (mirror) to 1
  float specular = 0.5f;  // dielectric reflectance at normal incidence, F0 = 0.08 * specular

  bool operator==(const SceneMaterial&) const = default;
};

struct StaticGeometry {
  TriangleMesh mesh;                             // world frame, metres
  std::vector<std::uint16_t> triangle_material;  // per triangle, index into `materials`
  std::vector<SceneMaterial> materials;
  double ground_z = 0.0;  // height of the ground plane, m
};

struct TrackGeometryOptions {
  // Largest distance between an arc and its chords at the outermost roadside point, m.
  double max_chord_error_m = 0.005;
  // Longest step along s anywhere, m.
  double max_step_m = 10.0;
  // Step along s inside bank and grade transitions, m.
  double transition_step_m = 1.0;
  // Embankments fall 1 m per `embankment_run` m outward.
  double embankment_run = 2.0;
  // Sides of the polygonal light poles.
  int pole_sides = 8;
  // Build the props (grandstands, gantries, light poles).
  bool props = true;

  // Throws std::invalid_argument when a value is out of range.
  void Check() const;
};

// A floodlight on a light pole's lamp head (Scene::night): where it is and where it points.
struct Floodlight {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // world, m: 2 cm under the lamp head
  Eigen::Vector3d axis = -Eigen::Vector3d::UnitZ();    // unit: towards the track, Night::aim down
};

// The floodlights the scene's light poles hold at night (Scene::night's settings, whether it is
// on or not), Night::lamps per lamp head, spread along the head and fanned 25 deg apart about
// the vertical; none with Night::floodlights off. In the order of the props, then along s.
std::vector<Floodlight> SceneFloodlights(const Scene& scene);

// Builds the static geometry of `scene`. Deterministic: the same scene and options give the
// same triangles in the same order.
StaticGeometry BuildTrackGeometry(const Scene& scene, const TrackGeometryOptions& options = {});

}  // namespace sparksim
