// Texturing masks of the eroded terrain, at the heightmap's resolution: what a
// material paints scree, river beds and alluvium with.
#pragma once
#include <cstdint>
#include <functional>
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

// The same masks made apart, each as soon as what it reads is final, so that
// a big world need not hold the erosion's floats and drainage until the
// heights are; and each a grid row at a time as it is written, with no array
// of its own (a big world's is half a gigabyte): `info` has no values,
// row(j, out) writes grid row j's width values. It reads what it was made
// from, which must outlive it.
struct MaskRows {
  Mask info;
  std::function<void(int j, std::uint16_t* out)> row;
};
// flow from the drainage area of `spacing`-metre cells (0s when it is empty),
MaskRows flow_mask_rows(const Drainage& drainage, double spacing, int width, std::size_t samples);
// erosion and deposition from the heights before and after it (the same
// values as from erosion_result's depths, without their 8 bytes a sample),
std::vector<MaskRows> depth_mask_rows(const mesh::Heightfield& blended, const mesh::Heightfield& eroded);
// slope and curvature from the heights as written.
std::vector<MaskRows> shape_mask_rows(const mesh::Heightfield& heights);

}  // namespace worldsmith::terrain
