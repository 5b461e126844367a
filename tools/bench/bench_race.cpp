// Platform benchmarks (issue: race platform):
//   sim      physics + referee steps per second, headless, 4 / 8 / 16 karts
//   latency  control-loop latency over DDS with 4 agent processes (real
//            time), beside ddsperf's round trip measured in the same run
//   race     wall time of a 3-lap lockstep 2v2 race on the complex track
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <thread>

#include "agents/controller.h"
#include "common/config.h"
#include "common/dds.h"
#include "common/textproto.h"
#include "server/race_sim.h"
#include "tools/bench/bench.h"
#include "tools/lib/launch.h"
#include "tools/lib/process.h"

namespace pitwall::bench {
namespace {

using clock = std::chrono::steady_clock;

proto::RaceConfig lane_followers(int karts, const std::string& track) {
  proto::RaceConfig c;
  c.set_track(track);
  c.set_laps(100);
  c.set_time_limit_s(1e6);
  for (int i = 0; i < karts; ++i) {
    auto* k = c.add_karts();
    k->set_id(static_cast<uint32_t>(i + 1));
    k->set_team(static_cast<uint32_t>(i % 2 + 1));
    k->set_controller("lane-follower");
    (*k->mutable_params())["lane"] = std::to_string(i % 4);
    (*k->mutable_params())["max_speed"] = std::to_string(11 + (i * 7) % 5);  // mixed speeds: karts meet
  }
  return c;
}

int bench_sim(const Args& a) {
  const Track track = Track::load(a.source_dir + "/tracks/oval-large.track");
  std::printf("  %-6s %12s %14s %12s\n", "karts", "steps/s", "x real time", "us/step");
  for (int karts : {4, 8, 16}) {
    const auto config = lane_followers(karts, track.name());
    sim::RaceSim sim(track, config);
    std::vector<Controller> ctl;
    for (int i = 0; i < karts; ++i) ctl.push_back(make_controller(track, config, i));
    proto::WorldState state;
    const int ticks = a.quick ? 4000 : 30000;
    double stepping = 0;
    for (int t = 0; t < ticks; t += 2) {
      sim.fill_state(state);
      for (int i = 0; i < karts; ++i) {
        const Controls c = ctl[static_cast<size_t>(i)].tracker->control(state, nullptr);
        sim.set_control(i, Controls{c.throttle, c.steer});
      }
      const auto t0 = clock::now();
      sim.step();
      sim.step();
      stepping += std::chrono::duration<double>(clock::now() - t0).count();
    }
    const double rate = ticks / stepping;
    std::printf("  %-6d %12.0f %14.0f %12.2f\n", karts, rate, rate / config.timing().physics_hz(), 1e6 / rate);
  }
  std::printf("  (only RaceSim::step is timed: Box2D step + tyres + referee; the lane followers drive at 50 Hz)\n");
  return 0;
}

struct Percentiles {
  double p50 = -1, p99 = -1;
};

// Runs ddsperf ping/pong on loopback for a few seconds and reads its last
// latency line ("... 50% 11.4us 90% ... 99% 21.7us ...").
Percentiles ddsperf_round_trip(const Args& a, int seconds) {
  const std::string cfg = dds::loopback_config();
  setenv("CYCLONEDDS_URI", cfg.c_str(), 1);
  const std::string dir = a.work_dir;
  ChildProcess pong({"/usr/bin/ddsperf", "-i", "150", "-D", std::to_string(seconds + 3), "pong"},
                    dir + "/ddsperf-pong.log");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  ChildProcess ping({"/usr/bin/ddsperf", "-i", "150", "-D", std::to_string(seconds), "ping", "size", "500"},
                    dir + "/ddsperf-ping.log");
  ping.wait();
  pong.terminate();
  unsetenv("CYCLONEDDS_URI");
  Percentiles p;
  std::ifstream in(dir + "/ddsperf-ping.log");
  std::string line;
  const std::regex re(R"(50% ([0-9.]+)us .* 99% ([0-9.]+)us)");
  std::smatch m;
  while (std::getline(in, line))
    if (std::regex_search(line, m, re)) p = Percentiles{std::stod(m[1]), std::stod(m[2])};
  return p;
}

int bench_latency(const Args& a) {
  const auto rt = ddsperf_round_trip(a, a.quick ? 2 : 5);
  auto config = load_race_config(a.source_dir + "/configs/race-2v2-oval.race");
  config.set_mode(proto::MODE_REALTIME);
  config.set_laps(1);
  config.set_time_limit_s(a.quick ? 8 : 20);
  const std::string dir = a.work_dir + "/latency";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/race.race";
  std::ofstream(path) << to_text(config);
  auto opt = race_options(a, path, dir, 151);
  opt.render = false;
  const auto r = launch_race(opt);
  if (r.results.control_latency().samples() == 0) {
    spdlog::error("latency race failed: {}", r.error);
    return 1;
  }
  const auto& l = r.results.control_latency();
  std::printf("  ddsperf round trip (500 B, loopback):      p50 %8.1f us   p99 %8.1f us\n", rt.p50, rt.p99);
  std::printf(
      "  state -> control, 4 agent processes:       p50 %8.1f us   p99 %8.1f us   max %8.1f us   (%lu samples)\n",
      l.p50_us(), l.p99_us(), l.max_us(), static_cast<unsigned long>(l.samples()));
  if (rt.p50 > 0) std::printf("  ratio p50 control loop / ddsperf: %.2f\n", l.p50_us() / rt.p50);
  return 0;
}

int bench_lockstep_race(const Args& a) {
  const auto opt = race_options(a, a.source_dir + "/configs/race-2v2-complex.race", a.work_dir + "/race", 152);
  const int runs = a.quick ? 1 : 3;
  for (int i = 0; i < runs; ++i) {
    const auto t0 = clock::now();
    const auto r = launch_race(opt);
    const double total = std::chrono::duration<double>(clock::now() - t0).count();
    if (!r.ok) {
      spdlog::error("race failed: {}", r.error);
      return 1;
    }
    std::printf(
        "  run %d: %.1f s of racing (3 laps, 4 agents, lockstep) in %.2f s server wall time, %.2f s with process "
        "start-up (%.0fx real time)\n",
        i + 1, r.results.race_time(), r.results.wall_time(), total, r.results.race_time() / r.results.wall_time());
    const auto& l = r.results.control_latency();
    std::printf("         lockstep state -> control: p50 %.1f us, p99 %.1f us (%lu samples)\n", l.p50_us(), l.p99_us(),
                static_cast<unsigned long>(l.samples()));
  }
  return 0;
}

const Register sim_reg("sim", "physics + referee steps per second, headless, 4/8/16 karts", bench_sim);
const Register lat_reg("latency", "state -> control latency with 4 agents over DDS vs ddsperf round trip",
                       bench_latency);
const Register race_reg("race", "wall time of a 3-lap lockstep 2v2 race on the complex track", bench_lockstep_race);

}  // namespace
}  // namespace pitwall::bench
