#include "mesh/distance.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace worldsmith::mesh {

namespace {

// The lower envelope of parabolas (x - q)² + f[q]: d[x] = min over q.
void squared_distance_1d(const std::vector<double>& f, std::vector<double>& d, std::vector<int>& v,
                         std::vector<double>& z) {
  const int n = int(f.size());
  const double inf = std::numeric_limits<double>::infinity();
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (f[std::size_t(q)] == inf) continue;
    while (k >= 0) {
      const int p = v[std::size_t(k)];
      const double s = ((f[std::size_t(q)] + double(q) * q) - (f[std::size_t(p)] + double(p) * p)) / (2.0 * (q - p));
      if (s > z[std::size_t(k)]) break;
      --k;
    }
    ++k;
    v[std::size_t(k)] = q;
    z[std::size_t(k)] =
        k == 0 ? -inf
               : ((f[std::size_t(q)] + double(q) * q) -
                  (f[std::size_t(v[std::size_t(k - 1)])] + double(v[std::size_t(k - 1)]) * v[std::size_t(k - 1)])) /
                     (2.0 * (q - v[std::size_t(k - 1)]));
  }
  if (k < 0) {
    std::fill(d.begin(), d.end(), inf);
    return;
  }
  int j = 0;
  for (int x = 0; x < n; ++x) {
    while (j < k && z[std::size_t(j + 1)] < x) ++j;
    const int p = v[std::size_t(j)];
    d[std::size_t(x)] = double(x - p) * (x - p) + f[std::size_t(p)];
  }
}

// The transform, handing each sample's distance in metres to emit(sample, d),
// from several threads (each sample once). Steps: a type that holds a row's length.
template <class Steps, class Emit>
void distances_held_as(std::span<const std::uint8_t> mask, int w, int h, double spacing, Emit emit) {
  const std::size_t n = std::size_t(w) * std::size_t(h);
  const double inf = std::numeric_limits<double>::infinity();
  // After the rows: the distance in samples to the row's nearest set sample (or
  // none), a whole number, held as such (2 or 4 bytes a sample, not a double's 8).
  constexpr Steps kNone = std::numeric_limits<Steps>::max();
  std::vector<Steps> g(n);
  const int longest = std::max(w, h);
  struct Scratch {  // one 1-D transform's
    std::vector<double> f, d, z;
    std::vector<int> v;
    explicit Scratch(int longest)
        : f(std::size_t(longest)), d(std::size_t(longest)), z(std::size_t(longest) + 1), v(std::size_t(longest)) {}
    void run() {  // over f as assigned
      d.resize(f.size());
      squared_distance_1d(f, d, v, z);
    }
  };
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 16), [&](const tbb::blocked_range<int>& rows) {
    Scratch s(longest);
    for (int j = rows.begin(); j < rows.end(); ++j) {  // along each row
      s.f.assign(std::size_t(w), inf);
      for (int i = 0; i < w; ++i)
        if (mask[std::size_t(j) * std::size_t(w) + std::size_t(i)]) s.f[std::size_t(i)] = 0.0;
      s.run();
      for (int i = 0; i < w; ++i)
        g[std::size_t(j) * std::size_t(w) + std::size_t(i)] =
            s.d[std::size_t(i)] == inf ? kNone : Steps(std::lround(std::sqrt(s.d[std::size_t(i)])));
    }
  });
  // Then along each column, kColumns at a time read and written row by row:
  // a column alone would touch a cache line a sample.
  constexpr int kColumns = 32;
  tbb::parallel_for(tbb::blocked_range<int>(0, (w + kColumns - 1) / kColumns), [&](const tbb::blocked_range<int>& r) {
    Scratch s(longest);
    std::vector<Steps> block(std::size_t(kColumns) * std::size_t(h));
    std::vector<float> out(block.size());
    for (int c = r.begin(); c < r.end(); ++c) {
      const int i0 = c * kColumns, m = std::min(kColumns, w - i0);
      for (int j = 0; j < h; ++j)
        for (int b = 0; b < m; ++b)
          block[std::size_t(b) * std::size_t(h) + std::size_t(j)] =
              g[std::size_t(j) * std::size_t(w) + std::size_t(i0 + b)];
      for (int b = 0; b < m; ++b) {
        const Steps* col = block.data() + std::size_t(b) * std::size_t(h);
        s.f.assign(std::size_t(h), inf);
        for (int j = 0; j < h; ++j)
          if (col[j] != kNone) s.f[std::size_t(j)] = double(col[j]) * col[j];
        s.run();
        for (int j = 0; j < h; ++j)
          out[std::size_t(b) * std::size_t(h) + std::size_t(j)] = float(std::sqrt(s.d[std::size_t(j)]) * spacing);
      }
      for (int j = 0; j < h; ++j)
        for (int b = 0; b < m; ++b)
          emit(std::size_t(j) * std::size_t(w) + std::size_t(i0 + b),
               out[std::size_t(b) * std::size_t(h) + std::size_t(j)]);
    }
  });
}

