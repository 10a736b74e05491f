#include "sparksim/shading/lights.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <tuple>

namespace sparksim {
namespace {

constexpr double kPi = 3.14159265358979323846;

float Luminance(const Eigen::Vector3f& c) {
  return 0.2126f * c.x() + 0.7152f * c.y() + 0.0722f * c.z();
}

// The angle between unit vectors, robust near 0 and pi.
double AngleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// The smallest cone holding both cones (axis, half-angle).
std::pair<Eigen::Vector3f, float> ConeUnion(Eigen::Vector3f a1, float t1, Eigen::Vector3f a2,
                                            float t2) {
  if (t2 > t1) {
    std::swap(a1, a2);
    std::swap(t1, t2);
  }
  const double td = AngleBetween(a1.cast<double>(), a2.cast<double>());
  if (td + t2 <= t1) return {a1, t1};
  const double to = 0.5 * (t1 + td + t2);
  if (to >= kPi) return {a1, static_cast<float>(kPi)};
  const Eigen::Vector3d w = a1.cast<double>().cross(a2.cast<double>());
  if (w.norm() < 1e-12) return {a1, static_cast<float>(kPi)};
  const Eigen::Vector3d axis = Eigen::AngleAxisd(to - t1, w.normalized()) * a1.cast<double>();
  return {axis.normalized().cast<float>(), static_cast<float>(to)};
}

}  // namespace

float SpotLight::Power() const {
  return Luminance(intensity) * static_cast<float>(2.0 * kPi * (1.0 - cos_outer));
}

void SpotLight::Check() const {
  if (!position.allFinite()) throw std::invalid_argument("SpotLight: position must be finite");
  if (!(std::abs(axis.norm() - 1.0f) < 1e-4f)) {
    throw std::invalid_argument("SpotLight: axis must be a unit vector");
  }
  if (!(cos_outer >= -1.0f && cos_outer < cos_inner && cos_inner <= 1.0f)) {
    throw std::invalid_argument("SpotLight: need -1 <= cos_outer < cos_inner <= 1");
  }
  if (!(intensity.allFinite() && intensity.minCoeff() >= 0.0f)) {
    throw std::invalid_argument("SpotLight: intensity must be finite and non-negative");
  }
}

LightSampler::LightSampler(std::vector<SpotLight> lights) : lights_(std::move(lights)) {
  static std::atomic<std::uint64_t> next_id{1};
  id_ = next_id.fetch_add(1, std::memory_order_relaxed);
  for (const SpotLight& light : lights_) light.Check();
  path_.assign(lights_.size(), 0);
  path_length_.assign(lights_.size(), 0);
  if (lights_.empty()) return;
  std::vector<int> order(lights_.size());
  std::iota(order.begin(), order.end(), 0);
  nodes_.reserve(2 * lights_.size());
  Build(order, 0, static_cast<int>(order.size()), 1);
  order_ = std::move(order);
  leaf_of_.assign(lights_.size(), -1);
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    if (nodes_[i].left < 0)
      leaf_of_[static_cast<std::size_t>(nodes_[i].light)] = static_cast<int>(i);
  }
  // Each light's path from the root, for Pdf.
  struct Step {
    int node;
    std::uint64_t bits;
    int length;
  };
  std::vector<Step> stack = {{0, 0, 0}};
  while (!stack.empty()) {
    const Step s = stack.back();
    stack.pop_back();
    const Node& node = nodes_[static_cast<std::size_t>(s.node)];
    if (node.left < 0) {
      path_[static_cast<std::size_t>(node.light)] = s.bits;
      path_length_[static_cast<std::size_t>(node.light)] = s.length;
      continue;
    }
    stack.push_back({node.left, s.bits, s.length + 1});
    stack.push_back({node.right, s.bits | (std::uint64_t{1} << s.length), s.length + 1});
  }
}

