#include "sparksim/render/renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>

#include "sparksim/geometry/option_error.h"
#include "sparksim/geometry/random.h"
#include "sparksim/render/pbr_shading.h"
#include "sparksim/render/sky_light.h"
#include "sparksim/sensor/sensor.h"
#include "sparksim/sensor/tone.h"
#include "sparksim/shading/lights.h"

namespace sparksim {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int kTile = 16;  // pixels per tile side; a tile is 16 packets of 4x4 pixels
constexpr int kMaxSpp = 256;
// A shadow ray to a floodlight stops this short of it (its lamp head is 2 cm beyond).
constexpr float kFloodlightClearance = 0.01f;

int SquareRoot(int n) {
  const int r = static_cast<int>(std::lround(std::sqrt(static_cast<double>(n))));
  return r * r == n ? r : -1;
}

float Luma(const Eigen::Vector3f& c) { return 0.2126f * c.x() + 0.7152f * c.y() + 0.0722f * c.z(); }

// How far a secondary ray's origin is lifted off a hit `dist` metres from the camera, along
// its normal (a float's error grows with the distance).
float Lift(float dist) { return 2e-3f + 2e-5f * dist; }

// The flat model's Blinn-Phong highlight at x = n.h: Schlick's rational x^n ~ x / (n - n x +
// x), so no pow, normalised so that a sharper lobe is brighter.
inline float FlatHighlight(float spec, float shininess, float x) {
  return spec * (x / (shininess - shininess * x + x)) * (shininess + 8.0f) / 25.0f;
}

// A sample's key for its random numbers: the bits of its image position (unique per sample).
std::uint64_t SampleKey(float u, float v) {
  return (std::uint64_t{std::bit_cast<std::uint32_t>(u)} << 32) | std::bit_cast<std::uint32_t>(v);
}

// Lane i of `ray` left out of a packet (no ray), at `time`.
void LeaveOut(RayPacket16& ray, int i, float time) {
  ray.valid[i] = 0;
  ray.ox[i] = ray.oy[i] = ray.oz[i] = ray.dx[i] = ray.dy[i] = 0.0f;
  ray.dz[i] = 1.0f;
  ray.tnear[i] = 0.0f;
  ray.tfar[i] = 0.0f;
  ray.time[i] = time;
}

// One traced sample, in display-linear units after tone mapping (exposure units, linear, for a
// sensor's photosites).
struct Sample {
  Eigen::Vector3f color = Eigen::Vector3f::Zero();
  float luma = 0.0f;          // of `color`
  float depth = kInf;         // along the optical axis
  float inv_depth = 0.0f;     // 1 / depth (0 where nothing is hit), for the edge test
  std::uint32_t key = 0;      // surface identity for edge detection (object and material)
  std::int16_t car = kNoHit;  // -1 static scene, kNoHit nothing hit
  bool valid = false;         // the pixel position has a ray
};

// Rays traced, counted per task and added to the frame's totals once per task (a shared
// counter per packet would bounce its cache line between the cores).
struct RayCount {
  std::uint64_t primary = 0;
  std::uint64_t shadow = 0;
};

struct RayCounters {
  std::atomic<std::uint64_t> primary_rays{0};
  std::atomic<std::uint64_t> shadow_rays{0};

  void Add(const RayCount& c) {
    primary_rays.fetch_add(c.primary, std::memory_order_relaxed);
    shadow_rays.fetch_add(c.shadow, std::memory_order_relaxed);
  }
};

// What the shading of a packet needs: per lane (structure of arrays) and per frame.
struct PacketLanes {
  alignas(64) float rx[16], ry[16], rz[16];  // the ray's direction (not unit)
  alignas(64) float nx[16], ny[16], nz[16];  // unit normal facing the ray
  alignas(64) float ar[16], ag[16], ab[16];  // albedo
  alignas(64) float spec[16], shin[16];      // specular weight, shininess
  alignas(64) float surface[16], dist[16];   // 1 where a surface is hit; its distance
  alignas(64) float lit[16];                 // 1 lit by the sun, 0 in shadow
  alignas(64) float transmittance[16];       // of the haze between the camera and the hit
  alignas(64) float er[16], eg[16], eb[16];  // added before the haze: emission, floodlights
  alignas(64) float open[16];                // the sky's share the surroundings leave (AO)
};

struct ShadingConstants {
  float sun_r, sun_g, sun_b;  // sun radiance
  float lx, ly, lz;           // towards the sun
  float hor_r, hor_g, hor_b;  // sky at the horizon
  float zen_r, zen_g, zen_b;  // sky at the zenith
  float gnd_r, gnd_g, gnd_b;  // below the horizon
  float as_r, as_g, as_b;     // ambient of the sky dome
  float ag_r, ag_g, ag_b;     // ambient of the ground
  float cos_sun_radius;
  float exposure;
  float draw_sky;  // 1 or 0
  float linear;    // 1: no tone curve (a sensor's photosites), 0: the renderer's own film
};

// The shading of 16 lanes without branches, so the compiler runs it on SIMD registers (8 lanes
// at once where the CPU has AVX2; the same IEEE operations in either clone, no contraction, so
// the same bytes): the sky for rays that miss, else sun (Lambert and a Blinn-Phong lobe by
// Schlick's rational x^n ~ x / (n - n x + x), so no pow), sky-dome ambient and distance haze;
// then exposure and the tone curve (none for a sensor's photosites).
__attribute__((target_clones("avx2", "default"))) void ShadeLanes(const ShadingConstants& k,
                                                                  const PacketLanes& p,
                                                                  float* __restrict red,
                                                                  float* __restrict green,
                                                                  float* __restrict blue) {
  const float sun_r = k.sun_r, sun_g = k.sun_g, sun_b = k.sun_b;
  const float lx = k.lx, ly = k.ly, lz = k.lz;
  const float hor_r = k.hor_r, hor_g = k.hor_g, hor_b = k.hor_b;
  const float zen_r = k.zen_r, zen_g = k.zen_g, zen_b = k.zen_b;
  const float gnd_r = k.gnd_r, gnd_g = k.gnd_g, gnd_b = k.gnd_b;
  const float as_r = k.as_r, as_g = k.as_g, as_b = k.as_b;
  const float ag_r = k.ag_r, ag_g = k.ag_g, ag_b = k.ag_b;
  const float cos_sun_radius = k.cos_sun_radius;
  const float exposure = k.exposure;
  const float draw_sky = k.draw_sky;
  const bool linear = k.linear != 0.0f;
  const float* const ray_x = p.rx;
  const float* const ray_y = p.ry;
  const float* const ray_z = p.rz;
  const float* const nx = p.nx;
  const float* const ny = p.ny;
  const float* const nz = p.nz;
  const float* const ar = p.ar;
  const float* const ag = p.ag;
  const float* const ab = p.ab;
  const float* const spec = p.spec;
  const float* const shin = p.shin;
  const float* const lit = p.lit;
  const float* const transmittance = p.transmittance;
  const float* const surface = p.surface;
  const float* const er = p.er;
  const float* const eg = p.eg;
  const float* const eb = p.eb;
  const float* const open = p.open;
#pragma GCC ivdep
  for (int i = 0; i < 16; ++i) {
    // The ray's unit direction.
    const float rx = ray_x[i], ry = ray_y[i], rz = ray_z[i];
    const float inv_len = 1.0f / std::sqrt(rx * rx + ry * ry + rz * rz);
    const float dx = rx * inv_len, dy = ry * inv_len, dz = rz * inv_len;
    // Sky: gradient, glow around the sun (cos^32), the disc; the ground below the horizon.
    const float w = std::sqrt(std::max(dz, 0.0f));
    const float cos_sun = dx * lx + dy * ly + dz * lz;
    const float g1 = std::max(cos_sun, 0.0f), g2 = g1 * g1, g4 = g2 * g2, g8 = g4 * g4,
                g16 = g8 * g8, glow = g16 * g16;
    const float disc = static_cast<float>(cos_sun > cos_sun_radius);
    const float sun_sky = 0.08f * glow + 20.0f * disc;
    const float below = static_cast<float>(dz < 0.0f);
    const float sky_r =
        below * gnd_r + (1.0f - below) * (hor_r * (1.0f - w) + zen_r * w + sun_r * sun_sky);
    const float sky_g =
        below * gnd_g + (1.0f - below) * (hor_g * (1.0f - w) + zen_g * w + sun_g * sun_sky);
    const float sky_b =
        below * gnd_b + (1.0f - below) * (hor_b * (1.0f - w) + zen_b * w + sun_b * sun_sky);
    // Surface: ambient from the sky dome above and the ground below the normal.
    const float up = 0.5f + 0.5f * nz[i];
    float cr = ar[i] * (as_r * up + ag_r * (1.0f - up)) * open[i];
    float cg = ag[i] * (as_g * up + ag_g * (1.0f - up)) * open[i];
    float cb = ab[i] * (as_b * up + ag_b * (1.0f - up)) * open[i];
    const float n_dot_l = nx[i] * lx + ny[i] * ly + nz[i] * lz;
    const float sun = lit[i] * std::max(n_dot_l, 0.0f);  // 0 in shadow or facing away
    // Half vector l - d, normalised; the lobe, normalised so a sharper one is brighter.
    const float hx = lx - dx, hy = ly - dy, hz = lz - dz;
    const float inv_h = 1.0f / std::sqrt(std::max(hx * hx + hy * hy + hz * hz, 1e-30f));
    const float x = std::max((nx[i] * hx + ny[i] * hy + nz[i] * hz) * inv_h, 0.0f);
    const float highlight = FlatHighlight(spec[i], shin[i], x);
    cr += (ar[i] + highlight) * sun_r * sun;
    cg += (ag[i] + highlight) * sun_g * sun;
    cb += (ab[i] + highlight) * sun_b * sun;
    cr += er[i];
    cg += eg[i];
    cb += eb[i];
    // Haze towards the horizon colour (the sky gradient of a horizontal direction).
    const float t = transmittance[i];
    cr = cr * t + hor_r * (1.0f - t);
    cg = cg * t + hor_g * (1.0f - t);
    cb = cb * t + hor_b * (1.0f - t);
    const float hit = surface[i];
    const float r = exposure * (hit * cr + (1.0f - hit) * draw_sky * sky_r);
    const float g = exposure * (hit * cg + (1.0f - hit) * draw_sky * sky_g);
    const float b = exposure * (hit * cb + (1.0f - hit) * draw_sky * sky_b);
    red[i] = linear ? r : ToneMapAces(r);
    green[i] = linear ? g : ToneMapAces(g);
    blue[i] = linear ? b : ToneMapAces(b);
  }
}

// The floodlights that may reach a packet, structure of arrays (LightSampler::LightsReaching).
struct ReachingLights {
  std::vector<int> index;  // into LightSampler::lights()
  std::vector<float> px, py, pz, ax, ay, az, cos_outer, inv_width, luminance;