template <class Emit>
void distances(std::span<const std::uint8_t> mask, int w, int h, double spacing, Emit emit) {
  if (w < std::numeric_limits<std::uint16_t>::max())
    distances_held_as<std::uint16_t>(mask, w, h, spacing, emit);
  else
    distances_held_as<std::uint32_t>(mask, w, h, spacing, emit);
}

}  // namespace

std::vector<float> distance_to_mask(std::span<const std::uint8_t> mask, int w, int h, double spacing) {
  std::vector<float> out(std::size_t(w) * std::size_t(h));
  distances(mask, w, h, spacing, [&](std::size_t k, float d) { out[k] = d; });
  return out;
}

std::vector<std::uint8_t> within_distance(std::span<const std::uint8_t> mask, int w, int h, double spacing, double min,
                                          double max) {
  std::vector<std::uint8_t> out(std::size_t(w) * std::size_t(h));
  distances(mask, w, h, spacing, [&](std::size_t k, float d) { out[k] = d >= min && d <= max; });
  return out;
}

void grow_mask(std::span<std::uint8_t> mask, int w, int h, int radius) {
  const auto W = std::size_t(w);
  if (radius <= 0) {
    for (auto& v : mask) v = v != 0;
    return;
  }
  // Along the rows, each on its own: a count of the set samples within radius.
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 64), [&](const tbb::blocked_range<int>& rows) {
    std::vector<std::uint8_t> was(W);
    for (int j = rows.begin(); j < rows.end(); ++j) {
      std::uint8_t* row = mask.data() + std::size_t(j) * W;
      std::copy(row, row + W, was.begin());
      int count = 0;
      for (int i = 0; i <= std::min(radius, w - 1); ++i) count += was[std::size_t(i)] != 0;
      for (int i = 0; i < w; ++i) {
        row[i] = count > 0;
        if (i + radius + 1 < w) count += was[std::size_t(i + radius + 1)] != 0;
        if (i - radius >= 0) count -= was[std::size_t(i - radius)] != 0;
      }
    }
  });
  // Then down the columns, row after row: a count per column over the rows
  // within radius, the last radius + 1 rows kept as the row pass left them.
  std::vector<int> count(W, 0);
  const auto ring = std::size_t(radius) + 1;
  std::vector<std::uint8_t> kept(ring * W);
  for (int j = 0; j <= std::min(radius, h - 1); ++j)
    for (std::size_t i = 0; i < W; ++i) count[i] += mask[std::size_t(j) * W + i];
  for (int j = 0; j < h; ++j) {
    std::uint8_t* row = mask.data() + std::size_t(j) * W;
    std::uint8_t* keep = kept.data() + (std::size_t(j) % ring) * W;
    std::copy(row, row + W, keep);
    for (std::size_t i = 0; i < W; ++i) row[i] = count[i] > 0;
    if (j + radius + 1 < h)
      for (std::size_t i = 0; i < W; ++i) count[i] += mask[std::size_t(j + radius + 1) * W + i];
    if (j - radius >= 0) {
      const std::uint8_t* gone = kept.data() + (std::size_t(j - radius) % ring) * W;
      for (std::size_t i = 0; i < W; ++i) count[i] -= gone[i];
    }
  }
}

}  // namespace worldsmith::mesh
