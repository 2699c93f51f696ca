#include "roads/road.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "mesh/error.h"
#include "mesh/raster.h"
#include "mesh/tin.h"
#include "roads/profile.h"

namespace worldsmith::roads {

namespace {

std::string where(double x, double y) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(1);
  s << "(" << x << ", " << y << ")";
  return s.str();
}

Vec3 lerp(const Vec3& a, const Vec3& b, double t) {
  return {a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t};
}

double dist3(const Vec3& a, const Vec3& b) { return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]); }

// The road's outer left edge, crown and outer right edge at centerline point
// k, and the deck's own edges inside the verges (the same points without).
struct Section {
  Vec3 left, crown, right;
  Vec3 left_in, right_in;
};

Section section_at(const Road& r, std::size_t k) {
  const double h = r.params.width / 2, H = r.params.outer();
  const Vec3& c = r.centerline[k];
  const Vec2& t = r.tangents[k];
  const Vec2 n{-t[1], t[0]};  // left
  const double e = r.superelevation.empty() ? 0.0 : r.superelevation[k];
  auto at = [&](double l) { return Vec3{c[0] + n[0] * l, c[1] + n[1] * l, deck_height(r.params, c[2], l, e)}; };
  return {at(H), c, at(-H), at(h), at(-h)};
}

// Cross-sections where linear interpolation between them stays within
// `tolerance` of the deck at every centerline point (edges and crown, in 3D):
// dense in curves and over crests, sparse on straight even grades.
std::vector<int> place_sections(const Road& r, double tolerance, double max_gap_m) {
  const int n = int(r.centerline.size());
  std::vector<Section> s(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) s[std::size_t(k)] = section_at(r, std::size_t(k));
  auto fits = [&](int a, int b) {
    for (int k = a + 1; k < b; ++k) {
      const double t = double(k - a) / double(b - a);
      const auto& sa = s[std::size_t(a)];
      const auto& sb = s[std::size_t(b)];
      const auto& sk = s[std::size_t(k)];
      if (dist3(lerp(sa.left, sb.left, t), sk.left) > tolerance ||
          dist3(lerp(sa.crown, sb.crown, t), sk.crown) > tolerance ||
          dist3(lerp(sa.right, sb.right, t), sk.right) > tolerance)
        return false;
    }
    return true;
  };
  const int max_gap = std::max(1, int(max_gap_m / r.spacing));
  std::vector<int> out{0};
  int a = 0;
  while (a < n - 1) {
    int b = a + 1;
    while (b + 1 < n && b + 1 - a <= max_gap && fits(a, b + 1)) ++b;
    out.push_back(b);
    a = b;
  }
  return out;
}

// Splits every segment of the closed loop where it crosses a tile line. Points
// within two outline-grid steps of a line are moved onto it first, so that no
// crossing lands on the grid point of a vertex already there.
void split_at_lines(DeckOutline& o, const TileLines& lines) {
  constexpr double snap = 2 * mesh::kOutlineGrid;
  o.fixed.resize(o.points.size(), 0);
  for (std::size_t k = 0; k < o.points.size(); ++k) {
    if (o.fixed[k]) continue;  // another road's vertex, already split and snapped
    auto& p = o.points[k];
    for (double x : lines.x)
      if (std::fabs(p[0] - x) < snap) p[0] = x;
    for (double y : lines.y)
      if (std::fabs(p[1] - y) < snap) p[1] = y;
  }
  DeckOutline out;
  const std::size_t n = o.points.size();
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t m = (k + 1) % n;
    const Vec3 a = o.points[k], b = o.points[m];
    out.points.push_back(a);
    out.section.push_back(o.section[k]);
    out.side.push_back(o.side[k]);
    out.across.push_back(o.across[k]);
    out.fixed.push_back(o.fixed[k]);
    struct Cut {
      double t;
      int axis;  // 0: on an x line, 1: on a y line
      double value;
    };
    std::vector<Cut> cuts;
    for (int axis = 0; axis < 2; ++axis) {
      const double lo = std::min(a[std::size_t(axis)], b[std::size_t(axis)]),
                   hi = std::max(a[std::size_t(axis)], b[std::size_t(axis)]);
      for (double v : axis == 0 ? lines.x : lines.y)
        if (v > lo && v < hi)
          cuts.push_back({(v - a[std::size_t(axis)]) / (b[std::size_t(axis)] - a[std::size_t(axis)]), axis, v});
    }
    std::sort(cuts.begin(), cuts.end(), [](const Cut& p, const Cut& q) { return p.t < q.t; });
    // The end section of the segment (the loop wraps from the last point to the first).
    const double sa = o.section[k], sb = o.section[m];
    for (std::size_t c = 0; c < cuts.size(); ++c) {
      Vec3 p = lerp(a, b, cuts[c].t);
      p[std::size_t(cuts[c].axis)] = cuts[c].value;  // exactly on the line, for both tiles
      // Near a tile corner (within two grid steps of the other line) the
      // crossing is the corner itself, and the segment's crossing of that
      // other line is the same point: otherwise a sliver of outline would
      // run along a tile side after snapping.
      const int other = 1 - cuts[c].axis;
      for (double v : other == 0 ? lines.x : lines.y)
        if (std::fabs(p[std::size_t(other)] - v) < snap) p[std::size_t(other)] = v;
      if (!out.points.empty() && out.points.back()[0] == p[0] && out.points.back()[1] == p[1]) continue;
      if (c + 1 < cuts.size() && cuts[c + 1].axis == other &&
          std::fabs(cuts[c + 1].value - p[std::size_t(other)]) == 0.0)
        ++c;
      out.points.push_back(p);
      out.section.push_back(sa + (sb - sa) * cuts[c].t);
      out.side.push_back(o.side[k] == o.side[m] ? o.side[k] : 2);
      out.across.push_back(o.across[k] + (o.across[m] - o.across[k]) * cuts[c].t);
      out.fixed.push_back(0);
    }
  }
  // A crossing next to a tile corner on the same line would leave a sliver
  // of outline along a tile side: the corner stands for both.
  auto on_x = [&](double v) { return std::find(lines.x.begin(), lines.x.end(), v) != lines.x.end(); };
  auto on_y = [&](double v) { return std::find(lines.y.begin(), lines.y.end(), v) != lines.y.end(); };
  auto corner = [&](const Vec3& p) { return on_x(p[0]) && on_y(p[1]); };
  for (std::size_t i = 0; out.points.size() > 3 && i < out.points.size();) {
    const std::size_t j = (i + 1) % out.points.size();
    const Vec3 &p = out.points[i], &q = out.points[j];
    const bool along = (p[0] == q[0] && on_x(p[0])) || (p[1] == q[1] && on_y(p[1]));
    // Only crossings go (cap points, or fractions between sections), never a section's own corner or crown.
    auto crossing = [&](std::size_t k) {
      return !out.fixed[k] && (out.side[k] == 2 || out.section[k] != std::floor(out.section[k]));
    };
    std::size_t drop = out.points.size();
    if (along && corner(p) && !corner(q) && crossing(j)) drop = j;
    if (along && corner(q) && !corner(p) && crossing(i)) drop = i;
    if (drop == out.points.size()) {
      ++i;
      continue;
    }
    const auto at = std::ptrdiff_t(drop);
    out.points.erase(out.points.begin() + at), out.section.erase(out.section.begin() + at),
        out.side.erase(out.side.begin() + at);
    out.across.erase(out.across.begin() + at), out.fixed.erase(out.fixed.begin() + at);
  }
  o = std::move(out);
}

