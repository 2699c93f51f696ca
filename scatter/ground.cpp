#include "scatter/ground.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>

namespace worldsmith::scatter {

void TriangleSoup::append(const TriangleSoup& other) {
  const auto base = std::uint32_t(positions.size());
  positions.insert(positions.end(), other.positions.begin(), other.positions.end());
  for (const auto& t : other.triangles) triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

namespace {

RTCDevice shared_device() {
  // One device for the process, so its creation cost is paid once.
  static RTCDevice device = [] {
    RTCDevice d = rtcNewDevice(nullptr);
    if (!d)
      throw std::runtime_error("Embree: cannot create a device (error " +
                               std::to_string(int(rtcGetDeviceError(nullptr))) + ")");
    return d;
  }();
  return device;
}

// A triangle geometry of float vertices (offset by `origin`) attached to `scene`.
void attach_triangles(RTCScene scene, const std::vector<std::array<float, 3>>& v,
                      const std::vector<std::array<std::uint32_t, 3>>& t) {
  if (t.empty()) return;
  RTCGeometry g = rtcNewGeometry(shared_device(), RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(
      rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), v.size()));
  auto* ib = static_cast<unsigned*>(
      rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), t.size()));
  for (std::size_t k = 0; k < v.size(); ++k) std::copy_n(v[k].data(), 3, vb + 3 * k);
  for (std::size_t k = 0; k < t.size(); ++k) std::copy_n(t[k].data(), 3, ib + 3 * k);
  rtcCommitGeometry(g);
  rtcAttachGeometry(scene, g);
  rtcReleaseGeometry(g);
}

RTCScene new_scene() {
  RTCScene s = rtcNewScene(shared_device());
  // Robust: rays through shared edges and vertices must not slip between triangles.
  rtcSetSceneFlags(s, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(s, RTC_BUILD_QUALITY_HIGH);
  return s;
}

// Lane k of a packet: a ray from org along dir, from 0 to tfar (in units of dir).
void set_lane(RTCRay16& r, std::size_t k, const std::array<float, 3>& org, const std::array<float, 3>& dir,
              float tfar) {
  r.org_x[k] = org[0], r.org_y[k] = org[1], r.org_z[k] = org[2];
  r.dir_x[k] = dir[0], r.dir_y[k] = dir[1], r.dir_z[k] = dir[2];
  r.tnear[k] = 0.0f;
  r.tfar[k] = tfar;
  r.mask[k] = 0xffffffffu;
  r.time[k] = 0.0f;
  r.flags[k] = 0;
}

// Any segment (a[k], b[k]) crossing a triangle of `scene`?
bool segments_occluded(RTCScene scene, const std::array<float, 3>* a, const std::array<float, 3>* b, std::size_t n) {
  RTCIntersectContext context;
  for (std::size_t base = 0; base < n; base += 16) {
    const std::size_t m = std::min<std::size_t>(16, n - base);
    alignas(64) int valid[16];
    alignas(64) RTCRay16 r;
    for (std::size_t k = 0; k < 16; ++k) {
      valid[k] = k < m ? -1 : 0;
      const std::size_t i = base + std::min(k, m - 1);
      // The segment, in units of its own direction.
      set_lane(r, k, a[i], {b[i][0] - a[i][0], b[i][1] - a[i][1], b[i][2] - a[i][2]}, 1.0f);
    }
    rtcInitIntersectContext(&context);
    rtcOccluded16(valid, scene, &context, &r);
    for (std::size_t k = 0; k < m; ++k)
      if (r.tfar[k] < 0.0f) return true;  // Embree marks an occluded ray with tfar = -inf
  }
  return false;
}

}  // namespace

struct GroundScene::Impl {
  RTCScene scene = nullptr, road_scene = nullptr;
  std::array<double, 2> origin{};
  float top = 0.0f;
  int road_geom = -1;  // the roads' geometry id in `scene` (terrain is 0)
  TriangleSoup terrain, roads;
  std::size_t triangles = 0;

  // The hit's height and normal from the double-precision triangle under (x, y).
  GroundHit exact(unsigned geom, unsigned prim, double x, double y) const {
    const TriangleSoup& s = int(geom) == road_geom ? roads : terrain;
    const auto& t = s.triangles[prim];
    const auto &a = s.positions[t[0]], &b = s.positions[t[1]], &c = s.positions[t[2]];
    const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
    const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
    double nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
    if (nz < 0.0) nx = -nx, ny = -ny, nz = -nz;
    const double len = std::sqrt(nx * nx + ny * ny + nz * nz);
    GroundHit h;
    h.road = int(geom) == road_geom;
    h.normal = {nx / len, ny / len, nz / len};
    // The plane through a with normal n at (x, y); a vertical triangle (nz 0) cannot be hit from above.
    h.z = nz > 0.0 ? a[2] - (nx * (x - a[0]) + ny * (y - a[1])) / nz : a[2];
    return h;
  }
};

