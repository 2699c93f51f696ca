// Writes the generated parts of schema/world.schema.json and docs/world-spec.md
// from the spec's section tables, and of schema/qa-rules.schema.json and
// docs/qa.md from the QA rules tables: `worldsmith_spec_docs SOURCE_DIR`
// (`make spec-docs`).
#include <cstdio>
#include <exception>
#include <fstream>
#include <sstream>
#include <string>

#include "pipeline/spec_fields.h"
#include "qa/rules.h"

namespace {

std::string read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot read");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_if_changed(const std::string& path, const std::string& text) {
  if (read(path) == text) return;
  std::ofstream(path, std::ios::binary) << text;
  std::printf("wrote %s\n", path.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: worldsmith_spec_docs SOURCE_DIR\n");
    return 2;
  }
  try {
    const std::string dir = argv[1];
    const std::string schema = dir + "/schema/world.schema.json", doc = dir + "/docs/world-spec.md";
    write_if_changed(schema, worldsmith::pipeline::generated_world_schema(read(schema)));
    write_if_changed(doc, worldsmith::pipeline::generated_world_spec_doc(read(doc)));
    const std::string rules = dir + "/schema/qa-rules.schema.json", qa_doc = dir + "/docs/qa.md";
    write_if_changed(rules, worldsmith::qa::generated_rules_schema(read(rules)));
    write_if_changed(qa_doc, worldsmith::qa::generated_qa_doc(read(qa_doc)));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "worldsmith_spec_docs: %s\n", e.what());
    return 1;
  }
  return 0;
}
