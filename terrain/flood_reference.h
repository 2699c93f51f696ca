// Priority-Flood+ε as Barnes, Lehman & Mulla (2014) write it: a binary heap,
// a byte a closed cell, std::nextafter. The yardstick that the tests hold
// terrain::priority_flood's bits to and that the benchmark times it against;
// with no two heights equal it takes the cells in one order only.
#pragma once
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <queue>
#include <span>
#include <utility>
#include <vector>

#include "terrain/drainage.h"

namespace worldsmith::terrain {

template <typename Real>
std::vector<Real> textbook_flood(std::span<const Real> heights, int w, int h) {
  std::vector<Real> z(heights.begin(), heights.end());
  std::vector<std::uint8_t> closed(z.size(), 0);
  using Open = std::pair<Real, std::uint32_t>;
  std::priority_queue<Open, std::vector<Open>, std::greater<Open>> open;
  std::queue<std::uint32_t> pit;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (x == 0 || y == 0 || x == w - 1 || y == h - 1) {
        const auto i = std::uint32_t(y * w + x);
        closed[i] = 1, open.push({z[i], i});
      }
  while (!open.empty() || !pit.empty()) {
    std::uint32_t c;
    if (!pit.empty())
      c = pit.front(), pit.pop();
    else
      c = open.top().second, open.pop();
    const Real spill = std::nextafter(z[c], std::numeric_limits<Real>::infinity());
    for (int k = 0; k < 8; ++k) {
      const int x = int(c % std::uint32_t(w)) + kD8x[k], y = int(c / std::uint32_t(w)) + kD8y[k];
      if (x < 0 || y < 0 || x >= w || y >= h) continue;
      const auto i = std::uint32_t(y * w + x);
      if (closed[i]) continue;
      closed[i] = 1;
      if (z[i] <= spill)
        z[i] = spill, pit.push(i);
      else
        open.push({z[i], i});
    }
  }
  return z;
}

}  // namespace worldsmith::terrain
