// The one translation unit with CGAL's box intersection and triangle predicates.
#define CGAL_LINKED_WITH_TBB 1
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/box_intersection_d.h>
#include <CGAL/intersections.h>
#include <tbb/enumerable_thread_specific.h>

#include <cmath>

#include "qa/mesh_checks.h"

namespace worldsmith::qa {

namespace {

using Epick = CGAL::Exact_predicates_inexact_constructions_kernel;
using P3 = Epick::Point_3;

// Whether two triangles meet anywhere but in the corners they share, with
// exact predicates (Epick's filters): neighbours across an edge only when
// they fold onto each other in one plane, neighbours at a corner only where
// one's opposite edge meets the other, others anywhere.
bool improper(const std::array<P3, 3>& a, const mesh::Triangle& ia, const std::array<P3, 3>& b,
              const mesh::Triangle& ib) {
  int shared = 0, sa[3], sb[3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (ia[std::size_t(i)] == ib[std::size_t(j)]) sa[shared] = i, sb[shared] = j, ++shared;
  if (shared == 3) return true;  // the same triangle twice
  if (shared == 2) {
    const P3& pa = a[std::size_t(3 - sa[0] - sa[1])];
    const P3& pb = b[std::size_t(3 - sb[0] - sb[1])];
    if (CGAL::orientation(a[0], a[1], a[2], pb) != CGAL::COPLANAR) return false;
    // In one plane: they overlap when both lie on the same side of the shared
    // edge, where their normals about that edge agree. The true normals of
    // two coplanar triangles are parallel, so computed ones within 60 degrees
    // of (anti)parallel have the right sign; else (slivers) the exact predicate.
    const P3 &p = a[std::size_t(sa[0])], &q = a[std::size_t(sa[1])];
    const auto e = q - p, na = CGAL::cross_product(e, pa - p), nb = CGAL::cross_product(e, pb - p);
    const double d = na * nb, bound = 0.5 * std::sqrt(na.squared_length() * nb.squared_length());
    if (d > bound) return true;
    if (d < -bound) return false;
    return CGAL::coplanar_orientation(p, q, pa, pb) == CGAL::POSITIVE;
  }
  if (shared == 1) {
    const P3 &a1 = a[std::size_t((sa[0] + 1) % 3)], &a2 = a[std::size_t((sa[0] + 2) % 3)];
    const P3 &b1 = b[std::size_t((sb[0] + 1) % 3)], &b2 = b[std::size_t((sb[0] + 2) % 3)];
    // Either triangle wholly on one side of the other's plane meets it only in the corner.
    const auto o1 = CGAL::orientation(a[0], a[1], a[2], b1), o2 = CGAL::orientation(a[0], a[1], a[2], b2);
    if (o1 == o2 && o1 != CGAL::COPLANAR) return false;
    const auto o3 = CGAL::orientation(b[0], b[1], b[2], a1), o4 = CGAL::orientation(b[0], b[1], b[2], a2);
    if (o3 == o4 && o3 != CGAL::COPLANAR) return false;
    if (o1 == CGAL::COPLANAR && o2 == CGAL::COPLANAR) {
      // One plane (a fan's triangles): the same test in the projection that
      // drops the normal's largest axis, exact and far cheaper than in 3D.
      const auto n = CGAL::cross_product(a[1] - a[0], a[2] - a[0]);
      const int drop = std::fabs(n.x()) >= std::fabs(n.y()) && std::fabs(n.x()) >= std::fabs(n.z()) ? 0
                       : std::fabs(n.y()) >= std::fabs(n.z())                                       ? 1
                                                                                                    : 2;
      auto flat = [&](const P3& p) {
        return drop == 0   ? Epick::Point_2(p.y(), p.z())
               : drop == 1 ? Epick::Point_2(p.z(), p.x())
                           : Epick::Point_2(p.x(), p.y());
      };
      const Epick::Triangle_2 ta(flat(a[0]), flat(a[1]), flat(a[2])), tb(flat(b[0]), flat(b[1]), flat(b[2]));
      return CGAL::do_intersect(Epick::Segment_2(flat(a1), flat(a2)), tb) ||
             CGAL::do_intersect(Epick::Segment_2(flat(b1), flat(b2)), ta);
    }
    const Epick::Triangle_3 ta(a[0], a[1], a[2]), tb(b[0], b[1], b[2]);
    return CGAL::do_intersect(Epick::Segment_3(a1, a2), tb) || CGAL::do_intersect(Epick::Segment_3(b1, b2), ta);
  }
  return CGAL::do_intersect(Epick::Triangle_3(a[0], a[1], a[2]), Epick::Triangle_3(b[0], b[1], b[2]));
}

}  // namespace

std::vector<std::pair<std::size_t, std::size_t>> self_intersections(const std::vector<Vec>& positions,
                                                                    const std::vector<mesh::Triangle>& triangles) {
  // CGAL's box intersection finds the candidate pairs; only those get the exact tests.
  using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, std::uint32_t,
                                                        CGAL::Box_intersection_d::ID_FROM_BOX_ADDRESS>;
  std::vector<Box> boxes;
  boxes.reserve(triangles.size());
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    CGAL::Bbox_3 box;
    for (auto v : triangles[t])
      box += CGAL::Bbox_3(positions[v][0], positions[v][1], positions[v][2], positions[v][0], positions[v][1],
                          positions[v][2]);
    boxes.emplace_back(box, std::uint32_t(t));
  }
  std::vector<const Box*> handles;
  handles.reserve(boxes.size());
  for (const auto& b : boxes) handles.push_back(&b);
  auto corners = [&](std::uint32_t t) {
    const auto& tri = triangles[t];
    return std::array<P3, 3>{P3(positions[tri[0]][0], positions[tri[0]][1], positions[tri[0]][2]),
                             P3(positions[tri[1]][0], positions[tri[1]][1], positions[tri[1]][2]),
                             P3(positions[tri[2]][0], positions[tri[2]][1], positions[tri[2]][2])};
  };
  tbb::enumerable_thread_specific<std::vector<std::pair<std::size_t, std::size_t>>> found;
  auto test = [&](const Box* a, const Box* b) {
    const auto ia = a->info(), ib = b->info();
    if (improper(corners(ia), triangles[ia], corners(ib), triangles[ib]))
      found.local().push_back(std::minmax<std::size_t>(ia, ib));
  };
  // Small meshes are not worth the tasks.
  if (triangles.size() > 20000)
    CGAL::box_self_intersection_d<CGAL::Parallel_tag>(handles.begin(), handles.end(), test, std::ptrdiff_t(1000));
  else
    CGAL::box_self_intersection_d<CGAL::Sequential_tag>(handles.begin(), handles.end(), test, std::ptrdiff_t(1000));
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (const auto& v : found) out.insert(out.end(), v.begin(), v.end());
  std::sort(out.begin(), out.end());  // the report's order does not depend on threads
  return out;
}

std::pair<Vec, Vec> intersection_segment(const std::array<Vec, 3>& a, const std::array<Vec, 3>& b) {
  using K = CGAL::Exact_predicates_exact_constructions_kernel;
  auto point = [](const Vec& p) { return K::Point_3(p[0], p[1], p[2]); };
  auto back = [](const K::Point_3& p) {
    return Vec{CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z())};
  };
  const K::Triangle_3 ta(point(a[0]), point(a[1]), point(a[2])), tb(point(b[0]), point(b[1]), point(b[2]));
  const auto result = CGAL::intersection(ta, tb);
  if (!result) return {a[0], a[0]};  // touching only where they share corners (not reported as crossing)
  if (const auto* p = boost::get<K::Point_3>(&*result)) return {back(*p), back(*p)};
  if (const auto* s = boost::get<K::Segment_3>(&*result)) return {back(s->source()), back(s->target())};
  // A coplanar overlap (triangle or polygon): its two points farthest apart.
  std::vector<K::Point_3> pts;
  if (const auto* t = boost::get<K::Triangle_3>(&*result))
    pts = {t->vertex(0), t->vertex(1), t->vertex(2)};
  else if (const auto* v = boost::get<std::vector<K::Point_3>>(&*result))
    pts = *v;
  std::pair<Vec, Vec> best{a[0], a[0]};
  double far = -1;
  for (std::size_t i = 0; i < pts.size(); ++i)
    for (std::size_t j = i + 1; j < pts.size(); ++j) {
      const double d = CGAL::to_double(CGAL::squared_distance(pts[i], pts[j]));
      if (d > far) far = d, best = {back(pts[i]), back(pts[j])};
    }
  return best;
}

}  // namespace worldsmith::qa
