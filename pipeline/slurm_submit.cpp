#include "pipeline/slurm_submit.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <algorithm>
#include <filesystem>
#include <set>
#include <stdexcept>

#include "exporters/files.h"
#include "mesh/error.h"
#include "pipeline/tile_jobs.h"

extern char** environ;

namespace worldsmith::pipeline {

namespace fs = std::filesystem;

namespace {

struct Ran {
  int status = 0;   // the exit status; 128 + n for signal n
  std::string out;  // its standard output
};

// Runs a program found on PATH with its standard output captured; its
// standard error goes to ours.
Ran run_program(const std::vector<std::string>& args) {
  int pipefd[2];
  if (::pipe(pipefd) != 0) throw std::runtime_error("cannot make a pipe for " + args[0]);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipefd[1], 1);
  posix_spawn_file_actions_addclose(&actions, pipefd[0]);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int err = posix_spawnp(&pid, args[0].c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(pipefd[1]);
  if (err != 0) {
    ::close(pipefd[0]);
    throw std::runtime_error(args[0] + ": cannot run it (" + std::strerror(err) + "); is Slurm installed here?");
  }
  Ran r;
  char buf[4096];
  for (ssize_t n; (n = ::read(pipefd[0], buf, sizeof buf)) != 0;)
    if (n > 0)
      r.out.append(buf, std::size_t(n));
    else if (errno != EINTR)
      break;
  ::close(pipefd[0]);
  int ws = 0;
  while (::waitpid(pid, &ws, 0) < 0 && errno == EINTR) {
  }
  r.status = WIFEXITED(ws) ? WEXITSTATUS(ws) : 128 + (WIFSIGNALED(ws) ? WTERMSIG(ws) : 0);
  return r;
}

// A word for sh, quoted.
std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// "1-3,7,9-10" for Slurm's --array.
std::string ranges(const std::vector<int>& sorted) {
  std::string s;
  for (std::size_t k = 0; k < sorted.size();) {
    std::size_t e = k;
    while (e + 1 < sorted.size() && sorted[e + 1] == sorted[e] + 1) ++e;
    s += (s.empty() ? "" : ",") + std::to_string(sorted[k]) + (e > k ? "-" + std::to_string(sorted[e]) : "");
    k = e + 1;
  }
  return s;
}

std::string sbatch_script(const SubmitOptions& o, const std::string& dir, const std::string& name,
                          const std::string& output, const std::string& command) {
  std::string s = "#!/bin/sh\n# " + name + " of the world in " + dir + " (written by worldsmith submit)\n";
  s += "#SBATCH --job-name=worldsmith-" + name + "\n";
  s += "#SBATCH --output=" + dir + "/jobs/slurm/" + output + "\n";
  if (!o.partition.empty()) s += "#SBATCH --partition=" + o.partition + "\n";
  if (o.cpus_per_job > 0) s += "#SBATCH --cpus-per-task=" + std::to_string(o.cpus_per_job) + "\n";
  if (o.mem_mb > 0) s += "#SBATCH --mem=" + std::to_string(o.mem_mb) + "M\n";
  return s + "exec " + quoted(o.worldsmith) + " " + command + " --log-format json --threads " +
         (o.cpus_per_job > 0 ? std::to_string(o.cpus_per_job) : "0") + "\n";
}

// Submits a script; returns its job id.
std::string sbatch(const std::vector<std::string>& flags, const std::string& script) {
  std::vector<std::string> args{"sbatch", "--parsable"};
  args.insert(args.end(), flags.begin(), flags.end());
  args.push_back(script);
  const Ran r = run_program(args);
  const std::string id = r.out.substr(0, r.out.find_first_of(";\n"));
  if (r.status != 0 || id.empty())
    throw std::runtime_error("sbatch " + script + " failed (exit " + std::to_string(r.status) + ")");
  return id;
}

// Waits until a job has ended; its exit status (1 when it was cancelled or
// killed). Polls scontrol, which answers from the controller's memory:
// sbatch --wait polls with a back-off of up to half a minute.
int wait_for(const std::string& id) {
  for (int k = 0;; ++k) {
    const Ran r = run_program({"scontrol", "show", "job", "-o", id});
    const auto field = [&](const std::string& key) {
      const auto at = r.out.find(" " + key + "=");
      if (at == std::string::npos) return std::string();
      const auto from = at + key.size() + 2;
      return r.out.substr(from, r.out.find_first_of(" \n", from) - from);
    };
    const std::string state = field("JobState");
    if (r.status != 0 || state.empty())
      throw std::runtime_error("scontrol show job " + id + ": no such job (any more)");
    if (state != "PENDING" && state != "RUNNING" && state != "CONFIGURING" && state != "COMPLETING" &&
        state != "SUSPENDED" && state != "REQUEUED" && state != "RESIZING") {
      if (state != "COMPLETED" && state != "FAILED") return 1;
      const std::string code = field("ExitCode");  // "status:signal"
      return code.empty() ? 1 : std::atoi(code.c_str());
    }
    ::usleep(useconds_t(std::min(5000, 250 * (k + 1))) * 1000);
  }
}

}  // namespace

int submit_jobs(const WorldSpec& spec, const SubmitOptions& given, Log& log) {
  SubmitOptions o = given;
  const std::string plan_text = tile_plan_json(spec, o.tile_quads);  // refused before anything is written
  if (o.worldsmith.empty()) o.worldsmith = fs::read_symlink("/proc/self/exe").string();
  const std::string dir = fs::absolute(o.dir).lexically_normal().string();
  const std::string plan_path = dir + "/jobs/plan.json";
  std::error_code ec;
  if (!fs::is_regular_file(plan_path, ec) || exporters::read_file_bytes(plan_path) != plan_text)
    write_job_plan(spec, dir, o.tile_quads);
  const JobPlan plan = read_job_plan(dir);
  const JobStatus status = job_status(plan);
  std::set<int> todo(status.missing.begin(), status.missing.end());
  todo.insert(status.stale.begin(), status.stale.end());
  const std::vector<int> tiles(todo.begin(), todo.end());

  fs::create_directories(dir + "/jobs/slurm", ec);
  const std::string scripts = dir + "/jobs/slurm/";
  const std::string q = quoted(dir);
  exporters::write_file_atomic(scripts + "global.sbatch",
                               sbatch_script(o, dir, "global", "global-%j.out", "run " + q + " --stage global"));
  exporters::write_file_atomic(scripts + "tiles.sbatch",
                               sbatch_script(o, dir, "tiles", "tile-%a.out", "run " + q + " --stage tile"));
  exporters::write_file_atomic(scripts + "merge.sbatch", sbatch_script(o, dir, "merge", "merge-%j.out", "merge " + q));

  std::vector<std::string> after;  // job ids the next job waits for
  if (!status.global_done) {
    after.push_back(sbatch({}, scripts + "global.sbatch"));
    log.info("submitted the global job " + after.back());
  }
  if (!tiles.empty()) {
    std::vector<std::string> flags{"--array=" + ranges(tiles) +
                                   (o.max_parallel > 0 ? "%" + std::to_string(o.max_parallel) : "")};
    if (!after.empty())
      flags.push_back("--dependency=afterok:" + after.back()), flags.push_back("--kill-on-invalid-dep=yes");
    after.push_back(sbatch(flags, scripts + "tiles.sbatch"));
    log.info("submitted " + std::to_string(tiles.size()) + (tiles.size() == 1 ? " tile job" : " tile jobs") +
             " as array " + after.back());
  }
  std::vector<std::string> flags{"--kill-on-invalid-dep=yes"};
  if (!after.empty()) {
    std::string dep = "--dependency=afterok";
    for (const auto& id : after) dep += ":" + id;
    flags.push_back(dep);
  }
  if (!o.wait) {
    log.info("submitted the merge job " + sbatch(flags, scripts + "merge.sbatch"));
    return 0;
  }
  const std::string merge_id = sbatch(flags, scripts + "merge.sbatch");
  log.info("submitted the merge job " + merge_id + "; waiting for it");
  const int merged = wait_for(merge_id);
  if (merged == 0) {
    log.info("merged " + dir);
    return 0;
  }
  const JobStatus after_run = job_status(read_job_plan(dir));
  std::string why =
      "the merge did not finish (exit " + std::to_string(merged) + ", see " + dir + "/jobs/slurm/merge-*.out)";
  if (!after_run.global_done) why += "; the global job failed (see jobs/slurm/global-*.out)";
  std::vector<int> failed = after_run.missing;
  failed.insert(failed.end(), after_run.stale.begin(), after_run.stale.end());
  if (after_run.global_done && !failed.empty()) {
    why += "; tiles not done:";
    for (int t : failed) why += " " + std::to_string(t);
    why += " (see jobs/slurm/tile-<n>.out; submitting again runs only those and the merge)";
  }
  std::fprintf(stderr, "worldsmith: %s\n", why.c_str());
  return merged;
}

}  // namespace worldsmith::pipeline