// Triangulates the deck between its left edge, crown and right edge.
void build_mesh(Road& r, double ox, double oy) {
  RoadMesh& m = r.mesh;
  const DeckOutline& o = r.outline;
  auto station = [&](double section) {
    const double f = std::floor(section);
    const std::size_t k = std::min(std::size_t(f), r.sections.size() - 1);
    const std::size_t k1 = std::min(k + 1, r.sections.size() - 1);
    const double t = section - f;
    return r.from + (r.sections[k] + (r.sections[k1] - r.sections[k]) * t) * r.spacing;  // v runs on across bridges
  };
  // Vertices: the outline, then the crown at the interior sections.
  for (std::size_t k = 0; k < o.points.size(); ++k) {
    m.positions.push_back(o.points[k]);
    m.uvs.push_back({float(o.across[k]), float(station(o.section[k]))});
  }
  const int last = int(r.sections.size()) - 1;
  const bool verges = r.params.verge > 0.0;
  std::vector<std::uint32_t> crown(r.sections.size()), left_in(r.sections.size()), right_in(r.sections.size());
  for (std::size_t k = 0; k < o.points.size(); ++k) {
    if (o.side[k] == 0) crown[std::size_t(o.section[k])] = std::uint32_t(k);
    if (o.side[k] == 3) left_in[std::size_t(o.section[k])] = std::uint32_t(k);
    if (o.side[k] == -3) right_in[std::size_t(o.section[k])] = std::uint32_t(k);
  }
  const float u_in = float(0.5 * r.params.width / (2.0 * r.params.outer()));
  for (int s = 1; s < last; ++s) {
    const std::size_t c = std::size_t(r.sections[std::size_t(s)]);
    crown[std::size_t(s)] = std::uint32_t(m.positions.size());
    m.positions.push_back(on_outline_grid(r.centerline[c], ox, oy));
    m.uvs.push_back({0.5f, float(r.from + double(c) * r.spacing)});
    if (!verges) continue;
    const Section q = section_at(r, c);
    left_in[std::size_t(s)] = std::uint32_t(m.positions.size());
    m.positions.push_back(on_outline_grid(q.left_in, ox, oy));
    m.uvs.push_back({0.5f + u_in, float(r.from + double(c) * r.spacing)});
    right_in[std::size_t(s)] = std::uint32_t(m.positions.size());
    m.positions.push_back(on_outline_grid(q.right_in, ox, oy));
    m.uvs.push_back({0.5f - u_in, float(r.from + double(c) * r.spacing)});
  }
  // Points on the caps between the corner and the crown, which the triangle at
  // the cap must include (a tile line crossing the cap).
  struct CapRun {
    std::uint32_t a, b;
    std::vector<std::uint32_t> inner;  // from a to b
  };
  std::vector<CapRun> caps;
  std::vector<std::uint32_t> left, right;
  for (std::size_t k = 0; k < o.points.size(); ++k) {
    if (o.side[k] == 1) left.push_back(std::uint32_t(k));
    if (o.side[k] == -1) right.push_back(std::uint32_t(k));
  }
  std::reverse(right.begin(), right.end());  // the outline runs backward along the right edge
  {
    const std::size_t n = o.points.size();
    for (std::size_t k = 0; k < n; ++k) {
      // A run of cap points between a corner and a crown.
      if (o.side[k] == 2) continue;
      std::size_t e = (k + 1) % n;
      std::vector<std::uint32_t> inner;
      while (o.side[e] == 2) {
        inner.push_back(std::uint32_t(e));
        e = (e + 1) % n;
      }
      if (!inner.empty()) caps.push_back({std::uint32_t(k), std::uint32_t(e), inner});
    }
  }
  auto emit = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    const std::array<std::uint32_t, 3> t{a, b, c};
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t p = t[std::size_t(e)], q = t[std::size_t((e + 1) % 3)], apex = t[std::size_t((e + 2) % 3)];
      for (const auto& cap : caps) {
        if (cap.a == p && cap.b == q) {  // the cap runs p -> q in the outline, as this triangle's edge does
          std::uint32_t prev = p;
          for (auto x : cap.inner) m.triangles.push_back({prev, x, apex}), prev = x;
          m.triangles.push_back({prev, q, apex});
          return;
        }
        if (cap.a == q && cap.b == p) {
          std::uint32_t prev = p;
          for (auto it = cap.inner.rbegin(); it != cap.inner.rend(); ++it)
            m.triangles.push_back({prev, *it, apex}), prev = *it;
          m.triangles.push_back({prev, q, apex});
          return;
        }
      }
    }
    m.triangles.push_back(t);
  };
  // Zips a chain (vertices with their sections) to a line of one vertex per
  // section further in, in the order that keeps triangles counter-clockwise.
  auto zip = [&](const std::vector<std::uint32_t>& edge, const std::vector<double>& at,
                 const std::vector<std::uint32_t>& inner, bool is_left) {
    std::size_t i = 0;
    int j = 0;
    while (i + 1 < edge.size() || j < last) {
      const bool advance_edge = j >= last || (i + 1 < edge.size() && at[i + 1] <= double(j + 1));
      if (advance_edge) {
        if (is_left)
          emit(inner[std::size_t(j)], edge[i + 1], edge[i]);
        else
          emit(inner[std::size_t(j)], edge[i], edge[i + 1]);
        ++i;
      } else {
        if (is_left)
          emit(inner[std::size_t(j)], inner[std::size_t(j + 1)], edge[i]);
        else
          emit(inner[std::size_t(j)], edge[i], inner[std::size_t(j + 1)]);
        ++j;
      }
    }
  };
  auto sections_of = [&](const std::vector<std::uint32_t>& chain) {
    std::vector<double> at;
    for (auto k : chain) at.push_back(o.section[k]);
    return at;
  };
  std::vector<double> whole(std::size_t(last + 1));
  for (int s = 0; s <= last; ++s) whole[std::size_t(s)] = s;
  if (verges) {
    zip(left, sections_of(left), left_in, true);
    zip(left_in, whole, crown, true);
    zip(right_in, whole, crown, false);
    zip(right, sections_of(right), right_in, false);
  } else {
    zip(left, sections_of(left), crown, true);
    zip(right, sections_of(right), crown, false);
  }
  // Area-weighted vertex normals of the deck.
  std::vector<Vec3> acc(m.positions.size(), Vec3{0, 0, 0});
  for (const auto& t : m.triangles) {
    const Vec3 &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
    const Vec3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const Vec3 n{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    for (auto i : t)
      for (int d = 0; d < 3; ++d) acc[i][std::size_t(d)] += n[std::size_t(d)];
  }
  for (const auto& n : acc) {
    const double l = std::hypot(n[0], n[1], n[2]);
    m.normals.push_back(l > 0 ? std::array<float, 3>{float(n[0] / l), float(n[1] / l), float(n[2] / l)}
                              : std::array<float, 3>{0, 0, 1});
  }
}

}  // namespace

