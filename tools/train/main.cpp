// pitwall-train: trains a low-level racing policy with MA-POCA on the
// headless training environment and exports the actor for the agents.
//
//   pitwall-train --config configs/train-fixed-rl.train --out runs/fixed-rl
//   pitwall-train --config ... --out runs/fixed-rl --resume      # continue a run
//   pitwall-train --config ... --out runs/b --init-from runs/a     # a new run from run a's networks
//   pitwall-train --config ... --out runs/c --init-from policies/mcts-rl.policy  # from a committed actor
//   pitwall-train --plot runs/a/log.jsonl runs/b/log.jsonl --svg curves.svg
//   pitwall-train --describe policies/*.policy                   # provenance table
//   pitwall-train --add-driver-spec policies/old.policy          # a spec from its provenance
//
// The output folder holds checkpoint.pt (every checkpoint_every iterations
// and at the end, or on SIGINT/SIGTERM after the current iteration),
// log.jsonl (one proto::TrainRecord per iteration), <name>.policy (the
// exported actor with its provenance) and curves.svg.
#include <malloc.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "common/json.h"
#include "common/cli.h"
#include "common/config.h"
#include "common/log.h"
#include "common/textproto.h"
#include "tools/train/curves.h"
#include "tools/train/poca/trainer.h"
#include "tools/train/racing_env.h"

using namespace pitwall;
namespace fs = std::filesystem;

namespace {

std::atomic<bool> stop_requested{false};
void on_signal(int) { stop_requested = true; }

std::string git_revision() {
  std::string out;
  if (FILE* p = popen("git -C \"" PITWALL_SOURCE_DIR "\" describe --always --dirty 2>/dev/null", "r")) {
    char buf[128];
    while (fgets(buf, sizeof buf, p)) out += buf;
    pclose(p);
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out.empty() ? "unknown" : out;
}

void write_atomic(const std::string& path, const std::string& data) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << data;
    if (!out) throw std::runtime_error("cannot write " + tmp);
  }
  fs::rename(tmp, path);
}

// A markdown table of policy files' provenance.
int describe(const std::vector<std::string>& files) {
  std::printf("| policy | layers | trained steps | seed | git revision | trainer |\n|---|---|---:|---:|---|---|\n");
  for (const auto& f : files) {
    proto::Policy p;
    if (!p.ParseFromString(pitwall::read_file(f))) throw std::runtime_error(f + ": not a policy file");
    std::string layers;
    for (const auto& l : p.layers())
      layers += (layers.empty() ? std::to_string(l.inputs()) : std::string()) + " -> " + std::to_string(l.outputs());
    const auto& v = p.provenance();
    // Steps of this run, then of each run it was initialised from.
    std::string steps = std::to_string(v.steps()), revisions = v.git_revision();
    for (const proto::PolicyProvenance* from = v.has_initialised_from() ? &v.initialised_from() : nullptr;
         from != nullptr; from = from->has_initialised_from() ? &from->initialised_from() : nullptr) {
      steps += " + " + std::to_string(from->steps());
      revisions += " (from " + from->git_revision() + ")";
    }
    std::printf("| %s (`%s`) | %s | %s | %llu | %s | %s |\n", p.name().c_str(), fs::path(f).filename().c_str(),
                layers.c_str(), steps.c_str(), static_cast<unsigned long long>(v.seed()), revisions.c_str(),
                v.trainer().c_str());
  }
  return 0;
}

// Adds the driver spec to policy files written before they carried one (from
// the training config in their provenance); the rest of each file, weights
// included, is kept byte for byte.
int add_driver_specs(const std::vector<std::string>& files) {
  for (const auto& f : files) {
    const std::string bytes = pitwall::read_file(f);
    proto::Policy p;
    if (!p.ParseFromString(bytes)) throw std::runtime_error(f + ": not a policy file");
    if (p.has_driver()) {
      spdlog::info("{}: has a driver spec already", f);
      continue;
    }
    train::add_driver_spec(p);
    proto::Policy without = p;
    without.clear_driver();
    if (without.SerializeAsString() != bytes) throw std::runtime_error(f + ": does not re-serialise byte for byte");
    write_atomic(f, p.SerializeAsString());
    spdlog::info("{}: driver spec {}", f, p.driver().ShortDebugString());
  }
  return 0;
}

