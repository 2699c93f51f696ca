#include "terrain/landform.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cstdint>
#include <cmath>
#include <map>
#include <tuple>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "terrain/drainage.h"

namespace worldsmith::terrain {

namespace {

// Rows [j0, j1) of an ht-row grid, cut into bands that run concurrently:
// every figure below is a count, a maximum or an order statistic of them, so
// it has the same bits whichever band runs first or on which thread.
template <class Band>
void in_bands(int ht, Band band) {
  tbb::parallel_for(tbb::blocked_range<int>(0, ht, 64),
                    [&](const tbb::blocked_range<int>& r) { band(r.begin(), r.end()); });
}

// The q[g]-quantile of each group g of non-negative floats: its k-th smallest,
// k = min(m - 1, q[g] m) of its m (0 for none). Exact, without a copy of a big
// world's values: a histogram of their high 16 bits (in the order of the
// values, for floats >= 0), then the values of the one bucket holding the
// k-th. visit(j0, j1, f) calls f(group, value) for every value of rows
// [j0, j1), the same each time; bands of rows run concurrently.
template <class Visit>
std::vector<double> quantiles(const std::vector<double>& q, int ht, Visit visit) {
  const std::size_t groups = q.size();
  auto bits = [](float v) { return std::bit_cast<std::uint32_t>(v); };
  using Counts = std::vector<std::vector<std::uint64_t>>;
  tbb::enumerable_thread_specific<Counts> counts([&] { return Counts(groups, std::vector<std::uint64_t>(65536, 0)); });
  in_bands(ht, [&](int j0, int j1) {
    Counts& c = counts.local();
    visit(j0, j1, [&](std::size_t g, float v) { ++c[g][bits(v) >> 16]; });
  });
  Counts count(groups, std::vector<std::uint64_t>(65536, 0));
  for (const Counts& c : counts)
    for (std::size_t g = 0; g < groups; ++g)
      for (std::size_t b = 0; b < 65536; ++b) count[g][b] += c[g][b];
  std::vector<std::uint32_t> bucket(groups, 0);
  std::vector<std::uint64_t> rank(groups, 0);
  std::vector<double> out(groups, 0.0);
  for (std::size_t g = 0; g < groups; ++g) {
    std::uint64_t m = 0;
    for (auto c : count[g]) m += c;
    if (m == 0) continue;
    std::uint64_t k = std::min<std::uint64_t>(m - 1, std::uint64_t(q[g] * double(m)));
    while (k >= count[g][bucket[g]]) k -= count[g][bucket[g]++];
    rank[g] = k;
  }
  using Values = std::vector<std::vector<float>>;
  tbb::enumerable_thread_specific<Values> found([&] { return Values(groups); });
  in_bands(ht, [&](int j0, int j1) {
    Values& f = found.local();
    visit(j0, j1, [&](std::size_t g, float v) {
      if (bits(v) >> 16 == bucket[g]) f[g].push_back(v);
    });
  });
  Values in(groups);
  for (const Values& f : found)
    for (std::size_t g = 0; g < groups; ++g) in[g].insert(in[g].end(), f[g].begin(), f[g].end());
  for (std::size_t g = 0; g < groups; ++g)
    if (!in[g].empty()) {  // the k-th smallest value, whatever order the bands filled it in
      std::nth_element(in[g].begin(), in[g].begin() + std::ptrdiff_t(rank[g]), in[g].end());
      out[g] = in[g][rank[g]];
    }
  return out;
}

}  // namespace

float slope_at(const mesh::Heightfield& h, int i, int j) {
  const int w = h.width(), ht = h.height();
  if (w < 2 || ht < 2) return 0.0f;
  const int i0 = std::max(i - 1, 0), i1 = std::min(i + 1, w - 1);
  const int j0 = std::max(j - 1, 0), j1 = std::min(j + 1, ht - 1);
  const double gx = (double(h.at(i1, j)) - h.at(i0, j)) / ((i1 - i0) * h.spacing());
  const double gy = (double(h.at(i, j1)) - h.at(i, j0)) / ((j1 - j0) * h.spacing());
  return float(std::hypot(gx, gy));
}

Landform measure_landform(const mesh::Heightfield& h, const std::vector<std::vector<std::uint8_t>>& layers,
                          const SurfaceDrainage* surface) {
  Landform f;
  const int w = h.width(), ht = h.height();
  const std::size_t n = h.size();
  if (n == 0) return f;
  // Slopes are worked out where they are read: a grid of them would be 4 bytes a sample.
  auto slope = [&](std::size_t k) { return slope_at(h, int(k % std::size_t(w)), int(k / std::size_t(w))); };
  // Inside: one biotope has the whole weight; the figure to beat is the steepest biotope's.
  // Group b < layers: inside biotope b; group layers.size(): the blend band.
  const std::size_t nb = layers.size();
  auto group = [&](std::size_t k) {
    std::size_t g = nb;
    for (std::size_t b = 0; b < nb; ++b)
      if (layers[b][k] == 255) g = b;
    return g;
  };
  const double t45 = 1.0, t60 = std::tan(60.0 * M_PI / 180.0);
  const auto row = [&](int j) { return std::size_t(j) * std::size_t(w); };
  std::atomic<std::size_t> n45 = 0, n60 = 0;
  in_bands(ht, [&](int j0, int j1) {
    std::size_t a = 0, b = 0;
    for (std::size_t k = row(j0); k < row(j1); ++k) {
      const float s = slope(k);
      a += s > t45, b += s > t60;
    }
    n45 += a, n60 += b;
  });
  f.steeper_than_45 = double(n45) / double(n);
  f.steeper_than_60 = double(n60) / double(n);
  // One pair of passes for all: every slope's median (0) and p99 (1), and each group's p99 (2 + group).
  std::vector<double> q(nb > 0 ? nb + 3 : 2, 0.99);
  q[0] = 0.5;
  const std::vector<double> quantile = quantiles(q, ht, [&](int j0, int j1, auto&& f) {
    for (std::size_t k = row(j0); k < row(j1); ++k) {
      const float s = slope(k);
      f(0, s), f(1, s);
      if (nb > 0) f(2 + group(k), s);
    }
  });
  f.slope_p50 = quantile[0];
  f.slope_p99 = quantile[1];

  SurfaceDrainage own;
  if (!surface) own = drain_surface(h.data(), w, ht, h.spacing()), surface = &own;
  const auto& filled = surface->filled;
  std::atomic<std::size_t> pits = 0;
  in_bands(ht, [&](int j0, int j1) {
    std::size_t p = 0;
    for (std::size_t i = row(j0); i < row(j1); ++i)
      p += filled.raised(i) && double(filled.level(i)) - double(h.data()[i]) > 0.5;
    pits += p;
  });
  f.pit_area = double(pits) / double(n);
  {
    // Depressions as 8-connected sets of samples below their spill height.
    std::vector<std::uint8_t> seen(n, 0);
    std::vector<std::uint32_t> todo, members;
    std::size_t outside = 0, lake = 0;
    const double cell_area = h.spacing() * h.spacing();
    for (std::size_t s0 = 0; s0 < n; ++s0) {
      if (seen[s0] || !filled.raised(s0)) continue;
      members.clear();
      todo.push_back(std::uint32_t(s0)), seen[s0] = 1;
      double depth = 0.0;
      while (!todo.empty()) {
        const std::size_t c = todo.back();
        todo.pop_back();
        members.push_back(std::uint32_t(c));
        depth = std::max(depth, double(filled.level(c)) - double(h.data()[c]));
        const int cx = int(c % std::size_t(w)), cy = int(c / std::size_t(w));
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int x = cx + dx, y = cy + dy;
            if (x < 0 || y < 0 || x >= w || y >= ht) continue;
            const std::size_t m = std::size_t(y) * std::size_t(w) + std::size_t(x);
            if (!seen[m] && filled.raised(m)) seen[m] = 1, todo.push_back(std::uint32_t(m));
          }
      }
      const bool is_lake = double(members.size()) * cell_area >= 1e4 && depth >= 1.0;
      std::size_t deep = 0;
      for (std::size_t c : members) deep += double(filled.level(c)) - double(h.data()[c]) > 0.5;
      if (is_lake)
        ++f.lake_candidates, lake += members.size();
      else
        outside += deep;
    }
    f.lake_candidate_area = double(lake) / double(n);
    f.pit_area_outside_lakes = double(outside) / double(n);
  }