  void Gather(const std::vector<SpotLight>& lights) {
    const std::size_t n = index.size();
    for (std::vector<float>* v :
         {&px, &py, &pz, &ax, &ay, &az, &cos_outer, &inv_width, &luminance}) {
      v->resize(n);
    }
    for (std::size_t j = 0; j < n; ++j) {
      const SpotLight& l = lights[static_cast<std::size_t>(index[j])];
      px[j] = l.position.x();
      py[j] = l.position.y();
      pz[j] = l.position.z();
      ax[j] = l.axis.x();
      ay[j] = l.axis.y();
      az[j] = l.axis.z();
      cos_outer[j] = l.cos_outer;
      inv_width[j] = 1.0f / (l.cos_inner - l.cos_outer);
      luminance[j] = Luma(l.intensity);
    }
  }
};

// A packet's 16 shading points' lobes for the floodlights' pick, structure of arrays: the flat
// model's albedo and Blinn-Phong lobe, or the physically based model's diffuse albedo / pi, F0
// and GGX alpha of the base and the coat (its masking left out, which only overestimates it).
struct PickLobes {
  alignas(64) float ox[16], oy[16], oz[16];  // the point, lifted off the surface
  alignas(64) float nx[16], ny[16], nz[16];  // the normal facing the ray
  alignas(64) float vx[16], vy[16], vz[16];  // towards the camera
  alignas(64) float mu_o[16];
  alignas(64) float pbr[16];                  // 1: the physically based model's lobes
  alignas(64) float albedo[16];               // luminance (pbr: of the diffuse albedo over pi)
  alignas(64) float spec[16], shininess[16];  // flat
  alignas(64) float f0[16], a2[16];           // pbr, base: F0, alpha^2
  alignas(64) float coat[16], c2[16];         // pbr, clear coat: weight, alpha^2
};

// Each reaching light's unshadowed reflected light at each of the 16 points (luminance), into
// weight[16 j + i]: its irradiance times the lobes towards the camera. Lane by lane without
// branches, so the compiler runs 8 lanes at once where the CPU has AVX2 (the same IEEE
// operations in either clone).
__attribute__((target_clones("avx2", "default"))) void PickWeights(const ReachingLights& r,
                                                                   const PickLobes& k,
                                                                   float* __restrict weight) {
  const int n = static_cast<int>(r.index.size());
  const float inv_pi = std::numbers::inv_pi_v<float>;
  for (int j = 0; j < n; ++j) {
    const float px = r.px[j], py = r.py[j], pz = r.pz[j];
    const float ax = r.ax[j], ay = r.ay[j], az = r.az[j];
    const float cos_outer = r.cos_outer[j], inv_width = r.inv_width[j], lum = r.luminance[j];
    float* __restrict out = weight + 16 * j;
#pragma GCC ivdep
    for (int i = 0; i < 16; ++i) {
      const float tx = px - k.ox[i], ty = py - k.oy[i], tz = pz - k.oz[i];
      const float d2 = std::max(tx * tx + ty * ty + tz * tz, 1e-12f);
      const float inv_d = 1.0f / std::sqrt(d2);
      const float lx = tx * inv_d, ly = ty * inv_d, lz = tz * inv_d;
      const float mu_i = k.nx[i] * lx + k.ny[i] * ly + k.nz[i] * lz;
      const float t =
          std::clamp((-(ax * lx + ay * ly + az * lz) - cos_outer) * inv_width, 0.0f, 1.0f);
      const float irradiance = t * t * (3.0f - 2.0f * t) * lum * std::max(mu_i, 0.0f) / d2;
      const float hx = lx + k.vx[i], hy = ly + k.vy[i], hz = lz + k.vz[i];
      const float inv_h = 1.0f / std::sqrt(std::max(hx * hx + hy * hy + hz * hz, 1e-30f));
      const float nh = std::max((k.nx[i] * hx + k.ny[i] * hy + k.nz[i] * hz) * inv_h, 0.0f);
      const float vh = std::clamp((k.vx[i] * hx + k.vy[i] * hy + k.vz[i] * hz) * inv_h, 0.0f, 1.0f);
      const float m = 1.0f - vh, m2 = m * m, w = m2 * m2 * m;
      const float over = 1.0f / (4.0f * k.mu_o[i] * std::max(mu_i, 1e-4f));
      const float a2 = k.a2[i], c2 = k.c2[i];
      const float sb = nh * nh * (a2 - 1.0f) + 1.0f, sc = nh * nh * (c2 - 1.0f) + 1.0f;
      const float ggx = a2 * inv_pi / (sb * sb), ggx_coat = c2 * inv_pi / (sc * sc);
      const float f0 = k.f0[i];
      const float pbr =
          ((f0 + (1.0f - f0) * w) * ggx + k.coat[i] * (0.04f + 0.96f * w) * ggx_coat) * over;
      const float shin = k.shininess[i];
      const float flat = FlatHighlight(k.spec[i], shin, nh);
      const float lobe = k.pbr[i] * pbr + (1.0f - k.pbr[i]) * flat;
      out[i] = irradiance * (k.albedo[i] + lobe);
    }
  }
}

// A camera that moves while its rows are exposed: each sample's time from its image row and
// its place in the exposure, and the camera's pose then, interpolated (translation and
// rotation matrix linearly) between knots of its trajectory spaced evenly over the window.
class MovingCamera {
 public:
  static constexpr int kKnots = 65;  // 8 per PoseTrajectory sample interval of the window

  MovingCamera(const PoseTrajectory& world_from_cam, const Shutter& shutter, int height)
      : first_(static_cast<float>(shutter.FirstReadout())),
        per_v_(static_cast<float>(shutter.readout_s / height)),
        exposure_(static_cast<float>(shutter.exposure_s)),
        start_(shutter.WindowStart()) {
    const double span = shutter.WindowEnd() - shutter.WindowStart();
    step_ = span / (kKnots - 1);
    inv_step_ = step_ > 0.0 ? static_cast<float>(1.0 / step_) : 0.0f;
    for (int k = 0; k < kKnots; ++k) {
      const Eigen::Isometry3d pose = world_from_cam.At(start_ + k * step_);
      rotation_[k] = pose.linear().cast<float>();
      origin_[k] = pose.translation().cast<float>();
    }
  }

  // The time of a sample at image row coordinate v, a fraction `xi` through its row's
  // exposure (0: its start, 1: its readout).
  float Time(float v, float xi) const {
    return first_ + per_v_ * (v + 0.5f) - exposure_ * (1.0f - xi);
  }

  // The camera's rotation and centre at time t.
  void Pose(float t, Eigen::Matrix3f& rotation, Eigen::Vector3f& origin) const {
    const float x = std::clamp(static_cast<float>(t - start_) * inv_step_, 0.0f,
                               static_cast<float>(kKnots - 1));
    const int k = std::min(static_cast<int>(x), kKnots - 2);
    const float f = x - static_cast<float>(k);
    rotation = rotation_[k] + f * (rotation_[k + 1] - rotation_[k]);
    origin = origin_[k] + f * (origin_[k + 1] - origin_[k]);
  }

  bool blurs() const { return exposure_ > 0.0f; }