// The provenance of the one policy file in a run's output folder.
proto::PolicyProvenance policy_provenance_in(const std::string& run_dir) {
  std::vector<fs::path> found;
  for (const auto& entry : fs::directory_iterator(run_dir))
    if (entry.path().extension() == ".policy") found.push_back(entry.path());
  if (found.size() != 1)
    throw ConfigError("--init-from: " + run_dir + " must hold exactly one .policy file, it has " +
                      std::to_string(found.size()));
  proto::Policy p;
  if (!p.ParseFromString(pitwall::read_file(found[0].string())))
    throw ConfigError(found[0].string() + ": not a policy file");
  return p.provenance();
}

// --init-from: an earlier run's folder (its checkpoint's actor, critic and
// normaliser) or an exported .policy file (its actor and normaliser; a fresh
// critic, trained alone first). Returns the provenance the new run keeps.
proto::PolicyProvenance init_networks(train::poca::Trainer& trainer, const std::string& from,
                                      const proto::TrainConfig& config) {
  if (fs::is_regular_file(from)) {
    proto::Policy p;
    if (!p.ParseFromString(pitwall::read_file(from))) throw ConfigError("--init-from: " + from + ": not a policy file");
    const proto::DriverSpec want = policy::to_proto(train::driver_spec(config));
    if (p.driver().SerializeAsString() != want.SerializeAsString())
      throw ConfigError("--init-from: " + from + " drives with " + p.driver().ShortDebugString() +
                        ", this config with " + want.ShortDebugString());
    try {
      trainer.load_policy(p, static_cast<double>(std::max<uint64_t>(p.provenance().steps(), 1000)));
    } catch (const std::invalid_argument& e) {
      throw ConfigError("--init-from: " + from + ": " + e.what());
    }
    spdlog::info("initialised the actor from {} ({} steps, git {}); a new critic trains alone for {} iterations", from,
                 p.provenance().steps(), p.provenance().git_revision(), config.poca().critic_warmup());
    return p.provenance();
  }
  const std::string ckpt = (fs::path(from) / "checkpoint.pt").string();
  if (!fs::exists(ckpt)) throw ConfigError("--init-from: " + ckpt + " does not exist");
  trainer.load_weights(ckpt);
  proto::PolicyProvenance prov = policy_provenance_in(from);
  spdlog::info("initialised from {} ({} steps, git {})", ckpt, prov.steps(), prov.git_revision());
  return prov;
}

int plot(const std::vector<std::string>& logs, const std::string& svg_path) {
  std::vector<train::Run> runs;
  for (const auto& l : logs) runs.push_back({train::run_name(l), train::read_log(l)});
  write_atomic(svg_path, train::curves_svg(runs));
  spdlog::info("wrote {}", svg_path);
  return 0;
}

}  // namespace

