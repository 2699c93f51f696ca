// Coherent noise bases and one fBm octave over arrays of positions, vectorised
// with Highway. Every function is a pure function of (seed, position): the same
// bits on every SIMD level it dispatches to (no fused multiply-add anywhere).
#pragma once
#include <cstddef>
#include <cstdint>

namespace worldsmith::terrain {

enum class NoiseBasis : int {
  value = 0,         // hashed lattice values, quintic interpolation
  perlin = 1,        // improved Perlin gradient noise, fade 6t^5 - 15t^4 + 10t^3
  simplex = 2,       // 2D simplex (Perlin 2001 / Gustavson), radius 0.5
  cellular_f1 = 3,   // Worley: distance to the nearest feature point, mapped to 2d - 1
  cellular_f2f1 = 4  // Worley: F2 - F1, mapped to 2d - 1
};

// How one octave's noise n in [-1, 1] enters the sum.
enum class OctaveShape : int {
  plain = 0,       // n
  turbulence = 1,  // |n|
  billow = 2,      // 2|n| - 1
  ridged = 3       // (1 - |n|)^2
};

struct Octave {
  float frequency = 1.0f;  // cycles per metre
  float amplitude = 1.0f;  // metres
  float offset_x = 0.0f;   // lattice units, added after scaling by frequency
  float offset_y = 0.0f;
  std::uint32_t seed = 0;
};

// acc[k] += amplitude * shape(basis(seed, x[k] * frequency + offset_x, y[k] * frequency + offset_y))
// for k in [0, n). x and y are world metres. Cost: ~2-5 ns per sample per core on AVX2.
void accumulate_octave(NoiseBasis basis, OctaveShape shape, const Octave& octave, const float* x, const float* y,
                       std::size_t n, float* acc);

// One sample of a basis at lattice position (x, y), in [-1, 1]; the same bits as
// accumulate_octave with frequency 1, amplitude 1, no offset and plain shape.
float noise_at(NoiseBasis basis, std::uint32_t seed, float x, float y);

// Counter-based 32-bit hash of (a, b, c): how noise octaves and lattices get
// their seeds. Other random streams use mesh/seed.h.
std::uint32_t hash3(std::uint32_t a, std::uint32_t b, std::uint32_t c);

}  // namespace worldsmith::terrain
