// `worldsmith mesh`: any 16-bit heightmap into LOD GLBs, without a world spec.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "pipeline/log.h"

namespace worldsmith::pipeline {

struct MeshCommand {
  std::string heightmap;
  double z_min = 0.0, z_max = 0.0;  // metres for values 0 and 65535
  double spacing = 1.0;
  std::optional<double> max_error;
  std::optional<std::size_t> max_triangles;
  std::vector<double> lods;  // errors of LOD1, LOD2, ... after LOD0
  int tile = 0;              // quads per tile; 0 = 512
  float skirt = 0.0f;
  bool draco = true;
  std::string out;  // LOD0's file; LOD k goes to <stem>_lod<k>.glb beside it
};

// Checks the options and the image (InputError on anything wrong), meshes,
// then writes every file (nothing is written if any level fails).
void run_mesh_command(const MeshCommand& command, Log& log);

}  // namespace worldsmith::pipeline
