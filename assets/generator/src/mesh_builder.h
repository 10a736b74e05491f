// Watertight primitive builders for the procedural car (private to the generator).
//
// Every primitive is a closed, 2-manifold triangle surface with its own vertices: each edge is
// shared by exactly two of its triangles, used in opposite directions. Triangles are
// counter-clockwise seen from outside; each primitive's orientation is checked with its signed
// volume when it is added and flipped if it came out inside-out, so a primitive only has to be
// built with a consistent winding. A part is a union of primitives (they may intersect) and
// is therefore watertight too.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "sparksim/asset/asset.h"

namespace sparksim {

// A closed polygon in 3D (a cross-section of a loft); consecutive points are connected and the
// last connects to the first.
using Ring = std::vector<Eigen::Vector3d>;

struct TubeOptions {
  int sides = 12;            // vertices around the tube, >= 3
  bool closed_loop = false;  // the path is a loop (last point joins the first), no end caps
  // Zero: rotation-minimising frames along the path. Non-zero: each cross-section is spanned
  // by (tangent x up) and the component of `up` normal to the tangent, which keeps a
  // symmetric path's tube symmetric; the path must never run parallel to `up`.
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
};

struct BuiltMesh {
  TriangleMesh mesh;
  std::vector<MeshPart> parts;
};

// Triangulates a simple polygon (either orientation, no three consecutive points collinear)
// by ear clipping, choosing the best-shaped ear each time. The triangles have the polygon's
// winding. Throws std::logic_error when the polygon is not simple.
std::vector<Eigen::Vector3i> TriangulatePolygon(const std::vector<Eigen::Vector2d>& polygon);

class MeshBuilder {
 public:
  // A position in the triangle and vertex streams (see AddMirrorY).
  struct Mark {
    int vertex = 0;
    int triangle = 0;
  };

  // Starts a new part; the following primitives belong to it. Names must be unique.
  void BeginPart(const std::string& name, int material);

  // Lofts through `rings` (at least 2, all with the same number >= 3 of points): quads between
  // consecutive rings, each end capped with a triangulation of its ring (which must be
  // planar-ish and simple seen along its normal). With `closed_loop` the last ring joins the
  // first and there are no caps (a torus-like surface).
  void AddLoft(const std::vector<Ring>& rings, bool closed_loop = false);

  // Box with centre `center`, edge directions the columns of `axes` (orthonormal) and
  // half-extents `half_extents` along them.
  void AddBox(const Eigen::Vector3d& center, const Eigen::Matrix3d& axes,
              const Eigen::Vector3d& half_extents);
  // Axis-aligned box between two corners.
  void AddAlignedBox(const Eigen::Vector3d& min, const Eigen::Vector3d& max);

  // Solid of revolution: the closed 2D `profile` (x = radius > 0, y = offset along `axis`)
  // swept around the axis through `center` in `segments` steps. Angle 0 points along the
  // reference direction of `axis` (see RadialBasis), so for a horizontal axis a vertex of every
  // profile point sits straight below the axis.
  void AddRevolved(const Eigen::Vector3d& center, const Eigen::Vector3d& axis,
                   const std::vector<Eigen::Vector2d>& profile, int segments);

  // Solid cylinder of `radius` around `axis` through `center`, from -half_length to
  // +half_length along the axis. Angle 0 as in AddRevolved.
  void AddCylinder(const Eigen::Vector3d& center, const Eigen::Vector3d& axis, double radius,
                   double half_length, int segments);

  // Hollow cylinder (a tyre): outer and inner walls and two annular faces.
  void AddAnnulus(const Eigen::Vector3d& center, const Eigen::Vector3d& axis, double inner_radius,
                  double outer_radius, double half_length, int segments);

  // Tube of `radius` along the polyline `path` (at least 2 points, no zero-length segments);
  // each cross-section lies in the plane normal to the mean of its neighbouring segments.
  void AddTube(const std::vector<Eigen::Vector3d>& path, double radius, const TubeOptions& options);

  // The closed 2D `profile` (coordinates along `u` and `v`) placed at `origin` and extruded
  // along `w` from w0 to w1 (w1 > w0). `u`, `v`, `w` need not be orthonormal but must be
  // independent.
  void AddExtrudedProfile(const std::vector<Eigen::Vector2d>& profile,
                          const Eigen::Vector3d& origin, const Eigen::Vector3d& u,
                          const Eigen::Vector3d& v, const Eigen::Vector3d& w, double w0, double w1);

  Mark CurrentMark() const;
  // Appends to the current part the mirror image (y -> -y, winding reversed) of everything
  // added to the current part since `since`.
  void AddMirrorY(const Mark& since);
  // Starts part `name` as the mirror image (y -> -y) of the finished part `source`.
  void MirrorPartY(const std::string& source, const std::string& name);

  // The vertices (in single precision) and the parts; the builder is left empty.
  BuiltMesh Finish();

 private:
  struct PartRange {
    MeshPart part;
    Mark begin;
    Mark end;  // valid once the part is finished
  };

  int AddVertex(const Eigen::Vector3d& p);
  void AddTriangle(int a, int b, int c);
  // Makes the primitive starting at `begin` face outwards (positive signed volume).
  void OrientPrimitive(const Mark& begin);
  void CloseCurrentPart();
  void CopyMirrored(const Mark& begin, const Mark& end);

  std::vector<Eigen::Vector3d> vertices_;
  std::vector<Eigen::Vector3i> triangles_;
  std::vector<PartRange> parts_;
  bool part_open_ = false;
};

// Two unit vectors (e1, e2) normal to the unit `axis` with e1 x e2 = axis. e1 is the
// direction of -z projected off the axis (straight down for a horizontal axis), or +x when the
// axis is (nearly) vertical.
void RadialBasis(const Eigen::Vector3d& axis, Eigen::Vector3d& e1, Eigen::Vector3d& e2);

}  // namespace sparksim