// One PPO minibatch step of the real networks on random data, timed: what the
// trainer needs from the machine (docs/performance.md, tools/bench-train.sh).
int bench_update(int count, int torch_threads) {
  train::poca::set_compute_threads(torch_threads);
  torch::manual_seed(1);
  const int B = 256, G = 2, D = 624, C = 78;  // 512 agent samples of the 2v2 observation
  train::poca::Actor actor(D, 256, 3, -0.5, 1.0);
  train::poca::Critic critic(C, 128);
  std::vector<torch::Tensor> params = actor->parameters();
  for (auto& t : critic->parameters()) params.push_back(t);
  torch::optim::Adam opt(params, torch::optim::AdamOptions(3e-4));
  auto obs = torch::randn({B, G, D});
  auto acts = train::poca::action_features(torch::randn({B, G}), torch::randint(0, 3, {B, G}, torch::kInt64));
  auto mask = torch::ones({B, G});
  std::vector<double> ms;
  for (int i = 0; i < count + 5; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    auto out = actor->forward(obs.view({int64_t{B} * G, D}));
    auto co = obs.slice(-1, 0, C);
    auto loss =
        out.pow(2).mean() + critic->value(co, mask).pow(2).mean() + critic->baseline(co, acts, mask).pow(2).mean();
    opt.zero_grad();
    loss.backward();
    opt.step();
    if (i >= 5) ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  std::printf(
      "update (actor 3x256 on %d inputs + attention critic, %d samples): p50 %.2f ms, p90 %.2f ms over %d, torch and "
      "BLAS threads %d\n",
      D, B * G, ms[ms.size() / 2], ms[ms.size() * 9 / 10], count, torch_threads);
  return 0;
}

// A command-line main (options, then dispatch), exempt like the 80-line rule:
// NOLINTNEXTLINE(readability-function-cognitive-complexity)
int main(int argc, char** argv) try {
  CLI::App app{"pitwall-train: MA-POCA training of a low-level racing policy"};
  std::string config_path, out_dir, log_level = "info", svg_path = "curves.svg";
  std::vector<std::string> plot_logs;
  bool resume = false;
  std::string init_from;
  long iterations = -1;
  app.add_option("--config", config_path, "training config (text proto::TrainConfig)");
  app.add_option("--out", out_dir, "output folder: checkpoint, log, policy, curves");
  app.add_flag("--resume", resume, "continue from OUT/checkpoint.pt");
  app.add_option("--init-from", init_from,
                 "start a new run from an earlier run's networks (RUN/checkpoint.pt) or a .policy file's actor (a new "
                 "critic); its provenance is kept");
  app.add_option("--iterations", iterations,
                 "stop after this many iterations of this invocation (default: until max_steps)");
  app.add_option("--plot", plot_logs, "only plot these log.jsonl files")->expected(1, -1);
  app.add_option("--svg", svg_path, "with --plot: the SVG to write");
  std::vector<std::string> describe_files;
  app.add_option("--describe", describe_files, "only print the provenance of these policy files (markdown)")
      ->expected(1, -1);
  std::vector<std::string> spec_files;
  app.add_option("--add-driver-spec", spec_files,
                 "only add the driver spec to these policy files, from their provenance")
      ->expected(1, -1);
  pitwall::cli::add_log_level(app, log_level);
  int bench = 0, bench_threads = 1;
  bool stock_malloc = false;
  app.add_option("--bench-update", bench, "only time this many minibatch updates on random data");
  app.add_option("--bench-threads", bench_threads, "with --bench-update: libtorch threads");
  app.add_flag("--stock-malloc", stock_malloc, "keep glibc's malloc thresholds (for comparison)");
  CLI11_PARSE(app, argc, argv);
  // libtorch allocates and frees large buffers on every update: with glibc's
  // default thresholds each one is an mmap/munmap pair plus page faults
  // (docs/performance.md has the measured difference).
  if (!stock_malloc) {
    mallopt(M_MMAP_THRESHOLD, 1 << 30);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
  }
  init_logging("train", log_level);
  if (bench > 0) return bench_update(bench, bench_threads);
  if (!plot_logs.empty()) return plot(plot_logs, svg_path);
  if (!describe_files.empty()) return describe(describe_files);
  if (!spec_files.empty()) return add_driver_specs(spec_files);
  if (config_path.empty() || out_dir.empty()) throw ConfigError("--config and --out are required (or --plot)");
  proto::TrainConfig config;
  parse_text_file(config_path, config);
  if (config.name().empty()) config.set_name(fs::path(config_path).stem().string());
  const auto tracks = train::load_training_tracks(config, fs::path(config_path).parent_path().string());
  train::RacingEnv env(config, tracks);
  train::poca::TrainerOptions opt;
  opt.poca = config.poca();
  opt.self_play = config.self_play();
  opt.seed = config.seed();
  opt.max_steps = config.max_steps();
  train::poca::Trainer trainer(env, opt);

  fs::create_directories(out_dir);
  const std::string ckpt = (fs::path(out_dir) / "checkpoint.pt").string();
  const std::string log_path = (fs::path(out_dir) / "log.jsonl").string();
  const std::string policy_path = (fs::path(out_dir) / (config.name() + ".policy")).string();
  const std::string curves_path = (fs::path(out_dir) / "curves.svg").string();
  if (resume && fs::exists(ckpt)) {
    trainer.load(ckpt);
    // Log lines written after the checkpoint are from iterations that are run again.
    std::string kept;
    if (fs::exists(log_path))
      for (const auto& r : train::read_log(log_path))
        if (r.iteration() <= trainer.iteration()) {
          kept += pitwall::to_json(r) + "\n";
        }
    write_atomic(log_path, kept);
    spdlog::info("resumed {} at iteration {}, {} steps", ckpt, trainer.iteration(), trainer.steps());
  } else if (resume) {
    spdlog::warn("--resume: no {} yet, starting a new run", ckpt);
  } else if (fs::exists(ckpt)) {
    throw ConfigError(ckpt + " exists: pass --resume to continue that run, or choose another --out");
  } else {
    write_atomic(log_path, "");
  }
  // Where this run's networks started: the earlier run's policy provenance
  // (kept in this run's policy file, so a resumed run still knows it).
  std::optional<proto::PolicyProvenance> initialised_from;
  if (!init_from.empty() && !(resume && trainer.iteration() > 0)) {
    initialised_from = init_networks(trainer, init_from, config);
  } else if (resume && trainer.iteration() > 0 && fs::exists(policy_path)) {
    proto::Policy mine;
    if (mine.ParseFromString(pitwall::read_file(policy_path)) && mine.provenance().has_initialised_from())
      initialised_from = mine.provenance().initialised_from();
  }
  // The code that trains is the code this process started with.
  const std::string revision = git_revision();
  spdlog::info("training {}: {} envs, {} inputs, up to {} steps, git {}", config.name(), env.envs(), env.obs_size(),
               config.max_steps(), revision);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  const std::string config_text = pitwall::read_file(config_path);
  auto checkpoint = [&] {
    trainer.save(ckpt);
    proto::Policy policy = trainer.export_policy();
    policy.set_name(config.name());
    *policy.mutable_driver() = policy::to_proto(train::driver_spec(config));
    auto* prov = policy.mutable_provenance();
    prov->set_config_text(config_text);
    prov->set_seed(config.seed());
    prov->set_steps(trainer.steps());
    prov->set_git_revision(revision);
    prov->set_trainer("pitwall-train MA-POCA, libtorch " TORCH_VERSION);
    if (initialised_from) *prov->mutable_initialised_from() = *initialised_from;
    write_atomic(policy_path, policy.SerializeAsString());
    write_atomic(curves_path, train::curves_svg({{config.name(), train::read_log(log_path)}}));
  };
  long done = 0;
  while (!trainer.finished() && (iterations < 0 || done < iterations) && !stop_requested) {
    const proto::TrainRecord rec = trainer.iterate();
    ++done;
    std::ofstream(log_path, std::ios::app) << pitwall::to_json(rec) << "\n";
    const double rate = rec.steps_per_s();
    const double eta =
        rate > 0 ? static_cast<double>(config.max_steps() - std::min(config.max_steps(), rec.steps())) / rate : 0;
    spdlog::info(
        "it {} | steps {}/{} | return {:.1f} | length {:.0f} | finish {:.0f}% | cps {:.1f} | vloss {:.3f} | ent "
        "{:.2f} | {:.0f} steps/s (rollout {:.1f} s, update {:.1f} s) | ETA {:.0f} min",
        rec.iteration(), rec.steps(), config.max_steps(), rec.mean_return(), rec.mean_length(), 100 * rec.finish_rate(),
        rec.checkpoints(), rec.value_loss(), rec.entropy(), rate, rec.rollout_s(), rec.update_s(), eta / 60);
    if (rec.iteration() % std::max(1u, config.checkpoint_every()) == 0) checkpoint();
  }
  checkpoint();
  spdlog::info("{} at iteration {}, {} steps, {:.0f} s of training: {}", trainer.finished() ? "finished" : "stopped",
               trainer.iteration(), trainer.steps(), trainer.wall_seconds(), policy_path);
  return 0;
} catch (const std::exception& e) {  // the options' set-up and the run
  spdlog::error("{}", e.what());
  return 1;
}
