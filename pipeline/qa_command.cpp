#include "pipeline/qa_command.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "exporters/files.h"
#include "exporters/landscape.h"
#include "mesh/error.h"
#include "mesh/image.h"
#include "qa/qa.h"

namespace worldsmith::pipeline {

namespace fs = std::filesystem;

int run_qa_command(const QaCommand& c, Log& log) {
  const qa::RuleSet rules = c.rules ? qa::read_rules(*c.rules) : qa::profile("default");
  // Each file with the path its rules' globs match: relative to the directory it was found in.
  struct Input {
    std::string path, relative;
  };
  std::vector<Input> files;
  for (const auto& in : c.inputs) {
    std::error_code ec;
    if (fs::is_directory(in, ec)) {
      std::vector<Input> found;
      for (auto it = fs::recursive_directory_iterator(in, fs::directory_options::skip_permission_denied, ec);
           !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
        std::string ext = it->path().extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return char(std::tolower(ch)); });
        if (it->is_regular_file(ec) && (ext == ".glb" || ext == ".gltf"))
          found.push_back({it->path().string(), fs::relative(it->path(), in, ec).generic_string()});
      }
      if (ec) throw InputError(in + ": cannot list the directory: " + ec.message());
      std::sort(found.begin(), found.end(), [](const Input& a, const Input& b) { return a.path < b.path; });
      if (found.empty()) throw InputError(in + ": no .glb or .gltf files in this directory");
      files.insert(files.end(), found.begin(), found.end());
    } else if (fs::exists(in, ec)) {
      files.push_back({in, fs::path(in).generic_string()});
    } else {
      throw InputError(in + ": no such file or directory");
    }
  }
  mesh::Heightfield field;
  if (c.heightmap) {
    if (!(c.z_max > c.z_min)) throw InputError("--z-range: expected MIN MAX with MIN < MAX");
    if (!(c.spacing > 0)) throw InputError("--spacing: expected a positive number of metres");
    const auto h = exporters::read_heightmap16(*c.heightmap);
    field = mesh::Heightfield(h.width, h.height, c.spacing, 0.0, 0.0);
    for (int row = 0; row < h.height; ++row)  // row 0 is the north edge
      for (int i = 0; i < h.width; ++i)
        field.at(i, mesh::grid_row(row, h.height)) = exporters::heightmap_metres(
            h.values[std::size_t(row) * std::size_t(h.width) + std::size_t(i)], c.z_min, c.z_max);
  }
  log.stage_begin("qa");
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<qa::FileReport> reports(files.size());
  std::atomic<std::size_t> done{0};
  tbb::parallel_for(std::size_t(0), files.size(), std::size_t(1), [&](std::size_t k) {
    reports[k] = qa::check_file_or_report(files[k].path, files[k].path, rules.for_path(files[k].relative),
                                          c.heightmap ? &field : nullptr);
    log.progress(double(++done) / double(files.size()));
  });
  log.stage_end(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());

  const std::string text = c.json ? qa::qa_json(reports) : qa::qa_table(reports);
  std::fwrite(text.data(), 1, text.size(), stdout);
  std::fflush(stdout);
  if (!c.out_dir.empty()) {
    exporters::OutputDir out(c.out_dir);
    out.write("report.json", c.json ? text : qa::qa_json(reports));
    out.write("report.html", qa::qa_html(reports));
  }
  if (c.junit) {
    const std::string xml = qa::qa_junit(reports);
    exporters::write_file_atomic(*c.junit, xml);
  }
  std::size_t unreadable = 0;
  bool all = true;
  for (const auto& r : reports) unreadable += !r.readable(), all = all && r.passed();
  if (unreadable) {
    std::fprintf(stderr, "worldsmith qa: %zu of %zu files could not be read:\n", unreadable, reports.size());
    for (const auto& r : reports)
      if (!r.readable()) std::fprintf(stderr, "  %s\n", r.unreadable.c_str());
    return 2;
  }
  return all ? 0 : 1;
}

}  // namespace worldsmith::pipeline
