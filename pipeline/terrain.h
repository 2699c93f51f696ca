// The terrain stage: biotope layout -> per-sample weights -> blended heightfield.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "mesh/heightfield.h"
#include "pipeline/spec.h"

namespace worldsmith::pipeline {

struct Terrain {
  mesh::Heightfield heights;
  // Per biotope, one 8-bit weight per sample (sample order, row 0 = south);
  // at every sample the biotopes' weights sum to exactly 255.
  std::vector<std::vector<std::uint8_t>> layers;
};

// Adds one noise layer (fBm, warp, cutoffs) at n world positions into out.
void add_noise_layer(const NoiseSpec& layer, const float* x, const float* y, std::size_t n, float* out);

// Evaluates one biotope's noise stack (base_height + height_scale * sum of layers)
// at n world positions. Pure: the same inputs give the same bits anywhere.
void evaluate_biotope(const BiotopeSpec& biotope, const float* x, const float* y, std::size_t n, float* out);

// Per-world data prepared once (sites, blurred mask weights), then tiles in any
// order and on any thread: generate_tile is a pure function of (spec, rect).
class TerrainGenerator {
 public:
  explicit TerrainGenerator(const WorldSpec& spec);
  ~TerrainGenerator();
  Terrain allocate() const;
  // Fills heights and layers inside rect. Tiles may run concurrently if disjoint.
  void generate_tile(const mesh::Rect& rect, Terrain& out) const;
  // Whole-field work after all tiles: the thesis's Gaussian border filter in
  // "gaussian" blend mode; nothing in "smooth" mode.
  void finish(Terrain& terrain, const std::function<void(double)>& progress = {}) const;

 private:
  struct Prepared;
  const WorldSpec& spec_;
  std::unique_ptr<Prepared> prep_;
};

// The whole stage: tiles of tile_size samples in parallel on the current TBB arena.
// progress(fraction) is called as tiles finish.
Terrain generate_terrain(const WorldSpec& spec, int tile_size, const std::function<void(double)>& progress = {});

}  // namespace worldsmith::pipeline
