// `worldsmith submit`: a world's jobs (pipeline/tile_jobs.h) as Slurm batch
// jobs: the global job, the tile array after it, the merge after both.
#pragma once
#include <string>

#include "pipeline/log.h"
#include "pipeline/spec.h"

namespace worldsmith::pipeline {

struct SubmitOptions {
  std::string dir;         // the pack's directory; the jobs' files go into DIR/jobs
  int tile_quads = 0;      // as for `plan`
  std::string partition;   // empty: the cluster's default
  int max_parallel = 0;    // tile jobs at once; 0: as many as Slurm runs
  int cpus_per_job = 0;    // 0: Slurm's default, and every core of the node for the job's threads
  int mem_mb = 0;          // per job; 0: the cluster's default
  bool wait = false;       // until the merge ends
  std::string worldsmith;  // the program the jobs run; empty: this one
};

// Writes the plan and DIR/jobs/slurm/{global,tiles,merge}.sbatch, then submits
// them with sbatch. A DIR that already holds the same plan keeps the
// results that are current: only the missing or stale jobs are submitted
// (and the merge). Returns the exit status to give: 0, or with `wait` the
// merge's (1 when a job failed, naming the tiles that did not finish).
int submit_jobs(const WorldSpec& spec, const SubmitOptions& options, Log& log);

}  // namespace worldsmith::pipeline
