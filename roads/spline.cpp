#include "roads/spline.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace worldsmith::roads {

namespace {

Vec2 add(Vec2 a, Vec2 b) { return {a[0] + b[0], a[1] + b[1]}; }
Vec2 sub(Vec2 a, Vec2 b) { return {a[0] - b[0], a[1] - b[1]}; }
Vec2 mul(Vec2 a, double k) { return {a[0] * k, a[1] * k}; }
double norm(Vec2 a) { return std::hypot(a[0], a[1]); }

// Gauss-Legendre, 5 points on [0, 1].
constexpr double kNodes[5] = {0.04691007703066800, 0.23076534494715845, 0.5, 0.76923465505284155, 0.95308992296933200};
constexpr double kWeights[5] = {0.11846344252809454, 0.23931433524968324, 0.28444444444444444, 0.23931433524968324,
                                0.11846344252809454};

}  // namespace

CatmullRom::CatmullRom(std::vector<Vec2> pts, SplineOptions options) : options_(options) {
  if (options.alpha < 0.0 || options.alpha > 1.0) throw std::invalid_argument("Catmull-Rom: alpha must be in 0..1");
  const bool guides = options.ends == SplineOptions::Ends::guides;
  if (pts.size() < (guides ? 4u : 2u))
    throw std::invalid_argument(guides ? "Catmull-Rom: needs at least 4 points with end guides"
                                       : "Catmull-Rom: needs at least 2 points");
  for (std::size_t k = 1; k < pts.size(); ++k)
    if (norm(sub(pts[k], pts[k - 1])) < 1e-9)
      throw std::invalid_argument("Catmull-Rom: two consecutive points coincide");
  if (!guides) {  // phantom ends: the second point reflected through the first, likewise at the end
    pts.insert(pts.begin(), sub(mul(pts[0], 2.0), pts[1]));
    pts.push_back(sub(mul(pts.back(), 2.0), pts[pts.size() - 2]));
  }
  cumulative_.push_back(0.0);
  for (std::size_t k = 0; k + 3 < pts.size(); ++k) {
    Segment s;
    s.p = {pts[k], pts[k + 1], pts[k + 2], pts[k + 3]};
    s.knot[0] = 0.0;
    for (int i = 1; i < 4; ++i)
      s.knot[std::size_t(i)] =
          s.knot[std::size_t(i - 1)] +
          (options.alpha > 0.0 ? std::pow(norm(sub(s.p[std::size_t(i)], s.p[std::size_t(i - 1)])), options.alpha)
                               : 1.0);
    // The thesis's matrix form: P(t) = [1 t t^2 t^3] M [p0 p1 p2 p3].
    const double tau = options.tension;
    const double m[4][4] = {
        {0, 1, 0, 0}, {-tau, 0, tau, 0}, {2 * tau, tau - 3, 3 - 2 * tau, -tau}, {-tau, 2 - tau, tau - 2, tau}};
    for (int r = 0; r < 4; ++r) {
      Vec2 c{0, 0};
      for (int i = 0; i < 4; ++i) c = add(c, mul(s.p[std::size_t(i)], m[r][i]));
      s.cubic[std::size_t(r)] = c;
    }
    segments_.push_back(s);
    Segment& seg = segments_.back();
    const int index = int(segments_.size() - 1);
    seg.arc.assign(kSteps + 1, 0.0);
    for (int q = 0; q < kSteps; ++q) {
      double len = 0.0;
      for (int g = 0; g < 5; ++g) len += kWeights[g] * norm(derivative(index, (q + kNodes[g]) / kSteps));
      seg.arc[std::size_t(q + 1)] = seg.arc[std::size_t(q)] + len / kSteps;
    }
    cumulative_.push_back(cumulative_.back() + seg.arc.back());
  }
}

Vec2 CatmullRom::position(int segment, double t) const {
  const Segment& s = segments_.at(std::size_t(segment));
  if (options_.alpha == 0.0) {
    const auto& c = s.cubic;
    return add(add(c[0], mul(c[1], t)), add(mul(c[2], t * t), mul(c[3], t * t * t)));
  }
  // Barry and Goldman's pyramid, on the knots t0..t3, evaluated between t1 and t2.
  const auto& k = s.knot;
  const double u = k[1] + t * (k[2] - k[1]);
  auto lerp = [](Vec2 a, Vec2 b, double ta, double tb, double x) {
    return add(mul(a, (tb - x) / (tb - ta)), mul(b, (x - ta) / (tb - ta)));
  };
  const Vec2 a1 = lerp(s.p[0], s.p[1], k[0], k[1], u), a2 = lerp(s.p[1], s.p[2], k[1], k[2], u),
             a3 = lerp(s.p[2], s.p[3], k[2], k[3], u);
  const Vec2 b1 = lerp(a1, a2, k[0], k[2], u), b2 = lerp(a2, a3, k[1], k[3], u);
  return lerp(b1, b2, k[1], k[2], u);
}

