// Texturing masks of the eroded terrain, at the heightmap's resolution: what a
// material paints scree, river beds and alluvium with.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "mesh/heightfield.h"
#include "terrain/erosion.h"

namespace worldsmith::terrain {

// One mask: 16-bit values per sample in grid order (row 0 south), and what
// they mean (for the manifest).
struct Mask {
  std::string name;      // written as landscape/masks/<name>.png
  std::string meaning;   // what is measured
  std::string encoding;  // how a value 0..65535 maps to it
  std::vector<std::uint16_t> values;
};

// flow, erosion, deposition, slope and curvature, in that order.
std::vector<Mask> terrain_masks(const mesh::Heightfield& heights, const ErosionResult& erosion);

}  // namespace worldsmith::terrain
