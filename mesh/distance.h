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

// 1 where that distance d (the same float) has min <= d <= max, else 0: a
// byte a sample beside the transform's four, not a float's.
std::vector<std::uint8_t> within_distance(std::span<const std::uint8_t> mask, int w, int h, double spacing, double min,
                                          double max);

// The mask grown in place by `radius` samples in a square (1 wherever a set
// sample lies within radius along both axes, else 0); a pass along the rows,
// then one down the columns, beside radius + 1 rows.
void grow_mask(std::span<std::uint8_t> mask, int w, int h, int radius);

}  // namespace worldsmith::mesh
