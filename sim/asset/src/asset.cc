#include "sparksim/asset/asset.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <sstream>

#include <nlohmann/json.hpp>

#include "asset_assimp.h"
#include "asset_gltf.h"
#include "sparksim/core/error.h"

namespace sparksim {
namespace {

// Tolerance of the origin convention (bottom centre of the box), metres.
constexpr double kOriginToleranceM = 0.02;
// Keypoints may lie this far outside the mesh's box, metres.
constexpr double kKeypointMarginM = 0.05;
// A box thinner than this along any axis has "zero extent", metres.
constexpr double kMinExtentM = 1e-6;

std::string FormatNumber(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

std::string FormatPoint(const Eigen::Vector3d& p) {
  std::ostringstream out;
  out << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return out.str();
}

// The double whose shortest decimal form is the shortest form of `value` as a float, so the
// JSON shows 0.7 rather than 0.699999988079071 for values stored at float precision.
double ShortFloat(float value) {
  if (!std::isfinite(value)) return value;
  char text[32];
  const auto written = std::to_chars(text, text + sizeof(text), value);
  double out = value;
  std::from_chars(text, written.ptr, out);
  return out;
}

std::string LowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

// True when the triangle has zero area: a repeated vertex, or twice its area |(b-a) x (c-a)|
// at most 1e-12 of its longest edge squared (collinear corners).
bool IsDegenerate(const TriangleMesh& mesh, const Eigen::Vector3i& t) {
  if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return true;
  const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
  const Eigen::Vector3d b = mesh.vertices[t[1]].cast<double>();
  const Eigen::Vector3d c = mesh.vertices[t[2]].cast<double>();
  const double longest_sq =
      std::max({(b - a).squaredNorm(), (c - a).squaredNorm(), (c - b).squaredNorm()});
  return (b - a).cross(c - a).norm() <= 1e-12 * longest_sq;
}

void CheckParts(const CarAsset& asset, const std::string& source) {
  const std::size_t num_triangles = asset.mesh.triangles.size();
  CheckInput(!asset.parts.empty(), source, 0, "parts", "the mesh has triangles but no parts");
  std::size_t next = 0;
  for (const MeshPart& part : asset.parts) {
    CheckInput(part.first_triangle == next, source, 0, part.name,
               "part starts at triangle " + std::to_string(part.first_triangle) + ", expected " +
                   std::to_string(next) + " (parts must cover the triangles in order)");
    CheckInput(part.num_triangles > 0, source, 0, part.name, "part has no triangles");
    CheckInput(part.material >= 0 && part.material < static_cast<int>(asset.materials.size()),
               source, 0, part.name,
               "material index " + std::to_string(part.material) + " is out of range (" +
                   std::to_string(asset.materials.size()) + " materials)");
    next += part.num_triangles;
    CheckInput(next <= num_triangles, source, 0, part.name,
               "part ends at triangle " + std::to_string(next) + ", beyond the mesh's " +
                   std::to_string(num_triangles) + " triangles");
  }
  CheckInput(next == num_triangles, source, 0, "parts",
             "parts cover " + std::to_string(next) + " of " + std::to_string(num_triangles) +
                 " triangles");
}

void CheckMeshGeometry(const TriangleMesh& mesh, const std::string& source) {
  const int num_vertices = static_cast<int>(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    const Eigen::Vector3i& t = mesh.triangles[i];
    for (int k = 0; k < 3; ++k) {
      CheckInput(t[k] >= 0 && t[k] < num_vertices, source, 0, "triangles",
                 "triangle " + std::to_string(i) + " refers to vertex " + std::to_string(t[k]) +
                     " of " + std::to_string(num_vertices));
    }
  }
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    CheckInput(mesh.vertices[i].allFinite(), source, 0, "vertices",
               "vertex " + std::to_string(i) + " is not finite " +
                   FormatPoint(mesh.vertices[i].cast<double>()));
  }
}

void CheckExtent(const Eigen::AlignedBox3d& box, const std::string& source,
                 const AssetLoadOptions& options) {
  const Eigen::Vector3d size = box.sizes();
  const std::string size_text = FormatNumber(size.x()) + " x " + FormatNumber(size.y()) + " x " +
                                FormatNumber(size.z()) + " (length x width x height)";
  const double largest = size.maxCoeff();
  if (largest > options.max_extent_m) {
    // A 5 m car is 5000 units in millimetres and 500 in centimetres.
    const bool millimetres = largest > 50.0 * options.max_extent_m;
    throw InputError(
        source, 0, "",
        "the mesh's box is " + size_text + ", larger than " + FormatNumber(options.max_extent_m) +
            " m: probably " +
            (millimetres ? "millimetres; use --scale 0.001" : "centimetres; use --scale 0.01"));
  }
  CheckInput(size.minCoeff() >= kMinExtentM, source, 0, "",
             "degenerate mesh: its box is " + size_text + ", flat along at least one axis");
}

void CheckNotDegenerate(const TriangleMesh& mesh, const std::string& source) {
  std::size_t degenerate = 0;
  for (const Eigen::Vector3i& t : mesh.triangles) degenerate += IsDegenerate(mesh, t);
  CheckInput(2 * degenerate <= mesh.triangles.size() && degenerate < mesh.triangles.size(), source,
             0, "",
             "degenerate mesh: " + std::to_string(degenerate) + " of " +
                 std::to_string(mesh.triangles.size()) + " triangles have zero area");
}

}  // namespace

void AssetLoadOptions::Check() const {
  CheckInput(std::isfinite(scale) && scale > 0.0, "", 0, "scale",
             "must be a positive finite number, got " + FormatNumber(scale));
  CheckInput(std::isfinite(max_extent_m) && max_extent_m > 0.0, "", 0, "max_extent_m",
             "must be a positive finite number, got " + FormatNumber(max_extent_m));
}

Eigen::AlignedBox3d MeshBounds(const TriangleMesh& mesh) {
  Eigen::AlignedBox3d box;  // empty
  for (const Eigen::Vector3f& v : mesh.vertices) box.extend(v.cast<double>());
  return box;
}

void FinalizeCarAsset(CarAsset& asset, const std::string& source, const AssetLoadOptions& options) {
  options.Check();
  CheckInput(!asset.mesh.triangles.empty(), source, 0, "", "empty mesh: no triangles");
  CheckParts(asset, source);
  CheckMeshGeometry(asset.mesh, source);
  for (int i = 0; i < kNumKeypoints; ++i) {
    CheckInput(asset.keypoints[i].allFinite(), source, 0, std::string(kKeypointNames[i]),
               "keypoint is not finite " + FormatPoint(asset.keypoints[i]));
  }

  Eigen::AlignedBox3d box = MeshBounds(asset.mesh);
  CheckExtent(box, source, options);
  CheckNotDegenerate(asset.mesh, source);

  // The origin convention: bottom centre of the box.
  const Eigen::Vector3d bottom_centre(box.center().x(), box.center().y(), box.min().z());
  if (options.recentre) {
    for (Eigen::Vector3f& v : asset.mesh.vertices) {
      v = (v.cast<double>() - bottom_centre).cast<float>();
    }
    for (Eigen::Vector3d& p : asset.keypoints) p -= bottom_centre;
    box = MeshBounds(asset.mesh);
  } else if (bottom_centre.cwiseAbs().maxCoeff() > kOriginToleranceM) {
    throw InputError(
        source, 0, "",
        "the bottom centre of the mesh's box is at " + FormatPoint(bottom_centre) +
            ", not at the origin: the vehicle frame (x forward, y left, z up) has its origin "
            "at the bottom centre of the car's box (ground plane, box centre in x and y), "
            "within " +
            FormatNumber(kOriginToleranceM) +
            " m; move the model in CAD or load it with recentre (--recentre)");
  }

  Eigen::AlignedBox3d keypoint_box = box;
  keypoint_box.min().array() -= kKeypointMarginM;
  keypoint_box.max().array() += kKeypointMarginM;
  for (int i = 0; i < kNumKeypoints; ++i) {
    CheckInput(keypoint_box.contains(asset.keypoints[i]), source, 0, std::string(kKeypointNames[i]),
               "keypoint " + FormatPoint(asset.keypoints[i]) +
                   " lies outside the mesh's box enlarged by " + FormatNumber(kKeypointMarginM) +
                   " m: min " + FormatPoint(box.min()) + ", max " + FormatPoint(box.max()));
  }

  const Eigen::Vector3d size = box.sizes();
  asset.dims.length = size.x();
  asset.dims.width = size.y();
  asset.dims.height = size.z();
}

CarAsset LoadCarAsset(const std::string& path, const AssetLoadOptions& options) {
  options.Check();
  std::error_code error;
  CheckInput(std::filesystem::is_regular_file(path, error), path, 0, "",
             "cannot open mesh file (no such file)");
  const std::string ext = LowerExtension(path);
  CarAsset asset = (ext == ".glb" || ext == ".gltf") ? internal::ReadCarAssetGltf(path, options)
                                                     : internal::ReadCarAssetAssimp(path, options);
  FinalizeCarAsset(asset, path, options);
  return asset;
}

std::string AssetInfoJson(const CarAsset& asset) {
  using Json = nlohmann::ordered_json;
  // Mesh-derived values are printed at float precision, the precision of the vertices.
  auto vec3f = [](const Eigen::Vector3d& v) {
    return Json::array({ShortFloat(static_cast<float>(v.x())),
                        ShortFloat(static_cast<float>(v.y())),
                        ShortFloat(static_cast<float>(v.z()))});
  };
  Json out;
  out["name"] = asset.name;
  out["dims"] = {{"length_m", ShortFloat(static_cast<float>(asset.dims.length))},
                 {"width_m", ShortFloat(static_cast<float>(asset.dims.width))},
                 {"height_m", ShortFloat(static_cast<float>(asset.dims.height))}};
  const Eigen::AlignedBox3d box = MeshBounds(asset.mesh);
  if (box.isEmpty()) {
    out["box"] = {{"min", nullptr}, {"max", nullptr}};
  } else {
    out["box"] = {{"min", vec3f(box.min())}, {"max", vec3f(box.max())}};
  }
  Json keypoints = Json::array();
  for (int i = 0; i < kNumKeypoints; ++i) {
    const Eigen::Vector3d& p = asset.keypoints[i];
    keypoints.push_back({{"index", i},
                         {"name", std::string(kKeypointNames[i])},
                         {"vehicle", Json::array({p.x(), p.y(), p.z()})}});
  }
  out["keypoints"] = std::move(keypoints);
  out["triangles"] = asset.mesh.triangles.size();
  out["vertices"] = asset.mesh.vertices.size();
  Json parts = Json::array();
  for (const MeshPart& part : asset.parts) {
    const bool valid =
        part.material >= 0 && part.material < static_cast<int>(asset.materials.size());
    parts.push_back({{"name", part.name},
                     {"material", valid ? Json(asset.materials[part.material].name) : Json()},
                     {"triangles", part.num_triangles}});
  }
  out["parts"] = std::move(parts);
  Json materials = Json::array();
  for (const Material& material : asset.materials) {
    materials.push_back({{"name", material.name},
                         {"base_color", Json::array({ShortFloat(material.base_color.x()),
                                                     ShortFloat(material.base_color.y()),
                                                     ShortFloat(material.base_color.z())})},
                         {"metallic", ShortFloat(material.metallic)},
                         {"roughness", ShortFloat(material.roughness)}});
  }
  out["materials"] = std::move(materials);
  return out.dump(2);
}

}  // namespace sparksim