 private:
  float first_, per_v_, exposure_;
  double start_, step_ = 0.0;
  float inv_step_ = 0.0f;
  std::array<Eigen::Matrix3f, kKnots> rotation_;
  std::array<Eigen::Vector3f, kKnots> origin_;
};

// Traces packets of camera rays and shades them. Stateless apart from the shared counters.
class Tracer {
 public:
  Tracer(const World& world, const RayTable& rays, const Eigen::Isometry3d& world_from_cam,
         const ShadingTables& shading, const Lighting& lighting, const RenderOptions& options,
         const MovingCamera* moving = nullptr)
      : world_(world),
        moving_(moving),
        rays_(rays),
        rotation_(world_from_cam.linear().cast<float>()),
        origin_(world_from_cam.translation().cast<float>()),
        shading_(shading),
        lighting_(lighting),
        options_(options),
        linear_(options.photosites.per_pixel > 0) {
    cos_sun_radius_ = std::cos(lighting_.sun_angular_radius);
    sun_shines_ = lighting_.sun_radiance.maxCoeff() > 0.0f;
    floodlights_ = lighting_.floodlights.get();
    if (floodlights_ && floodlights_->lights().empty()) floodlights_ = nullptr;
    // A pixel's angle at the image centre (the textures' footprint): the step between the rays
    // of two neighbouring pixels there.
    if (!shading_.static_texture.empty()) {
      const double u = 0.5 * rays_.width(), v = 0.5 * rays_.height();
      const std::optional<Eigen::Vector3f> a = rays_.Ray(u - 0.5, v), b = rays_.Ray(u + 0.5, v);
      if (a && b) pixel_angle_ = (*b - *a).norm();
    }
    // The sky dome seen by an upward normal: half zenith, half horizon; the ground below.
    ambient_sky_ =
        lighting_.ambient * 0.5f * (SkyGradient(Eigen::Vector3f::UnitZ()) + lighting_.sky_horizon);
    ambient_ground_ = lighting_.ambient * lighting_.ground_below_horizon;
    const Lighting& L = lighting_;
    constants_ = {L.sun_radiance.x(),
                  L.sun_radiance.y(),
                  L.sun_radiance.z(),
                  L.sun_direction.x(),
                  L.sun_direction.y(),
                  L.sun_direction.z(),
                  L.sky_horizon.x(),
                  L.sky_horizon.y(),
                  L.sky_horizon.z(),
                  L.sky_zenith.x(),
                  L.sky_zenith.y(),
                  L.sky_zenith.z(),
                  L.ground_below_horizon.x(),
                  L.ground_below_horizon.y(),
                  L.ground_below_horizon.z(),
                  ambient_sky_.x(),
                  ambient_sky_.y(),
                  ambient_sky_.z(),
                  ambient_ground_.x(),
                  ambient_ground_.y(),
                  ambient_ground_.z(),
                  cos_sun_radius_,
                  options_.exposure,
                  L.draw_sky ? 1.0f : 0.0f,
                  options_.photosites.per_pixel > 0 ? 1.0f : 0.0f};
    if (L.shading == ShadingModel::kPbr) {
      sky_ = L.sky_light ? L.sky_light : BuildSkyLight(L);
      pbr_constants_ = {options_.exposure, L.draw_sky, linear_};
      for (const ShadingMaterial& m : shading_.static_materials) {
        static_pbr_.push_back(PbrSurfaceOf(m));
      }
      for (const auto& table : shading_.car_materials) {
        car_pbr_.emplace_back();
        for (const ShadingMaterial& m : table) car_pbr_.back().push_back(PbrSurfaceOf(m));
      }
    }
  }

  // Traces up to 16 image positions. Lane by lane in structure-of-arrays loops without
  // branches where it can (the compiler vectorises them); the material lookups stay scalar.
  // With a moving camera each lane is traced at its own time (MovingCamera::Time of its v and
  // xi[i]; xi null: mid-exposure) from the camera where it is then.
  // `picks`: floodlights picked per lane (0: options_.light_samples).
  __attribute__((target_clones("avx2", "default"))) void Trace(const float* u, const float* v,
                                                               int n, Sample* out, RayCount& count,
                                                               const float* xi = nullptr,
                                                               int picks = 0) const {
    alignas(64) float cam_x[16] = {}, cam_y[16] = {};
    bool has_ray[16] = {};  // false beyond n
    rays_.Rays(u, v, n, cam_x, cam_y, has_ray);
    RayPacket16 packet;
    if (moving_) {
      SetMovingRays(v, n, cam_x, cam_y, has_ray, xi, packet);
    } else {
      SetRays(cam_x, cam_y, has_ray, packet);
    }
    int active = 0;
    for (int i = 0; i < 16; ++i) active += has_ray[i];
    if (active == 0) {
      for (int i = 0; i < 16; ++i) out[i] = Sample{};
      return;
    }
    HitPacket16 hits;
    world_.Intersect16(packet, hits);

    // The materials of the lanes that hit a surface.
    PacketLanes lanes;
    std::uint32_t material_of[16];
    LookUpMaterials(hits, lanes, material_of);
    // The normal facing the ray, the hit's distance, and a shadow ray towards the sun (its
    // origin lifted off the surface).
    RayPacket16 shadow;
    const Eigen::Vector3f& l = lighting_.sun_direction;
    const float lx = l.x(), ly = l.y(), lz = l.z();
    const bool shadows = options_.shadows && sun_shines_;
    int num_shadow = 0;
    for (int i = 0; i < 16; ++i) {
      const bool hit = hits.car[i] != kNoHit;
      const float dx = packet.dx[i], dy = packet.dy[i], dz = packet.dz[i];
      const float hx = hits.nx[i], hy = hits.ny[i], hz = hits.nz[i];
      const bool flip = hx * dx + hy * dy + hz * dz > 0.0f;  // shade the side the ray sees
      const float nx = hit ? (flip ? -hx : hx) : 0.0f;
      const float ny = hit ? (flip ? -hy : hy) : 0.0f;
      const float nz = hit ? (flip ? -hz : hz) : 1.0f;
      lanes.nx[i] = nx;
      lanes.ny[i] = ny;
      lanes.nz[i] = nz;
      const float t = hit ? hits.t[i] : 0.0f;
      const float dist = t * std::sqrt(dx * dx + dy * dy + dz * dz);
      lanes.dist[i] = dist;
      lanes.surface[i] = hit ? 1.0f : 0.0f;
      const bool cast = shadows && hit && nx * lx + ny * ly + nz * lz > 0.0f;
      const float lift = Lift(dist);
      shadow.valid[i] = cast ? -1 : 0;
      shadow.ox[i] = cast ? packet.ox[i] + t * dx + nx * lift : 0.0f;
      shadow.oy[i] = cast ? packet.oy[i] + t * dy + ny * lift : 0.0f;
      shadow.oz[i] = cast ? packet.oz[i] + t * dz + nz * lift : 0.0f;
      shadow.dx[i] = lx;
      shadow.dy[i] = ly;
      shadow.dz[i] = lz;
      shadow.tnear[i] = 0.0f;
      shadow.tfar[i] = kInf;
      shadow.time[i] = packet.time[i];
      num_shadow += cast;
    }
    bool occluded[16] = {};
    if (num_shadow > 0) world_.Occluded16(shadow, occluded);
    LaneLights spots;
    if (floodlights_) {
      SampleFloodlights(packet, hits, lanes, material_of, u, v, n,
                        picks > 0 ? picks : options_.light_samples, spots, count);
    }
    Occlude(packet, hits, lanes, u, v, n, count);
    alignas(64) float tint[3][16];
    const bool textured = !shading_.static_texture.empty();
    if (textured) Texture(packet, hits, material_of, lanes, tint);
    count.primary += active;
    count.shadow += num_shadow;

    // Shading, lane by lane in structure-of-arrays form (ShadeLanes).
    for (int i = 0; i < 16; ++i) {
      lanes.lit[i] = options_.shadows && occluded[i] ? 0.0f : 1.0f;
      lanes.transmittance[i] =
          lanes.surface[i] > 0.0f ? std::exp(-lighting_.haze_per_m * lanes.dist[i]) : 1.0f;
      lanes.rx[i] = packet.dx[i];
      lanes.ry[i] = packet.dy[i];
      lanes.rz[i] = packet.dz[i];
    }
    alignas(64) float red[16], green[16], blue[16];
    if (sky_) {
      ShadePbr(hits, lanes, material_of, textured ? tint : nullptr, floodlights_ ? &spots : nullptr,
               red, green, blue);
    } else {
      if (textured) {
        for (int i = 0; i < 16; ++i) {
          lanes.ar[i] *= tint[0][i];
          lanes.ag[i] *= tint[1][i];
          lanes.ab[i] *= tint[2][i];
        }
      }
      if (floodlights_) AddFlatFloodlights(spots, lanes);
      ShadeLanes(constants_, lanes, red, green, blue);
    }
    for (int i = 0; i < 16; ++i) {
      Sample& o = out[i];
      const bool valid = packet.valid[i] != 0;
      const bool hit = hits.car[i] != kNoHit;
      o.color = valid ? Eigen::Vector3f(red[i], green[i], blue[i]) : Eigen::Vector3f::Zero();
      // The edge test's luminance in display units either way.
      o.luma = !valid ? 0.0f : linear_ ? ToneMapAces(Luma(o.color)) : Luma(o.color);
      o.depth = hits.t[i];  // +inf where nothing is hit
      o.inv_depth = hit ? 1.0f / hits.t[i] : 0.0f;
      o.key = hit ? (static_cast<std::uint32_t>(hits.car[i] + 2) << 16) | material_of[i] : 0u;
      o.car = static_cast<std::int16_t>(hits.car[i]);
      o.valid = valid;
    }
  }

 public:
  const MovingCamera* moving() const { return moving_; }

