// pitwall-tournament --spec F --out DIR [--backend local|slurm]: every pairing
// of the spec's teams on every track, each grid assignment, as real races
// (server + agent processes over DDS), then the paper's table (markdown, CSV,
// JSON) and charts. Reruns resume. --run-task T runs one array task (Slurm,
// Kubernetes); --aggregate builds the table from the records under DIR.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>

#include "common/cli.h"
#include "agents/controller.h"
#include "common/config.h"
#include "common/integrity.h"
#include "common/log.h"
#include "tools/lib/process.h"
#include "tools/tournament/log.h"
#include "tools/tournament/report.h"
#include "tools/tournament/runner.h"
#include "tools/tournament/schedule.h"
#include "tools/tournament/slurm.h"

namespace fs = std::filesystem;
using namespace pitwall;
using namespace pitwall::tournament;

namespace {

int exit_code(uint32_t failed, uint32_t missing, bool interrupted) {
  return interrupted ? 130 : (failed || missing) ? 2 : 0;
}

std::string report_line(const proto::TournamentReport& r) {
  return std::to_string(r.scheduled()) + " scheduled, " + std::to_string(r.finished()) + " finished, " +
         std::to_string(r.failed()) + " failed, " + std::to_string(r.missing()) + " missing";
}

// Every team the runner starts agents for needs a registered controller
// (external teams need none): checked on the first race of each pairing.
void check_team_controllers(const proto::TournamentSpec& spec) {
  std::vector<std::string> registered;
  for (const auto& [name, what] : Registry::instance().list()) registered.push_back(name);
  const auto schedule = make_schedule(spec);
  for (const auto& race : schedule.races())
    if (race.repetition() == 0 && race.permutation() == 0) check_controllers(race_config(spec, race, 0), registered);
}

}  // namespace