bool deck_contains(const Road& road, double x, double y);

std::vector<Vec2> ease_tight_turns(std::vector<Vec2> points, double min_radius) {
  // Where the spline turns too tightly, first relax the control points there
  // towards their neighbours' midpoint (a local Laplacian step, which keeps
  // the path and its grades nearly as planned); only if that does not
  // suffice, drop the control point nearest the worst turn.
  for (int round = 0; round < 400 && points.size() > 2; ++round) {
    const CatmullRom spline(points);
    std::vector<char> tight(points.size(), 0);
    double worst = 1.0 / min_radius;
    Vec2 at{};
    bool found = false;
    for (const auto& s : spline.sample(1.0)) {
      if (std::fabs(s.curvature) <= 1.0 / min_radius) continue;
      std::size_t near = 1;
      double best = 1e300;
      for (std::size_t k = 1; k + 1 < points.size(); ++k)
        if (const double d = std::hypot(points[k][0] - s.position[0], points[k][1] - s.position[1]); d < best)
          best = d, near = k;
      tight[near] = 1;
      if (std::fabs(s.curvature) > worst) worst = std::fabs(s.curvature), at = s.position, found = true;
    }
    if (!found) break;
    if (round < 300) {
      const std::vector<Vec2> before = points;
      for (std::size_t k = 1; k + 1 < points.size(); ++k)
        if (tight[k])
          for (int c = 0; c < 2; ++c)
            points[k][std::size_t(c)] = 0.5 * before[k][std::size_t(c)] +
                                        0.25 * (before[k - 1][std::size_t(c)] + before[k + 1][std::size_t(c)]);
      // Points that came together are merged (the spline needs distinct neighbours).
      std::vector<Vec2> kept{points.front()};
      for (std::size_t k = 1; k < points.size(); ++k)
        if (std::hypot(points[k][0] - kept.back()[0], points[k][1] - kept.back()[1]) > 0.5 || k + 1 == points.size())
          kept.push_back(points[k]);
      points = kept;
      continue;
    }
    std::size_t drop = 1;
    double best = 1e300;
    for (std::size_t k = 1; k + 1 < points.size(); ++k)
      if (const double d = std::hypot(points[k][0] - at[0], points[k][1] - at[1]); d < best) best = d, drop = k;
    points.erase(points.begin() + std::ptrdiff_t(drop));
  }
  return points;
}