int LightSampler::Build(std::vector<int>& order, int begin, int end, int level) {
  depth_ = std::max(depth_, level);
  const int index = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  nodes_.back().begin = begin;
  nodes_.back().end = end;
  if (end - begin == 1) {
    const int l = order[static_cast<std::size_t>(begin)];
    const SpotLight& light = lights_[static_cast<std::size_t>(l)];
    Node& leaf = nodes_.back();
    leaf.box = Eigen::AlignedBox3f(light.position, light.position);
    leaf.power = light.Power();
    leaf.axis = light.axis;
    leaf.theta_o = 0.0f;
    leaf.theta_e = static_cast<float>(std::acos(std::clamp(light.cos_outer, -1.0f, 1.0f)));
    leaf.light = l;
    SetCone(leaf);
    return index;
  }
  // Split at the median along the axis whose halves bound their lights best: the least
  // surface-area-orientation cost (Conty Estevez and Kulla's SAOH, at the median only), each
  // half's power x box area x the solid-angle measure of its cone, the axis's cost scaled by
  // the longest extent over its own (so thin slabs are not favoured). Ties by index, so the
  // tree is the same on every machine.
  Eigen::AlignedBox3f centres;
  for (int i = begin; i < end; ++i) {
    centres.extend(lights_[static_cast<std::size_t>(order[static_cast<std::size_t>(i)])].position);
  }
  const int mid = begin + (end - begin) / 2;
  const auto by = [&](int dim) {
    return [this, dim](int a, int b) {
      const float pa = lights_[static_cast<std::size_t>(a)].position[dim];
      const float pb = lights_[static_cast<std::size_t>(b)].position[dim];
      return pa < pb || (pa == pb && a < b);
    };
  };
  // The cost of the lights order[from, to) as one node.
  const auto cost = [&](const std::vector<int>& o, int from, int to) {
    Eigen::AlignedBox3f box;
    double power = 0.0;
    Eigen::Vector3f axis =
        lights_[static_cast<std::size_t>(o[static_cast<std::size_t>(from)])].axis;
    float theta_o = 0.0f, theta_e = 0.0f;
    for (int i = from; i < to; ++i) {
      const SpotLight& l = lights_[static_cast<std::size_t>(o[static_cast<std::size_t>(i)])];
      box.extend(l.position);
      power += l.Power();
      std::tie(axis, theta_o) = ConeUnion(axis, theta_o, l.axis, 0.0f);
      theta_e =
          std::max(theta_e, static_cast<float>(std::acos(std::clamp(l.cos_outer, -1.0f, 1.0f))));
    }
    const double to_ = theta_o, tw = std::min(to_ + theta_e, kPi);
    const double m_omega = 2.0 * kPi * (1.0 - std::cos(to_)) +
                           0.5 * kPi *
                               (2.0 * tw * std::sin(to_) - std::cos(to_ - 2.0 * tw) -
                                2.0 * to_ * std::sin(to_) + std::cos(to_));
    const Eigen::Vector3d d = box.sizes().cast<double>();
    const double area = 2.0 * (d.x() * d.y() + d.y() * d.z() + d.z() * d.x());
    return power * m_omega * std::max(area, 1e-6);
  };
  const Eigen::Vector3f extent = centres.sizes();
  const float longest = extent.maxCoeff();
  int dim = 0;
  extent.maxCoeff(&dim);
  double best = std::numeric_limits<double>::infinity();
  std::vector<int> trial;
  for (int axis = 0; axis < 3; ++axis) {
    if (!(extent[axis] > 0.0f)) continue;
    trial.assign(order.begin(), order.end());
    std::nth_element(trial.begin() + begin, trial.begin() + mid, trial.begin() + end, by(axis));
    const double c = (longest / extent[axis]) * (cost(trial, begin, mid) + cost(trial, mid, end));
    if (c < best) {
      best = c;
      dim = axis;
    }
  }
  std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end, by(dim));
  const int left = Build(order, begin, mid, level + 1);
  const int right = Build(order, mid, end, level + 1);
  const Node& l = nodes_[static_cast<std::size_t>(left)];
  const Node& r = nodes_[static_cast<std::size_t>(right)];
  Node node;
  node.box = l.box.merged(r.box);
  node.power = l.power + r.power;
  std::tie(node.axis, node.theta_o) = ConeUnion(l.axis, l.theta_o, r.axis, r.theta_o);
  node.theta_e = std::max(l.theta_e, r.theta_e);
  node.left = left;
  node.right = right;
  node.begin = begin;
  node.end = end;
  SetCone(node);
  nodes_[static_cast<std::size_t>(index)] = node;
  return index;
}

void LightSampler::SetCone(Node& node) {
  const double cone = static_cast<double>(node.theta_o) + node.theta_e;
  node.cone_cos = cone < kPi ? static_cast<float>(std::cos(cone)) : -1.0f;
  node.cone_sin = cone < kPi ? static_cast<float>(std::sin(cone)) : -1.0f;  // -1: every direction
  node.centre = node.box.center();
  node.radius = 0.5f * node.box.diagonal().norm();
}

double LightSampler::Importance(const Node& node, const Eigen::Vector3f& p,
                                const Eigen::Vector3f& n) const {
  if (node.left < 0 || node.end - node.begin > kExactNode) return BoundImportance(node, p, n);
  double sum = 0.0;
  for (int i = node.begin; i < node.end; ++i) {
    const int light = order_[static_cast<std::size_t>(i)];
    sum += BoundImportance(
        nodes_[static_cast<std::size_t>(leaf_of_[static_cast<std::size_t>(light)])], p, n);
  }
  return sum;
}

