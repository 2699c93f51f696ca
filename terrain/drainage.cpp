#include "terrain/drainage.h"

#include <cmath>
#include <limits>
#include <queue>

namespace worldsmith::terrain {

namespace {

// D8 neighbours: the four sides first, then the diagonals (the tie order).
constexpr int kDx[8] = {1, -1, 0, 0, 1, -1, 1, -1};
constexpr int kDy[8] = {0, 0, 1, -1, 1, 1, -1, -1};

}  // namespace

template <typename Real>
std::vector<Real> priority_flood(std::span<const Real> heights, int width, int height) {
  const std::size_t n = std::size_t(width) * std::size_t(height);
  std::vector<Real> z(heights.begin(), heights.end());
  std::vector<std::uint8_t> closed(n, 0);
  struct Open {
    Real z;
    std::uint32_t i;
    bool operator>(const Open& o) const { return z != o.z ? z > o.z : i > o.i; }
  };
  std::priority_queue<Open, std::vector<Open>, std::greater<Open>> open;
  std::queue<std::uint32_t> pit;  // cells raised to a spill level, taken before the open ones
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      if (x == 0 || y == 0 || x == width - 1 || y == height - 1) {
        const std::uint32_t i = std::uint32_t(std::size_t(y) * std::size_t(width) + std::size_t(x));
        closed[i] = 1;
        open.push({z[i], i});
      }
  while (!open.empty() || !pit.empty()) {
    std::uint32_t c;
    if (!pit.empty()) {
      c = pit.front();
      pit.pop();
    } else {
      c = open.top().i;
      open.pop();
    }
    const int cx = int(c % std::uint32_t(width)), cy = int(c / std::uint32_t(width));
    const Real spill = std::nextafter(z[c], std::numeric_limits<Real>::infinity());
    for (int k = 0; k < 8; ++k) {
      const int x = cx + kDx[k], y = cy + kDy[k];
      if (x < 0 || y < 0 || x >= width || y >= height) continue;
      const std::uint32_t i = std::uint32_t(std::size_t(y) * std::size_t(width) + std::size_t(x));
      if (closed[i]) continue;
      closed[i] = 1;
      if (z[i] <= spill) {
        z[i] = spill;
        pit.push(i);
      } else {
        open.push({z[i], i});
      }
    }
  }
  return z;
}

template <typename Real>
Drainage drain(std::span<const Real> z, int width, int height, double cell) {
  Drainage d;
  d.width = width, d.height = height, d.cell = cell;
  const std::size_t n = std::size_t(width) * std::size_t(height);
  d.receiver.resize(n);
  d.length.assign(n, 0.0f);
  const double diag = cell * std::sqrt(2.0);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const std::size_t i = std::size_t(y) * std::size_t(width) + std::size_t(x);
      d.receiver[i] = std::uint32_t(i);
      if (x == 0 || y == 0 || x == width - 1 || y == height - 1) continue;
      double best = 0.0;
      for (int k = 0; k < 8; ++k) {
        const std::size_t j = std::size_t(y + kDy[k]) * std::size_t(width) + std::size_t(x + kDx[k]);
        const double l = k < 4 ? cell : diag;
        const double s = (double(z[i]) - double(z[j])) / l;
        if (s > best) best = s, d.receiver[i] = std::uint32_t(j), d.length[i] = float(l);
      }
    }
  // Donors as compressed rows, then a depth-first walk up from every outlet.
  std::vector<std::uint32_t> first(n + 1, 0), donors(n);
  for (std::size_t i = 0; i < n; ++i)
    if (d.receiver[i] != i) ++first[d.receiver[i] + 1];
  for (std::size_t i = 0; i < n; ++i) first[i + 1] += first[i];
  {
    std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      if (d.receiver[i] != i) donors[fill[d.receiver[i]]++] = std::uint32_t(i);
  }
  d.stack.reserve(n);
  std::vector<std::uint32_t> todo;
  for (std::size_t o = 0; o < n; ++o) {
    if (d.receiver[o] != o) continue;
    todo.push_back(std::uint32_t(o));
    while (!todo.empty()) {
      const std::uint32_t c = todo.back();
      todo.pop_back();
      d.stack.push_back(c);
      for (std::uint32_t k = first[c + 1]; k-- > first[c];) todo.push_back(donors[k]);
    }
  }
  d.area.assign(n, cell * cell);
  for (std::size_t k = n; k-- > 0;) {
    const std::uint32_t i = d.stack[k];
    if (d.receiver[i] != i) d.area[d.receiver[i]] += d.area[i];
  }
  return d;
}

SurfaceDrainage drain_surface(std::span<const float> heights, int width, int height, double cell) {
  SurfaceDrainage s;
  s.filled = priority_flood<float>(heights, width, height);
  s.drainage = drain<float>(s.filled, width, height, cell);
  return s;
}

template std::vector<float> priority_flood<float>(std::span<const float>, int, int);
template std::vector<double> priority_flood<double>(std::span<const double>, int, int);
template Drainage drain<float>(std::span<const float>, int, int, double);
template Drainage drain<double>(std::span<const double>, int, int, double);

}  // namespace worldsmith::terrain