 private:
  // The albedo's modulation of each lane by its static surface's texture (1 elsewhere), at the
  // hit's surface coordinates, filtered by the pixel's footprint there: its distance times the
  // pixel's angle, stretched by the grazing angle (at most 20x).
  void Texture(const RayPacket16& packet, const HitPacket16& hits,
               const std::uint32_t material_of[16], const PacketLanes& lanes,
               float tint[3][16]) const {
    for (int i = 0; i < 16; ++i) {
      tint[0][i] = tint[1][i] = tint[2][i] = 1.0f;
      if (hits.car[i] != -1) continue;  // cars and misses
      const auto kind = static_cast<SurfaceTexture>(shading_.static_texture[material_of[i]]);
      if (kind == SurfaceTexture::kNone) continue;
      const Eigen::Vector3d d(packet.dx[i], packet.dy[i], packet.dz[i]);
      const Eigen::Vector3d p =
          Eigen::Vector3d(packet.ox[i], packet.oy[i], packet.oz[i]) + double(hits.t[i]) * d;
      const Eigen::Vector3d n(lanes.nx[i], lanes.ny[i], lanes.nz[i]);
      const double cos_view = std::abs(n.dot(d)) / d.norm();
      const double footprint = lanes.dist[i] * pixel_angle_ / std::max(cos_view, 0.05);
      const Eigen::Vector3f m = TextureModulation(kind, SurfaceUv(p, n), footprint,
                                                  shading_.texture_seed, shading_.texture);
      tint[0][i] = m.x();
      tint[1][i] = m.y();
      tint[2][i] = m.z();
    }
  }

  // The physically based model's shading of the lanes (pbr_shading.h); `tint` (or null) the
  // textures' modulation of the diffuse albedo.
  void ShadePbr(const HitPacket16& hits, const PacketLanes& lanes,
                const std::uint32_t material_of[16], const float (*tint)[16],
                const LaneLights* lights, float* red, float* green, float* blue) const {
    PbrLanes p;
    p.lights = lights;
    p.tinted = tint != nullptr;
    if (tint) {
      for (int c = 0; c < 3; ++c) std::copy(tint[c], tint[c] + 16, p.tint[c]);
    }
    for (int i = 0; i < 16; ++i) {
      p.rx[i] = lanes.rx[i];
      p.ry[i] = lanes.ry[i];
      p.rz[i] = lanes.rz[i];
      p.nx[i] = lanes.nx[i];
      p.ny[i] = lanes.ny[i];
      p.nz[i] = lanes.nz[i];
      p.surface[i] = lanes.surface[i];
      p.lit[i] = lanes.lit[i];
      p.transmittance[i] = lanes.transmittance[i];
      p.emission[0][i] = lanes.er[i];
      p.emission[1][i] = lanes.eg[i];
      p.emission[2][i] = lanes.eb[i];
      p.open[i] = lanes.open[i];
      p.material[i] = PbrMaterialOf(hits, material_of, i);
    }
    ShadePbrLanes(*sky_, pbr_constants_, p, red, green, blue);
  }

  // Ambient occlusion: the share of options_.ao_rays cosine-distributed rays from each hit that
  // leave it unblocked within options_.ao_distance_m (1 everywhere without them), which scales
  // the sky's (and the flat model's ambient) light there. Directions are stratified over the
  // hemisphere, from a hash of the seed and the sample's image position.
  void Occlude(const RayPacket16& packet, const HitPacket16& hits, PacketLanes& lanes,
               const float* u, const float* v, int n, RayCount& count) const {
    for (int i = 0; i < 16; ++i) lanes.open[i] = 1.0f;
    const int rays = options_.ao_rays;
    if (rays == 0) return;
    const int side = static_cast<int>(std::lround(std::sqrt(static_cast<double>(rays))));
    int blocked_count[16] = {};
    static constexpr std::uint64_t kPurpose = PurposeId("render.ao");
    std::uint64_t keys[16] = {};
    for (int i = 0; i < n; ++i) keys[i] = SampleKey(u[i], v[i]);
    for (int k = 0; k < rays; ++k) {
      RayPacket16 ray;
      int cast = 0;
      for (int i = 0; i < 16; ++i) {
        LeaveOut(ray, i, packet.time[i]);
        if (i >= n || hits.car[i] == kNoHit) continue;
        ray.valid[i] = -1;
        ray.tfar[i] = options_.ao_distance_m;
        const Eigen::Vector3f normal(lanes.nx[i], lanes.ny[i], lanes.nz[i]);
        const float t = hits.t[i];
        const Eigen::Vector3f origin =
            Eigen::Vector3f(packet.ox[i], packet.oy[i], packet.oz[i]) +
            t * Eigen::Vector3f(packet.dx[i], packet.dy[i], packet.dz[i]) +
            normal * Lift(lanes.dist[i]);
        // Cosine-distributed: a stratified point on the unit disc lifted onto the hemisphere.
        CounterRng rng(options_.seed, keys[i],
                       HashCombine(kPurpose, static_cast<std::uint64_t>(k)));
        const float a = static_cast<float>(((k % side) + rng.Uniform()) / side);
        const float b = static_cast<float>(((k / side) + rng.Uniform()) / side);
        const float r = std::sqrt(a), phi = 2.0f * std::numbers::pi_v<float> * b;
        const Eigen::Vector3f helper =
            std::abs(normal.z()) < 0.9f ? Eigen::Vector3f::UnitZ() : Eigen::Vector3f::UnitX();
        const Eigen::Vector3f tx = helper.cross(normal).normalized(), ty = normal.cross(tx);
        const Eigen::Vector3f d = r * std::cos(phi) * tx + r * std::sin(phi) * ty +
                                  std::sqrt(std::max(0.0f, 1.0f - a)) * normal;
        ray.ox[i] = origin.x();
        ray.oy[i] = origin.y();
        ray.oz[i] = origin.z();
        ray.dx[i] = d.x();
        ray.dy[i] = d.y();
        ray.dz[i] = d.z();
        ++cast;
      }
      if (cast == 0) break;
      bool blocked[16] = {};
      world_.Occluded16(ray, blocked);
      count.shadow += cast;
      for (int i = 0; i < 16; ++i) blocked_count[i] += blocked[i];
    }
    for (int i = 0; i < n; ++i) lanes.open[i] = 1.0f - static_cast<float>(blocked_count[i]) / rays;
  }

  // Lane i's physically based material, or null where nothing is hit.
  const PbrSurface* PbrMaterialOf(const HitPacket16& hits, const std::uint32_t material_of[16],
                                  int i) const {
    const int car = hits.car[i];
    const int table = car < static_cast<int>(car_pbr_.size()) ? car : 0;
    return car == kNoHit ? nullptr
           : car >= 0    ? &car_pbr_[table][material_of[i]]
                         : &static_pbr_[material_of[i]];
  }

  // The packet's rays from the camera at rest: one origin, one rotation, options_.time_s.
  void SetRays(const float* cam_x, const float* cam_y, const bool* has_ray,
               RayPacket16& packet) const {
    const Eigen::Matrix3f& r = rotation_;
    const float r00 = r(0, 0), r01 = r(0, 1), r02 = r(0, 2);
    const float r10 = r(1, 0), r11 = r(1, 1), r12 = r(1, 2);
    const float r20 = r(2, 0), r21 = r(2, 1), r22 = r(2, 2);
    const float ox = origin_.x(), oy = origin_.y(), oz = origin_.z();
    for (int i = 0; i < 16; ++i) {
      const bool ok = has_ray[i];
      const float x = cam_x[i], y = cam_y[i];
      packet.valid[i] = ok ? -1 : 0;
      packet.ox[i] = ox;
      packet.oy[i] = oy;
      packet.oz[i] = oz;
      packet.dx[i] = ok ? r00 * x + r01 * y + r02 : 0.0f;  // rotation * (x, y, 1)
      packet.dy[i] = ok ? r10 * x + r11 * y + r12 : 0.0f;
      packet.dz[i] = ok ? r20 * x + r21 * y + r22 : 1.0f;
      packet.tnear[i] = 0.0f;
      packet.tfar[i] = kInf;
      packet.time[i] = options_.time_s;
    }
  }

  // The same from a moving camera: each lane at its own time and the camera's pose then.
  void SetMovingRays(const float* v, int n, const float* cam_x, const float* cam_y,
                     const bool* has_ray, const float* xi, RayPacket16& packet) const {
    for (int i = 0; i < 16; ++i) {
      const bool ok = has_ray[i];
      const float t = i < n ? moving_->Time(v[i], xi ? xi[i] : 0.5f) : 0.0f;
      Eigen::Matrix3f r;
      Eigen::Vector3f o;
      moving_->Pose(t, r, o);
      const float x = cam_x[i], y = cam_y[i];
      packet.valid[i] = ok ? -1 : 0;
      packet.ox[i] = o.x();
      packet.oy[i] = o.y();
      packet.oz[i] = o.z();
      packet.dx[i] = ok ? r(0, 0) * x + r(0, 1) * y + r(0, 2) : 0.0f;
      packet.dy[i] = ok ? r(1, 0) * x + r(1, 1) * y + r(1, 2) : 0.0f;
      packet.dz[i] = ok ? r(2, 0) * x + r(2, 1) * y + r(2, 2) : 1.0f;
      packet.tnear[i] = 0.0f;
      packet.tfar[i] = kInf;
      packet.time[i] = t;
    }
  }