double ground_height(const mesh::Heightfield& f, double x, double y) {
  const double u = std::clamp((x - f.origin_x()) / f.spacing(), 0.0, double(f.width() - 1));
  const double v = std::clamp((y - f.origin_y()) / f.spacing(), 0.0, double(f.height() - 1));
  const int i = std::min(int(u), f.width() - 2), j = std::min(int(v), f.height() - 2);
  const double a = u - i, b = v - j;
  return (1 - b) * ((1 - a) * f.at(i, j) + a * f.at(i + 1, j)) +
         b * ((1 - a) * f.at(i, j + 1) + a * f.at(i + 1, j + 1));
}

namespace {

// Where the segment a -> b (parameter 0..tmax along it) first meets the loop: the
// loop segment, its parameter, and the parameter on a -> b; none when it misses.
struct Hit {
  std::size_t segment = 0;
  double u = 0.0, t = 1e300;
};
Hit first_hit(const std::vector<Vec3>& loop, const Vec2& a, const Vec2& b, double tmin, double tmax) {
  Hit best;
  const double dx = b[0] - a[0], dy = b[1] - a[1];
  for (std::size_t i = 0, n = loop.size(); i < n; ++i) {
    const Vec3 &p = loop[i], &q = loop[(i + 1) % n];
    const double ex = q[0] - p[0], ey = q[1] - p[1];
    const double den = dx * ey - dy * ex;
    if (std::fabs(den) < 1e-15) continue;
    const double t = ((p[0] - a[0]) * ey - (p[1] - a[1]) * ex) / den;
    const double u = ((p[0] - a[0]) * dy - (p[1] - a[1]) * dx) / den;
    if (u < 0.0 || u > 1.0 || t < tmin || t > tmax) continue;
    if (std::fabs(t - 1.0) < std::fabs(best.t - 1.0)) best = {i, u, t};
  }
  return best;
}

Vec3 on_loop(const std::vector<Vec3>& loop, const Hit& h) {
  return lerp(loop[h.segment], loop[(h.segment + 1) % loop.size()], h.u);
}

// Puts p into the outline on segment `seg` (it lies on it, up to the grid) and returns its index.
std::size_t insert_into(DeckOutline& o, std::size_t seg, double u, const Vec3& p) {
  const std::size_t m = (seg + 1) % o.points.size();
  if (o.points[seg] == p) return seg;
  if (o.points[m] == p) return m;
  const auto at = std::ptrdiff_t(seg + 1);
  o.points.insert(o.points.begin() + at, p);
  o.section.insert(o.section.begin() + at, o.section[seg] + (o.section[m] - o.section[seg]) * u);
  o.side.insert(o.side.begin() + at, o.side[seg] == o.side[m] ? o.side[seg] : 2);
  o.across.insert(o.across.begin() + at, o.across[seg] + (o.across[m] - o.across[seg]) * u);
  o.fixed.insert(o.fixed.begin() + at, 0);
  return seg + 1;
}

std::size_t index_of(const DeckOutline& o, const Vec3& p) {
  return std::size_t(std::find(o.points.begin(), o.points.end(), p) - o.points.begin());
}

void measure_deck(Road& r) {
  const int last = int(r.sections.size()) - 1;
  for (int s = 0; s < last; ++s) {
    const int a = r.sections[std::size_t(s)], b = r.sections[std::size_t(s + 1)];
    for (int k = a; k <= b; ++k) {
      const double t = double(k - a) / double(b - a);
      const double zc =
          r.centerline[std::size_t(a)][2] + (r.centerline[std::size_t(b)][2] - r.centerline[std::size_t(a)][2]) * t;
      r.deck_error = std::max(r.deck_error, std::fabs(zc - r.centerline[std::size_t(k)][2]));
    }
  }
}

// The outline gains a point: its section, side and place across as DeckOutline has them.
void add_point(DeckOutline& o, const Vec3& p, double section, int side, double across) {
  o.points.push_back(p);
  o.section.push_back(section);
  o.side.push_back(side);
  o.across.push_back(across);
}

// The deck edges' u, either side of the crown's 0.5.
double u_in_of(const RoadParams& p) { return 0.5 * p.width / (2.0 * p.outer()); }

// Where the road stops: after the whole spline, or (ending on another road)
// where its centerline first crosses that road's deck edge.
struct End {
  Road* on = nullptr;   // the road it ends on, if any
  double length = 0.0;  // metres of arc to the end
  Vec3 edge{};          // with `on`: the crossing, on that deck's edge
};

End find_end(const CatmullRom& spline, const mesh::Heightfield& ground, Road* end_on, double to,
             const std::string& name) {
  End end{end_on, std::min(spline.length(), to), {}};
  if (!end_on) return end;
  const auto& loop = end_on->outline.points;
  const auto samples = spline.sample(ground.spacing());
  std::size_t k = 0;
  while (k < samples.size() && !mesh::inside_loop(loop, samples[k].position[0], samples[k].position[1])) ++k;
  if (k < 2 || k == samples.size())
    throw InputError(name + ": its end lies on road \"" + end_on->params.name + "\" but the road " +
                     (k == samples.size() ? "never reaches that road's deck" : "starts on it too"));
  const Hit join = first_hit(loop, samples[k - 1].position, samples[k].position, 0.0, 1.0);
  end.length = samples[k - 1].distance + join.t * (samples[k].distance - samples[k - 1].distance);
  end.edge = on_loop(loop, join);
  return end;
}

// What the centerline passes over: the ground's height, and the bank its curvature asks for.
struct Under {
  std::vector<double> ground, bank;
};

// The centerline in equal steps (so the profile's grade limit holds for the
// last one too) of about the ground's spacing.
Under sample_centerline(Road& r, const mesh::Heightfield& ground, const CatmullRom& spline, const std::string& name) {
  const RoadParams& params = r.params;
  const int steps = std::max(1, int(std::ceil(r.length / ground.spacing())));
  r.spacing = r.length / steps;
  Under under;
  for (int k = 0; k <= steps; ++k) {
    const SplineSample s = spline.at_distance(k == steps ? r.from + r.length : r.from + k * r.spacing);
    r.centerline.push_back({s.position[0], s.position[1], 0.0});
    r.tangents.push_back(s.tangent);
    // Superelevation grows with curvature up to `bank` at bank_radius; the inside of the curve is lower.
    under.bank.push_back(params.bank * std::min(1.0, std::fabs(s.curvature) * params.bank_radius) *
                         (s.curvature > 0 ? 1.0 : -1.0));
    under.ground.push_back(ground_height(ground, s.position[0], s.position[1]));
    if (std::fabs(s.curvature) * params.outer() > 0.8)
      throw InputError(name + ": turns with a radius of " + std::to_string(1.0 / std::fabs(s.curvature)) + " m near " +
                       where(s.position[0], s.position[1]) + ", tighter than its half-width of " +
                       std::to_string(params.outer()) + " m allows; move its points apart or make it narrower");
  }
  return under;
}

// The bank runs in and out over about 30 m (a moving average), not in a step.
std::vector<double> eased_bank(const std::vector<double>& bank, double spacing, double max_bank) {
  std::vector<double> out;
  if (max_bank > 0.0) {
    const std::ptrdiff_t n = std::ptrdiff_t(bank.size()),
                         half = std::max<std::ptrdiff_t>(1, std::ptrdiff_t(15.0 / spacing));
    std::vector<double> prefix(bank.size() + 1, 0.0);
    for (std::ptrdiff_t k = 0; k < n; ++k) prefix[std::size_t(k + 1)] = prefix[std::size_t(k)] + bank[std::size_t(k)];
    for (std::ptrdiff_t k = 0; k < n; ++k) {
      const std::ptrdiff_t lo = std::max<std::ptrdiff_t>(0, k - half), hi = std::min(n - 1, k + half);
      out.push_back((prefix[std::size_t(hi + 1)] - prefix[std::size_t(lo)]) / double(hi - lo + 1));
    }
  } else {
    out.assign(bank.size(), 0.0);
  }
  return out;
}

// Ending on another deck, the end meets that deck's edge height: the profile
// is pulled to it within the grade limit.
void pull_to_edge(Road& r, std::vector<double>& z, const End& end) {
  if (!end.on) return;
  const Vec3& c = end.edge;
  r.centerline.back()[0] = c[0], r.centerline.back()[1] = c[1];
  const double step = r.params.max_grade * r.spacing * (1.0 - 1e-12);
  const std::size_t n = z.size() - 1;
  for (std::size_t k = 0; k <= n; ++k)
    z[k] = std::clamp(z[k], c[2] - double(n - k) * step, c[2] + double(n - k) * step);
  z[n] = c[2];
}

// A stretch between bridges meets their decks' heights at its ends, within the grade limit.
void pin_ends(const Road& r, std::vector<double>& z, const Stretch& stretch) {
  const double step = r.params.max_grade * r.spacing * (1.0 - 1e-12);
  const std::size_t n = z.size() - 1;
  for (std::size_t k = 0; k <= n; ++k) {
    if (stretch.from_z) z[k] = std::clamp(z[k], *stretch.from_z - double(k) * step, *stretch.from_z + double(k) * step);
    if (stretch.to_z)
      z[k] = std::clamp(z[k], *stretch.to_z - double(n - k) * step, *stretch.to_z + double(n - k) * step);
  }
  if (stretch.from_z) z[0] = *stretch.from_z;
  if (stretch.to_z) z[n] = *stretch.to_z;
}

// The grade-limited profile and the bank onto the centerline, and how far the
// profile leaves the ground.
void lay_profile(Road& r, const Under& under, const End& end, const Stretch& stretch) {
  const std::vector<double>& z0 = under.ground;
  auto z = road_profile(z0, r.spacing, r.params.max_grade, r.params.smoothing);
  r.superelevation = eased_bank(under.bank, r.spacing, r.params.bank);
  pull_to_edge(r, z, end);
  pin_ends(r, z, stretch);
  for (std::size_t k = 0; k < z.size(); ++k) {
    r.centerline[k][2] = z[k];
    r.max_cut = std::max(r.max_cut, z0[k] - z[k]);
    r.max_fill = std::max(r.max_fill, z[k] - z0[k]);
    if (k > 0) {
      r.ground_max_grade = std::max(r.ground_max_grade, std::fabs(z0[k] - z0[k - 1]) / r.spacing);
      r.profile_max_grade = std::max(r.profile_max_grade, std::fabs(z[k] - z[k - 1]) / r.spacing);
    }
  }
}

// Ending on another deck, the last section lies on that deck's edge, and the
// sections before it must lie wholly outside that deck (an oblique arrival
// reaches it with one corner first).
void clear_of_end_deck(Road& r, const End& end, const std::string& name) {
  if (!end.on) return;
  if (r.sections.size() < 2) throw InputError(name + ": too short to end on road \"" + end.on->params.name + "\"");
  auto clear = [&](int s) {
    const Section q = section_at(r, std::size_t(r.sections[std::size_t(s)]));
    for (const Vec3* p : {&q.left, &q.crown, &q.right})
      if (mesh::inside_loop(end.on->outline.points, (*p)[0], (*p)[1])) return false;
    return true;
  };
  while (r.sections.size() > 2 && !clear(int(r.sections.size()) - 2)) r.sections.erase(r.sections.end() - 2);
  if (!clear(int(r.sections.size()) - 2))
    throw InputError(name + ": too short to end on road \"" + end.on->params.name + "\"");
}

// The end cap at the road's own last section: with verges, the deck's edges on it too.
void own_end_cap(Road& r) {
  DeckOutline& o = r.outline;
  const int last = int(r.sections.size()) - 1;
  const double u_in = u_in_of(r.params);
  const Section b = section_at(r, std::size_t(r.sections.back()));
  if (r.params.verge > 0.0) add_point(o, b.left_in, last, 3, 0.5 + u_in);
  add_point(o, r.centerline[std::size_t(r.sections.back())], last, 0, 0.5);
  if (r.params.verge > 0.0) add_point(o, b.right_in, last, -3, 0.5 - u_in);
}

// The points of this road's end cap on the other deck's outline, snapped:
// the corners, the crown, and with verges the deck's own edges (else the crown).
struct CapPoints {
  Vec3 left, crown, right, left_in, right_in;
};

// This road's edges, crown and deck edges, carried on straight from its last
// own section, cross the other deck's outline, which gains the crossings.
// (As far as two widths past the last section: an oblique arrival reaches the
// edge late on one side.)
CapPoints meet_outline(const Road& r, Road& end_on, const mesh::Heightfield& ground, const std::string& name) {
  const RoadParams& params = r.params;
  DeckOutline& other = end_on.outline;
  const int last = int(r.sections.size()) - 1;
  const Section a = section_at(r, std::size_t(r.sections[std::size_t(last - 1)]));
  const Section b = section_at(r, std::size_t(r.sections.back()));
  const double reach = std::max(4.0, 2.0 * params.width / std::max(dist3(a.crown, b.crown), 1e-3));
  const Hit hl = first_hit(other.points, {a.left[0], a.left[1]}, {b.left[0], b.left[1]}, 0.0, reach);
  const Hit hr = first_hit(other.points, {a.right[0], a.right[1]}, {b.right[0], b.right[1]}, 0.0, reach);
  const Hit hc = first_hit(other.points, {a.crown[0], a.crown[1]}, {b.crown[0], b.crown[1]}, 0.0, reach);
  if (hl.t > reach || hr.t > reach || hc.t > reach)
    throw InputError(name + ": cannot meet road \"" + end_on.params.name + "\" near " + where(b.crown[0], b.crown[1]) +
                     "; let it arrive more squarely");
  CapPoints x;
  x.left = on_outline_grid(on_loop(other.points, hl), ground.origin_x(), ground.origin_y());
  x.right = on_outline_grid(on_loop(other.points, hr), ground.origin_x(), ground.origin_y());
  x.crown = on_outline_grid(on_loop(other.points, hc), ground.origin_x(), ground.origin_y());
  // Found again on the outline as it is now: each insertion splits a segment.
  auto insert_hit = [&](const Vec3& from, const Vec3& to, const Vec3& p) {
    const Hit h = first_hit(other.points, {from[0], from[1]}, {to[0], to[1]}, 0.0, reach);
    if (h.t > reach)
      throw InputError(name + ": cannot meet road \"" + end_on.params.name + "\" near " + where(p[0], p[1]));
    insert_into(other, h.segment, h.u, p);
  };
  insert_hit(a.left, b.left, x.left);
  insert_hit(a.crown, b.crown, x.crown);
  insert_hit(a.right, b.right, x.right);
  x.left_in = x.right_in = x.crown;
  if (params.verge > 0.0) {
    const Hit hli = first_hit(other.points, {a.left_in[0], a.left_in[1]}, {b.left_in[0], b.left_in[1]}, 0.0, reach);
    const Hit hri = first_hit(other.points, {a.right_in[0], a.right_in[1]}, {b.right_in[0], b.right_in[1]}, 0.0, reach);
    if (hli.t > reach || hri.t > reach)
      throw InputError(name + ": cannot meet road \"" + end_on.params.name + "\" near " +
                       where(b.crown[0], b.crown[1]) + "; let it arrive more squarely");
    x.left_in = on_outline_grid(on_loop(other.points, hli), ground.origin_x(), ground.origin_y());
    x.right_in = on_outline_grid(on_loop(other.points, hri), ground.origin_x(), ground.origin_y());
    insert_hit(a.left_in, b.left_in, x.left_in);
    insert_hit(a.right_in, b.right_in, x.right_in);
  }
  return x;
}

// The other deck's outline from this road's left corner back to its right
// one (both loops run counter-clockwise): the end cap, if it passes through
// every cap point and is not much longer than the road is wide.
std::vector<Vec3> cap_along(const Road& r, const Road& end_on, const CapPoints& x, const std::string& name) {
  const DeckOutline& other = end_on.outline;
  std::vector<Vec3> end_cap;  // from the left corner to the right one
  const std::size_t n = other.points.size();
  std::size_t i = index_of(other, x.left);
  for (std::size_t guard = 0; guard <= n; ++guard, i = (i + n - 1) % n) {
    end_cap.push_back(other.points[i]);
    if (other.points[i] == x.right) break;
  }
  double cap_length = 0.0;
  for (std::size_t k = 1; k < end_cap.size(); ++k) cap_length += dist3(end_cap[k - 1], end_cap[k]);
  auto on_cap = [&](const Vec3& p) { return std::find(end_cap.begin(), end_cap.end(), p) != end_cap.end(); };
  if (end_cap.back() != x.right || !on_cap(x.crown) || !on_cap(x.left_in) || !on_cap(x.right_in) ||
      cap_length > 4.0 * 2.0 * r.params.outer())
    throw InputError(name + ": cannot meet road \"" + end_on.params.name + "\" squarely near " +
                     where(x.crown[0], x.crown[1]));
  return end_cap;
}

// Ending on another deck, the end cap is that deck's outline between this
// road's corners: points both roads share, fixed (never moved) from here on.
void cap_on_deck(Road& r, Road& end_on, const mesh::Heightfield& ground, const std::string& name) {
  const CapPoints x = meet_outline(r, end_on, ground, name);
  const std::vector<Vec3> end_cap = cap_along(r, end_on, x, name);
  r.centerline.back() = x.crown;
  DeckOutline& o = r.outline;
  const int last = int(r.sections.size()) - 1;
  const bool verges = r.params.verge > 0.0;
  const Vec2 n_end{-r.tangents.back()[1], r.tangents.back()[0]};
  for (std::size_t k = 0; k < end_cap.size(); ++k) {
    const Vec3& p = end_cap[k];
    const double lateral = (p[0] - x.crown[0]) * n_end[0] + (p[1] - x.crown[1]) * n_end[1];
    const int side = k == 0                      ? 1
                     : k + 1 == end_cap.size()   ? -1
                     : p == x.crown              ? 0
                     : verges && p == x.left_in  ? 3
                     : verges && p == x.right_in ? -3
                                                 : 2;
    add_point(o, p, last, side, std::clamp(0.5 + lateral / (2.0 * r.params.outer()), 0.0, 1.0));
  }
  o.fixed.assign(o.points.size(), 0);
  for (std::size_t k = o.points.size() - end_cap.size(); k < o.points.size(); ++k) o.fixed[k] = 1;
}

// The start cap, from the right edge through the crown to the left.
void start_cap(Road& r) {
  DeckOutline& o = r.outline;
  const double u_in = u_in_of(r.params);
  const Section f = section_at(r, std::size_t(r.sections.front()));
  if (r.params.verge > 0.0) add_point(o, f.right_in, 0, -3, 0.5 - u_in);
  add_point(o, r.centerline[0], 0, 0, 0.5);
  if (r.params.verge > 0.0) add_point(o, f.left_in, 0, 3, 0.5 + u_in);
}

// The outline: left edge forward, end cap through the crown, right edge back, start cap.
void trace_outline(Road& r, const End& end, const mesh::Heightfield& ground, const std::string& name) {
  DeckOutline& o = r.outline;
  const int last = int(r.sections.size()) - 1;
  const int own_last = end.on ? last - 1 : last;  // ending on a deck, the last section lies on its edge
  for (int s = 0; s <= own_last; ++s)
    add_point(o, section_at(r, std::size_t(r.sections[std::size_t(s)])).left, s, 1, 1.0);
  if (end.on)
    cap_on_deck(r, *end.on, ground, name);
  else
    own_end_cap(r);
  for (int s = own_last; s >= 0; --s)
    add_point(o, section_at(r, std::size_t(r.sections[std::size_t(s)])).right, s, -1, 0.0);
  start_cap(r);
  o.fixed.resize(o.points.size(), 0);
}

// The outline inside the world, split at the tile lines, and on the outline
// grid (but for a junction's shared points, which are on it already).
void fit_to_tiles(DeckOutline& o, const mesh::Heightfield& ground, const TileLines& lines, const std::string& name) {
  const double x1 = ground.x_of(ground.width() - 1), y1 = ground.y_of(ground.height() - 1);
  for (const auto& p : o.points)
    if (p[0] < ground.origin_x() || p[0] > x1 || p[1] < ground.origin_y() || p[1] > y1)
      throw InputError(name + ": its deck leaves the world near " + where(p[0], p[1]) +
                       "; keep its points further from the edge");
  split_at_lines(o, lines);
  for (std::size_t k = 0; k < o.points.size(); ++k)
    if (!o.fixed[k]) o.points[k] = on_outline_grid(o.points[k], ground.origin_x(), ground.origin_y());
}

// Seen from above every deck triangle turns counter-clockwise; one that does
// not folds over its neighbours (an arrival too oblique for its cap).
void check_unfolded(const Road& road, const End& end, const std::string& name) {
  for (const auto& t : road.mesh.triangles) {
    const Vec3 &a = road.mesh.positions[t[0]], &b = road.mesh.positions[t[1]], &c = road.mesh.positions[t[2]];
    if ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]) <= 0.0)
      throw InputError(
          name +
          (end.on ? ": cannot meet road \"" + end.on->params.name + "\" squarely near " : ": folds over itself near ") +
          where(a[0], a[1]) + (end.on ? "; let it arrive more squarely" : "; move its points apart"));
  }
}

