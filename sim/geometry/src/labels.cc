#include "sparksim/geometry/labels.h"

#include <stdexcept>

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

const char* VisibilityModelName(VisibilityModel model) {
  return model == VisibilityModel::kFeature ? "feature" : "point";
}

VisibilityModel VisibilityModelFromName(std::string_view name) {
  if (name == "point") return VisibilityModel::kPoint;
  if (name == "feature") return VisibilityModel::kFeature;
  throw std::invalid_argument("visibility model '" + std::string(name) +
                              "': expected point or feature");
}

}  // namespace sparksim
