// The worldsmith command line. The one place that turns errors into messages
// and exit codes: 0 success, 1 runtime failure, 2 bad input.
#include <tbb/global_control.h>

#include <malloc.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "mesh/error.h"
#include "pipeline/build.h"
#include "pipeline/mesh_command.h"
#include "pipeline/qa_command.h"
#include "pipeline/slurm_submit.h"
#include "pipeline/tile_jobs.h"
#include "pipeline/view_command.h"
#include "worldsmith_version.h"

using namespace worldsmith;

int main(int argc, char** argv) {
  // Tiles allocate and free many large buffers: keep them in the heap instead
  // of returning them to the kernel and faulting fresh pages in each time.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  CLI::App app{"worldsmith: one JSON world description in, a terrain asset pack for UE5 and glTF out."};
  app.set_version_flag("--version", std::string("worldsmith ") + WORLDSMITH_VERSION);
  app.require_subcommand(1);

  std::string spec_path, out_dir, log_format = "text";
  int threads = 0, tile_size = 256;
  bool quiet = false, no_draco = false;

  CLI::App* build = app.add_subcommand("build", "Build a world (the embedded default world when SPEC is omitted).");
  build->add_option("SPEC", spec_path, "World spec (JSON)");
  build->add_option("-o,--out", out_dir, "Output directory")->required();
  build->add_option("--threads", threads, "Worker threads (0 = all cores); never changes the output")
      ->check(CLI::Range(0, 1024));
  build->add_option("--tile-size", tile_size, "Terrain tile size in samples; never changes the output")
      ->check(CLI::Range(16, 8192));
  build->add_option("--log-format", log_format, "Progress and messages on stderr")
      ->check(CLI::IsMember({"text", "json"}));
  build->add_flag("-q,--quiet", quiet, "No progress or messages, only errors");
  build->add_flag("--no-draco", no_draco, "Terrain meshes with plain accessors instead of KHR_draco_mesh_compression");

  pipeline::MeshCommand mesh;
  std::vector<double> z_range;
  double max_error = 0.0;
  std::size_t max_triangles = 0;
  CLI::App* mesh_cmd = app.add_subcommand("mesh", "Mesh a 16-bit heightmap (PNG or .r16) into error-bounded LOD GLBs.");
  mesh_cmd->add_option("HEIGHTMAP", mesh.heightmap, "16-bit grayscale PNG or square .r16")->required();
  mesh_cmd->add_option("--z-range", z_range, "Metres for values 0 and 65535")->expected(2)->required();
  mesh_cmd->add_option("--spacing", mesh.spacing, "Metres between samples (default 1)");
  auto* error_opt = mesh_cmd->add_option("--max-error", max_error, "LOD0's maximum vertical error, metres");
  auto* budget_opt =
      mesh_cmd->add_option("--max-triangles", max_triangles, "LOD0's triangle budget")->check(CLI::PositiveNumber);
  error_opt->excludes(budget_opt);
  mesh_cmd->add_option("--lods", mesh.lods, "Errors of LOD1, LOD2, ... in metres")->delimiter(',');
  mesh_cmd->add_option("--tile", mesh.tile, "Quads per tile side (default 512)")->check(CLI::Range(1, 1 << 20));
  mesh_cmd->add_option("--skirt", mesh.skirt, "Skirt depth in metres below tile borders (default none)")
      ->check(CLI::Range(0.0f, 1e6f));
  mesh_cmd->add_option("--threads", threads, "Worker threads (0 = all cores); never changes the output")
      ->check(CLI::Range(0, 1024));
  mesh_cmd->add_flag("--no-draco", no_draco, "Plain accessors instead of KHR_draco_mesh_compression");
  mesh_cmd->add_option("-o,--out", mesh.out, "Output .glb (LOD k > 0 beside it as <name>_lod<k>.glb)")->required();
  mesh_cmd->add_option("--log-format", log_format, "Progress and messages on stderr")
      ->check(CLI::IsMember({"text", "json"}));
  mesh_cmd->add_flag("-q,--quiet", quiet, "No progress or messages, only errors");

  pipeline::QaCommand qa;
  std::vector<double> qa_z_range;
  CLI::App* qa_cmd = app.add_subcommand("qa",
                                        "Check glTF/GLB meshes (files or directories); exit 0 all pass, 1 an error "
                                        "finding, 2 a file unreadable (after the report).");
  qa_cmd->add_option("FILE_OR_DIR", qa.inputs, "glTF or GLB files, or directories searched for them")->required();
  qa_cmd->add_option("--rules", qa.rules,
                     "Rules file (JSON): severities, thresholds, overrides by path glob (docs/qa.md)");
  auto* qa_heightmap = qa_cmd->add_option("--heightmap", qa.heightmap,
                                          "Source heightmap (16-bit PNG or .r16) for the true error of every LOD");
  auto* qa_range = qa_cmd->add_option("--z-range", qa_z_range, "Metres for heightmap values 0 and 65535")->expected(2);
  qa_heightmap->needs(qa_range);
  qa_range->needs(qa_heightmap);
  qa_cmd->add_option("--spacing", qa.spacing, "Metres between heightmap samples (default 1)");
  qa_cmd->add_flag("--json", qa.json, "The report as JSON on stdout instead of the table");
  qa_cmd->add_option("-o,--out", qa.out_dir, "Directory for report.json and report.html");
  qa_cmd->add_option("--junit", qa.junit, "JUnit XML report: one test case per file");
  qa_cmd->add_option("--threads", threads, "Worker threads (0 = all cores)")->check(CLI::Range(0, 1024));
  qa_cmd->add_option("--log-format", log_format, "Progress and messages on stderr")
      ->check(CLI::IsMember({"text", "json"}));
  qa_cmd->add_flag("-q,--quiet", quiet, "No progress or messages, only errors");

  pipeline::ViewCommand view;
  CLI::App* view_cmd = app.add_subcommand("view", "Serve a pack on 127.0.0.1 for its viewer; prints the URL.");
  view_cmd->add_option("DIR", view.dir, "A pack (a build's output directory)")->required();
  view_cmd->add_option("--port", view.port, "Port (0 = a free one)")->check(CLI::Range(0, 65535));

  // A world as jobs (docs/distributed.md).
  std::string jobs_dir, stage;
  int plan_tile_quads = 0, tile_index = -1;
  CLI::App* plan_cmd = app.add_subcommand(
      "plan", "Cut a world into tile jobs: write DIR/jobs/plan.json and DIR/jobs/spec.json (docs/distributed.md).");
  plan_cmd->add_option("SPEC", spec_path, "World spec (JSON); the embedded default world when omitted");
  plan_cmd->add_option("-o,--out", jobs_dir, "The pack's directory")->required();
  plan_cmd
      ->add_option("--tile-size", plan_tile_quads,
                   "Quads per tile job side, a multiple of the mesh tiles (default: at most 2048)")
      ->check(CLI::Range(1, 1 << 20));
  plan_cmd->add_flag("-q,--quiet", quiet, "No messages, only errors");

  CLI::App* run_cmd = app.add_subcommand("run", "Run one job of a planned world: the global job or one tile's.");
  run_cmd->add_option("DIR", jobs_dir, "The planned pack's directory")->required();
  run_cmd->add_option("--stage", stage, "global, or tile (with --tile N)")->check(CLI::IsMember({"global", "tile"}));
  run_cmd->add_option("--tile", tile_index, "The tile (default: $SLURM_ARRAY_TASK_ID, else $JOB_COMPLETION_INDEX)")
      ->check(CLI::NonNegativeNumber);

  CLI::App* merge_cmd =
      app.add_subcommand("merge", "Merge a planned world's jobs into the pack; refuses missing or stale tiles.");
  merge_cmd->add_option("DIR", jobs_dir, "The planned pack's directory")->required();

  pipeline::SubmitOptions submit;
  std::string scheduler;
  CLI::App* submit_cmd = app.add_subcommand(
      "submit", "Plan a world and submit its jobs to a batch scheduler; again, only the jobs not done.");
  submit_cmd->add_option("SPEC", spec_path, "World spec (JSON); the embedded default world when omitted");
  submit_cmd->add_option("-o,--out", submit.dir, "The pack's directory (shared by the jobs)")->required();
  submit_cmd->add_option("--scheduler", scheduler, "The batch scheduler")->required()->check(CLI::IsMember({"slurm"}));
  submit_cmd->add_option("--partition", submit.partition, "Slurm partition (default: the cluster's)");
  submit_cmd->add_option("--max-parallel", submit.max_parallel, "Tile jobs at once (default: as Slurm schedules)")
      ->check(CLI::PositiveNumber);
  submit_cmd->add_option("--cpus-per-job", submit.cpus_per_job, "CPUs per job (default: Slurm's; threads: all)")
      ->check(CLI::PositiveNumber);
  submit_cmd->add_option("--mem", submit.mem_mb, "Memory per job in MB (default: the cluster's)")
      ->check(CLI::PositiveNumber);
  submit_cmd
      ->add_option("--tile-size", submit.tile_quads,
                   "Quads per tile job side, a multiple of the mesh tiles (default: at most 2048)")
      ->check(CLI::Range(1, 1 << 20));
  submit_cmd->add_flag("--wait", submit.wait, "Wait for the merge; exit with its status");

  for (CLI::App* c : {run_cmd, merge_cmd, submit_cmd}) {
    c->add_option("--threads", threads, "Worker threads (0 = all cores); never changes the output")
        ->check(CLI::Range(0, 1024));
    c->add_option("--log-format", log_format, "Progress and messages on stderr")
        ->check(CLI::IsMember({"text", "json"}));
    c->add_flag("-q,--quiet", quiet, "No progress or messages, only errors");
  }

  CLI::App* validate = app.add_subcommand("validate", "Check a world spec completely without building it.");
  validate->add_option("SPEC", spec_path, "World spec (JSON)")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "worldsmith: %s\nRun 'worldsmith --help' for usage.\n", e.what());
    return 2;
  }

  if (*mesh_cmd && error_opt->count() + budget_opt->count() != 1) {
    std::fprintf(
        stderr, "worldsmith: mesh needs --max-error M or --max-triangles N\nRun 'worldsmith mesh --help' for usage.\n");
    return 2;
  }

  std::unique_ptr<tbb::global_control> pool;
  if (threads > 0)
    pool = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
  try {
    if (*qa_cmd) {
      if (qa_z_range.size() == 2) qa.z_min = qa_z_range[0], qa.z_max = qa_z_range[1];
      pipeline::Log log(log_format == "json" ? pipeline::LogFormat::json : pipeline::LogFormat::text, quiet);
      return pipeline::run_qa_command(qa, log);
    }
    if (*view_cmd) return pipeline::run_view_command(view);
    if (*mesh_cmd) {
      mesh.z_min = z_range.at(0), mesh.z_max = z_range.at(1);
      if (error_opt->count()) mesh.max_error = max_error;
      if (budget_opt->count()) mesh.max_triangles = max_triangles;
      mesh.draco = !no_draco;
      pipeline::Log log(log_format == "json" ? pipeline::LogFormat::json : pipeline::LogFormat::text, quiet);
      pipeline::run_mesh_command(mesh, log);
      return 0;
    }
    pipeline::Log log(log_format == "json" ? pipeline::LogFormat::json : pipeline::LogFormat::text, quiet);
    if (*run_cmd) {
      if (stage == "global" && tile_index >= 0) throw InputError("--tile: not with --stage global");
      if (stage.empty() && tile_index < 0) throw InputError("run: needs --stage global or --tile N");
      if (stage == "global") {
        pipeline::run_global_job(jobs_dir, log);
        return 0;
      }
      if (tile_index < 0)
        for (const char* var : {"SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX"})
          if (const char* v = std::getenv(var)) {
            char* end = nullptr;
            const long n = std::strtol(v, &end, 10);
            if (*v == '\0' || *end != '\0' || n < 0 || n > (1 << 30))
              throw InputError(std::string(var) + ": expected a tile index, got \"" + v + "\"");
            tile_index = int(n);
            break;
          }
      if (tile_index < 0) throw InputError("--tile: needed (or SLURM_ARRAY_TASK_ID or JOB_COMPLETION_INDEX)");
      pipeline::run_tile_job(jobs_dir, tile_index, log);
      return 0;
    }
    if (*merge_cmd) {
      pipeline::merge_jobs(jobs_dir, log);
      log.info("wrote " + jobs_dir + "/manifest.json");
      return 0;
    }
    const pipeline::WorldSpec spec =
        spec_path.empty() ? pipeline::default_world_spec() : pipeline::load_world_spec(spec_path);
    if (*plan_cmd) {
      pipeline::write_job_plan(spec, jobs_dir, plan_tile_quads);
      if (!quiet) std::printf("wrote %s/jobs/plan.json\n", jobs_dir.c_str());
      return 0;
    }
    if (*submit_cmd) return pipeline::submit_jobs(spec, submit, log);
    if (*validate) {
      std::printf("%s: valid (%d x %d samples, %zu biotopes)\n", spec_path.c_str(), spec.width, spec.height,
                  spec.biotopes.size());
      return 0;
    }
    pipeline::BuildOptions options;
    options.out_dir = out_dir;
    options.tile_size = tile_size;
    options.no_draco = no_draco;
    build_world(spec, options, log);
    log.info("wrote " + out_dir + "/manifest.json");
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "worldsmith: error: %s\n", e.what());
    return 1;
  }
}
