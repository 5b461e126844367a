#include "tools/tournament/slurm.h"

#include <fcntl.h>
#include <spawn.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <thread>

#include "tools/tournament/log.h"
#include "tools/tournament/report.h"
#include "tools/tournament/runner.h"
#include "tools/tournament/schedule.h"

namespace pitwall::tournament {

namespace fs = std::filesystem;

namespace {

// The environment of this process with `extra` ("NAME=value") set on top.
std::vector<std::string> environment_with(const std::vector<std::string>& extra) {
  std::vector<std::string> env;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string entry(*e);
    const std::string name = entry.substr(0, entry.find('=') + 1);
    bool replaced = false;
    for (const auto& x : extra) replaced = replaced || x.rfind(name, 0) == 0;
    if (!replaced) env.push_back(entry);
  }
  env.insert(env.end(), extra.begin(), extra.end());
  return env;
}

std::vector<char*> c_strings(std::vector<std::string>& v) {
  std::vector<char*> out;
  for (auto& s : v) out.push_back(s.data());
  out.push_back(nullptr);
  return out;
}

}  // namespace

int run_command(std::vector<std::string> argv, std::string& output, const std::vector<std::string>& env) {
  output.clear();
  if (argv.empty()) return -1;
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) return -1;
  posix_spawn_file_actions_t actions;
  ::posix_spawn_file_actions_init(&actions);
  ::posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
  ::posix_spawn_file_actions_adddup2(&actions, fds[1], STDERR_FILENO);
  std::vector<std::string> envs = environment_with(env);
  std::vector<char*> args = c_strings(argv), envp = c_strings(envs);
  pid_t pid = -1;
  const int rc = ::posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), envp.data());
  ::posix_spawn_file_actions_destroy(&actions);
  ::close(fds[1]);
  if (rc != 0) {
    ::close(fds[0]);
    output = argv[0] + ": " + std::strerror(rc);
    return -1;
  }
  char buf[4096];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) != 0;) {
    if (n > 0)
      output.append(buf, static_cast<size_t>(n));
    else if (errno != EINTR)
      break;
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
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
  write_atomically(script, kTaskScript);
  ::chmod(script.c_str(), 0755);
  std::vector<std::string> cmd{"sbatch",
                               "--parsable",
                               "--job-name=pitwall-" + slug(schedule.spec().name()),
                               "--array=" + array_ranges(tasks),
                               "--cpus-per-task=" + std::to_string(schedule.spec().slurm_cpus_per_task()),
                               "--output=" + dir + "/task-%A_%a.log",
                               "--chdir=" + out,
                               "--export=ALL"};
  cmd.insert(cmd.end(), schedule.spec().sbatch_args().begin(), schedule.spec().sbatch_args().end());
  cmd.push_back(script);
  std::string shown;
  for (const auto& a : cmd) shown += (shown.empty() ? "" : " ") + a;
  std::string output;
  const int rc = run_command(cmd, output, {"PITWALL_TOURNAMENT_BIN=" + opt.self, "PITWALL_TOURNAMENT_OUT=" + out});
  if (rc != 0)
    throw std::runtime_error("sbatch failed (exit " + std::to_string(rc) + "): " + output + "\n  arguments: " + shown);
  // --parsable prints "jobid" or "jobid;cluster".
  std::string id = output.substr(0, output.find_first_of(";\n"));
  if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    throw std::runtime_error("sbatch: unexpected output: " + output);
  tlog().info("submitted Slurm array job {} ({} tasks: {}), logs in {}/task-{}_*.log", id, tasks.size(),
              array_ranges(tasks), dir, id);
  return id;
}

namespace {

// Whether squeue's answer says the job has left the queue (no task line, or
// "Invalid job id specified" once it is purged); a failure otherwise is logged.
bool job_gone(int rc, const std::string& output) {
  const bool gone = (rc == 0 && output.find_first_not_of(" \n") == std::string::npos) ||
                    (rc != 0 && output.find("Invalid job id") != std::string::npos);
  if (rc != 0 && !gone) tlog().warn("squeue failed (exit {}): {}", rc, output);
  return gone;
}

int count_of(const std::string& text, const std::string& word) {
  int n = 0;
  for (size_t p = 0; (p = text.find(word, p)) != std::string::npos; p += word.size()) ++n;
  return n;
}

// The job's task lines by state and the records written so far.
void log_progress(const std::string& job_id, const std::string& squeue_output, const proto::Schedule& schedule,
                  const SlurmOptions& opt, double elapsed) {
  uint32_t done = 0, failed = 0;
  for (const auto& race : schedule.races())
    if (auto r = load_record(opt.out_dir, race)) (r->status() == "finished" ? done : failed) += 1;
  tlog().info("job {}: {} running, {} pending task lines; records: {} finished, {} failed of {} ({:.0f} s)", job_id,
              count_of(squeue_output, "RUNNING"), count_of(squeue_output, "PENDING"), done, failed,
              schedule.races_size(), elapsed);
}

}  // namespace

bool wait_for_job(const std::string& job_id, const proto::Schedule& schedule, const SlurmOptions& opt) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  auto last_log = start - std::chrono::hours(1);
  for (;;) {
    std::string output;
    const int rc = run_command({"squeue", "-h", "-j", job_id, "-o", "%T"}, output);
    if (job_gone(rc, output)) return true;
    if (Clock::now() - last_log > std::chrono::seconds(10)) {
      log_progress(job_id, output, schedule, opt, std::chrono::duration<double>(Clock::now() - start).count());
      last_log = Clock::now();
    }
    if (opt.timeout_s > 0 && std::chrono::duration<double>(Clock::now() - start).count() > opt.timeout_s) return false;
    std::this_thread::sleep_for(std::chrono::duration<double>(opt.poll_s));
  }
}

}  // namespace pitwall::tournament
