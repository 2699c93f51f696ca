// The terrain stage: its parameters (biotopes, layout, blend, base heightmap),
// then biotope layout -> per-sample weights -> blended heightfield.
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "mesh/heightfield.h"
#include "mesh/image.h"
#include "terrain/erosion.h"
#include "terrain/noise.h"

namespace worldsmith::terrain {

struct OctaveOverride {
  int octave = 0;
  std::optional<double> amplitude, frequency;
};

struct Warp {
  double amplitude = 0.0;  // metres of displacement at most per octave sum
  double frequency = 0.005;
  int octaves = 2;
  double persistence = 0.5, lacunarity = 2.0;
  std::int64_t seed = 0;
};

// One fBm layer of a biotope's noise stack.
struct NoiseLayer {
  NoiseBasis basis = NoiseBasis::perlin;
  std::int64_t seed = 0;
  int octaves = 1;
  double amplitude = 1.0;                  // metres, first octave
  double persistence = 0.5;                // amplitude factor per octave
  double frequency = 0.01;                 // cycles per metre, first octave
  double lacunarity = 2.0;                 // frequency factor per octave
  std::array<double, 2> offset{0.0, 0.0};  // metres added to the sampling position
  OctaveShape modifier = OctaveShape::plain;
  std::optional<double> cutoff;           // values below become this (metres)
  std::optional<double> inverted_cutoff;  // values above become this (metres)
  std::optional<Warp> domain_warp;
  std::vector<OctaveOverride> octave_overrides;
};

enum class BaseMode { add, replace };

struct ClimatePoint {
  double temperature_c = 10.0;
  double moisture = 0.5;  // 0 dry .. 1 wet
};

struct Biotope {
  std::string name;
  std::array<std::uint8_t, 3> color{128, 128, 128};
  double base_height = 0.0;   // metres
  double height_scale = 1.0;  // multiplies the noise stack
  std::vector<NoiseLayer> noise;
  BaseMode base_mode = BaseMode::add;  // with a base heightmap: add to it or replace it
  std::optional<ClimatePoint> climate;
  Material material;  // how its ground erodes
  // A lake's level where this biotope holds the majority of the blend weight
  // (the water stage floods the ground below it from there).
  std::optional<double> water_level;
};

struct Site {
  double x = 0.0, y = 0.0;  // metres
  int biotope = 0;
};

enum class LayoutKind { random_voronoi, manual_voronoi, tile_grid, mask, climate };

struct ClimateModel {
  double sea_level_temperature_c = 15.0;
  double lapse_rate_c_per_km = 6.5;
  double latitude_gradient_c_per_km = 0.0;  // cooling per km northwards
  double temperature_span_c = 40.0;         // one unit of climate distance
  double blend_width = 0.08;                // in climate units
  NoiseLayer altitude;                      // metres; ignored with a base heightmap
  NoiseLayer moisture;                      // mapped to 0..1
};

struct Layout {
  LayoutKind kind = LayoutKind::random_voronoi;
  int count = 16;                          // random_voronoi
  std::int64_t seed = 0;                   // random_voronoi
  std::vector<Site> sites;                 // manual_voronoi and tile_grid (tile centres)
  std::string mask_path;                   // mask: as written in the spec
  mesh::Image16 mask;                      // mask: decoded at validation
  std::vector<int> mask_biotope_of_value;  // 256 entries, -1 unmapped
  std::optional<Warp> border_warp;
  ClimateModel climate;
};

enum class BlendMode { smooth, gaussian };

struct Blend {
  BlendMode mode = BlendMode::smooth;
  double width = 120.0;  // metres, smooth mode
  // Smooth mode with a Voronoi layout: a border between biotopes whose mean
  // heights differ by d is at least d / max_border_slope wide (rise over run).
  std::optional<double> max_border_slope;
  int kernel = 3;      // gaussian: kernel size (odd)
  double sigma = 1.0;  // gaussian: in samples
  int range = 30;      // gaussian: samples either side of a border that get filtered
  int passes = 20;
};

struct BaseHeightmap {
  std::string path;                         // as written in the spec
  std::array<double, 2> range_m{0.0, 1.0};  // metres that values 0 and 65535 stand for
  mesh::Image16 raster;                     // decoded at validation, so a bad file is bad input
};

// What the stage reads: the world's sample grid and its terrain sections. A
// view: the referenced values outlive the generator.
struct TerrainParams {
  int width = 0, height = 0;  // samples
  double spacing = 1.0;       // metres
  std::array<double, 2> origin{0.0, 0.0};
  const std::vector<Biotope>* biotopes = nullptr;
  const Layout* layout = nullptr;
  const Blend* blend = nullptr;
  const BaseHeightmap* base_heightmap = nullptr;  // none: heights from the noise alone
};

struct Terrain {
  mesh::Heightfield heights;
  // Per biotope, one 8-bit weight per sample (sample order, row 0 = south);
  // at every sample the biotopes' weights sum to exactly 255.
  std::vector<std::vector<std::uint8_t>> layers;
};

// Adds one noise layer (fBm, warp, cutoffs) at n world positions into out.
void add_noise_layer(const NoiseLayer& layer, const float* x, const float* y, std::size_t n, float* out);

// Evaluates one biotope's noise stack (base_height + height_scale * sum of layers)
// at n world positions. Pure: the same inputs give the same bits anywhere.
void evaluate_biotope(const Biotope& biotope, const float* x, const float* y, std::size_t n, float* out);

// Per-world data prepared once (sites, blurred mask weights), then tiles in any
// order and on any thread: generate_tile is a pure function of (params, rect).
class TerrainGenerator {
 public:
  explicit TerrainGenerator(const TerrainParams& params);
  ~TerrainGenerator();
  Terrain allocate() const;
  // A window of the world alone: its samples' heights (the origin at its
  // first sample) and weights, for generate_tile with `at` its corner.
  Terrain allocate(const mesh::Rect& window) const;
  // Fills heights and layers inside rect (world samples) into `out`, which
  // holds the samples from world sample `at` on: the same bits whatever the
  // window. Tiles may run concurrently if disjoint.
  void generate_tile(const mesh::Rect& rect, Terrain& out, std::array<int, 2> at = {0, 0}) const;
  // Whole-field work after all tiles: the thesis's Gaussian border filter in
  // "gaussian" blend mode; nothing in "smooth" mode.
  void finish(Terrain& terrain, const std::function<void(double)>& progress = {}) const;

 private:
  struct Prepared;
  TerrainParams params_;
  std::unique_ptr<Prepared> prep_;
};

// The whole stage: tiles of tile_size samples in parallel on the current TBB arena.
// progress(fraction) is called as tiles finish.
Terrain generate_terrain(const TerrainParams& params, int tile_size, const std::function<void(double)>& progress = {});

}  // namespace worldsmith::terrain
