// Many lights: spot lights (floodlights on the track's light poles at night) and a sampler that
// picks one of them per shading point with a probability close to its share of the light
// there, through a bounding volume hierarchy over the lights, so that a frame under hundreds of
// floodlights costs a few node visits per shading point instead of a loop over every light.
// After Conty Estevez and Kulla, "Importance Sampling of Many Lights with Adaptive Tree
// Splitting" (HPG 2018), and pbrt-v4's BVHLightSampler.
//
// A spot light at position q with unit axis a radiates I(w) = I0 s(cos angle(a, w)) towards
// direction w, s the smoothstep from cos_outer (0) to cos_inner (1). The irradiance it gives a
// surface at p with unit normal n is E = I(w) max(n . -w, 0) / |p - q|^2, w = (p - q) / |p - q|.
//
// Each node of the hierarchy bounds its lights: their box, the sum of their powers Phi (the
// luminance of I0 times the cone's solid angle), and a cone of directions: an axis with the
// angle theta_o that holds every light's axis, and theta_e, the largest light's emission
// half-angle. Its importance at (p, n) bounds the irradiance any of its lights can give:
//   Phi cos(theta') |cos(theta_i')| / max(d^2, r^2)
// d the distance from p to the box's centre, r half its diagonal, theta_b the half-angle the box
// subtends from p (pi when p is inside), theta' = max(0, angle(axis, p - centre) - theta_o -
// theta_b) and zero when theta' >= theta_e (no light of the node points at p), theta_i' =
// max(0, angle(n, centre - p) - theta_b) and zero past pi/2 (the node is behind the surface).
// A node of at most kExactNode lights takes instead the sum of its lights' own importances
// (each light's exact cone and normal test): the bound of a large node is loose, a small one's
// need not be, and a descent then never ends in a node none of whose lights reaches p.
// Sampling descends from the root, taking each child with the probability of its share of the
// two importances; a leaf holds one light, so a light that cannot light p is never picked, and
// one that can has a non-zero probability: dividing by the pick's probability is unbiased.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace sparksim {

struct SpotLight {
  Eigen::Vector3f position = Eigen::Vector3f::Zero();
  Eigen::Vector3f axis = -Eigen::Vector3f::UnitZ();     // unit, where it points
  float cos_inner = 0.9f;                               // full intensity inside this cone
  float cos_outer = 0.8f;                               // none outside this one (< cos_inner)
  Eigen::Vector3f intensity = Eigen::Vector3f::Ones();  // on the axis, per steradian, linear RGB

  // I(w) towards unit direction w (from the light).
  Eigen::Vector3f IntensityToward(const Eigen::Vector3f& w) const {
    return intensity * Falloff(axis.dot(w));
  }
  // The smoothstep s of the cosine of the angle from the axis.
  float Falloff(float cos_angle) const {
    const float t = std::clamp((cos_angle - cos_outer) / (cos_inner - cos_outer), 0.0f, 1.0f);
    return t * t * (3.0f - 2.0f * t);
  }
  // Irradiance at point p on a surface with unit normal n (from the light's side only).
  Eigen::Vector3f IrradianceAt(const Eigen::Vector3f& p, const Eigen::Vector3f& n) const {
    const Eigen::Vector3f to_p = p - position;
    const float d2 = to_p.squaredNorm();
    if (!(d2 > 0.0f)) return Eigen::Vector3f::Zero();
    const Eigen::Vector3f w = to_p / std::sqrt(d2);
    const float cos_surface = std::max(-n.dot(w), 0.0f);
    return IntensityToward(w) * (cos_surface / d2);
  }
  // Luminance of the intensity times the outer cone's solid angle (a bound of its power).
  float Power() const;

  void Check() const;  // std::invalid_argument naming the field
};

class LightSampler {
 public:
  explicit LightSampler(std::vector<SpotLight> lights);

  struct Pick {
    int light = -1;    // -1: no light can light the point
    double pdf = 0.0;  // the probability of this pick
  };
  // A light for shading point p with unit normal n, from the uniform number u in [0, 1).
  Pick Sample(const Eigen::Vector3f& p, const Eigen::Vector3f& n, double u) const;
  // The probability that Sample picks `light` at (p, n).
  double Pdf(const Eigen::Vector3f& p, const Eigen::Vector3f& n, int light) const;

  // The lights that may light some point of `region` (by position and beam alone, not by a
  // surface's side): every light that can is in `out`, in the order of the leaves; most that
  // cannot are not. A descent that leaves out each node whose box cannot see the region
  // inside its cone (the region's bounding sphere seen from the node's), so the cost grows
  // with the lights near the region's beams, not with all of them.
  void LightsReaching(const Eigen::AlignedBox3f& region, std::vector<int>& out) const;

  const std::vector<SpotLight>& lights() const { return lights_; }
  // Levels of the hierarchy (a sample visits at most this many nodes).
  int depth() const { return depth_; }
  // A number no other sampler of this process has (a cache key that outlives the sampler).
  std::uint64_t id() const { return id_; }

 private:
  struct Node {
    Eigen::AlignedBox3f box;
    float power = 0.0f;
    Eigen::Vector3f axis = Eigen::Vector3f::UnitZ();
    float theta_o = 0.0f;       // the axes' spread about `axis`
    float theta_e = 0.0f;       // the widest emission half-angle
    int left = -1, right = -1;  // children; a leaf has left = -1 and `light`
    int light = -1;
    int begin = 0, end = 0;                            // its lights: order_[begin, end)
    float cone_cos = -1.0f, cone_sin = -1.0f;          // of theta_o + theta_e; sin -1: past pi
    Eigen::Vector3f centre = Eigen::Vector3f::Zero();  // the box's, and half its diagonal
    float radius = 0.0f;
  };
  static void SetCone(Node& node);
  static constexpr int kExactNode = 8;
  int Build(std::vector<int>& order, int begin, int end, int level);
  double Importance(const Node& node, const Eigen::Vector3f& p, const Eigen::Vector3f& n) const;
  double BoundImportance(const Node& node, const Eigen::Vector3f& p,
                         const Eigen::Vector3f& n) const;

  std::vector<SpotLight> lights_;
  std::vector<Node> nodes_;
  std::vector<int> order_;           // the lights in the order of the leaves
  std::vector<int> leaf_of_;         // each light's leaf node
  std::vector<std::uint64_t> path_;  // per light: the left/right turns from the root, bit by bit
  std::vector<int> path_length_;
  int depth_ = 0;
  std::uint64_t id_ = 0;
};

}  // namespace sparksim
