// The QA report: a table for the terminal, report.json (schema/qa-report.schema.json),
// report.html and JUnit XML.
#pragma once
#include <array>
#include <string>
#include <vector>

#include "qa/mesh_checks.h"

namespace worldsmith::qa {

struct PrimitiveReport {
  std::string name;  // the mesh's name (or "mesh N"), " primitive K" when it has several
  int mesh = -1, index = -1;
  std::vector<std::string> nodes;  // the nodes that draw it; empty: in no scene (checked in its own frame)
  int mode = 4;
  std::size_t vertices = 0, triangles = 0;
  std::vector<QaCheck> checks;  // every check that ran, severity applied
};

struct FileReport {
  std::string path;
  std::string unreadable;  // why the file could not be read at all; empty: it was read
  std::size_t triangles = 0;
  std::vector<PrimitiveReport> primitives;
  std::vector<QaCheck> file_checks;  // across the file: images, tile_borders, heightmap_error, ...
  Vec lo{}, hi{};                    // the bounding box of its positions (glTF axes), for the pictures
  std::vector<Vec> sample;           // up to 150 of its vertices, evenly spread: the asset's shape in the pictures
  bool readable() const { return unreadable.empty(); }
  bool passed() const;                           // readable and no error-severity finding
  std::vector<const QaCheck*> failed() const;    // checks with error findings
  std::vector<const QaCheck*> warnings() const;  // checks with warning findings
};

std::string qa_table(const std::vector<FileReport>& files);
std::string qa_json(const std::vector<FileReport>& files);
// viewer: when not empty, the URL of a pack's viewer (viewer/index.html,
// relative to the report): each located finding links to its spot there.
std::string qa_html(const std::vector<FileReport>& files, const std::string& viewer = "");
std::string qa_junit(const std::vector<FileReport>& files);

}  // namespace worldsmith::qa