// A command-line main (options, then dispatch), exempt like the 80-line rule:
// NOLINTNEXTLINE(readability-function-cognitive-complexity)
int main(int argc, char** argv) try {
  CLI::App app{
      "pitwall tournaments: every pairing x track x grid assignment as real races, the paper's table and charts"};
  std::string spec_path, out = "out/tournament", backend = "local", log_level = "info";
  int workers = 0;
  int64_t run_task = -1;
  int batch = 0;
  bool aggregate = false, plan_only = false, recompute = false, accept_damaged = false;
  RunOptions opt;
  double poll_s = 2.0, slurm_timeout_s = 0;
  app.add_option("--spec", spec_path, "tournament spec (text format, proto/tournament.proto TournamentSpec)");
  app.add_option("--out", out, "output folder (shared by every node for --backend slurm)");
  app.add_option("--backend", backend, "local: worker threads on this host; slurm: an sbatch array job")
      ->check(CLI::IsMember({"local", "slurm"}));
  app.add_option("--workers", workers, "races at once (local backend; default: the spec's)")->check(CLI::Range(1, 64));
  app.add_option("--batch", batch, "races per array task (overrides the spec)")->check(CLI::Range(1, 100000));
  app.add_option("--run-task", run_task, "run array task T (SLURM_ARRAY_TASK_ID, JOB_COMPLETION_INDEX) and exit")
      ->check(CLI::Range(0, 10000000));
  app.add_flag("--aggregate", aggregate, "build the table and charts from the records under --out");
  app.add_flag("--recompute-metrics", recompute,
               "with --aggregate: recompute each race's metrics from its replay first");
  app.add_flag(kAcceptDamagedFlag, accept_damaged, kAcceptDamagedHelp);
  app.add_flag("--plan-only", plan_only, "write OUT/schedule.json, print the number of array tasks, run nothing");
  app.add_option("--bin-dir", opt.bin_dir, "folder of pitwall-server and pitwall-agent (default: beside this program)");
  app.add_option("--poll", poll_s, "seconds between squeue polls (slurm backend)");
  app.add_option("--slurm-timeout", slurm_timeout_s,
                 "give up waiting for the Slurm job after this many seconds (0: never)");
  pitwall::cli::add_log_level(app, log_level, "log level of this program");
  CLI11_PARSE(app, argc, argv);
  init_logging("tournament", log_level);
  // Progress through the tournament logger; the per-race launcher lines only at debug.
  tlog();
  if (spdlog::get_level() == spdlog::level::info) spdlog::set_level(spdlog::level::warn);
  opt.out_dir = out;
  opt.workers = workers;
  // Resolved once: a rebuild replacing this executable mid-run must not lose the siblings.
  if (opt.bin_dir.empty()) opt.bin_dir = executable_dir();
  fs::create_directories(out);
  auto schedule_from_spec = [&] {
    if (spec_path.empty()) throw std::runtime_error("--spec is required");
    auto spec = load_spec(spec_path);
    if (batch > 0) spec.set_batch(static_cast<uint32_t>(batch));
    check_team_controllers(spec);
    return prepare_schedule(spec, out);
  };
  if (run_task >= 0) {
    const auto schedule = fs::exists(out + "/schedule.json") ? load_schedule(out) : schedule_from_spec();
    const auto s = pitwall::tournament::run_task(schedule, static_cast<uint32_t>(run_task), opt);
    tlog().info("task {}: {}", run_task, s.line());
    // A task succeeds when its own races have records; the others are not its business.
    return s.interrupted ? 130 : 0;
  }
  if (aggregate) {
    const auto schedule = spec_path.empty() ? load_schedule(out) : schedule_from_spec();
    const auto report = aggregate_dir(schedule, out, recompute, accept_damaged);
    std::fputs(markdown_table(report.overall()).c_str(), stdout);
    std::printf("%s; wrote %s/report.{md,csv,json} and charts\n", report_line(report).c_str(), out.c_str());
    return exit_code(report.failed(), report.missing(), false);
  }
  const auto schedule = schedule_from_spec();
  if (plan_only) {
    std::printf("%d races in %u array tasks of %u; schedule in %s/schedule.json\n", schedule.races_size(),
                schedule.tasks(), schedule.spec().batch(), out.c_str());
    return 0;
  }
  if (backend == "local") {
    // Every race of this run starts the same server and agent: copies made
    // now, so a rebuild while the tournament runs (which used to make the
    // races starting during the link fail, "Permission denied") changes
    // nothing. A later run copies afresh.
    const std::string snap = out + "/bin";
    fs::create_directories(snap);
    for (const char* prog : {"pitwall-server", "pitwall-agent"}) {
      const fs::path tmp = fs::path(snap) / (std::string(prog) + ".tmp");
      fs::copy_file(fs::path(opt.bin_dir) / prog, tmp, fs::copy_options::overwrite_existing);
      fs::rename(tmp, fs::path(snap) / prog);
    }
    opt.bin_dir = snap;
    const auto s = run_local(schedule, opt);
    if (!s.interrupted) {
      const auto report = aggregate_dir(schedule, out, false, accept_damaged);
      std::fputs(markdown_table(report.overall()).c_str(), stdout);
    }
    tlog().info("{}", s.line());
    std::printf("%s\n", s.line().c_str());
    return exit_code(s.failed, s.missing, s.interrupted);
  }
  // Slurm.
  SlurmOptions so;
  so.out_dir = out;
  so.self = executable_dir() + "/pitwall-tournament";
  so.poll_s = poll_s;
  so.timeout_s = slurm_timeout_s;
  const auto tasks = pending_tasks(schedule, out);
  if (!tasks.empty()) {
    const std::string job = submit_array(schedule, tasks, so);
    if (!wait_for_job(job, schedule, so))
      throw std::runtime_error("Slurm job " + job + " did not end within --slurm-timeout");
    tlog().info("Slurm job {} has ended; aggregating", job);
  } else {
    tlog().info("every race is done already; aggregating");
  }
  const auto report = aggregate_dir(schedule, out, false, accept_damaged);
  std::fputs(markdown_table(report.overall()).c_str(), stdout);
  std::printf("%s\n", report_line(report).c_str());
  return exit_code(report.failed(), report.missing(), false);
} catch (const std::exception& e) {  // the options' set-up and the run
  tlog().error("{}", e.what());
  return pitwall::failure_exit(e);
}
