// The camera image: RGB, depth and instance ids of a World seen through a Camera.
//
// Rays come from the camera model's ray table, so the lens distortion is in the image and the
// labels' projection and the image agree. Shading: base colour under the sun (Lambert plus a
// Blinn-Phong lobe for paint and carbon) with shadow rays, a sky-dome ambient term, an
// analytic sky with a sun disc, and distance haze.
//
// Sampling: every pixel is first traced through its centre, which alone decides its depth and
// instance id. Pixels where the centre samples of the 3x3 neighbourhood disagree (another car,
// material or depth, or a luminance step: an edge) are re-rendered with `edge_spp` stratified
// jittered samples; the others with `spp`. Jitter is a counter-based hash of (seed, pixel,
// sample), and each pixel is computed on its own, so the image is byte-identical for any
// thread count.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sparksim/core/image.h"
#include "sparksim/geometry/camera.h"
#include "sparksim/geometry/shutter.h"
#include "sparksim/geometry/trajectory.h"
#include "sparksim/render/world.h"
#include "sparksim/shading/texture.h"

namespace sparksim {

struct ShadingMaterial {
  Eigen::Vector3f albedo = Eigen::Vector3f(0.5f, 0.5f, 0.5f);  // linear RGB
  float specular = 0.0f;                                       // weight of the Blinn-Phong lobe
  float shininess = 16.0f;                                     // Blinn-Phong exponent
  // The physically based model's glTF metallic-roughness parameters (PbrMaterial, see
  // sparksim/shading/bsdf.h); the flat model reads only the three above.
  Eigen::Vector3f base_color = Eigen::Vector3f(0.5f, 0.5f, 0.5f);  // linear RGB
  float metallic = 0.0f;                                           // 0 .. 1
  float roughness = 0.5f;                                          // 0 .. 1
  float f0 = 0.04f;                  // a dielectric's reflectance at normal incidence
  float clearcoat = 0.0f;            // 0 .. 1
  float clearcoat_roughness = 0.0f;  // 0 .. 1
  // Light the surface gives off itself, radiance, linear RGB (a lamp head, a rain light), under
  // either model; with night_only, only under a Lighting::night.
  Eigen::Vector3f emission = Eigen::Vector3f::Zero();
  bool night_only = false;

  // From physically based parameters: reflectance at normal incidence `f0` (0.04 for most
  // dielectrics), roughness 0 (mirror) .. 1, metallic 0 .. 1.
  static ShadingMaterial FromPbr(const Eigen::Vector3f& base_color, float f0, float roughness,
                                 float metallic = 0.0f);
  // From glTF metallic-roughness parameters (dielectric f0 = 0.04).
  static ShadingMaterial FromMetallicRoughness(const Eigen::Vector3f& base_color, float metallic,
                                               float roughness);
};

// What each triangle of the world is made of.
struct ShadingTables {
  std::vector<ShadingMaterial> static_materials;
  std::vector<std::uint16_t> static_triangle_material;  // one per static triangle
  std::vector<std::uint16_t> car_triangle_material;     // one per car-mesh triangle
  // Per car (in World::SetCars order), its material table (liveries differ); a car without
  // an entry uses car_materials[0].
  std::vector<std::vector<ShadingMaterial>> car_materials;
  // Per static material, its procedural texture (a SurfaceTexture, sparksim/shading/texture.h);
  // empty: no textures (every output as without them).
  std::vector<std::uint8_t> static_texture;
  TextureOptions texture;
  std::uint64_t texture_seed = 0;
};

// How surfaces are shaded: the flat model (the default) or the physically based one.
enum class ShadingModel : std::uint8_t { kFlat, kPbr };
// The sky: the two-colour gradient (the default) or Preetham's daylight sky.
enum class SkyModel : std::uint8_t { kGradient, kPreetham };

class SkyLight;      // sparksim/render/sky_light.h
class LightSampler;  // sparksim/shading/lights.h

struct Lighting {
  Eigen::Vector3f sun_direction = Eigen::Vector3f(0.3f, 0.2f, 0.93f).normalized();  // to the sun
  Eigen::Vector3f sun_radiance = Eigen::Vector3f(3.0f, 2.9f, 2.7f);  // irradiance at normal
  float sun_angular_radius = 0.0047f;                                // rad (the real sun)
  Eigen::Vector3f sky_zenith = Eigen::Vector3f(0.18f, 0.35f, 0.75f);
  Eigen::Vector3f sky_horizon = Eigen::Vector3f(0.65f, 0.75f, 0.88f);
  Eigen::Vector3f ground_below_horizon = Eigen::Vector3f(0.25f, 0.24f, 0.20f);  // rays that miss
  float ambient = 0.55f;       // sky-dome ambient strength
  float haze_per_m = 0.0012f;  // extinction of distance haze, 1/m (0: none)
  bool draw_sky = true;        // false: rays that miss everything stay black (masks, tests)
  ShadingModel shading = ShadingModel::kFlat;
  SkyModel sky_model = SkyModel::kGradient;
  float turbidity = 3.0f;  // the Preetham sky's, 2 .. 10
  // kPbr: the sky's light precomputed from the fields above (BuildSkyLight in
  // sparksim/render/sky_light.h); null: the renderer builds it for each frame.
  std::shared_ptr<const SkyLight> sky_light;
  // Night: the lamps are lit (ShadingMaterial::night_only), and the floodlights are spot lights
  // in a hierarchy that picks RenderOptions::light_samples of them per shading point, each with
  // a shadow ray (null: none).
  bool night = false;
  std::shared_ptr<const LightSampler> floodlights;