double LightSampler::BoundImportance(const Node& node, const Eigen::Vector3f& p,
                                     const Eigen::Vector3f& n) const {
  if (node.power <= 0.0f) return 0.0;
  const Eigen::Vector3d centre = node.box.center().cast<double>();
  const Eigen::Vector3d to_p = p.cast<double>() - centre;
  const double d2 = to_p.squaredNorm();
  const double r = 0.5 * node.box.diagonal().cast<double>().norm();
  // The half-angle the box subtends from p.
  const double theta_b = d2 <= r * r ? kPi : std::asin(std::min(1.0, r / std::sqrt(d2)));
  const Eigen::Vector3d w =
      d2 > 0.0 ? Eigen::Vector3d(to_p / std::sqrt(d2)) : Eigen::Vector3d::UnitZ();
  // Can a light of the node point at p?
  const double theta =
      std::max(0.0, AngleBetween(node.axis.cast<double>(), w) - node.theta_o - theta_b);
  if (theta >= node.theta_e && theta_b < kPi) return 0.0;
  // Is the node in front of the surface?
  const double theta_i = std::max(0.0, AngleBetween(n.cast<double>(), -w) - theta_b);
  if (theta_i >= 0.5 * kPi) return 0.0;
  // Past a right angle from the axes (lights wider than a hemisphere) the cosine would be
  // negative: a small positive bound keeps every light that can reach p pickable.
  const double cos_theta = theta_b < kPi ? std::max(std::cos(theta), 0.01) : 1.0;
  return node.power * cos_theta * std::cos(theta_i) / std::max(d2, std::max(r * r, 1e-12));
}

LightSampler::Pick LightSampler::Sample(const Eigen::Vector3f& p, const Eigen::Vector3f& n,
                                        double u) const {
  if (nodes_.empty()) return {};
  const Node* node = &nodes_[0];
  double pdf = 1.0;
  if (node->left < 0 && Importance(*node, p, n) <= 0.0) return {};
  while (node->left >= 0) {
    const Node& left = nodes_[static_cast<std::size_t>(node->left)];
    const Node& right = nodes_[static_cast<std::size_t>(node->right)];
    const double il = Importance(left, p, n), ir = Importance(right, p, n);
    if (!(il + ir > 0.0)) return {};
    const double pl = il / (il + ir);
    if (u < pl) {
      u = std::min(u / pl, std::nextafter(1.0, 0.0));
      pdf *= pl;
      node = &left;
    } else {
      u = std::min((u - pl) / (1.0 - pl), std::nextafter(1.0, 0.0));
      pdf *= 1.0 - pl;
      node = &right;
    }
  }
  return {node->light, pdf};
}

void LightSampler::LightsReaching(const Eigen::AlignedBox3f& region, std::vector<int>& out) const {
  out.clear();
  if (nodes_.empty() || region.isEmpty()) return;
  const Eigen::Vector3f c = region.center();
  const float r_region = 0.5f * region.diagonal().norm();
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[static_cast<std::size_t>(stack[--top])];
    if (node.power <= 0.0f) continue;
    // The directions from the node's box to the region lie within theta_b of the direction
    // between their centres, at angle A from the node's axis: no light of the node reaches the
    // region when A >= theta_o + theta_e + theta_b (< pi), that is cos A <= cos(theta_o +
    // theta_e + theta_b), with sin theta_b = r / d.
    // (In float, with a relative margin of 1e-4 towards keeping the node.)
    const float r = (node.radius + r_region) * 1.0001f + 1e-4f;
    const Eigen::Vector3f to_region = c - node.centre;
    const float d = to_region.norm();
    if (d > r && node.cone_sin >= 0.0f) {
      const float sin_b = r / d, cos_b = std::sqrt(1.0f - sin_b * sin_b);
      const float cos_sum = node.cone_cos * cos_b - node.cone_sin * sin_b;  // cos(cone + theta_b)
      const bool past_pi = node.cone_sin * cos_b + node.cone_cos * sin_b < 0.0f;
      if (!past_pi && node.axis.dot(to_region) <= (cos_sum - 1e-4f) * d) continue;
    }
    if (node.left < 0) {
      out.push_back(node.light);
    } else if (top + 2 <= 128) {
      stack[top++] = node.right;
      stack[top++] = node.left;
    } else {  // deeper than any balanced tree of 2^64 lights: keep the node's lights
      for (int i = node.begin; i < node.end; ++i)
        out.push_back(order_[static_cast<std::size_t>(i)]);
    }
  }
}

double LightSampler::Pdf(const Eigen::Vector3f& p, const Eigen::Vector3f& n, int light) const {
  if (light < 0 || light >= static_cast<int>(lights_.size())) return 0.0;
  const Node* node = &nodes_[0];
  if (node->left < 0) return Importance(*node, p, n) > 0.0 ? 1.0 : 0.0;
  const std::uint64_t bits = path_[static_cast<std::size_t>(light)];
  double pdf = 1.0;
  for (int level = 0; node->left >= 0; ++level) {
    const Node& left = nodes_[static_cast<std::size_t>(node->left)];
    const Node& right = nodes_[static_cast<std::size_t>(node->right)];
    const double il = Importance(left, p, n), ir = Importance(right, p, n);
    if (!(il + ir > 0.0)) return 0.0;
    const bool go_right = (bits >> level) & 1u;
    pdf *= (go_right ? ir : il) / (il + ir);
    node = go_right ? &right : &left;
  }
  return pdf;
}

}  // namespace sparksim
