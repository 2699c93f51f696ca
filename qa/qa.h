// Mesh QA of glTF files: `worldsmith qa`, and the check of every build's own meshes.
#pragma once
#include <string>
#include <string_view>

#include "mesh/heightfield.h"
#include "qa/mesh_checks.h"
#include "qa/report.h"
#include "qa/rules.h"

namespace worldsmith::qa {

// Checks one file (bytes as read; `name` in messages and the report; external
// buffers and images relative to base_dir). `heightfield` (world axes), when
// given, adds heightmap_error. Throws InputError when the bytes cannot be
// parsed as glTF at all.
FileReport check_file(std::string_view bytes, const std::string& name, const std::string& base_dir, const Rules& rules,
                      const mesh::Heightfield* heightfield = nullptr);

// The same, never throwing for bad input: an unreadable file is a report that says why.
FileReport check_file_or_report(const std::string& path, const std::string& name, const Rules& rules,
                                const mesh::Heightfield* heightfield = nullptr);

// Terrain and roads meet exactly: every open edge of the road meshes is an
// edge around a hole in the terrain file, with identical end points, and every
// such hole edge belongs to a road. (World glTF axes, decoded positions.)
QaCheck road_seams(std::string_view terrain_glb, std::string_view roads_glb, const std::string& name);

}  // namespace worldsmith::qa
