// The Slurm backend: the tasks with races still to run as one sbatch array
// job (each task: pitwall-tournament --out DIR --run-task $SLURM_ARRAY_TASK_ID),
// polled with squeue -j until it ends; the caller then aggregates.
#pragma once

#include <string>
#include <vector>

#include "proto/tournament.pb.h"

namespace pitwall::tournament {

// Array tasks with at least one race not done yet.
std::vector<uint32_t> pending_tasks(const proto::Schedule& schedule, const std::string& out_dir);
// "0-3,5,7-9" (sbatch --array syntax) from sorted task ids.
std::string array_ranges(const std::vector<uint32_t>& tasks);

struct SlurmOptions {
  std::string out_dir;  // shared by every node
  std::string self;     // this executable (absolute; must exist on the nodes)
  double poll_s = 2.0;
  double timeout_s = 0;  // 0: wait as long as it takes
};

// Writes OUT/slurm/task.sh, submits the array and returns the job id. Throws
// with sbatch's output when it fails.
std::string submit_array(const proto::Schedule& schedule, const std::vector<uint32_t>& tasks, const SlurmOptions& opt);
// Polls `squeue -h -j ID` until the job has left the queue; logs progress
// (records written so far). False on timeout.
bool wait_for_job(const std::string& job_id, const proto::Schedule& schedule, const SlurmOptions& opt);

// Runs a shell command, returns its exit code and output (stdout + stderr).
int run_command(const std::string& command, std::string& output);
std::string shell_quote(const std::string& s);

}  // namespace pitwall::tournament
