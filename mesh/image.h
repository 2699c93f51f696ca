// A single-channel 16-bit image as a file holds it, and the one place where a
// file's rows (north first) meet the grid's rows (south first).
#pragma once
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "mesh/huge_pages.h"

namespace worldsmith::mesh {

// width * height values, rows top (north) to bottom, as decoded from a PNG or
// .r16 file (8-bit files widened to 0..255). Owns its values.
struct Image16 {
  int width = 0, height = 0;
  BigVector<std::uint16_t> values;
  std::uint16_t at(int x, int row) const { return values[std::size_t(row) * std::size_t(width) + std::size_t(x)]; }
};

// The grid row (0 = south) of an image row (0 = north) of an image `height`
// rows tall, and back: the flip is its own inverse.
inline int grid_row(int image_row, int height) { return height - 1 - image_row; }

}  // namespace worldsmith::mesh