Vec2 CatmullRom::derivative(int segment, double t) const {
  const Segment& s = segments_.at(std::size_t(segment));
  if (options_.alpha == 0.0) {
    const auto& c = s.cubic;
    return add(c[1], add(mul(c[2], 2 * t), mul(c[3], 3 * t * t)));
  }
  // Central difference of the exact position (the pyramid's derivative has no short closed form).
  const double h = 1e-6;
  const double a = std::max(0.0, t - h), b = std::min(1.0, t + h);
  return mul(sub(position(segment, b), position(segment, a)), 1.0 / (b - a));
}

Vec2 CatmullRom::second_derivative(int segment, double t) const {
  if (options_.alpha == 0.0) {
    const auto& c = segments_.at(std::size_t(segment)).cubic;
    return add(mul(c[2], 2.0), mul(c[3], 6 * t));
  }
  const double h = 1e-4;
  const double a = std::max(0.0, t - h), b = std::min(1.0, t + h), m = (a + b) / 2;
  return mul(sub(add(position(segment, b), position(segment, a)), mul(position(segment, m), 2.0)),
             4.0 / ((b - a) * (b - a)));
}

double CatmullRom::segment_t(int segment, double s) const {
  const auto& arc = segments_[std::size_t(segment)].arc;
  s = std::clamp(s, 0.0, arc.back());
  const auto it = std::upper_bound(arc.begin(), arc.end(), s);
  const int q = std::clamp(int(it - arc.begin()) - 1, 0, kSteps - 1);
  // Newton from the table's linear guess, on the exact length of the step.
  double t = (q + (s - arc[std::size_t(q)]) / std::max(arc[std::size_t(q + 1)] - arc[std::size_t(q)], 1e-12)) / kSteps;
  for (int it_n = 0; it_n < 4; ++it_n) {
    const double t0 = double(q) / kSteps;
    double len = 0.0;
    for (int g = 0; g < 5; ++g) len += kWeights[g] * norm(derivative(segment, t0 + (t - t0) * kNodes[g]));
    len *= (t - t0);
    const double speed = norm(derivative(segment, t));
    if (speed < 1e-12) break;
    t = std::clamp(t - (arc[std::size_t(q)] + len - s) / speed, 0.0, 1.0);
  }
  return t;
}

SplineSample CatmullRom::at_distance(double s) const {
  s = std::clamp(s, 0.0, length());
  int seg = int(std::upper_bound(cumulative_.begin(), cumulative_.end(), s) - cumulative_.begin()) - 1;
  seg = std::clamp(seg, 0, segments() - 1);
  const double t = segment_t(seg, s - cumulative_[std::size_t(seg)]);
  SplineSample out;
  out.position = position(seg, t);
  const Vec2 d = derivative(seg, t), dd = second_derivative(seg, t);
  const double speed = norm(d);
  out.tangent = speed > 0 ? mul(d, 1.0 / speed) : Vec2{1, 0};
  out.normal = {-out.tangent[1], out.tangent[0]};
  out.distance = s;
  out.curvature = speed > 0 ? (d[0] * dd[1] - d[1] * dd[0]) / (speed * speed * speed) : 0.0;
  return out;
}

std::vector<SplineSample> CatmullRom::sample(double spacing) const {
  if (!(spacing > 0.0)) throw std::invalid_argument("Catmull-Rom: sample spacing must be positive");
  std::vector<SplineSample> out;
  const double total = length();
  const auto n = std::size_t(std::floor(total / spacing));
  for (std::size_t k = 0; k <= n; ++k) out.push_back(at_distance(double(k) * spacing));
  // The end: a sample of its own, or the last one moved onto it when that is a
  // hair short of it (two samples a rounding error apart make a zero-length step).
  if (total - double(n) * spacing > 1e-6 * spacing)
    out.push_back(at_distance(total));
  else if (n > 0)
    out.back() = at_distance(total);
  return out;
}

std::vector<int> simplify_polyline(const std::vector<Vec2>& p, double tol) {
  std::vector<std::uint8_t> keep(p.size(), 0);
  keep.front() = keep.back() = 1;
  std::vector<std::pair<std::size_t, std::size_t>> stack{{0, p.size() - 1}};
  while (!stack.empty()) {
    const auto [a, b] = stack.back();
    stack.pop_back();
    const double lx = p[b][0] - p[a][0], ly = p[b][1] - p[a][1], l = std::hypot(lx, ly);
    double worst = -1;
    std::size_t w = a;
    for (std::size_t k = a + 1; k < b; ++k) {
      const double x = p[k][0] - p[a][0], y = p[k][1] - p[a][1];
      const double d = l > 0 ? std::fabs(x * ly - y * lx) / l : std::hypot(x, y);
      if (d > worst) worst = d, w = k;
    }
    if (worst > tol) keep[w] = 1, stack.push_back({a, w}), stack.push_back({w, b});
  }
  std::vector<int> idx;
  for (std::size_t k = 0; k < p.size(); ++k)
    if (keep[k]) idx.push_back(int(k));
  return idx;
}

}  // namespace worldsmith::roads