  void Check() const;
};

// A sensor's photosites (sparksim/sensor/sensor.h) in place of the renderer's own film: the
// image is not tone-mapped into `rgb`; every photosite of an RGGB mosaic of `per_pixel` x
// `per_pixel` photosites per pixel gets the linear radiance (times the exposure) of its colour,
// into RenderResult::mosaic. A photosite of a pixel that gets n samples is traced with
// max(1, sqrt(n) / per_pixel)^2 of them, stratified over it, or at its centre where n = 1;
// red and blue photosites through positions scaled about (cx, cy) by their magnification (so
// their colour's image is scaled by its inverse: lateral colour). Where
// a photosite has stratified samples (at edges: where the image has detail), each is displaced
// by a Gaussian deviate of `psf_sigma_px`, so the samples integrate the lens's point spread
// function with the photosite's area; away from edges the image is smooth over it.
struct PhotositeOptions {
  int per_pixel = 0;           // 0: the renderer's film (sRGB `rgb`); 1 or 2: a mosaic
  float cx = 0.0f, cy = 0.0f;  // the principal point, px
  float red_magnification = 1.0f;
  float blue_magnification = 1.0f;
  float psf_sigma_px = 0.0f;  // image px

  void Check() const;
};

inline constexpr int kMaxLightSamples = 4;  // RenderOptions::light_samples at most

struct RenderOptions {
  int spp = 1;                  // samples per pixel away from edges (a square: 1, 4, 9, 16, ...)
  int edge_spp = 16;            // samples per pixel at edges (a square)
  bool adaptive = true;         // false: every pixel gets edge_spp
  float edge_luminance = 0.0f;  // luminance step between neighbouring pixel centres (display
                                // units) that marks an edge, e.g. a shadow's border; 0: off
                                // (0.03 adds about 23% edge pixels, and frame time, to the
                                // benchmark frame)
  float edge_depth = 0.02f;     // second difference of inverse depth, relative: a crease or step
  bool shadows = true;
  // Floodlights (Lighting::floodlights) picked per shading point, stratified, each with a shadow
  // ray: 1 to 4. The image's noise under many lights falls as its square root.
  int light_samples = 2;
  // Ambient occlusion: rays per hit (a square: 0, 1, 4, 9, 16) cast over the hemisphere within
  // ao_distance_m; the share that escapes scales the sky's light (and the flat model's
  // ambient). 0: none (every surface sees the whole sky, as before).
  int ao_rays = 0;
  float ao_distance_m = 2.0f;
  float exposure = 0.6f;   // multiplies radiance before tone mapping (mid-grey asphalt in sun)
  std::uint64_t seed = 0;  // jitter seed
  // The time every ray is traced at, seconds from the frame's timestamp: moving cars are
  // where they are then (World), and `world_from_cam` must be the camera's pose then.
  float time_s = 0.0f;
  // Image regions [x1, y1, x2, y2] where every pixel gets edge_spp samples, edge or not: the
  // boxes of small, distant cars, whose thin parts (wing endplates, the camera dome) can fall
  // between pixel centres and so escape the edge test.
  std::vector<std::array<double, 4>> supersample_boxes;
  PhotositeOptions photosites;

  void Check() const;
};

struct RenderStats {
  std::uint64_t primary_rays = 0;
  std::uint64_t shadow_rays = 0;  // to the sun and to the floodlights
  std::uint64_t edge_pixels = 0;
  std::uint64_t invalid_pixels = 0;  // outside the distortion model's valid region
};

struct RenderResult {
  Image<std::uint8_t> rgb;       // sRGB, 3 channels (not written with photosites)
  Image<float> depth;            // metres along the optical axis; +inf where nothing is hit
  Image<std::uint16_t> ids;      // 0 sky/track, 1..N cars in SetCars order
  Image<std::uint16_t> samples;  // samples per pixel: the centre's, or those supersampled
                                 // at StratifiedSamplePositions (the adaptive AA's choice)
  Image<float> mosaic;           // with photosites: (per_pixel * width) x (per_pixel * height)
  RenderStats stats;
};

// The n = m * m stratified, jittered sample positions of pixel (x, y) (image coordinates;
// `pixel` = y * width + x) of a frame rendered with `seed`: the positions the renderer traces
// where it supersamples.
void StratifiedSamplePositions(int x, int y, int n, std::uint64_t seed, std::uint64_t pixel,
                               float* u, float* v);

// The memory one render takes per pixel, bytes: its scratch buffers (kept per thread between
// frames) and the RenderResult's images.
std::uint64_t RenderBytesPerPixel();

RenderResult Render(const World& world, const RayTable& rays,
                    const Eigen::Isometry3d& world_from_cam, const ShadingTables& shading,
                    const Lighting& lighting, const RenderOptions& options = {});
// The same into `result`, reusing its images when they have the right size (frame loops).
void RenderInto(const World& world, const RayTable& rays, const Eigen::Isometry3d& world_from_cam,
                const ShadingTables& shading, const Lighting& lighting,
                const RenderOptions& options, RenderResult& result);
// Through a camera moving along `world_from_cam` with `shutter` (sparksim/geometry/shutter.h):
// rolling shutter, each sample traced at its own row's time from the camera where it is then;
// motion blur, each sample at an instant of its row's exposure (a centre at a random one,
// seeded per pixel; a supersampled pixel's samples stratified over the exposure in shuffled
// order), so the image integrates the moving scene over every row's exposure. The camera's
// pose is interpolated between 65 knots of the trajectory over the window. options.time_s is
// not used. A still shutter gives RenderInto(world, rays, world_from_cam.At(0), ...) exactly.
void RenderInto(const World& world, const RayTable& rays, const PoseTrajectory& world_from_cam,
                const Shutter& shutter, const ShadingTables& shading, const Lighting& lighting,
                const RenderOptions& options, RenderResult& result);

}  // namespace sparksim