// Ending on another deck, that deck is meshed again, with the shared points on its edge.
void rebuild_end_deck(const End& end, const mesh::Heightfield& ground, const std::string& name) {
  if (!end.on) return;
  end.on->mesh = {};
  build_mesh(*end.on, ground.origin_x(), ground.origin_y());
  check_unfolded(*end.on, end, name);
}

}  // namespace

Road build_road(const mesh::Heightfield& ground, const RoadParams& params, std::vector<Vec2> control_points,
                const TileLines& lines, double tolerance, SplineOptions spline_options, Road* end_on,
                const Stretch& stretch) {
  Road r;
  r.params = params;
  r.control_points = control_points;
  const std::string name = "road \"" + params.name + "\"";
  const CatmullRom spline(control_points, spline_options);
  if (end_on && stretch.to < spline.length())
    throw std::invalid_argument("build_road: a stretch that ends before the spline cannot end on a road");
  const End end = find_end(spline, ground, end_on, stretch.to, name);
  r.from = stretch.from;
  r.length = end.length - stretch.from;
  if (!(r.length > 0)) throw std::invalid_argument("build_road: an empty stretch");
  lay_profile(r, sample_centerline(r, ground, spline, name), end, stretch);
  r.sections = place_sections(r, tolerance, 25.0);
  clear_of_end_deck(r, end, name);
  trace_outline(r, end, ground, name);
  fit_to_tiles(r.outline, ground, lines, name);
  build_mesh(r, ground.origin_x(), ground.origin_y());
  check_unfolded(r, end, name);
  rebuild_end_deck(end, ground, name);
  measure_deck(r);
  return r;
}