  // Each lane's material: its index into its table (material_of), and its albedo and
  // specular parameters in `lanes` (zero albedo where nothing is hit).
  void LookUpMaterials(const HitPacket16& hits, PacketLanes& lanes,
                       std::uint32_t material_of[16]) const {
    for (int i = 0; i < 16; ++i) {
      material_of[i] = 0;
      lanes.ar[i] = lanes.ag[i] = lanes.ab[i] = lanes.spec[i] = 0.0f;
      lanes.er[i] = lanes.eg[i] = lanes.eb[i] = 0.0f;
      lanes.shin[i] = 1.0f;
      const int car = hits.car[i];  // kNoHit also where the lane has no ray
      if (car == kNoHit) continue;
      const ShadingMaterial* material;
      if (car >= 0) {
        const auto& table = car < static_cast<int>(shading_.car_materials.size())
                                ? shading_.car_materials[car]
                                : shading_.car_materials[0];
        material_of[i] = shading_.car_triangle_material[hits.primitive[i]];
        material = &table[material_of[i]];
      } else {
        material_of[i] = shading_.static_triangle_material[hits.primitive[i]];
        material = &shading_.static_materials[material_of[i]];
      }
      lanes.ar[i] = material->albedo.x();
      lanes.ag[i] = material->albedo.y();
      lanes.ab[i] = material->albedo.z();
      lanes.spec[i] = material->specular;
      lanes.shin[i] = material->shininess;
      if (!material->night_only || lighting_.night) {
        lanes.er[i] = material->emission.x();
        lanes.eg[i] = material->emission.y();
        lanes.eb[i] = material->emission.z();
      }
    }
  }

  // Picks `picks` floodlights for each lane that hits a surface, with a shadow
  // ray to each. The light hierarchy gives the lights that may reach the packet's hit points
  // (LightSampler::LightsReaching, once per packet); at each point a light is picked with the
  // probability of its share of their unshadowed reflected light there (luminance: the
  // irradiance times the flat model's lobes exactly, or under the physically based model its
  // diffuse albedo plus the GGX specular and coat lobes without their masking, which only
  // overestimates them), by stratified numbers of a hash of the seed and the lane's image
  // position. So a point that sees every light it picks gets nearly its exact light: the
  // noise is that of the shadows, and glints of a far light on the paint are not fireflies.
  void SampleFloodlights(const RayPacket16& packet, const HitPacket16& hits,
                         const PacketLanes& lanes, const std::uint32_t material_of[16],
                         const float* u, const float* v, int n, int picks, LaneLights& out,
                         RayCount& count) const {
    out.count = picks;
    RayPacket16 rays[kMaxLightSamples];
    for (int k = 0; k < picks; ++k) {
      for (int i = 0; i < 16; ++i) {
        out.dx[k][i] = out.dy[k][i] = out.dz[k][i] = 0.0f;
        out.r[k][i] = out.g[k][i] = out.b[k][i] = 0.0f;
        LeaveOut(rays[k], i, packet.time[i]);
      }
    }
    Eigen::Vector3f points[16];
    Eigen::AlignedBox3f region;
    for (int i = 0; i < n; ++i) {
      if (hits.car[i] == kNoHit) continue;
      points[i] = Eigen::Vector3f(packet.ox[i], packet.oy[i], packet.oz[i]) +
                  hits.t[i] * Eigen::Vector3f(packet.dx[i], packet.dy[i], packet.dz[i]);
      region.extend(points[i]);
    }
    thread_local ReachingLights reaching;
    thread_local std::vector<float> share;
    const std::vector<SpotLight>& lights = floodlights_->lights();
    if (region.isEmpty()) return;
    floodlights_->LightsReaching(region, reaching.index);
    reaching.Gather(lights);
    if (reaching.index.empty()) return;
    const std::size_t num = reaching.index.size();
    PickLobes lobes;
    Eigen::Vector3f origins[16];
    float lift[16];
    for (int i = 0; i < 16; ++i) {
      const bool hit = i < n && hits.car[i] != kNoHit;
      const Eigen::Vector3f normal(lanes.nx[i], lanes.ny[i], lanes.nz[i]);
      lift[i] = Lift(lanes.dist[i]);
      origins[i] = hit ? Eigen::Vector3f(points[i] + normal * lift[i]) : Eigen::Vector3f::Zero();
      const Eigen::Vector3f view =
          hit ? Eigen::Vector3f(
                    -Eigen::Vector3f(packet.dx[i], packet.dy[i], packet.dz[i]).normalized())
              : Eigen::Vector3f::UnitZ();
      const Eigen::Vector3f at = hit ? points[i] : Eigen::Vector3f::Zero();
      lobes.ox[i] = at.x(), lobes.oy[i] = at.y(), lobes.oz[i] = at.z();
      lobes.nx[i] = normal.x(), lobes.ny[i] = normal.y(), lobes.nz[i] = normal.z();
      lobes.vx[i] = view.x(), lobes.vy[i] = view.y(), lobes.vz[i] = view.z();
      lobes.mu_o[i] = std::max(normal.dot(view), 1e-4f);
      const PbrSurface* pbr = hit && sky_ ? PbrMaterialOf(hits, material_of, i) : nullptr;
      lobes.pbr[i] = pbr ? 1.0f : 0.0f;
      lobes.albedo[i] = !hit  ? 0.0f
                        : pbr ? Luma(pbr->diffuse) * std::numbers::inv_pi_v<float>
                              : Luma(Eigen::Vector3f(lanes.ar[i], lanes.ag[i], lanes.ab[i]));
      lobes.spec[i] = pbr ? 0.0f : lanes.spec[i];
      lobes.shininess[i] = pbr ? 1.0f : lanes.shin[i];
      lobes.f0[i] = pbr ? Luma(pbr->f0) : 0.0f;
      lobes.a2[i] = pbr ? pbr->alpha * pbr->alpha : 1.0f;
      lobes.coat[i] = pbr ? pbr->clearcoat : 0.0f;
      lobes.c2[i] = pbr ? pbr->coat_alpha * pbr->coat_alpha : 1.0f;
    }
    share.resize(16 * num);
    PickWeights(reaching, lobes, share.data());
    int cast[kMaxLightSamples] = {};
    thread_local std::vector<float> cdf;
    cdf.resize(num);
    for (int i = 0; i < n; ++i) {
      if (hits.car[i] == kNoHit) continue;
      const Eigen::Vector3f& origin = origins[i];
      float total = 0.0f;
      for (std::size_t j = 0; j < num; ++j) {
        total += share[16 * j + static_cast<std::size_t>(i)];
        cdf[j] = total;
      }
      if (!(total > 0.0f)) continue;
      const std::uint64_t key = SampleKey(u[i], v[i]);
      static constexpr std::uint64_t kPurpose = PurposeId("render.floodlight");
      CounterRng rng(options_.seed, key, kPurpose);
      std::size_t previous = num;  // the last pick's light, and the pick it went into
      int previous_k = -1;
      for (int k = 0; k < picks; ++k) {
        const float x = static_cast<float>((k + rng.Uniform()) / picks) * total;
        const std::size_t j = std::min<std::size_t>(
            std::upper_bound(cdf.begin(), cdf.end(), x) - cdf.begin(), num - 1);
        const float below = j > 0 ? cdf[j - 1] : 0.0f;
        const float pdf = (cdf[j] - below) / total;
        if (!(pdf > 0.0f)) continue;
        // The light at the surface point; its shadow ray from the point lifted off it.
        const SpotLight& light = lights[static_cast<std::size_t>(reaching.index[j])];
        const Eigen::Vector3f to_light = light.position - points[i];
        const float dist2 = to_light.squaredNorm();
        const float dist = std::sqrt(dist2);
        const Eigen::Vector3f l = to_light / dist;
        const Eigen::Vector3f e = light.IntensityToward(-l) / (dist2 * pdf * picks);
        // The strata come in order, so a light picked twice is picked in a row: its second
        // pick adds to the first (the same light, the same shadow ray: the same sum).
        if (j == previous) {
          out.r[previous_k][i] += e.x();
          out.g[previous_k][i] += e.y();
          out.b[previous_k][i] += e.z();
          continue;
        }
        out.dx[k][i] = l.x();
        out.dy[k][i] = l.y();
        out.dz[k][i] = l.z();
        out.r[k][i] = e.x();
        out.g[k][i] = e.y();
        out.b[k][i] = e.z();
        RayPacket16& ray = rays[k];
        ray.valid[i] = -1;
        ray.ox[i] = origin.x();
        ray.oy[i] = origin.y();
        ray.oz[i] = origin.z();
        // Along l from the lifted origin: it passes the light within the lift (2 mm at 20 m).
        ray.dx[i] = l.x();
        ray.dy[i] = l.y();
        ray.dz[i] = l.z();
        ray.tfar[i] = std::max(dist - lift[i] - kFloodlightClearance, 0.0f);
        ++cast[k];
        previous = j;
        previous_k = k;
      }
    }
    for (int k = 0; k < picks; ++k) {
      if (cast[k] == 0) continue;
      bool blocked[16] = {};
      world_.Occluded16(rays[k], blocked);
      count.shadow += cast[k];
      for (int i = 0; i < 16; ++i) {
        if (!blocked[i]) continue;
        out.r[k][i] = out.g[k][i] = out.b[k][i] = 0.0f;
      }
    }
  }

