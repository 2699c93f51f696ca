// Erosion of the blended heightfield into a landscape: rivers cut valleys and
// fill plains, hillslopes creep, cliffs fall to scree.
//
// On a coarse grid (a few metres per cell) the whole world is eroded as one:
// fluvial incision by the stream-power law, solved implicitly along the
// drainage stack (Braun & Willett 2013, n = 1), with sediment deposited as
// Yuan et al. 2019 add it (G), over priority-flood drainage so that every cell
// drains; hillslope diffusion; thermal collapse to a talus angle. The coarse
// change is interpolated onto the full grid; where water gathers, the detail
// finer than the coarse grid is worn off the beds; a talus pass at full
// resolution takes what the coarse grid cannot see.
//
// Optionally the ground rises as it erodes (uplift in proportion to the
// blended height, Cordonnier et al. 2016's authoring idea): rivers then
// grade towards the balance of uplift and incision, S = k A^-m, where
// erosion of the initial noise alone leaves slopes the noise set.
//
// Deterministic: the coarse passes are sequential or Jacobi (each cell from
// the previous iterate), the fine pass Jacobi, so any thread count gives the
// same bits. The coarse grid depends on the world's size and spacing only.
//
// Cost (measured in docs/PERFORMANCE.md): the coarse steps are
// O(steps * n / factor²), their floods sequential; the fine pass is
// O(fine_talus_iterations * n) and parallel, with two floats per sample of a
// tile and its halo as scratch.
#pragma once
#include <array>
#include <memory>
#include <cstdint>
#include <functional>
#include <vector>

#include "mesh/heightfield.h"
#include "terrain/drainage.h"

namespace worldsmith::terrain {

// How one biotope's ground erodes; blended per sample with the biotope weights.
struct Material {
  double erodibility = 1.0;  // multiplies the stream power
  double talus_deg = 35.0;   // the steepest slope loose rock holds
  double deposition = 1.0;   // multiplies G
  double uplift = 1.0;       // multiplies the uplift (0: a basin that does not rise)
};

struct ErosionParams {
  int steps = 40;              // coarse time steps
  double cell = 0.0;           // metres per coarse cell; 0: the longer side / 512, at least 2 samples
  double stream_power = 0.01;  // K dt per step with m = 0.5 (dimensionless)
  double area_exponent = 0.5;  // m; the slope exponent n is 1
  double deposition = 1.0;     // G (0: detachment-limited, every grain leaves)
  double diffusion = 2.0;      // hillslope diffusivity times dt per step, m²
  int talus_iterations = 10;   // per coarse step
  int fine_talus_iterations = 24;
  double uplift = 0.0;        // m per step at the highest blended ground, in proportion to the height above the lowest
  double base_uplift = 0.0;   // m per step everywhere
  double channel_area = 1e3;  // m² of drainage that wears half the sub-coarse detail off a bed (0: none)
  std::vector<Material> materials;  // per biotope, in spec order
};

struct ErosionResult {
  int coarse_width = 0, coarse_height = 0;
  double coarse_cell = 0.0;      // metres
  std::vector<float> eroded;     // per sample: metres of ground removed (>= 0)
  std::vector<float> deposited;  // per sample: metres of ground added (>= 0)
  SurfaceDrainage surface;       // of the eroded heights
};

// The world-wide part: the coarse grid's steps. Its size is the world's over
// the factor squared (505² for 2017², 2,040² for a 32k² world at factor 16).
struct CoarseErosion {
  int factor = 1;               // samples per coarse cell
  int width = 0, height = 0;    // nodes; node I sits on sample min(I * factor, width - 1)
  double cell = 0.0;            // metres
  std::vector<double> change;   // metres per node, eroded minus blended
  std::vector<double> blended;  // metres per node: the blended heights restricted to the coarse grid
  std::vector<double>
      log_area;  // per node: ln of the eroded coarse grid's drainage area in m² (none: beds keep their detail)
};
CoarseErosion erode_coarse(const mesh::Heightfield& blended, const std::vector<std::vector<std::uint8_t>>& layers,
                           const ErosionParams& params, const std::function<void(double)>& progress = {});

// The same from the world's rows in blocks, top to bottom from row 0 (a
// global job streams the terrain so): memory on the coarse grid and one
// block, the bits erode_coarse gives.
class CoarseGrid {
 public:
  CoarseGrid(int width, int height, double spacing, const ErosionParams& params);
  ~CoarseGrid();
  // World rows [j0, j0 + rows.height()): the blended heights, full width, and
  // the biotope weights of those samples alone (row-major, as Terrain's).
  void add_rows(const mesh::Heightfield& rows, const std::vector<std::vector<std::uint8_t>>& layers, int j0);
  CoarseErosion erode(const std::function<void(double)>& progress = {});

 private:
  struct Nodes;
  ErosionParams params_;
  int width_, height_, factor_ = 0, next_row_ = 0;
  double spacing_;
  std::unique_ptr<Nodes> nodes_;
};

// Samples either side of a rectangle that its fine pass reads: the fine talus
// passes (each Jacobi pass is exact one sample further in).
int fine_halo(const ErosionParams& params);

// Where the fields erode_fine works on lie in the world: by default they are
// the whole world; a tile job's hold only the samples from world sample `at`
// on, of a world world_width x world_height.
struct WorldWindow {
  std::array<int, 2> at{0, 0};
  int world_width = 0, world_height = 0;  // 0: the fields' own
};

// The full-resolution part for one rectangle (world samples): writes out's
// samples inside rect from `blended` within rect grown by fine_halo (clipped
// to the world) and the coarse change. A rectangle alone gives the bits the
// whole world gives, in a window of the world too (which must hold that halo).
void erode_fine(const mesh::Heightfield& blended, const mesh::Rect& rect,
                const std::vector<std::vector<std::uint8_t>>& layers, const ErosionParams& params,
                const CoarseErosion& coarse, mesh::Heightfield& out, const WorldWindow& window = {});

// The erosion and deposition depths of every sample and the drainage of the eroded heights.
ErosionResult erosion_result(const mesh::Heightfield& blended, const mesh::Heightfield& eroded,
                             const CoarseErosion& coarse);

// Both parts over the whole world, in place, then the erosion and deposition
// depths and the drainage of the result. layers: per biotope one weight per sample summing
// to 255 (terrain::Terrain's). Runs on the current TBB arena.
ErosionResult erode(mesh::Heightfield& heights, const std::vector<std::vector<std::uint8_t>>& layers,
                    const ErosionParams& params, const std::function<void(double)>& progress = {});

}  // namespace worldsmith::terrain
