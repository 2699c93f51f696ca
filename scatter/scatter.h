// The scatter stage's core: species rules -> candidates -> ground ray casts ->
// rules -> exact collisions -> instances. Knows nothing of specs or files.
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "mesh/heightfield.h"
#include "scatter/asset.h"
#include "scatter/ground.h"

namespace worldsmith::scatter {

struct Interval {
  double min = -1e300, max = 1e300;
  bool contains(double v) const { return v >= min && v <= max; }
};

struct SpeciesRules {
  std::string name;
  int asset = 0;                // index into ScatterInput::assets
  double density = 0.0;         // instances per m^2 where the density map is 1
  std::int64_t count = -1;      // >= 0: keep the first `count` placed (by rank) instead
  double spacing = 1.0;         // metres between instances of this species
  double spacing_others = 0.0;  // metres from instances of species placed earlier
  Interval slope_deg{0.0, 90.0};
  Interval altitude;
  Interval relative_height;
  double relative_radius = 50.0;
  Interval road_distance{0.0, 1e300};
  int priority = 0;
  double priority_radius = 0.0;
  Interval yaw_deg{0.0, 360.0};
  double align = 0.0;  // 0 upright .. 1 the surface normal
  Interval scale{1.0, 1.0};
  std::uint64_t seed = 0;
  bool collide = true;
};

// One placed instance. The asset's frame maps to the world by
// p_world = position + rotation * (scale * p_asset).
struct Instance {
  int species = 0;
  std::array<double, 3> position{};  // world metres (X east, Y north, Z up)
  std::array<double, 9> rotation{};  // column-major 3x3, world axes
  double scale = 1.0;
  std::uint64_t rank = 0;  // the candidate's rank (lower places first)
};

enum class Reason : int { slope, altitude, relative_height, road, spacing, priority, collision, count, no_ground };
inline constexpr int kReasons = 9;
const char* reason_name(Reason r);

struct Rejected {
  int species = 0;
  std::array<double, 3> position{};
  Reason reason = Reason::slope;
};

struct SpeciesStats {
  std::size_t candidates = 0;  // after thinning by the density map
  std::size_t placed = 0;
  std::array<std::size_t, kReasons> rejected{};
  std::size_t ground_rays = 0, collision_rays = 0;
  std::size_t rounds = 0;  // parallel rounds of the rank-order choice
  double seconds = 0.0;
  // Wall time of: candidates, ground casts (and rank sort), place rules and
  // earlier species, the species' own choice, bookkeeping.
  std::array<double, 5> phase_seconds{};
};

// row(j, i0, i1, out): the density factors of samples i0 .. i1 - 1 of row j
// (row 0 = south) into out, from any thread. The scatter asks for the four
// samples round each candidate (and, for a species with a count, for every
// row once to sum them): no map of the world is made.
using DensityRow = std::function<void(int j, int i0, int i1, float* out)>;

struct ScatterInput {
  const mesh::Heightfield* heights = nullptr;  // the carved field: extent, relative heights
  // The shipped terrain and road meshes. Road distances are measured to the
  // road meshes' open edges (the deck outlines), negative where the ground is a road.
  const GroundScene* ground = nullptr;
  std::vector<Asset> assets;
  std::vector<SpeciesRules> species;
  // A species' density factor, 0..1, on the heightfield's samples, read
  // bilinearly between them: the blended biotope weights times noise and
  // masks. Asked for once per species, when it is placed; the DensityRow is
  // dropped after its candidates. Not set, or an empty DensityRow: 1 everywhere.
  std::function<DensityRow(std::size_t species)> density;
  bool keep_rejected = false;
};

struct ScatterResult {
  std::vector<Instance> instances;  // species in input order; within one, by rank
  std::vector<Rejected> rejected;   // when keep_rejected
  std::vector<SpeciesStats> stats;  // per species
  std::size_t ground_rays = 0;      // rays cast onto the ground
  double ground_seconds = 0.0;      // wall time of those casts
  std::size_t collision_rays = 0;   // edge segments cast against asset and road meshes
};

// Candidates per m^2 at most for a spacing (denser requests are clipped to it).
inline double max_candidates_per_m2(double spacing) { return 4.0 / (spacing * spacing); }

// Places every species: higher priority first (ties in input order). The
// result is a function of the input alone, whatever the thread count.
ScatterResult scatter(const ScatterInput& input, const std::function<void(double)>& progress = {});

}  // namespace worldsmith::scatter
