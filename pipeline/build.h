// The `build` command: every stage in order, the output directory, the manifest.
#pragma once
#include <string>
#include <vector>

#include "pipeline/log.h"
#include "pipeline/spec.h"

namespace worldsmith::pipeline {

struct BuildOptions {
  std::string out_dir = "out";
  int tile_size = 256;    // samples per terrain tile side; never changes the output
  bool no_draco = false;  // overrides the spec's export.meshes.draco
};

struct Build;  // what the stages have made so far (build.cpp)

// One stage of the build: whether a spec needs it, and what it adds to the
// Build (its typed result, its files, its part of the manifest).
// Where a stage's work goes in a world built as tile jobs (docs/distributed.md):
// once for the world, per tile (a pure function of the spec, the global
// results and the tile with its halo), or when the tiles are merged.
enum class StageScope { global, tile, merge };

struct BuildStage {
  const char* name;  // as the log and the manifest's "stages" say it
  bool (*runs)(const WorldSpec&);
  void (*run)(Build&);
  StageScope scope;
};

// The stages in the order they run; each reads only what earlier ones made.
const std::vector<BuildStage>& build_stages();

// Builds a validated spec into options.out_dir. Throws std::runtime_error on
// runtime failures; files already renamed into place are complete.
void build_world(const WorldSpec& spec, const BuildOptions& options, Log& log);

}  // namespace worldsmith::pipeline
