// Topology checks of triangle meshes on OpenMesh's half-edge structure.
#pragma once
#include <array>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "mesh/tin.h"

namespace worldsmith::qa {

struct TopologyReport {
  std::size_t vertices = 0, faces = 0;
  std::size_t rejected_faces = 0;  // faces OpenMesh could not add: non-manifold edges or inconsistent winding
  std::size_t non_manifold_vertices = 0;
  std::size_t boundary_loops = 0;
  std::size_t degenerate_faces = 0;  // area below 1e-12 m^2
  std::size_t flipped_faces = 0;     // facing against `up` (when given)
  std::size_t isolated_vertices = 0;
  bool manifold() const { return rejected_faces == 0 && non_manifold_vertices == 0; }
  std::string summary() const;
};

// `up`: faces whose normal has a negative component along it count as flipped;
// `check_up_faces` limits that test to the first faces (e.g. a TIN's surface,
// not its vertical skirts).
TopologyReport check_topology(std::span<const std::array<double, 3>> positions,
                              std::span<const mesh::Triangle> triangles,
                              std::optional<std::array<double, 3>> up = std::nullopt,
                              std::size_t check_up_faces = std::size_t(-1));

// OpenMesh reports refused faces on a global stream that is not safe to set
// up from several threads at once: this silences it, once, for every caller.
void silence_openmesh();

}  // namespace worldsmith::qa
