#include "terrain/landform.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "terrain/drainage.h"

namespace worldsmith::terrain {

namespace {

double quantile(std::vector<float> v, double q) {
  if (v.empty()) return 0.0;
  const std::size_t k = std::min(v.size() - 1, std::size_t(q * double(v.size())));
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
  return v[k];
}

}  // namespace

std::vector<float> slope_grid(const mesh::Heightfield& h) {
  const int w = h.width(), ht = h.height();
  std::vector<float> s(h.size(), 0.0f);
  if (w < 2 || ht < 2) return s;
  for (int j = 0; j < ht; ++j)
    for (int i = 0; i < w; ++i) {
      const int i0 = std::max(i - 1, 0), i1 = std::min(i + 1, w - 1);
      const int j0 = std::max(j - 1, 0), j1 = std::min(j + 1, ht - 1);
      const double gx = (double(h.at(i1, j)) - h.at(i0, j)) / ((i1 - i0) * h.spacing());
      const double gy = (double(h.at(i, j1)) - h.at(i, j0)) / ((j1 - j0) * h.spacing());
      s[std::size_t(j) * std::size_t(w) + std::size_t(i)] = float(std::hypot(gx, gy));
    }
  return s;
}

Landform measure_landform(const mesh::Heightfield& h, const std::vector<std::vector<std::uint8_t>>& layers,
                          const SurfaceDrainage* surface) {
  Landform f;
  const int w = h.width(), ht = h.height();
  const std::size_t n = h.size();
  if (n == 0) return f;
  const std::vector<float> slope = slope_grid(h);
  const double t45 = 1.0, t60 = std::tan(60.0 * M_PI / 180.0);
  std::size_t n45 = 0, n60 = 0;
  for (float s : slope) n45 += s > t45, n60 += s > t60;
  f.steeper_than_45 = double(n45) / double(n);
  f.steeper_than_60 = double(n60) / double(n);
  f.slope_p50 = quantile(slope, 0.5);
  f.slope_p99 = quantile(slope, 0.99);

  SurfaceDrainage own;
  if (!surface) own = drain_surface(h.data(), w, ht, h.spacing()), surface = &own;
  const std::vector<float>& filled = surface->filled;
  std::size_t pits = 0;
  for (std::size_t i = 0; i < n; ++i) pits += double(filled[i]) - double(h.data()[i]) > 0.5;
  f.pit_area = double(pits) / double(n);
  {
    // Depressions as 8-connected sets of samples below their spill height.
    std::vector<std::uint8_t> seen(n, 0);
    std::vector<std::size_t> todo, members;
    std::size_t outside = 0, lake = 0;
    const double cell_area = h.spacing() * h.spacing();
    for (std::size_t s0 = 0; s0 < n; ++s0) {
      if (seen[s0] || !(filled[s0] > h.data()[s0])) continue;
      members.clear();
      todo.push_back(s0), seen[s0] = 1;
      double depth = 0.0;
      while (!todo.empty()) {
        const std::size_t c = todo.back();
        todo.pop_back();
        members.push_back(c);
        depth = std::max(depth, double(filled[c]) - double(h.data()[c]));
        const int cx = int(c % std::size_t(w)), cy = int(c / std::size_t(w));
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int x = cx + dx, y = cy + dy;
            if (x < 0 || y < 0 || x >= w || y >= ht) continue;
            const std::size_t m = std::size_t(y) * std::size_t(w) + std::size_t(x);
            if (!seen[m] && filled[m] > h.data()[m]) seen[m] = 1, todo.push_back(m);
          }
      }
      const bool is_lake = double(members.size()) * cell_area >= 1e4 && depth >= 1.0;
      std::size_t deep = 0;
      for (std::size_t c : members) deep += double(filled[c]) - double(h.data()[c]) > 0.5;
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
    std::map<int, std::vector<float>> bins;  // by tenths of a decade of area
    for (std::size_t i = 0; i < n; ++i) {
      if (d.receiver[i] == i || d.area[i] < lo || double(filled[i]) - double(h.data()[i]) > 0.01) continue;
      const int bin = int(std::floor(10.0 * std::log10(d.area[i])));
      if (bin >= top_bin) continue;
      const double s = (double(h.data()[i]) - double(h.data()[d.receiver[i]])) / d.length[i];
      if (s <= 0) continue;
      bins[bin].push_back(float(s));
    }
    std::vector<std::pair<double, double>> pts;
    for (auto& [b, v] : bins)
      if (v.size() >= 5) {
        const double median = quantile(v, 0.5);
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
  // Inside: one biotope has the whole weight; the figure to beat is the steepest biotope's.
  std::vector<std::vector<float>> inside(layers.size());
  std::vector<float> band;
  std::vector<int> whole(n, -1);
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t b = 0; b < layers.size(); ++b)
      if (layers[b][k] == 255) whole[k] = int(b);
  for (int j = 0; j < ht; ++j)
    for (int i = 0; i < w; ++i) {
      const std::size_t k = std::size_t(j) * std::size_t(w) + std::size_t(i);
      const int in = whole[k];
      (in >= 0 ? inside[std::size_t(in)] : band).push_back(slope[k]);
      double step = 0.0;  // to the east and north neighbours on the same side
      if (i + 1 < w && whole[k + 1] == in) step = std::abs(double(h.at(i + 1, j)) - h.at(i, j));
      if (j + 1 < ht && whole[k + std::size_t(w)] == in)
        step = std::max(step, std::abs(double(h.at(i, j + 1)) - h.at(i, j)));
      double& m = in >= 0 ? f.inside_max_step : f.band_max_step;
      m = std::max(m, step);
    }
  f.band_slope_p99 = quantile(band, 0.99);
  for (auto& v : inside) f.inside_slope_p99 = std::max(f.inside_slope_p99, quantile(std::move(v), 0.99));
  return f;
}

}  // namespace worldsmith::terrain
