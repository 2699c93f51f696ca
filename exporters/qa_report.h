// The QA report: a table for the terminal, report.json and report.html.
#pragma once
#include <array>
#include <string>
#include <vector>

#include "mesh/mesh_checks.h"

namespace worldsmith::exporters {

struct QaPrimitiveReport {
  std::string name;
  std::size_t vertices = 0, triangles = 0;
  std::vector<mesh::QaCheck> checks;
};

struct QaFileReport {
  std::string path;
  std::size_t triangles = 0;
  std::vector<QaPrimitiveReport> primitives;
  std::vector<mesh::QaCheck> set_checks;  // across the file's primitives: tile_borders, heightmap_error
  std::array<double, 4> ground_box{};     // x_min, z_min, x_max, z_max in the file's glTF axes, for the picture
  bool passed() const;
  std::vector<const mesh::QaCheck*> failed() const;
};

std::string qa_table(const std::vector<QaFileReport>& files);
std::string qa_json(const std::vector<QaFileReport>& files);
std::string qa_html(const std::vector<QaFileReport>& files);

}  // namespace worldsmith::exporters
