#include "tools/tournament/slurm.h"

#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <thread>

#include "tools/tournament/log.h"
#include "tools/tournament/report.h"
#include "tools/tournament/runner.h"
#include "tools/tournament/schedule.h"

namespace pitwall::tournament {

namespace fs = std::filesystem;

std::string shell_quote(const std::string& s) {
  std::string o = "'";
  for (char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return o + "'";
}

int run_command(const std::string& command, std::string& output) {
  output.clear();
  std::FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (!p) return -1;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) output.append(buf, n);
  const int status = ::pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::vector<uint32_t> pending_tasks(const proto::Schedule& schedule, const std::string& out_dir) {
  std::vector<uint32_t> tasks;
  const uint32_t total = static_cast<uint32_t>(schedule.races_size());
  for (uint32_t t = 0; t < schedule.tasks(); ++t) {
    const auto [begin, end] = task_range(t, schedule.spec().batch(), total);
    for (uint32_t i = begin; i < end; ++i)
      if (!is_done(schedule, out_dir, schedule.races(static_cast<int>(i)))) {
        tasks.push_back(t);
        break;
      }
  }
  return tasks;
}

std::string array_ranges(const std::vector<uint32_t>& tasks) {
  std::string out;
  for (size_t i = 0; i < tasks.size();) {
    size_t j = i;
    while (j + 1 < tasks.size() && tasks[j + 1] == tasks[j] + 1) ++j;
    if (!out.empty()) out += ",";
    out += std::to_string(tasks[i]);
    if (j > i) out += "-" + std::to_string(tasks[j]);
    i = j + 1;
  }
  return out;
}

std::string submit_array(const proto::Schedule& schedule, const std::vector<uint32_t>& tasks, const SlurmOptions& opt) {
  if (tasks.empty()) throw std::runtime_error("nothing to submit");
  const std::string out = fs::absolute(opt.out_dir).lexically_normal().string();
  const std::string dir = out + "/slurm";
  fs::create_directories(dir);
  const std::string script = dir + "/task.sh";
  write_atomically(script, "#!/bin/sh\n# One array task of tournament " + schedule.spec().name() +
                               " (written by pitwall-tournament).\nexec " + shell_quote(opt.self) + " --out " +
                               shell_quote(out) + " --run-task \"$SLURM_ARRAY_TASK_ID\"\n");
  ::chmod(script.c_str(), 0755);
  std::string cmd = "sbatch --parsable --job-name=" + shell_quote("pitwall-" + slug(schedule.spec().name())) +
                    " --array=" + array_ranges(tasks) +
                    " --cpus-per-task=" + std::to_string(schedule.spec().slurm_cpus_per_task()) +
                    " --output=" + shell_quote(dir + "/task-%A_%a.log") + " --chdir=" + shell_quote(out);
  for (const auto& a : schedule.spec().sbatch_args()) cmd += " " + shell_quote(a);
  cmd += " " + shell_quote(script);
  std::string output;
  const int rc = run_command(cmd, output);
  if (rc != 0)
    throw std::runtime_error("sbatch failed (exit " + std::to_string(rc) + "): " + output + "\n  command: " + cmd);
  // --parsable prints "jobid" or "jobid;cluster".
  std::string id = output.substr(0, output.find_first_of(";\n"));
  if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    throw std::runtime_error("sbatch: unexpected output: " + output);
  tlog().info("submitted Slurm array job {} ({} tasks: {}), logs in {}/task-{}_*.log", id, tasks.size(),
              array_ranges(tasks), dir, id);
  return id;
}

bool wait_for_job(const std::string& job_id, const proto::Schedule& schedule, const SlurmOptions& opt) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  auto last_log = start - std::chrono::hours(1);
  for (;;) {
    std::string output;
    const int rc = run_command("squeue -h -j " + job_id + " -o %T", output);
    // After the job is purged squeue says "Invalid job id specified" (exit 1).
    const bool gone = (rc == 0 && output.find_first_not_of(" \n") == std::string::npos) ||
                      (rc != 0 && output.find("Invalid job id") != std::string::npos);
    if (rc != 0 && !gone) tlog().warn("squeue failed (exit {}): {}", rc, output);
    if (gone) return true;
    if (Clock::now() - last_log > std::chrono::seconds(10)) {
      uint32_t done = 0, failed = 0;
      for (const auto& race : schedule.races())
        if (auto r = load_record(opt.out_dir, race)) (r->status() == "finished" ? done : failed) += 1;
      int running = 0, queued = 0;
      for (size_t p = 0; (p = output.find("RUNNING", p)) != std::string::npos; p += 7) ++running;
      for (size_t p = 0; (p = output.find("PENDING", p)) != std::string::npos; p += 7) ++queued;
      const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
      tlog().info("job {}: {} running, {} pending task lines; records: {} finished, {} failed of {} ({:.0f} s)", job_id,
                  running, queued, done, failed, schedule.races_size(), elapsed);
      last_log = Clock::now();
    }
    if (opt.timeout_s > 0 && std::chrono::duration<double>(Clock::now() - start).count() > opt.timeout_s) return false;
    std::this_thread::sleep_for(std::chrono::duration<double>(opt.poll_s));
  }
}

}  // namespace pitwall::tournament