  // The flat model's share of the floodlights, into lanes.er/eg/eb: each pick as the sun (its
  // irradiance over pi in place of the sun's radiance), Lambert and the Blinn-Phong lobe.
  static void AddFlatFloodlights(const LaneLights& spots, PacketLanes& lanes) {
    constexpr float kInvPi = std::numbers::inv_pi_v<float>;
    for (int i = 0; i < 16; ++i) {
      if (lanes.surface[i] == 0.0f) continue;
      const Eigen::Vector3f n(lanes.nx[i], lanes.ny[i], lanes.nz[i]);
      const Eigen::Vector3f d = Eigen::Vector3f(lanes.rx[i], lanes.ry[i], lanes.rz[i]).normalized();
      const Eigen::Vector3f albedo(lanes.ar[i], lanes.ag[i], lanes.ab[i]);
      for (int k = 0; k < spots.count; ++k) {
        const Eigen::Vector3f e(spots.r[k][i], spots.g[k][i], spots.b[k][i]);
        if (e.isZero()) continue;
        const Eigen::Vector3f l(spots.dx[k][i], spots.dy[k][i], spots.dz[k][i]);
        const float n_dot_l = std::max(n.dot(l), 0.0f);
        const Eigen::Vector3f h = (l - d).normalized();
        const float x = std::max(n.dot(h), 0.0f);
        const float highlight = FlatHighlight(lanes.spec[i], lanes.shin[i], x);
        const Eigen::Vector3f c =
            (albedo + Eigen::Vector3f::Constant(highlight)).cwiseProduct(e) * (n_dot_l * kInvPi);
        lanes.er[i] += c.x();
        lanes.eg[i] += c.y();
        lanes.eb[i] += c.z();
      }
    }
  }

  Eigen::Vector3f SkyGradient(const Eigen::Vector3f& d) const {
    const float up = std::max(d.z(), 0.0f);
    const float w = std::sqrt(up);
    return lighting_.sky_horizon * (1.0f - w) + lighting_.sky_zenith * w;
  }

  const World& world_;
  const MovingCamera* moving_;  // null: at rest, at options_.time_s
  const RayTable& rays_;
  Eigen::Matrix3f rotation_;
  Eigen::Vector3f origin_;
  const ShadingTables& shading_;
  const Lighting& lighting_;
  const RenderOptions& options_;
  bool linear_;  // photosites: linear samples
  float cos_sun_radius_ = 1.0f;
  double pixel_angle_ = 0.0;  // rad, with textures
  Eigen::Vector3f ambient_sky_;
  Eigen::Vector3f ambient_ground_;
  ShadingConstants constants_;
  bool sun_shines_ = true;                     // false: no sun, no shadow rays to it
  const LightSampler* floodlights_ = nullptr;  // Lighting::floodlights, or none
  // The physically based model's (null sky_: the flat model).
  std::shared_ptr<const SkyLight> sky_;
  PbrConstants pbr_constants_;
  std::vector<PbrSurface> static_pbr_;
  std::vector<std::vector<PbrSurface>> car_pbr_;
};

// The fractions through the exposure of a pixel's n samples under motion blur: stratified,
// one per n-th of the exposure, the strata shuffled over the samples (so that time does not
// follow the samples' stratified positions), jittered within each.
void StratifiedSampleTimes(int n, std::uint64_t seed, std::uint64_t pixel, float* xi) {
  CounterRng rng(seed, pixel, "render.time");
  int strata[kMaxSpp];
  for (int k = 0; k < n; ++k) strata[k] = k;
  for (int k = n - 1; k > 0; --k) {
    const int j = std::min(k, static_cast<int>(rng.Uniform() * (k + 1)));
    std::swap(strata[k], strata[j]);
  }
  for (int k = 0; k < n; ++k) xi[k] = static_cast<float>((strata[k] + rng.Uniform()) / n);
}

// Averages `n` samples of one pixel, traced 16 at a time.
Eigen::Vector3f SuperSample(const Tracer& tracer, int x, int y, int n, std::uint64_t seed,
                            std::uint64_t pixel, RayCount& count) {
  float u[kMaxSpp], v[kMaxSpp], xi[kMaxSpp];
  StratifiedSamplePositions(x, y, n, seed, pixel, u, v);
  const bool blur = tracer.moving() && tracer.moving()->blurs();
  if (blur) StratifiedSampleTimes(n, seed, pixel, xi);
  Eigen::Vector3f sum = Eigen::Vector3f::Zero();
  int valid = 0;
  Sample samples[16];
  for (int start = 0; start < n; start += 16) {
    const int lanes = std::min(16, n - start);
    // One floodlight a sample: the pixel's n samples pick n.
    tracer.Trace(&u[start], &v[start], lanes, samples, count, blur ? &xi[start] : nullptr, 1);
    for (int i = 0; i < lanes; ++i) {
      if (!samples[i].valid) continue;
      sum += samples[i].color;
      ++valid;
    }
  }
  return valid > 0 ? Eigen::Vector3f(sum / static_cast<float>(valid)) : Eigen::Vector3f::Zero();
}

}  // namespace

ShadingMaterial ShadingMaterial::FromPbr(const Eigen::Vector3f& base_color, float f0,
                                         float roughness, float metallic) {
  ShadingMaterial m;
  const float r = std::clamp(roughness, 0.02f, 1.0f);
  m.base_color = base_color;
  m.metallic = metallic;
  m.roughness = roughness;
  m.f0 = f0;
  m.albedo = base_color * (1.0f - 0.5f * metallic);
  m.specular = (f0 + (0.5f - f0) * metallic) * (1.0f - r) * 4.0f;
  m.shininess = std::clamp(2.0f / (r * r * r * r) - 2.0f, 2.0f, 2000.0f);
  return m;
}

ShadingMaterial ShadingMaterial::FromMetallicRoughness(const Eigen::Vector3f& base_color,
                                                       float metallic, float roughness) {
  return FromPbr(base_color, 0.04f, roughness, metallic);
}

void Lighting::Check() const {
  if (!(std::abs(sun_direction.norm() - 1.0f) < 1e-3f)) {
    throw std::invalid_argument("Lighting: sun_direction must be a unit vector");
  }
  if (!(haze_per_m >= 0.0f) || !(ambient >= 0.0f) || !(sun_angular_radius > 0.0f)) {
    throw std::invalid_argument("Lighting: haze, ambient and sun radius must be non-negative");
  }
  if (sky_model == SkyModel::kPreetham && !(turbidity >= 2.0f && turbidity <= 10.0f)) {
    throw std::invalid_argument("Lighting: turbidity must be within [2, 10]");
  }
}

void PhotositeOptions::Check() const {
  if (per_pixel < 0 || per_pixel > 2) throw OptionError("per_pixel", "must be 0, 1 or 2");
  if (!(red_magnification > 0.5f && red_magnification < 2.0f)) {
    throw OptionError("red_magnification", "must be within (0.5, 2)");
  }
  if (!(blue_magnification > 0.5f && blue_magnification < 2.0f)) {
    throw OptionError("blue_magnification", "must be within (0.5, 2)");
  }
  if (!(psf_sigma_px >= 0.0f && psf_sigma_px <= 20.0f)) {
    throw OptionError("psf_sigma_px", "must be within [0, 20]");
  }
}

void RenderOptions::Check() const {
  photosites.Check();
  if (spp < 1 || SquareRoot(spp) < 0) throw OptionError("spp", "must be a square (1, 4, 9, ...)");
  if (edge_spp < 1 || SquareRoot(edge_spp) < 0) {
    throw OptionError("edge_spp", "must be a square (1, 4, 9, ...)");
  }
  if (!(exposure > 0.0f)) throw OptionError("exposure", "must be positive");
  if (!(edge_luminance >= 0.0f)) throw OptionError("edge_luminance", "must be non-negative");
  if (!(edge_depth >= 0.0f)) throw OptionError("edge_depth", "must be non-negative");
  if (!std::isfinite(time_s)) throw OptionError("time_s", "must be finite");
  if (ao_rays < 0 || ao_rays > 16 || (ao_rays > 0 && SquareRoot(ao_rays) < 0)) {
    throw OptionError("ao_rays", "must be 0, 1, 4, 9 or 16");
  }
  if (!(ao_distance_m > 0.0f && ao_distance_m <= 100.0f)) {
    throw OptionError("ao_distance_m", "must be within (0, 100]");
  }
  if (light_samples < 1 || light_samples > kMaxLightSamples) {
    throw OptionError("light_samples",
                      "must be within [1, " + std::to_string(kMaxLightSamples) + "]");
  }
}

RenderResult Render(const World& world, const RayTable& rays,
                    const Eigen::Isometry3d& world_from_cam, const ShadingTables& shading,
                    const Lighting& lighting, const RenderOptions& options) {
  RenderResult result;
  RenderInto(world, rays, world_from_cam, shading, lighting, options, result);
  return result;
}

