// A world built as jobs that share one directory (docs/distributed.md): the
// plan, one global job, one job per tile, then the merge into the pack. Any
// batch engine can run the commands; pipeline/slurm_submit.h runs them on Slurm.
//
// DIR/jobs/ holds what the jobs hand on, each file written atomically and
// only by its own job: plan.json and spec.json (the plan), global.json and
// coarse_erosion.bin (the global job), tiles/tile_<n>.json and .bin (tile n;
// the .json, written last, names the spec, plan and global result it was
// made from and its .bin's SHA-256). The pack itself goes into DIR.
#pragma once
#include <string>
#include <vector>

#include "pipeline/build.h"
#include "pipeline/spec.h"

namespace worldsmith::pipeline {

// The tile plan's text (plan.json): the world, the tiles (cores on the mesh
// tile grid, and cores grown by the halo the tile stages read, clipped to
// the world), each stage with the job that runs it, and the jobs.
// InputError when tile_quads is not a positive multiple of the mesh tiles
// (0: the largest multiple of at most 2048 quads).
std::string tile_plan_json(const WorldSpec& spec, int tile_quads);

// `worldsmith plan`: writes DIR/jobs/spec.json and DIR/jobs/plan.json.
void write_job_plan(const WorldSpec& spec, const std::string& dir, int tile_quads);

// A plan as read back by a job: its spec, tiles and SHA-256.
struct JobPlan {
  std::string dir;  // DIR
  WorldSpec spec;
  std::string sha256;  // of plan.json's bytes
  struct Tile {
    int index = 0;
    mesh::Rect owned;  // the samples this tile writes: its core less the borders the next tiles own
    std::vector<int> core;
  };
  std::vector<Tile> tiles;
};

// Reads DIR/jobs/plan.json and its spec; InputError naming the file when
// either is missing, malformed or changed since the plan was written.
JobPlan read_job_plan(const std::string& dir);

// What is there of the jobs' results: whether the global one is current,
// and the tiles that are missing or stale (made from another plan, spec or
// global result, or with a .bin that no longer matches).
struct JobStatus {
  bool global_done = false;
  std::vector<int> missing, stale;
};
JobStatus job_status(const JobPlan& plan);

// `worldsmith run DIR --stage global`.
void run_global_job(const std::string& dir, Log& log);
// `worldsmith run DIR --tile N`; InputError when N is not a tile of the plan
// or the global job's result is missing or stale.
void run_tile_job(const std::string& dir, int tile, Log& log);
// `worldsmith merge DIR`: refuses (InputError naming them) missing or stale
// results, then builds the merge's stages into DIR.
void merge_jobs(const std::string& dir, Log& log);

}  // namespace worldsmith::pipeline
