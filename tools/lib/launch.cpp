#include "tools/lib/launch.h"

#include <google/protobuf/text_format.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>
#include <vector>

#include "common/json.h"
#include "common/config.h"
#include "common/dds.h"
#include "common/integrity.h"
#include "common/textproto.h"
#include "tools/lib/process.h"
#include "tools/lib/render.h"

namespace pitwall {

proto::Results load_results_json(const std::string& path) {
  proto::Results r;
  const std::string text = read_file(path);
  try {
    parse_json(text, r, path);
  } catch (const std::runtime_error& e) {
    throw DamagedFile(e.what());
  }
  if (const auto problem = seal_problem(r); !problem.empty()) throw DamagedFile(path + ": " + problem);
  r.clear_digest();  // the file's, not the results'
  return r;
}

namespace {

// "rejected messages: N" and, when N > 0, every non-zero counter by its
// field name: counters added to proto::Rejections show up without a change here.
std::string rejections_text(const proto::Rejections& rej) {
  const auto* d = rej.GetDescriptor();
  const auto* refl = rej.GetReflection();
  uint64_t total = 0;
  std::string parts;
  for (int i = 0; i < d->field_count(); ++i) {
    const auto* f = d->field(i);
    if (f->cpp_type() != google::protobuf::FieldDescriptor::CPPTYPE_UINT64) continue;
    const uint64_t n = refl->GetUInt64(rej, f);
    if (n == 0) continue;
    total += n;
    parts += (parts.empty() ? "" : ", ") + f->name() + " " + std::to_string(n);
  }
  return "rejected messages: " + std::to_string(total) + (parts.empty() ? "" : " (" + parts + ")");
}

}  // namespace

std::string format_results(const proto::Results& r) {
  std::ostringstream out;
  char line[256];
  out << "Race " << (r.race().empty() ? r.track() : r.race()) << ": " << r.laps() << " laps of " << r.track()
      << ", seed " << r.seed() << (r.completed() ? "" : "  [NOT COMPLETED: " + r.error() + "]") << "\n";
  std::snprintf(line, sizeof line, "  %-4s %-10s %-5s %-14s %9s %6s %10s %8s %8s\n", "pos", "kart", "team",
                "controller", "time", "points", "collisions", "lanes", "walls");
  out << line;
  for (const auto& k : r.karts()) {
    const std::string pos = k.finished() ? std::to_string(k.position()) : "DNF";
    const std::string time =
        k.finished() ? std::to_string(k.finish_time()).substr(0, 7) + "s" : std::to_string(k.checkpoints()) + " cp";
    std::snprintf(line, sizeof line, "  %-4s %-10s %-5u %-14s %9s %6.1f %10u %8u %8u\n", pos.c_str(), k.name().c_str(),
                  k.team(), k.controller().c_str(), time.c_str(), k.points(), k.collisions_at_fault(),
                  k.illegal_lane_changes(), k.track_limits());
    out << line;
  }
  out << "  team points:";
  for (const auto& t : r.teams()) {
    std::snprintf(line, sizeof line, "  team %u %.1f", t.team(), t.points());
    out << line;
  }
  out << "\n";
  std::snprintf(line, sizeof line, "  %.1f s race time in %.2f s wall time; ", r.race_time(), r.wall_time());
  out << line << rejections_text(r.rejected()) << "\n";
  return out.str();
}

namespace {

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// The command line's CYCLONEDDS_URI for an outside agent: the race's own
// configuration when the config names one, else what this launcher's
// children get ($CYCLONEDDS_URI when set, otherwise dds::loopback_config()).
std::string cyclone_env(const proto::RaceConfig& config) {
  const char* env = std::getenv("CYCLONEDDS_URI");
  if (config.transport().cyclone_config().empty() && env != nullptr && *env != '\0') return "";
  const std::string xml =
      config.transport().cyclone_config().empty() ? dds::default_config() : config.transport().cyclone_config();
  return "CYCLONEDDS_URI=" + shell_quote(xml) + " ";
}

}  // namespace

std::string external_karts_notice(const proto::RaceConfig& config, uint32_t domain, const std::string& bin_dir) {
  std::string lines;
  int count = 0;
  for (const auto& k : config.karts()) {
    if (!is_external(k)) continue;
    ++count;
    lines += "\n  kart " + std::to_string(k.id()) + " \"" + kart_name(k) + "\" (team " + std::to_string(k.team()) +
             ", " + k.controller() + "): ";
    if (k.controller() == kHumanController)
      lines += "driven from pitwall-view's page";
    else
      lines += cyclone_env(config) + bin_dir + "/pitwall-c-agent --domain " + std::to_string(domain) + " --kart " +
               std::to_string(k.id()) + (config.mode() == proto::MODE_REALTIME ? " --realtime" : "");
  }
  if (count == 0) return "";
  return "waiting for " + std::to_string(count) + " external kart" + (count > 1 ? "s" : "") + " on DDS domain " +
         std::to_string(domain) + " (the server gives up after " +
         std::to_string(static_cast<int>(config.timing().join_timeout_s())) +
         " s); start their agents now, e.g. the example agent of examples/c-agent:" + lines;
}

namespace {

// "<name> failed (<status>); its log ends:" and the log's last lines.
std::string child_failure(const std::string& name, const ExitStatus& status, const ChildProcess& child) {
  return name + " failed (" + status.describe() + "); its log ends:\n" + tail_file(child.log_path(), 15);
}

// iproute2's `ip`, from $PATH or the sbin folders (not always on a user's PATH).
std::string ip_command() {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(std::string(path == nullptr ? "" : path) + ":/usr/sbin:/sbin:/usr/bin:/bin");
  for (std::string dir; std::getline(dirs, dir, ':');)
    if (!dir.empty() && access((dir + "/ip").c_str(), X_OK) == 0) return dir + "/ip";
  throw std::runtime_error("--netns: no `ip` command (Debian package iproute2)");
}

// The command run on host `host` of tools/netns.sh's namespaces NETNS-h*.
std::vector<std::string> on_host(const std::string& netns, int host, std::vector<std::string> command) {
  if (netns.empty()) return command;
  std::vector<std::string> out{ip_command(), "netns",
                               "exec",       netns + "-h" + std::to_string(host),
                               "env",        "PITWALL_DDS_INTERFACE=" + netns + "v"};
  out.insert(out.end(), command.begin(), command.end());
  return out;
}

// Polls the server and the agents until the server exits, and returns its
// status. An agent that fails first, or no exit within `guard` seconds, is
// `error` instead (nullopt).
std::optional<ExitStatus> wait_for_server(ChildProcess& server, std::vector<ChildProcess>& agents,
                                          const std::vector<std::string>& names, double guard, std::string& error) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(guard);
  std::optional<ExitStatus> server_status;
  while (!server_status) {
    server_status = server.poll();
    for (size_t i = 0; i < agents.size() && !server_status; ++i) {
      if (auto st = agents[i].poll(); st && !st->ok()) {
        error = child_failure(names[i], *st, agents[i]);
        return std::nullopt;
      }
    }
    if (std::chrono::steady_clock::now() > deadline) {
      error = "race did not end within " + std::to_string(static_cast<int>(guard)) + " s; server log ends:\n" +
              tail_file(server.log_path(), 15);
      return std::nullopt;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return server_status;
}

// Agents leave when they see the end: gives them 10 s, then stops the ones
// still there. The first agent that failed or stayed is the race's `error`
// unless it already has one.
void wait_for_agents(std::vector<ChildProcess>& agents, const std::vector<std::string>& names, std::string& error) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  for (size_t i = 0; i < agents.size(); ++i) {
    while (!agents[i].poll() && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    auto st = agents[i].poll();
    if (!st) {
      agents[i].terminate();
      if (error.empty()) error = names[i] + " did not exit after the race";
    } else if (!st->ok() && error.empty()) {
      error = child_failure(names[i], *st, agents[i]);
    }
  }
}

}  // namespace

LaunchResult launch_race(const LaunchOptions& opt) {
  LaunchResult result;
  const proto::RaceConfig config = load_race_config(opt.config_path);  // fail early on a bad config
  const std::string bin = opt.bin_dir.empty() ? executable_dir() : opt.bin_dir;
  const std::string logs = opt.out_dir + "/logs";
  std::filesystem::create_directories(logs);
  std::filesystem::remove(opt.out_dir + "/results.json");
  const uint32_t domain_id = opt.domain >= 0 ? static_cast<uint32_t>(opt.domain) : config.transport().domain();
  const std::string domain = std::to_string(domain_id);

  std::vector<ChildProcess> agents;
  std::vector<std::string> names;
  ChildProcess server(on_host(opt.netns, 0,
                              {bin + "/pitwall-server", "--config", opt.config_path, "--out", opt.out_dir, "--domain",
                               domain, "--log-level", opt.log_level}),
                      logs + "/server.log");
  for (const auto& k : config.karts()) {
    if (is_external(k)) continue;
    agents.emplace_back(on_host(opt.netns, static_cast<int>(agents.size()) + 1,
                                {bin + "/pitwall-agent", "--config", opt.config_path, "--kart", std::to_string(k.id()),
                                 "--domain", domain, "--log-level", opt.log_level}),
                        logs + "/kart" + std::to_string(k.id()) + ".log");
    names.push_back("agent of kart " + std::to_string(k.id()));
  }
  spdlog::info("started server (pid {}) and {} agents on DDS domain {}; logs in {}", server.pid(), agents.size(),
               domain, logs);
  if (const auto notice = external_karts_notice(config, domain_id, executable_dir()); !notice.empty())
    spdlog::info("{}", notice);

  const double guard = opt.timeout_s > 0
                           ? opt.timeout_s
                           : config.timing().join_timeout_s() + 60.0 +
                                 config.time_limit_s() * (config.mode() == proto::MODE_LOCKSTEP ? 5.0 : 1.5);
  const auto server_status = wait_for_server(server, agents, names, guard, result.error);
  if (!server_status) return result;  // destructors stop the rest
  wait_for_agents(agents, names, result.error);
  const std::string results_path = opt.out_dir + "/results.json";
  if (std::filesystem::exists(results_path)) result.results = load_results_json(results_path);
  if (!server_status->ok()) {
    result.error = "server failed (" + server_status->describe() + ")" +
                   (result.results.error().empty() ? "" : ": " + result.results.error()) + "; its log ends:\n" +
                   tail_file(server.log_path(), 15);
    return result;
  }
  if (!result.results.completed() && result.error.empty())
    result.error = "race not completed: " + result.results.error();
  if (opt.render && std::filesystem::exists(opt.out_dir + "/race.replay")) {
    std::ofstream svg(opt.out_dir + "/race.svg");
    svg << render_replay_svg(opt.out_dir + "/race.replay", RenderOptions{});
  }
  result.ok = result.error.empty();
  return result;
}

LaunchResult launch_in(const proto::RaceConfig& config, const std::string& dir, const std::string& log_level) {
  std::filesystem::create_directories(dir);
  LaunchOptions lo;
  lo.config_path = (std::filesystem::path(dir) / "race.race").string();
  lo.out_dir = dir;
  lo.log_level = log_level;
  std::string text;
  google::protobuf::TextFormat::PrintToString(config, &text);
  std::ofstream(lo.config_path) << text;
  return launch_race(lo);
}

proto::RaceConfig solo_config(const SoloRace& race, double& wear) {
  std::mt19937_64 rng(race.seed);
  wear = std::uniform_real_distribution<double>(race.wear_min, race.wear_max)(rng);
  proto::RaceConfig c;
  c.set_name(race.controller + " solo seed " + std::to_string(race.seed));
  c.set_track(std::filesystem::absolute(race.track).string());
  c.set_laps(static_cast<uint32_t>(race.laps));
  c.set_time_limit_s(race.time_limit_s);
  c.set_seed(race.seed);
  c.set_mode(proto::MODE_LOCKSTEP);
  c.mutable_transport()->set_domain(static_cast<uint32_t>(race.domain));
  c.mutable_physics()->set_initial_wear(wear);
  auto* k = c.add_karts();
  k->set_id(1);
  k->set_team(1);
  k->set_controller(race.controller);
  k->set_name(race.controller);
  for (const auto& [key, value] : race.params) (*k->mutable_params())[key] = value;
  return c;
}

}  // namespace pitwall
