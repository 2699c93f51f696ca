// The mesher's inner loop: the largest vertical error along one row of samples.
#pragma once

namespace worldsmith::mesh {

// max over k in [0, n) of |heights[k] - (c + a * (x0 + k))|, in double, 0 for
// n <= 0. SIMD-dispatched; every target gives the same bits (no fused ops).
double row_max_error(const float* heights, int n, double c, double a, int x0);

}  // namespace worldsmith::mesh