namespace {

// What the edge test reads of each centre sample, packed (it reads 9 neighbours per pixel):
// the surface key with the top bit set where there is no ray, luma, inverse depth.
struct EdgeInfo {
  std::uint32_t key;
  float luma;
  float inv_depth;
};

// Pass 1: the centre of every pixel, 4x4 pixels per packet, 16x16-pixel tiles, into `centre`
// and `edge_info` (w x h, every entry overwritten).
// Under motion blur each centre is traced at a random instant of its exposure (seeded per
// pixel), so that a moving object's streak shows in the edge test.
void TraceCentres(const Tracer& tracer, int w, int h, std::uint64_t seed,
                  std::vector<Sample>& centre, std::vector<EdgeInfo>& edge_info,
                  RayCounters& counters) {
  const bool blur = tracer.moving() && tracer.moving()->blurs();
  const int tiles_x = (w + kTile - 1) / kTile;
  const int tiles_y = (h + kTile - 1) / kTile;
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles_x * tiles_y), [&](const auto& range) {
    RayCount count;
    for (int tile = range.begin(); tile != range.end(); ++tile) {
      const int x0 = (tile % tiles_x) * kTile;
      const int y0 = (tile / tiles_x) * kTile;
      for (int by = y0; by < std::min(y0 + kTile, h); by += 4) {
        for (int bx = x0; bx < std::min(x0 + kTile, w); bx += 4) {
          float u[16], v[16], xi[16];
          int px[16], py[16];
          int n = 0;
          for (int j = 0; j < 4; ++j) {
            for (int i = 0; i < 4; ++i) {
              if (bx + i >= w || by + j >= h) continue;
              px[n] = bx + i;
              py[n] = by + j;
              u[n] = static_cast<float>(bx + i);
              v[n] = static_cast<float>(by + j);
              if (blur) {
                xi[n] = static_cast<float>(
                    CounterRng(seed, static_cast<std::uint64_t>(by + j) * w + bx + i,
                               "render.time.centre")
                        .Uniform());
              }
              ++n;
            }
          }
          Sample samples[16];
          tracer.Trace(u, v, n, samples, count, blur ? xi : nullptr);
          for (int k = 0; k < n; ++k) {
            const std::size_t p = static_cast<std::size_t>(py[k]) * w + px[k];
            const Sample& c = samples[k];
            centre[p] = c;
            edge_info[p] = {c.key | (c.valid ? 0u : 0x80000000u), c.luma, c.inv_depth};
          }
        }
      }
    }
    counters.Add(count);
  });
}

// The edge test of pass 2. An edge: another object or material, or a luminance step, among
// the 8 neighbours; or a depth discontinuity or crease. On a plane the inverse depth is affine
// in the image, so a smooth surface seen at a grazing angle (the road towards the horizon) is
// not an edge however fast its depth grows: the test is the second difference of inverse
// depth across the pixel, along the 4 directions.
class EdgeTest {
 public:
  EdgeTest(const std::vector<EdgeInfo>& info, int w, int h, const RenderOptions& options)
      : info_(info),
        w_(w),
        h_(h),
        luminance_edges_(options.edge_luminance > 0.0f),
        edge_luminance_(options.edge_luminance),
        edge_depth_(options.edge_depth) {}

  bool operator()(int x, int y) const {
    return y > 0 && y < h_ - 1 && x > 0 && x < w_ - 1 ? Interior(x, y) : Border(x, y);
  }

 private:
  // Any pixel, with bounds checks.
  bool Border(int x, int y) const {
    const EdgeInfo& c = info_[static_cast<std::size_t>(y) * w_ + x];
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const int nx = x + dx;
        const int ny = y + dy;
        if ((dx == 0 && dy == 0) || nx < 0 || ny < 0 || nx >= w_ || ny >= h_) continue;
        const EdgeInfo& s = info_[static_cast<std::size_t>(ny) * w_ + nx];
        if (s.key != c.key) return true;  // another surface, or a ray against none
        if (luminance_edges_ && std::abs(s.luma - c.luma) > edge_luminance_) return true;
      }
    }
    // No surface (inverse depth 0: nothing hit), or the image border: no depth test.
    if (c.inv_depth == 0.0f || x == 0 || y == 0 || x == w_ - 1 || y == h_ - 1) return false;
    const float inv = c.inv_depth;
    const float limit = edge_depth_ * inv;
    constexpr int kDirections[4][2] = {{1, 0}, {0, 1}, {1, 1}, {1, -1}};
    for (const auto& d : kDirections) {
      const EdgeInfo& a = info_[static_cast<std::size_t>(y + d[1]) * w_ + x + d[0]];
      const EdgeInfo& b = info_[static_cast<std::size_t>(y - d[1]) * w_ + x - d[0]];
      if (std::abs(2.0f * inv - a.inv_depth - b.inv_depth) > limit) return true;
    }
    return false;
  }

  // An interior pixel, on three row pointers (no bounds checks).
  bool Interior(int x, int y) const {
    const EdgeInfo* const row = &info_[static_cast<std::size_t>(y) * w_ + x];
    const EdgeInfo* const above = row - w_;
    const EdgeInfo* const below = row + w_;
    const std::uint32_t key = row->key;
    const bool other_key = (above[-1].key ^ key) | (above[0].key ^ key) | (above[1].key ^ key) |
                           (row[-1].key ^ key) | (row[1].key ^ key) | (below[-1].key ^ key) |
                           (below[0].key ^ key) | (below[1].key ^ key);
    if (other_key) return true;  // another surface, or a ray against none
    if (luminance_edges_) {
      const float l = row->luma, t = edge_luminance_;
      for (const EdgeInfo* n :
           {above - 1, above, above + 1, row - 1, row + 1, below - 1, below, below + 1}) {
        if (std::abs(n->luma - l) > t) return true;
      }
    }
    const float inv = row->inv_depth;
    if (inv == 0.0f) return false;  // no surface: no depth test
    const float limit = edge_depth_ * inv;
    return std::abs(2.0f * inv - row[1].inv_depth - row[-1].inv_depth) > limit ||
           std::abs(2.0f * inv - below[0].inv_depth - above[0].inv_depth) > limit ||
           std::abs(2.0f * inv - below[1].inv_depth - above[-1].inv_depth) > limit ||
           std::abs(2.0f * inv - above[1].inv_depth - below[-1].inv_depth) > limit;
  }

  const std::vector<EdgeInfo>& info_;
  int w_, h_;
  bool luminance_edges_;
  float edge_luminance_, edge_depth_;
};

// The columns of row y inside a supersample box (grown by a pixel), as [x0, x1].
void SupersampleSpans(const RenderOptions& options, int y, int w,
                      std::vector<std::array<int, 2>>& spans) {
  spans.clear();
  for (const auto& b : options.supersample_boxes) {
    if (!(y >= b[1] - 1.0 && y <= b[3] + 1.0)) continue;
    const double x0 = std::max(std::ceil(b[0] - 1.0), -1.0);
    const double x1 = std::min(std::floor(b[2] + 1.0), static_cast<double>(w));
    if (x0 <= x1) spans.push_back({static_cast<int>(x0), static_cast<int>(x1)});
  }
}

// The photosites of one image row (PhotositeOptions): their samples queued and traced 16 at a
// time, whichever pixels they belong to, and averaged per photosite into the mosaic's rows.
class PhotositeRow {
 public:
  PhotositeRow(const Tracer& tracer, const PhotositeOptions& options, std::uint64_t seed,
               Image<float>& mosaic, RayCount& count)
      : tracer_(tracer),
        o_(options),
        p_(options.per_pixel),
        mosaic_(mosaic),
        seed_(seed),
        count_(count),
        blur_(tracer.moving() && tracer.moving()->blurs()),
        sum_(static_cast<std::size_t>(p_) * mosaic.width),
        hits_(sum_.size()) {}

  void Start(int y) {
    y_ = y;
    std::fill(sum_.begin(), sum_.end(), 0.0f);
    std::fill(hits_.begin(), hits_.end(), 0);
  }

  // Pixel x of the row, which gets n samples; `centre` is its centre sample.
  void AddPixel(int x, int n, const Sample& centre) {
    const int m = SquareRoot(n);
    const int per_site = n == 1 ? 0 : std::max(1, m / p_);  // 0: at the centre
    for (int j = 0; j < p_; ++j) {
      for (int i = 0; i < p_; ++i) {
        const int col = p_ * x + i, row = p_ * y_ + j;
        const int slot = j * mosaic_.width + col;
        const int colour = MosaicColour(col, row);
        const float mag = colour == 0   ? o_.red_magnification
                          : colour == 2 ? o_.blue_magnification
                                        : 1.0f;
        const std::uint64_t site = static_cast<std::uint64_t>(row) * mosaic_.width + col;
        if (per_site == 0) {
          if (p_ == 1 && mag == 1.0f) {  // the pixel's centre is the photosite's
            sum_[slot] = centre.valid ? centre.color[colour] : 0.0f;
            hits_[slot] = centre.valid ? 1 : 0;
            continue;
          }
          const float xi =
              blur_ ? static_cast<float>(CounterRng(seed_, site, "render.time.site").Uniform())
                    : 0.5f;
          Push(x + (i + 0.5f) / p_ - 0.5f, y_ + (j + 0.5f) / p_ - 0.5f, mag, xi, slot, colour);
          continue;
        }
        const int k = per_site * per_site;
        // The PSF's displacements, two deviates per draw.
        std::optional<CounterRng> psf;
        std::uint64_t psf_bits = 0;
        int psf_left = 0;
        auto blur = [&](float& u, float& v) {
          if (o_.psf_sigma_px == 0.0f) return;
          if (!psf) psf.emplace(seed_, site, "render.psf");
          if (psf_left == 0) {
            psf_bits = psf->Bits();
            psf_left = 2;
          }
          u += o_.psf_sigma_px * NormalFromBits(static_cast<std::uint16_t>(psf_bits));
          v += o_.psf_sigma_px * NormalFromBits(static_cast<std::uint16_t>(psf_bits >> 16));
          psf_bits >>= 32;
          --psf_left;
        };
        float xi[kMaxSpp];
        if (blur_) StratifiedSampleTimes(k, seed_, site, xi);
        CounterRng rng(seed_, site, "render.aa.site");
        for (int b = 0; b < per_site; ++b) {
          for (int a = 0; a < per_site; ++a) {
            float u = static_cast<float>(x - 0.5 + (i + (a + rng.Uniform()) / per_site) / p_);
            float v = static_cast<float>(y_ - 0.5 + (j + (b + rng.Uniform()) / per_site) / p_);
            blur(u, v);
            Push(u, v, mag, blur_ ? xi[b * per_site + a] : 0.5f, slot, colour);
          }
        }
      }
    }
  }

