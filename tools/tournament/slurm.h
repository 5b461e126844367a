// The Slurm backend: the tasks with races still to run as one sbatch array
// job (each task: pitwall-tournament --out DIR --run-task $SLURM_ARRAY_TASK_ID),
// polled with squeue -j until it ends; the caller then aggregates. No shell
// text is ever built: sbatch and squeue get their arguments as a vector.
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

// The array task's script, the same for every tournament: nothing in it comes
// from the spec. sbatch passes the executable and the output folder on in the
// environment (PITWALL_TOURNAMENT_BIN, PITWALL_TOURNAMENT_OUT; submit_array
// asks for --export=ALL before the spec's sbatch_args).
inline constexpr const char* kTaskScript =
    "#!/bin/sh\n"
    "# One array task of a pitwall tournament (written by pitwall-tournament).\n"
    "exec \"$PITWALL_TOURNAMENT_BIN\" --out \"$PITWALL_TOURNAMENT_OUT\" --run-task \"$SLURM_ARRAY_TASK_ID\"\n";

// Runs argv[0] (looked up on PATH) with its arguments as they are, no shell,
// with `env` ("NAME=value") added to this process's environment; returns its
// exit code (-1 when it could not start or was killed) and its output
// (stdout + stderr).
int run_command(std::vector<std::string> argv, std::string& output, const std::vector<std::string>& env = {});

}  // namespace pitwall::tournament
