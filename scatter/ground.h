// Embree scenes: the shipped ground (terrain LOD0 and road meshes) for ray
// casts, and one scene per asset for exact collisions. The one Embree TU.
#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "scatter/asset.h"

namespace worldsmith::scatter {

// Triangles in world metres.
struct TriangleSoup {
  std::vector<std::array<double, 3>> positions;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  void append(const TriangleSoup& other);
};

struct GroundHit {
  double z = 0.0;
  std::array<double, 3> normal{0.0, 0.0, 1.0};  // unit, facing up
  bool road = false;                            // the hit triangle is a road mesh's
};

// The surface instances stand on. Embree works in float, so positions are kept
// relative to `origin` (the world's south-west corner) and hits are exact to
// float rounding there (well under a millimetre in a 4 km world).
class GroundScene {
 public:
  GroundScene(TriangleSoup terrain, TriangleSoup roads, std::array<double, 2> origin);  // kept for exact heights
  ~GroundScene();
  GroundScene(const GroundScene&) = delete;
  GroundScene& operator=(const GroundScene&) = delete;
  // The highest surface at (x, y), or none outside the meshes. Thread-safe.
  std::optional<GroundHit> cast_down(double x, double y) const;
  // n casts at once (packets of 16): hits[k] for (x[k], y[k]).
  void cast_down(const double* x, const double* y, std::size_t n, std::optional<GroundHit>* hits) const;
  std::size_t triangles() const;
  // Does any world segment (a[k], b[k]) cross a road mesh triangle? Thread-safe.
  bool road_segments_hit(const std::array<double, 3>* a, const std::array<double, 3>* b, std::size_t n) const;
  const TriangleSoup& roads() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One asset's collision mesh as an Embree scene in its own frame, shared by all
// its instances. Two placed meshes intersect exactly when an edge of one
// crosses a triangle of the other; edges are cast as rays of their own length.
class AssetScene {
 public:
  explicit AssetScene(const AssetMesh& mesh);
  ~AssetScene();
  AssetScene(const AssetScene&) = delete;
  AssetScene& operator=(const AssetScene&) = delete;
  // Does any of the segments (a[k], b[k]) (asset frame) cross a triangle? Thread-safe.
  bool any_segment_hits(const std::array<float, 3>* a, const std::array<float, 3>* b, std::size_t n) const;
  // Is the point (asset frame) inside the mesh? Only a closed mesh (every edge
  // shared by two triangles) has an inside; an open one contains nothing.
  // The parity of the crossings of one skewed ray. Thread-safe.
  bool contains(const std::array<float, 3>& p) const;
  bool closed() const { return closed_; }
  const AssetMesh& mesh() const { return mesh_; }
  // Unique undirected edges of the mesh (vertex index pairs).
  const std::vector<std::array<std::uint32_t, 2>>& edges() const { return edges_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  AssetMesh mesh_;
  std::vector<std::array<std::uint32_t, 2>> edges_;
  bool closed_ = false;
};

}  // namespace worldsmith::scatter