  // Traces what is queued and writes the row's photosites.
  void Finish() {
    Flush();
    for (int j = 0; j < p_; ++j) {
      float* out = &mosaic_.data[static_cast<std::size_t>(p_ * y_ + j) * mosaic_.width];
      const float* sum = &sum_[static_cast<std::size_t>(j) * mosaic_.width];
      const int* hits = &hits_[static_cast<std::size_t>(j) * mosaic_.width];
      for (int col = 0; col < mosaic_.width; ++col) {
        out[col] = hits[col] > 0 ? sum[col] / static_cast<float>(hits[col]) : 0.0f;
      }
    }
  }

 private:
  void Push(float u, float v, float magnification, float xi, int slot, int colour) {
    u_[queued_] = o_.cx + (u - o_.cx) * magnification;
    v_[queued_] = o_.cy + (v - o_.cy) * magnification;
    xi_[queued_] = xi;
    slot_[queued_] = slot;
    colour_[queued_] = colour;
    if (++queued_ == 16) Flush();
  }

  void Flush() {
    if (queued_ == 0) return;
    Sample samples[16];
    tracer_.Trace(u_, v_, queued_, samples, count_, blur_ ? xi_ : nullptr);
    for (int k = 0; k < queued_; ++k) {
      if (!samples[k].valid) continue;
      sum_[slot_[k]] += samples[k].color[colour_[k]];
      ++hits_[slot_[k]];
    }
    queued_ = 0;
  }

  const Tracer& tracer_;
  const PhotositeOptions& o_;
  int p_;
  Image<float>& mosaic_;
  std::uint64_t seed_;
  RayCount& count_;
  bool blur_;
  int y_ = 0;
  std::vector<float> sum_;  // p rows of the mosaic
  std::vector<int> hits_;
  float u_[16], v_[16], xi_[16];
  int slot_[16], colour_[16];
  int queued_ = 0;
};

// Pass 2: every pixel's depth and id from its centre sample, and its colour from the centre
// alone or, at edges and in supersample boxes, from edge_spp samples; with photosites, its
// photosites' values instead (PhotositeRow).
void ShadePixels(const Tracer& tracer, const std::vector<Sample>& centre, const EdgeTest& is_edge,
                 const RenderOptions& options, RenderResult& result, RayCounters& counters) {
  const int w = result.depth.width, h = result.depth.height;
  const SrgbQuantizer& quantize = SrgbQuantizer::Get();
  const bool sites = options.photosites.per_pixel > 0;
  std::atomic<std::uint64_t> edge_pixels{0};
  std::atomic<std::uint64_t> invalid_pixels{0};
  tbb::parallel_for(
      tbb::blocked_range<int>(0, h, 4),
      [&](const auto& range) {
        RayCount count;
        std::uint64_t edges = 0, invalid = 0;
        std::vector<std::array<int, 2>> spans;
        std::optional<PhotositeRow> site_row;
        if (sites) site_row.emplace(tracer, options.photosites, options.seed, result.mosaic, count);
        for (int y = range.begin(); y != range.end(); ++y) {
          SupersampleSpans(options, y, w, spans);
          if (sites) site_row->Start(y);
          const std::size_t row = static_cast<std::size_t>(y) * w;
          const Sample* const centre_row = &centre[row];
          float* const depth_row = &result.depth.data[row];
          std::uint16_t* const id_row = &result.ids.data[row];
          std::uint16_t* const samples_row = &result.samples.data[row];
          std::uint8_t* const rgb_row = &result.rgb.data[3 * row];
          for (int x = 0; x < w; ++x) {
            const Sample& c = centre_row[x];
            invalid += !c.valid;
            depth_row[x] = c.depth;
            id_row[x] = c.car >= 0 ? static_cast<std::uint16_t>(c.car + 1) : 0;
            int n = options.spp;
            if (!options.adaptive) {
              n = options.edge_spp;
            } else {
              bool edge = false;
              for (const auto& span : spans) edge |= x >= span[0] && x <= span[1];
              if (edge || is_edge(x, y)) {
                n = options.edge_spp;
                ++edges;
              }
            }
            samples_row[x] = static_cast<std::uint16_t>(n);
            if (sites) {
              site_row->AddPixel(x, n, c);
              continue;
            }
            const Eigen::Vector3f color =
                n == 1 ? c.color : SuperSample(tracer, x, y, n, options.seed, row + x, count);
            rgb_row[3 * x] = quantize(color[0]);
            rgb_row[3 * x + 1] = quantize(color[1]);
            rgb_row[3 * x + 2] = quantize(color[2]);
          }
          if (sites) site_row->Finish();
        }
        counters.Add(count);
        edge_pixels.fetch_add(edges, std::memory_order_relaxed);
        invalid_pixels.fetch_add(invalid, std::memory_order_relaxed);
      },
      tbb::simple_partitioner());
  result.stats.edge_pixels = edge_pixels.load();
  result.stats.invalid_pixels = invalid_pixels.load();
}

}  // namespace

std::uint64_t RenderBytesPerPixel() {
  return sizeof(Sample) + sizeof(EdgeInfo) + 3 * sizeof(std::uint8_t) + sizeof(float) +
         2 * sizeof(std::uint16_t);
}

namespace {

void RenderWith(const World& world, const RayTable& rays, const Eigen::Isometry3d& world_from_cam,
                const MovingCamera* moving, const ShadingTables& shading, const Lighting& lighting,
                const RenderOptions& options, RenderResult& result) {
  options.Check();
  lighting.Check();
  if (shading.car_materials.empty() && world.num_cars() > 0) {
    throw std::invalid_argument("Render: no car materials");
  }
  const int w = rays.width();
  const int h = rays.height();
  RayCounters counters;
  const Tracer tracer(world, rays, world_from_cam, shading, lighting, options, moving);
  // The buffers are kept between frames (every entry is overwritten), so a frame loop does
  // not pay for fresh pages each time. Named references: the worker threads must all use the
  // calling thread's buffers.
  static thread_local std::vector<Sample> centre_scratch;
  static thread_local std::vector<EdgeInfo> edge_scratch;
  std::vector<Sample>& centre = centre_scratch;
  std::vector<EdgeInfo>& edge_info = edge_scratch;
  centre.resize(static_cast<std::size_t>(w) * h);
  edge_info.resize(static_cast<std::size_t>(w) * h);
  TraceCentres(tracer, w, h, options.seed, centre, edge_info, counters);

  if (result.rgb.width != w || result.rgb.height != h || result.rgb.channels != 3) {
    result.rgb = Image<std::uint8_t>(w, h, 3);
    result.depth = Image<float>(w, h, 1);
    result.ids = Image<std::uint16_t>(w, h, 1);
    result.samples = Image<std::uint16_t>(w, h, 1);
  }
  const int p = options.photosites.per_pixel;
  if (p > 0 && (result.mosaic.width != p * w || result.mosaic.height != p * h)) {
    result.mosaic = Image<float>(p * w, p * h, 1);
  }
  ShadePixels(tracer, centre, EdgeTest(edge_info, w, h, options), options, result, counters);
  result.stats.primary_rays = counters.primary_rays.load();
  result.stats.shadow_rays = counters.shadow_rays.load();
}

}  // namespace

void RenderInto(const World& world, const RayTable& rays, const Eigen::Isometry3d& world_from_cam,
                const ShadingTables& shading, const Lighting& lighting,
                const RenderOptions& options, RenderResult& result) {
  RenderWith(world, rays, world_from_cam, nullptr, shading, lighting, options, result);
}

void RenderInto(const World& world, const RayTable& rays, const PoseTrajectory& world_from_cam,
                const Shutter& shutter, const ShadingTables& shading, const Lighting& lighting,
                const RenderOptions& options, RenderResult& result) {
  shutter.Check();
  if (shutter.still()) {
    RenderWith(world, rays, world_from_cam.At(0.0), nullptr, shading, lighting, options, result);
    return;
  }
  const MovingCamera moving(world_from_cam, shutter, rays.height());
  RenderWith(world, rays, world_from_cam.At(0.0), &moving, shading, lighting, options, result);
}

void StratifiedSamplePositions(int x, int y, int n, std::uint64_t seed, std::uint64_t pixel,
                               float* u, float* v) {
  const int m = SquareRoot(n);
  CounterRng rng(seed, pixel, "render.aa");
  for (int j = 0; j < m; ++j) {
    for (int i = 0; i < m; ++i) {
      const int k = j * m + i;
      u[k] = static_cast<float>(x - 0.5 + (i + rng.Uniform()) / m);
      v[k] = static_cast<float>(y - 0.5 + (j + rng.Uniform()) / m);
    }
  }
}

}  // namespace sparksim
