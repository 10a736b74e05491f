// Procedural surface textures of the track world: deterministic (a pure function of the seed and
// the surface point), mean-preserving and filtered by the pixel's footprint, so that a surface
// seen at 120 m has the colour it has up close and nothing finer than its pixels to alias into
// shimmer from frame to frame.
//
// Noise. GradientNoise is Perlin's gradient noise on the integer lattice (quintic fade, unit
// gradients drawn per lattice point from a SplitMix64 hash of the seed and the point), zero at
// the lattice points and within [-1, 1]. An octave of frequency f (cycles per metre) seen with a
// footprint w (metres per pixel on the surface) keeps the weight
//   W(f w) = 1 for f w <= 1/4,  0 for f w >= 1/2,  smoothstep between,
// i.e. it is kept while a period spans at least four pixels and gone before it reaches the
// pixel's Nyquist limit (two pixels a period).
//
// Filtering a non-linear detail. A texture is its material's base colour times a modulation
//   m(p) = 1 + sum_k a_k W_k (g_k(p) - E[g_k]),
// each detail g_k (aggregate, stones, patches, cracks, stains, wear) a function of noise at its
// own frequency and E[g_k] its mean over the plane (estimated once from a fixed grid of points:
// the noise is stationary, so the mean does not depend on the seed). Where a detail is finer
// than the footprint its term fades to its mean, zero: the filtered texture is the expected
// value of the fine one over what the pixel cannot resolve, E[m] = 1 at every footprint, and the
// far surface keeps the base colour (the flat-shaded look's colour). m is clamped at 0.
//
// Coordinates. A surface point is given in metres on the surface: the world (x, y) for ground
// surfaces (asphalt, grass, gravel, paint), the horizontal coordinate along a wall and z for
// walls (SurfaceUv chooses by the normal).
#pragma once

#include <cstdint>
#include <string_view>

#include <Eigen/Core>

namespace sparksim {

// Perlin gradient noise at p (lattice units), in [-1, 1], zero at integer points.
double GradientNoise(const Eigen::Vector2d& p, std::uint64_t seed);

// The weight W(f w) of an octave of frequency `frequency` (1/m) under a footprint
// `footprint` (m), see above.
double OctaveWeight(double frequency, double footprint);

// Filtered fractional Brownian motion: sum over `octaves` of gain^i W(f_i w) noise(p f_i),
// f_i = base_frequency 2^i, each octave with its own seed; divided by sum gain^i (so within
// [-1, 1]). Mean zero at every footprint.
double FilteredFbm(const Eigen::Vector2d& p_m, double footprint_m, std::uint64_t seed,
                   double base_frequency, int octaves, double gain = 0.5);

enum class SurfaceTexture {
  kNone,      // the base colour alone
  kAsphalt,   // aggregate, bright stones, patches of newer asphalt, cracks
  kGrass,     // clumps and blades, lighter and yellower patches
  kGravel,    // stones
  kConcrete,  // walls, barriers, structures: mottling and vertical rain stains
  kPaint,     // kerbs, lines, boards: the paint worn through in places
};

// The texture of a scene material by its role (the material name's part before the colour:
// "asphalt", "kerb", "ground", "wall", ...); kNone for roles without one.
SurfaceTexture TextureOfRole(std::string_view role);

struct TextureOptions {
  double strength = 1.0;  // scales every detail's amplitude (0: the base colour alone), 0 .. 2
  double wear = 0.3;      // share of paint worn through where it is worn, 0 .. 1
  double stain = 0.5;     // strength of the stains on concrete, 0 .. 1
  // false: every detail at every footprint, as an unfiltered texture would be (for comparisons:
  // it shimmers at range).
  bool filtered = true;

  void Check() const;
};

// The surface coordinates (m) of world point `p` with unit normal `n`: (x, y) on ground that
// faces up or down, else (the horizontal coordinate along the surface, z).
Eigen::Vector2d SurfaceUv(const Eigen::Vector3d& p, const Eigen::Vector3d& n);

// The modulation m of texture `kind` at surface point `uv_m` seen with footprint `footprint_m`
// (see above): the albedo is base colour x m, per channel (grass shifts its hue, so three
// values).
Eigen::Vector3f TextureModulation(SurfaceTexture kind, const Eigen::Vector2d& uv_m,
                                  double footprint_m, std::uint64_t seed,
                                  const TextureOptions& options = {});

}  // namespace sparksim