Vec3 on_outline_grid(const Vec3& p, double ox, double oy) {
  const double g = mesh::kOutlineGrid;
  return {ox + std::round((p[0] - ox) / g) * g, oy + std::round((p[1] - oy) / g) * g, std::round(p[2] / g) * g};
}

bool deck_contains(const Road& road, double x, double y) { return mesh::inside_loop(road.outline.points, x, y); }

bool mesh_covers(const RoadMesh& m, double x, double y) {
  for (const auto& t : m.triangles) {
    const Vec3 &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
    const double d1 = (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0]);
    const double d2 = (c[0] - b[0]) * (y - b[1]) - (c[1] - b[1]) * (x - b[0]);
    const double d3 = (a[0] - c[0]) * (y - c[1]) - (a[1] - c[1]) * (x - c[0]);
    const bool neg = d1 < 0 || d2 < 0 || d3<0, pos = d1> 0 || d2 > 0 || d3 > 0;
    if (!(neg && pos) && (neg || pos)) return true;  // inside or on an edge, not degenerate
  }
  return false;
}

void for_each_deck_sample(const Road& road, const mesh::Heightfield& field, double shrink,
                          const std::function<void(int, int)>& fn) {
  for_each_sample_under(road.mesh, field, shrink, fn);
}

void for_each_sample_under(const RoadMesh& m, const mesh::Heightfield& field, double shrink,
                           const std::function<void(int, int)>& fn) {
  const mesh::Rect all{0, 0, field.width(), field.height()};
  for (const auto& t : m.triangles) {
    std::array<std::array<double, 2>, 3> p;
    for (int k = 0; k < 3; ++k)
      p[std::size_t(k)] = {(m.positions[t[std::size_t(k)]][0] - field.origin_x()) / field.spacing(),
                           (m.positions[t[std::size_t(k)]][1] - field.origin_y()) / field.spacing()};
    const double cx = (p[0][0] + p[1][0] + p[2][0]) / 3, cy = (p[0][1] + p[1][1] + p[2][1]) / 3;
    for (auto& q : p) q = {cx + (q[0] - cx) * (1 - shrink), cy + (q[1] - cy) * (1 - shrink)};
    mesh::for_each_row_span(p, all, [&](int y, int x0, int x1) {
      for (int x = x0; x <= x1; ++x) fn(x, y);
    });
  }
}

}  // namespace worldsmith::roads
