// Carving roads into the heightfield, driven by an OpenVDB distance field of
// the road corridors that later stages keep querying.
#pragma once
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "mesh/heightfield.h"
#include "roads/road.h"

namespace worldsmith::roads {

// Signed distance (metres, horizontal) from the nearest road's deck edge:
// negative on a deck, positive outside, within the corridors' narrow band
// (deck plus shoulders plus a margin); `outside()` beyond it.
class RoadDistance {
 public:
  RoadDistance();
  ~RoadDistance();
  RoadDistance(RoadDistance&&) noexcept;
  RoadDistance& operator=(RoadDistance&&) noexcept;
  double at(double x, double y) const;  // world metres; bilinear between samples
  double outside() const { return band_; }
  std::size_t active_voxels() const;

 private:
  friend RoadDistance carve_roads(mesh::Heightfield&, std::span<const Road>);
  friend std::vector<std::uint8_t> road_mask(const mesh::Heightfield&, const RoadDistance&);
  struct Grid;
  std::unique_ptr<Grid> grid_;
  double band_ = 0.0;
};

// Across each deck the terrain takes the road's surface (profile and cross
// fall); over the shoulders it blends back into the ground with a smoothstep
// whose reach is strength x shoulder (0 leaves a wall at the deck edge).
// Each sample follows its nearest road; at a T junction or a crossing the
// earlier road's deck is the junction. Throws InputError when two decks
// overlap otherwise (side by side).
RoadDistance carve_roads(mesh::Heightfield& field, std::span<const Road> roads);

// 8-bit road coverage per sample (sample order, row 0 = south), antialiased
// over one sample at the deck edge.
std::vector<std::uint8_t> road_mask(const mesh::Heightfield& field, const RoadDistance& distance);

}  // namespace worldsmith::roads