  // Slope-area: channel slope to the receiver on the real surface, where it descends,
  // from `lo` m² of drainage to 5 % of the world, outside lakes and pits.
  const Drainage& d = surface->drainage;
  const double world = double(n) * h.spacing() * h.spacing();
  const int top_bin = int(std::floor(10.0 * std::log10(0.05 * world)));  // the first bin reaching past 5 %
  auto fit = [&](double lo, std::vector<Landform::SlopeAreaBin>* used) {
    using Bins = std::map<int, std::vector<float>>;  // by tenths of a decade of area
    tbb::enumerable_thread_specific<Bins> found;
    in_bands(ht, [&](int j0, int j1) {
      Bins& mine = found.local();
      for (std::size_t i = row(j0); i < row(j1); ++i) {
        if (d.receiver(i) == i || d.area(i) < lo ||
            (filled.raised(i) && double(filled.level(i)) - double(h.data()[i]) > 0.01))
          continue;
        const int bin = int(std::floor(10.0 * std::log10(d.area(i))));
        if (bin >= top_bin) continue;
        const double s = (double(h.data()[i]) - double(h.data()[d.receiver(i)])) / d.length(i);
        if (s <= 0) continue;
        mine[bin].push_back(float(s));
      }
    });
    Bins bins;  // each bin's median below is its middle value, whatever order the bands filled it in
    for (const Bins& mine : found)
      for (const auto& [bin, v] : mine) bins[bin].insert(bins[bin].end(), v.begin(), v.end());
    std::vector<std::pair<double, double>> pts;
    for (auto& [b, v] : bins)
      if (v.size() >= 5) {
        const std::size_t k = std::min(v.size() - 1, std::size_t(0.5 * double(v.size())));
        std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
        const double median = v[k];
        pts.push_back({(b + 0.5) / 10.0, std::log10(median)});
        if (used) used->push_back({pts.back().first, median, v.size()});
      }
    std::pair<double, double> theta_r2{0.0, 0.0};
    if (pts.size() < 3) return theta_r2;
    double sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
    for (auto [x, y] : pts) sx += x, sy += y, sxx += x * x, sxy += x * y, syy += y * y;
    const double m = double(pts.size());
    const double cov = sxy - sx * sy / m, vx = sxx - sx * sx / m, vy = syy - sy * sy / m;
    if (vx > 0 && vy > 0) theta_r2 = {-cov / vx, cov * cov / (vx * vy)};
    return theta_r2;
  };
  std::tie(f.concavity, f.concavity_r2) = fit(1e4, nullptr);
  std::tie(f.concavity_from_1e3, f.concavity_r2_from_1e3) = fit(1e3, &f.slope_area);

