// `worldsmith qa`: every glTF file given or found, checked and reported.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "pipeline/log.h"

namespace worldsmith::pipeline {

struct QaCommand {
  std::vector<std::string> inputs;  // files or directories (searched for .glb and .gltf)
  std::optional<std::string> rules;
  std::optional<std::string> heightmap;
  double z_min = 0.0, z_max = 0.0, spacing = 1.0;
  bool json = false;
  std::string out_dir;  // report.json and report.html; empty: none
  std::optional<std::string> junit;
};

// 0: every file passed; 1: an error finding; 2: a file could not be read (the
// report of everything else is written first). InputError for bad options or
// rules (then nothing is written).
int run_qa_command(const QaCommand& command, Log& log);

}  // namespace worldsmith::pipeline
