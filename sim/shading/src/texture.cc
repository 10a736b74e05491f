#include "sparksim/shading/texture.h"

#include <algorithm>
#include <cmath>

#include "sparksim/geometry/option_error.h"
#include "sparksim/geometry/random.h"

namespace sparksim {
namespace {

double Smoothstep(double edge0, double edge1, double x) {
  const double t = std::clamp((x - edge0) / (edge1 - edge0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

double Fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }

// The unit gradient of lattice point (i, j).
Eigen::Vector2d Gradient(std::int64_t i, std::int64_t j, std::uint64_t seed) {
  const std::uint64_t h =
      HashCombine(HashCombine(seed, static_cast<std::uint64_t>(i)), static_cast<std::uint64_t>(j));
  const double angle = 2.0 * 3.14159265358979323846 * ToUnit(h);
  return {std::cos(angle), std::sin(angle)};
}

// Each detail's seed, from the texture's.
std::uint64_t DetailSeed(std::uint64_t seed, std::uint64_t detail) {
  return HashCombine(seed, 0xD37A11ull + detail);
}

// The details: non-linear functions of noise at unit frequency (the frequency is applied by
// the caller), so that their means over the plane can be estimated once.
double Stones(double n) { return Smoothstep(0.3, 0.55, n); }
double Patches(double fbm) { return Smoothstep(0.12, 0.3, fbm); }
double Cracks(double n) { return std::pow(1.0 - std::abs(n), 40.0); }
// Where the asphalt is cracked at all: patches tens of metres across over part of the road.
double CrackedArea(double n) { return Smoothstep(0.25, 0.4, n); }
double GravelStones(double n) { return Smoothstep(-0.2, 0.4, n); }
double Stains(double n) { return Smoothstep(0.05, 0.45, n); }
double Worn(double fbm) { return Smoothstep(0.15, 0.4, fbm); }

// Unfiltered fBm of unit base frequency (for the details' shapes at low frequency).
double Fbm(const Eigen::Vector2d& p, std::uint64_t seed, int octaves) {
  double sum = 0.0, norm = 0.0, amplitude = 1.0, frequency = 1.0;
  for (int i = 0; i < octaves; ++i) {
    sum +=
        amplitude * GradientNoise(p * frequency, HashCombine(seed, static_cast<std::uint64_t>(i)));
    norm += amplitude;
    amplitude *= 0.5;
    frequency *= 2.0;
  }
  return sum / norm;
}

constexpr int kPatchOctaves = 3;
constexpr int kWornOctaves = 4;

// E[g] of each detail: averages over a 512 x 512 grid spaced 0.173 lattice units (about 88 x 88
// cells), computed once.
struct DetailMeans {
  double stones = 0, patches = 0, cracks = 0, gravel = 0, stains = 0, worn = 0;
};

const DetailMeans& Means() {
  static const DetailMeans means = [] {
    DetailMeans m;
    constexpr int kN = 512;
    constexpr std::uint64_t kSeed = 0x5EEDull;
    for (int i = 0; i < kN; ++i) {
      for (int j = 0; j < kN; ++j) {
        const Eigen::Vector2d p(0.173 * i + 0.05, 0.173 * j + 0.11);
        const double n = GradientNoise(p, kSeed);
        m.stones += Stones(n);
        m.cracks += Cracks(n);
        m.gravel += GravelStones(n);
        m.stains += Stains(n);
        m.patches += Patches(Fbm(p, kSeed, kPatchOctaves));
        m.worn += Worn(Fbm(p, kSeed, kWornOctaves));
      }
    }
    const double count = static_cast<double>(kN) * kN;
    for (double* v : {&m.stones, &m.patches, &m.cracks, &m.gravel, &m.stains, &m.worn}) {
      *v /= count;
    }
    return m;
  }();
  return means;
}

// One detail's term: amplitude x W(f w) x (g - E[g]), g of the noise at frequency f.
template <class Detail>
double Term(Detail g, double mean, double amplitude, const Eigen::Vector2d& p, double frequency,
            double footprint, std::uint64_t seed) {
  const double weight = OctaveWeight(frequency, footprint);
  if (weight == 0.0 || amplitude == 0.0) return 0.0;
  return amplitude * weight * (g(GradientNoise(p * frequency, seed)) - mean);
}

}  // namespace

double GradientNoise(const Eigen::Vector2d& p, std::uint64_t seed) {
  const double fx = std::floor(p.x()), fy = std::floor(p.y());
  const auto i = static_cast<std::int64_t>(fx), j = static_cast<std::int64_t>(fy);
  const double x = p.x() - fx, y = p.y() - fy;
  const double n00 = Gradient(i, j, seed).dot(Eigen::Vector2d(x, y));
  const double n10 = Gradient(i + 1, j, seed).dot(Eigen::Vector2d(x - 1.0, y));
  const double n01 = Gradient(i, j + 1, seed).dot(Eigen::Vector2d(x, y - 1.0));
  const double n11 = Gradient(i + 1, j + 1, seed).dot(Eigen::Vector2d(x - 1.0, y - 1.0));
  const double u = Fade(x), v = Fade(y);
  const double a = n00 + u * (n10 - n00), b = n01 + u * (n11 - n01);
  // 2D Perlin noise with unit gradients stays within sqrt(2)/2 of zero: scaled to [-1, 1].
  return std::clamp((a + v * (b - a)) * std::sqrt(2.0), -1.0, 1.0);
}

double OctaveWeight(double frequency, double footprint) {
  return 1.0 - Smoothstep(0.25, 0.5, frequency * std::max(footprint, 0.0));
}

double FilteredFbm(const Eigen::Vector2d& p_m, double footprint_m, std::uint64_t seed,
                   double base_frequency, int octaves, double gain) {
  double sum = 0.0, norm = 0.0, amplitude = 1.0, frequency = base_frequency;
  for (int i = 0; i < octaves; ++i) {
    const double weight = OctaveWeight(frequency, footprint_m);
    if (weight > 0.0) {
      sum += amplitude * weight *
             GradientNoise(p_m * frequency, HashCombine(seed, static_cast<std::uint64_t>(i)));
    }
    norm += amplitude;
    amplitude *= gain;
    frequency *= 2.0;
  }
  return norm > 0.0 ? sum / norm : 0.0;
}

SurfaceTexture TextureOfRole(std::string_view role) {
  if (role == "asphalt") return SurfaceTexture::kAsphalt;
  if (role == "ground" || role == "grass") return SurfaceTexture::kGrass;
  if (role == "gravel" || role == "runoff") return SurfaceTexture::kGravel;
  if (role == "wall" || role == "structure" || role == "grandstand")
    return SurfaceTexture::kConcrete;
  if (role == "kerb" || role == "edge_line" || role == "tecpro") return SurfaceTexture::kPaint;
  return SurfaceTexture::kNone;
}

void TextureOptions::Check() const {
  if (!(strength >= 0.0 && strength <= 2.0)) {
    throw OptionError("texture.strength", "must be within [0, 2]");
  }
  if (!(wear >= 0.0 && wear <= 1.0)) throw OptionError("texture.wear", "must be within [0, 1]");
  if (!(stain >= 0.0 && stain <= 1.0)) throw OptionError("texture.stain", "must be within [0, 1]");
}

Eigen::Vector2d SurfaceUv(const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
  if (std::abs(n.z()) >= 0.7) return {p.x(), p.y()};
  return std::abs(n.x()) > std::abs(n.y()) ? Eigen::Vector2d(p.y(), p.z())
                                           : Eigen::Vector2d(p.x(), p.z());
}

Eigen::Vector3f TextureModulation(SurfaceTexture kind, const Eigen::Vector2d& uv_m,
                                  double footprint_m, std::uint64_t seed,
                                  const TextureOptions& options) {
  const DetailMeans& mean = Means();
  const double s = options.strength;
  const double w = options.filtered ? footprint_m : 0.0;
  double m = 1.0, hue = 0.0;
  switch (kind) {
    case SurfaceTexture::kNone:
      return Eigen::Vector3f::Ones();
    case SurfaceTexture::kAsphalt: {
      // Aggregate (2.5 cm and finer), bright stones (7 mm), patches of newer, darker asphalt
      // (tens of metres), thin cracks (a 0.7 m cell, lines about a centimetre wide) in old
      // stretches.
      m += s * 0.2 * FilteredFbm(uv_m, w, DetailSeed(seed, 1), 40.0, 4);
      m += Term(Stones, mean.stones, s * 0.8, uv_m, 150.0, w, DetailSeed(seed, 2));
      const double patch_frequency = 0.06;
      const double patch_weight = OctaveWeight(patch_frequency * 8.0, w);
      m -=
          s * 0.25 * patch_weight *
          (Patches(Fbm(uv_m * patch_frequency, DetailSeed(seed, 3), kPatchOctaves)) - mean.patches);
      // A crack line is about 1/60 of its cell wide (a centimetre): its frequency for the
      // filter. Cracks only where the mask, a noise independent of theirs, says the surface is
      // old: the product keeps the mean (E[mask (g - E[g])] = E[mask] 0).
      const double crack_frequency = 1.4;
      const double cracked = CrackedArea(GradientNoise(uv_m * 0.03, DetailSeed(seed, 20)));
      if (cracked > 0.0) {
        m -= s * 0.35 * cracked * OctaveWeight(crack_frequency * 60.0, w) *
             (Cracks(GradientNoise(uv_m * crack_frequency, DetailSeed(seed, 4))) - mean.cracks);
      }
      break;
    }
    case SurfaceTexture::kGrass:
      m += s * 0.3 * FilteredFbm(uv_m, w, DetailSeed(seed, 5), 3.0, 4);
      m += s * 0.25 * FilteredFbm(uv_m, w, DetailSeed(seed, 6), 60.0, 2);
      hue = s * FilteredFbm(uv_m, w, DetailSeed(seed, 7), 0.15, 3);
      break;
    case SurfaceTexture::kGravel:
      m += Term(GravelStones, mean.gravel, s * 0.5, uv_m, 40.0, w, DetailSeed(seed, 8));
      m += s * 0.2 * FilteredFbm(uv_m, w, DetailSeed(seed, 9), 200.0, 2);
      break;
    case SurfaceTexture::kConcrete: {
      m += s * 0.12 * FilteredFbm(uv_m, w, DetailSeed(seed, 10), 0.8, 5);
      // Rain stains run down: noise stretched along the vertical (v) coordinate.
      const Eigen::Vector2d stretched(uv_m.x() * 2.0, uv_m.y() * 0.25);
      m -= s * 0.3 * options.stain * OctaveWeight(2.0, w) *
           (Stains(GradientNoise(stretched, DetailSeed(seed, 11))) - mean.stains);
      break;
    }
    case SurfaceTexture::kPaint: {
      const double worn_frequency = 1.5;
      m -= s * 0.6 * options.wear * OctaveWeight(worn_frequency * 8.0, w) *
           (Worn(Fbm(uv_m * worn_frequency, DetailSeed(seed, 12), kWornOctaves)) - mean.worn);
      m += s * 0.06 * FilteredFbm(uv_m, w, DetailSeed(seed, 13), 30.0, 2);
      break;
    }
  }
  m = std::max(m, 0.0);
  // Grass: lighter, yellower patches (red up, blue down) and greener ones; zero-mean in each
  // channel.
  return Eigen::Vector3f(static_cast<float>(std::max(m + 0.15 * hue, 0.0)),
                         static_cast<float>(std::max(m + 0.05 * hue, 0.0)),
                         static_cast<float>(std::max(m - 0.1 * hue, 0.0)));
}

}  // namespace sparksim