  if (layers.empty()) return f;
  tbb::enumerable_thread_specific<std::array<double, 2>> steps(std::array<double, 2>{0.0, 0.0});  // inside, band
  in_bands(ht, [&](int j0, int j1) {
    auto& most = steps.local();
    for (int j = j0; j < j1; ++j)
      for (int i = 0; i < w; ++i) {
        const std::size_t k = std::size_t(j) * std::size_t(w) + std::size_t(i);
        const std::size_t in = group(k);
        double step = 0.0;  // to the east and north neighbours on the same side
        if (i + 1 < w && group(k + 1) == in) step = std::abs(double(h.at(i + 1, j)) - h.at(i, j));
        if (j + 1 < ht && group(k + std::size_t(w)) == in)
          step = std::max(step, std::abs(double(h.at(i, j + 1)) - h.at(i, j)));
        double& m = most[in < nb ? 0 : 1];
        m = std::max(m, step);
      }
  });
  for (const auto& most : steps)
    f.inside_max_step = std::max(f.inside_max_step, most[0]), f.band_max_step = std::max(f.band_max_step, most[1]);
  f.band_slope_p99 = quantile[2 + nb];
  for (std::size_t b = 0; b < nb; ++b) f.inside_slope_p99 = std::max(f.inside_slope_p99, quantile[2 + b]);
  return f;
}

}  // namespace worldsmith::terrain
