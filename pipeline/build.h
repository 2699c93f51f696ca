// The `build` command: every stage in order, the output directory, the manifest.
#pragma once
#include <string>

#include "pipeline/log.h"
#include "pipeline/spec.h"

namespace worldsmith::pipeline {

struct BuildOptions {
  std::string out_dir = "out";
  int tile_size = 256;  // samples per terrain tile side; never changes the output
  bool no_draco = false;  // overrides the spec's export.meshes.draco
};

// Builds a validated spec into options.out_dir. Throws std::runtime_error on
// runtime failures; files already renamed into place are complete.
void build_world(const WorldSpec& spec, const BuildOptions& options, Log& log);

}  // namespace worldsmith::pipeline
