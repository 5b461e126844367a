// policy: single-sample inference latency of an actor network in the agent
// (Eigen, no libtorch): the paper's 3 x 256 hidden layers on 8 stacked frames
// of 78 observations (2v2), 3 outputs.
#include <chrono>
#include <cstdio>
#include <random>

#include <filesystem>

#include "agents/controller.h"
#include "agents/policy/mlp.h"
#include "server/race_sim.h"
#include "tools/bench/bench.h"

namespace pitwall::bench {
namespace {

proto::Policy random_policy(int inputs, int hidden, int layers, int outputs, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> w(0.0f, 0.05f);
  proto::Policy p;
  p.set_name("bench");
  int width = inputs;
  for (int l = 0; l <= layers; ++l) {
    const int out = l == layers ? outputs : hidden;
    auto* d = p.add_layers();
    d->set_inputs(static_cast<uint32_t>(width));
    d->set_outputs(static_cast<uint32_t>(out));
    for (int i = 0; i < width * out; ++i) d->add_weights(w(rng));
    for (int i = 0; i < out; ++i) d->add_bias(w(rng));
    d->set_activation(l == layers ? proto::DenseLayer::IDENTITY : proto::DenseLayer::SWISH);
    width = out;
  }
  return p;
}

struct Timing {
  double p50 = 0, mean = 0, sink = 0;
};

// Times n calls of `call(i)` (which returns a value kept as a checksum), in microseconds.
template <class F>
Timing time_calls(int n, F&& call) {
  std::vector<double> t(static_cast<size_t>(n));
  Timing r;
  for (int i = 0; i < n; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    r.sink += call(i);
    t[static_cast<size_t>(i)] =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  }
  for (double v : t) r.mean += v / n;
  std::nth_element(t.begin(), t.begin() + n / 2, t.end());
  r.p50 = t[static_cast<size_t>(n / 2)];
  return r;
}

int bench_policy(const Args& a) {
  std::printf("  %-22s %10s %10s\n", "network", "p50 us", "mean us");
  for (int hidden : {128, 256}) {
    Mlp m = Mlp::from_proto(random_policy(78 * 8, hidden, 3, 3, 1));
    Eigen::VectorXf x = Eigen::VectorXf::Random(m.inputs());
    const Timing t = time_calls(a.quick ? 2000 : 20000, [&](int i) {
      x[i % x.size()] += 1e-3f;
      return static_cast<double>(m.forward(x)[0]);
    });
    std::printf("  624 -> 3 x %-3d -> 3      %10.2f %10.2f   (checksum %.3f)\n", hidden, t.p50, t.mean, t.sink);
  }
  // The committed policies as the agents run them: one decision of the
  // tracker = the observation (9 rays, 3 other karts, 5 targets) + the
  // forward pass, in a 2v2 race on the complex track.
  const std::string dir = std::string(PITWALL_SOURCE_DIR) + "/policies";
  const Track track = Track::load(std::string(PITWALL_SOURCE_DIR) + "/tracks/complex.track");
  std::printf("  %-22s %10s %10s   (a tracker decision: observation + forward pass)\n", "trained policy", "p50 us",
              "mean us");
  for (const std::string name : {"mcts-rl", "fixed-rl", "e2e"}) {
    const std::string path = dir + "/" + name + ".policy";
    if (!std::filesystem::exists(path)) continue;
    proto::RaceConfig c;
    c.set_track(std::string(PITWALL_SOURCE_DIR) + "/tracks/complex.track");
    c.set_mode(proto::MODE_LOCKSTEP);
    for (int i = 0; i < 4; ++i) {
      auto* k = c.add_karts();
      k->set_id(static_cast<uint32_t>(i + 1));
      k->set_team(static_cast<uint32_t>(i % 2 + 1));
      k->set_controller(i == 0 ? name : "lane-follower");
      if (i == 0) (*k->mutable_params())["policy"] = path;
    }
    Controller ctl = make_controller(track, c, 0);
    sim::RaceSim sim(track, c);
    proto::WorldState state;
    sim.fill_state(state);
    const Timing t = time_calls(a.quick ? 2000 : 20000, [&](int i) {
      state.set_tick(static_cast<uint64_t>(i) * 1000);  // always a decision tick
      return ctl.tracker->control(state, nullptr).steer;
    });
    std::printf("  %-22s %10.2f %10.2f   (checksum %.3f)\n", name.c_str(), t.p50, t.mean, t.sink);
  }
  return 0;
}

const Register reg("policy", "single-sample actor inference latency (Eigen), 3 x 256 on 624 inputs", bench_policy);

}  // namespace
}  // namespace pitwall::bench
