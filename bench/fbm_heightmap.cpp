// Writes the benchmark heightmap: SIZE x SIZE 16-bit PNG of 8-octave Perlin fBm
// stretched over the full 0..65535 range (mesh it with --z-range 0 1000 for 1000 m of relief).
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "exporters/files.h"
#include "exporters/png.h"
#include "pipeline/noise.h"

using namespace worldsmith;

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s SIZE OUT.png\n", argv[0]);
    return 2;
  }
  const int size = std::stoi(argv[1]);
  std::vector<float> h(std::size_t(size) * std::size_t(size));
  tbb::parallel_for(0, size, [&](int j) {
    for (int i = 0; i < size; ++i) {
      double z = 0, amp = 1.0, freq = 1.0 / 1024.0;
      for (int o = 0; o < 8; ++o, amp *= 0.5, freq *= 2.0)
        z += amp * pipeline::noise_at(pipeline::NoiseBasis::perlin, 1000u + std::uint32_t(o), float(i * freq), float(j * freq));
      h[std::size_t(j) * std::size_t(size) + std::size_t(i)] = float(z);
    }
  });
  const auto [lo, hi] = std::minmax_element(h.begin(), h.end());
  std::vector<std::uint16_t> v(h.size());
  for (std::size_t k = 0; k < h.size(); ++k) v[k] = std::uint16_t(std::lround(65535.0 * (h[k] - *lo) / (*hi - *lo)));
  const auto png = exporters::encode_png_gray16(size, size, v);
  exporters::write_file_atomic(argv[2], png);
  return 0;
}