GroundScene::GroundScene(TriangleSoup terrain_soup, TriangleSoup road_soup, std::array<double, 2> origin)
    : impl_(std::make_unique<Impl>()) {
  impl_->origin = origin;
  impl_->terrain = std::move(terrain_soup);
  impl_->roads = std::move(road_soup);
  const TriangleSoup &terrain = impl_->terrain, &roads = impl_->roads;
  impl_->scene = new_scene();
  double top = -1e300;
  auto to_float = [&](const TriangleSoup& s) {
    std::vector<std::array<float, 3>> v(s.positions.size());
    for (std::size_t k = 0; k < v.size(); ++k) {
      v[k] = {float(s.positions[k][0] - origin[0]), float(s.positions[k][1] - origin[1]), float(s.positions[k][2])};
      top = std::max(top, s.positions[k][2]);
    }
    return v;
  };
  attach_triangles(impl_->scene, to_float(terrain), terrain.triangles);
  if (!roads.triangles.empty()) {
    impl_->road_geom = terrain.triangles.empty() ? 0 : 1;
    const auto v = to_float(roads);
    attach_triangles(impl_->scene, v, roads.triangles);
    impl_->road_scene = new_scene();
    attach_triangles(impl_->road_scene, v, roads.triangles);
    rtcCommitScene(impl_->road_scene);
  }
  rtcCommitScene(impl_->scene);
  impl_->top = float(top) + 10.0f;
  impl_->triangles = terrain.triangles.size() + roads.triangles.size();
}

GroundScene::~GroundScene() {
  if (impl_ && impl_->scene) rtcReleaseScene(impl_->scene);
  if (impl_ && impl_->road_scene) rtcReleaseScene(impl_->road_scene);
}

bool GroundScene::road_segments_hit(const std::array<double, 3>* a, const std::array<double, 3>* b,
                                    std::size_t n) const {
  if (!impl_->road_scene) return false;
  std::vector<std::array<float, 3>> fa(n), fb(n);
  for (std::size_t k = 0; k < n; ++k) {
    fa[k] = {float(a[k][0] - impl_->origin[0]), float(a[k][1] - impl_->origin[1]), float(a[k][2])};
    fb[k] = {float(b[k][0] - impl_->origin[0]), float(b[k][1] - impl_->origin[1]), float(b[k][2])};
  }
  return segments_occluded(impl_->road_scene, fa.data(), fb.data(), n);
}

const TriangleSoup& GroundScene::roads() const { return impl_->roads; }

std::size_t GroundScene::triangles() const { return impl_->triangles; }

std::optional<GroundHit> GroundScene::cast_down(double x, double y) const {
  std::optional<GroundHit> h;
  cast_down(&x, &y, 1, &h);
  return h;
}

void GroundScene::cast_down(const double* x, const double* y, std::size_t n, std::optional<GroundHit>* hits) const {
  RTCIntersectContext context;
  for (std::size_t base = 0; base < n; base += 16) {
    const std::size_t m = std::min<std::size_t>(16, n - base);
    alignas(64) int valid[16];
    alignas(64) RTCRayHit16 rh;
    for (std::size_t k = 0; k < 16; ++k) {
      valid[k] = k < m ? -1 : 0;
      const std::size_t i = base + std::min(k, m - 1);
      set_lane(rh.ray, k, {float(x[i] - impl_->origin[0]), float(y[i] - impl_->origin[1]), impl_->top},
               {0.0f, 0.0f, -1.0f}, std::numeric_limits<float>::infinity());
      rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcInitIntersectContext(&context);
    rtcIntersect16(valid, impl_->scene, &context, &rh);
    for (std::size_t k = 0; k < m; ++k) {
      if (rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID)
        hits[base + k].reset();
      else
        hits[base + k] = impl_->exact(rh.hit.geomID[k], rh.hit.primID[k], x[base + k], y[base + k]);
    }
  }
}

struct AssetScene::Impl {
  RTCScene scene = nullptr;
};

AssetScene::AssetScene(const AssetMesh& mesh) : impl_(std::make_unique<Impl>()), mesh_(mesh) {
  impl_->scene = new_scene();
  attach_triangles(impl_->scene, mesh.positions, mesh.triangles);
  rtcCommitScene(impl_->scene);
  std::map<std::array<std::uint32_t, 2>, int> uses;
  for (const auto& t : mesh.triangles)
    for (int e = 0; e < 3; ++e) {
      const auto [a, b] = std::minmax(t[e], t[(e + 1) % 3]);
      if (a != b) ++uses[{a, b}];
    }
  closed_ = !uses.empty();
  for (const auto& [e, n] : uses) {
    edges_.push_back(e);
    closed_ = closed_ && n == 2;
  }
}

AssetScene::~AssetScene() {
  if (impl_ && impl_->scene) rtcReleaseScene(impl_->scene);
}

bool AssetScene::contains(const std::array<float, 3>& p) const {
  if (!closed_) return false;
  // A direction no built-in edge or face lies along, so the ray meets faces, not edges.
  const float d[3] = {0.8660254f, 0.4226183f, 0.2672612f};
  RTCIntersectContext context;
  int crossings = 0;
  float from = 0.0f;
  for (int guard = 0; guard < 1000; ++guard) {
    RTCRayHit rh;
    rh.ray.org_x = p[0], rh.ray.org_y = p[1], rh.ray.org_z = p[2];
    rh.ray.dir_x = d[0], rh.ray.dir_y = d[1], rh.ray.dir_z = d[2];
    rh.ray.tnear = from;
    rh.ray.tfar = std::numeric_limits<float>::infinity();
    rh.ray.mask = 0xffffffffu, rh.ray.time = 0.0f, rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcInitIntersectContext(&context);
    rtcIntersect1(impl_->scene, &context, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) break;
    ++crossings;
    from = std::nextafter(rh.ray.tfar, std::numeric_limits<float>::infinity()) * 1.0000005f + 1e-7f;
  }
  return crossings % 2 == 1;
}

bool AssetScene::any_segment_hits(const std::array<float, 3>* a, const std::array<float, 3>* b, std::size_t n) const {
  return segments_occluded(impl_->scene, a, b, n);
}

}  // namespace worldsmith::scatter
