// Exact Euclidean distance transform of a grid mask (Felzenszwalb &
// Huttenlocher 2012): O(n), one pass along the rows and one along the columns.
#pragma once
#include <cstdint>
#include <span>
#include <vector>

namespace worldsmith::mesh {

// Per sample, metres to the nearest sample whose mask is set (0 on one);
// +infinity everywhere if none is set. Row-major, w x h samples `spacing` apart.
std::vector<float> distance_to_mask(std::span<const std::uint8_t> mask, int w, int h, double spacing);

}  // namespace worldsmith::mesh
