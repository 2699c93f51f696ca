// The `build` command: every stage in order, the output directory, the manifest.
#pragma once
#include <string>
#include <vector>

#include "exporters/manifest.h"
#include "pipeline/log.h"
#include "pipeline/spec.h"
#include "terrain/terrain.h"

namespace worldsmith::pipeline {

struct BuildOptions {
  std::string out_dir = "out";
  int tile_size = 256;    // samples per terrain tile side; never changes the output
  bool no_draco = false;  // overrides the spec's export.meshes.draco
};

struct Build;  // what the stages have made so far (build.cpp)

// One stage of the build: whether a spec needs it, and what it adds to the
// Build (its typed result, its files, its part of the manifest).
// Which job runs a stage when a world is built as jobs (docs/distributed.md):
// the global one (once for the world), the tile jobs (a pure function of the
// spec, the global results and the tile with its halo), or the merge.
enum class StageScope { global, tile, merge };

struct BuildStage {
  const char* name;  // as the log and the manifest's "stages" say it
  bool (*runs)(const WorldSpec&);
  void (*run)(Build&);
  StageScope scope;
};

// The stages in the order they run; each reads only what earlier ones made.
const std::vector<BuildStage>& build_stages();

// What the global and tile jobs made, for the merge (pipeline/tile_jobs.h):
// the results of every stage that is not the merge's.
struct JobResults {
  terrain::Terrain terrain;                  // eroded heights (when erosion ran) and the biotope weights
  mesh::Heightfield blended;                 // the heights before erosion; empty without it
  terrain::CoarseErosion coarse_erosion;     // empty without erosion
  std::vector<exporters::StageTime> stages;  // the stages they ran, each with the seconds of all its jobs
};

// Builds a validated spec into options.out_dir: every stage, or with `jobs`
// only the merge's stages from the jobs' results. Throws std::runtime_error
// on runtime failures; files already renamed into place are complete.
void build_world(const WorldSpec& spec, const BuildOptions& options, Log& log, JobResults* jobs = nullptr);

}  // namespace worldsmith::pipeline
