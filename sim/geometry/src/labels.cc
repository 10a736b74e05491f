#include "sparksim/geometry/labels.h"

namespace sparksim {

std::array<Eigen::Vector3d, 8> BoxCorners(double l, double w, double h) {
  const double x = l / 2, y = w / 2;
  return {Eigen::Vector3d(x, y, 0),   Eigen::Vector3d(-x, y, 0), Eigen::Vector3d(-x, -y, 0),
          Eigen::Vector3d(x, -y, 0),  Eigen::Vector3d(x, y, h),  Eigen::Vector3d(-x, y, h),
          Eigen::Vector3d(-x, -y, h), Eigen::Vector3d(x, -y, h)};
}

int KittiOccludedLevel(double occlusion) {
  if (occlusion < 0.05) return 0;
  if (occlusion < 0.5) return 1;
  return 2;
}

}  // namespace sparksim
