// The `plan` command: a world cut into tile jobs (docs/distributed.md).
#pragma once
#include <string>

#include "pipeline/spec.h"

namespace worldsmith::pipeline {

struct PlanCommand {
  std::string out_dir;
  int tile_quads = 0;  // quads per tile job side; 0 = the largest multiple of the mesh tiles of at most 2048
};

// The tile plan's text (plan.json): the world, the tiles (cores on the mesh
// tile grid, and cores grown by the halo the tile stages read, clipped to
// the world), each stage with its scope (global, tile, merge), and the jobs.
// InputError when tile_quads is not a positive multiple of the mesh tiles.
std::string tile_plan_json(const WorldSpec& spec, int tile_quads);

// Validates nothing more than the spec already was; writes DIR/spec.json (the
// spec as read, normalised) and DIR/plan.json, each atomically.
void run_plan_command(const WorldSpec& spec, const PlanCommand& command);

}  // namespace worldsmith::pipeline
