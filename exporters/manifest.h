// manifest.json: every file written, the spec hash, the UE5 import settings, timings.
#pragma once
#include <string>
#include <vector>

#include "exporters/files.h"
#include "exporters/landscape.h"

namespace worldsmith::exporters {

struct StageTime {
  std::string name;
  double seconds = 0.0;
};

struct ManifestInfo {
  std::string world_name;
  std::string spec_sha256;
  std::vector<WrittenFile> inputs;  // files the spec refers to (bytes unused)
  std::vector<std::string> biotopes;
  int width = 0, height = 0;
  double spacing = 1.0;
  HeightEncoding encoding;
  LandscapeImport landscape;
  std::vector<StageTime> stages;
  std::vector<std::string> notes;
};

// The manifest's text: keys sorted, two-space indent; `files` as given.
std::string manifest_json(const ManifestInfo& info, const std::vector<WrittenFile>& files);

}  // namespace worldsmith::exporters
