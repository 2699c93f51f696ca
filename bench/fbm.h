// The benchmark terrain: 8-octave Perlin fBm over `relief` metres (lowest
// sample 0, highest `relief`), quantised to 16 bits as a heightmap file would be.
#pragma once
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "mesh/heightfield.h"
#include "terrain/noise.h"

namespace worldsmith::bench {

inline std::vector<std::uint16_t> fbm_heightmap16(int size) {
  std::vector<float> h(std::size_t(size) * std::size_t(size));
  tbb::parallel_for(0, size, [&](int j) {
    for (int i = 0; i < size; ++i) {
      double z = 0, amp = 1.0, freq = 1.0 / 1024.0;
      for (int o = 0; o < 8; ++o, amp *= 0.5, freq *= 2.0)
        z += amp *
             terrain::noise_at(terrain::NoiseBasis::perlin, 1000u + std::uint32_t(o), float(i * freq), float(j * freq));
      h[std::size_t(j) * std::size_t(size) + std::size_t(i)] = float(z);
    }
  });
  const auto [lo, hi] = std::minmax_element(h.begin(), h.end());
  std::vector<std::uint16_t> v(h.size());
  for (std::size_t k = 0; k < h.size(); ++k) v[k] = std::uint16_t(std::lround(65535.0 * (h[k] - *lo) / (*hi - *lo)));
  return v;
}

// The heightfield `worldsmith mesh --z-range 0 relief` reads from that image.
inline mesh::Heightfield fbm_field(int size, double relief) {
  const auto v = fbm_heightmap16(size);
  mesh::Heightfield f(size, size, 1.0, 0.0, 0.0);
  for (int row = 0; row < size; ++row)
    for (int i = 0; i < size; ++i)
      f.at(i, size - 1 - row) = float(relief / 65535.0 * v[std::size_t(row) * std::size_t(size) + std::size_t(i)]);
  return f;
}

}  // namespace worldsmith::bench
