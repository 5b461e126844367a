#include "tools/train/racing_env.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <optional>
#include <thread>

#include "agents/controllers/lane_follower.h"
#include "common/config.h"
#include "common/rules.h"
#include "common/track_generator.h"
#include "common/textproto.h"

namespace pitwall::train {
namespace {

constexpr int kKarts = 4;

// Kart i's place in env e's share of the learner arrays (karts 0 and 1) or
// of the opponent arrays (karts 2 and 3): two places per env.
size_t slot(int e, int i) { return static_cast<size_t>(e) * 2 + static_cast<size_t>(i < 2 ? i : i - 2); }

}  // namespace

namespace {

// generated_tracks: the generator's circuits (the range, then the listed
// seeds), held-out seeds refused.
void add_generated(const proto::GeneratedTracks& g, std::vector<TrainingTrack>& out) {
  std::vector<uint64_t> seeds;
  for (uint64_t seed = g.first_seed(); seed < g.first_seed() + g.count(); ++seed) seeds.push_back(seed);
  seeds.insert(seeds.end(), g.seeds().begin(), g.seeds().end());
  if (seeds.empty()) return;
  for (const uint64_t seed : seeds)
    if (seed >= kFirstHeldOutSeed)
      throw ConfigError("generated_tracks: seed " + std::to_string(seed) + " is held out (seeds from " +
                        std::to_string(kFirstHeldOutSeed) + ")");
  GeneratorOptions opt;
  opt.min_length = g.min_length();
  opt.max_length = g.max_length();
  for (const uint64_t seed : seeds) {
    proto::Track spec;
    try {
      spec = generate_track(seed, opt);
    } catch (const std::exception& e) {
      throw ConfigError(std::string("generated_tracks: ") + e.what());
    }
    TrainingTrack t{"generated:" + std::to_string(seed), Track::from_proto(spec), {}};
    t.line = optimise_racing_line(t.track);
    out.push_back(std::move(t));
  }
  const std::string range = g.count() == 0 ? "no range"
                                           : "seeds " + std::to_string(g.first_seed()) + ".." +
                                                 std::to_string(g.first_seed() + g.count() - 1);
  spdlog::info("{} generated training tracks ({}, {} listed)", seeds.size(), range, g.seeds_size());
}

}  // namespace

std::vector<TrainingTrack> load_training_tracks(const proto::TrainConfig& config, const std::string& base_dir) {
  if (config.tracks_size() == 0 && config.generated_tracks().count() == 0 &&
      config.generated_tracks().seeds_size() == 0)
    throw ConfigError("tracks: at least one training track is required");
  std::vector<TrainingTrack> out;
  for (const auto& rel : config.tracks()) {
    const std::string path = (std::filesystem::path(base_dir) / rel).lexically_normal().string();
    TrainingTrack t{path, Track::load(path), {}};
    const std::string line = racing_line_path(path);
    if (std::filesystem::exists(line)) {
      t.line = load_racing_line(line);
    } else {
      spdlog::info("no racing line beside {}: optimising one", path);
      t.line = optimise_racing_line(t.track);
    }
    out.push_back(std::move(t));
  }
  add_generated(config.generated_tracks(), out);
  return out;
}

policy::DriverSpec driver_spec(const proto::TrainConfig& config) {
  policy::DriverSpec spec;
  switch (config.targets()) {
    case proto::TrainConfig::TARGETS_PLAN:
      spec.targets = TargetKind::Plan;
      break;
    case proto::TrainConfig::TARGETS_RACING_LINE:
      spec.targets = TargetKind::RacingLine;
      break;
    case proto::TrainConfig::TARGETS_CENTRES:
      spec.targets = TargetKind::Checkpoints;
      break;
  }
  spec.frames = static_cast<int>(config.frames());
  spec.decision_ticks = static_cast<int>(config.decision_ticks());
  spec.observation.karts = kKarts;
  spec.observation.kart_range = config.kart_range();
  return spec;
}

void add_driver_spec(proto::Policy& policy) {
  proto::TrainConfig config;
  parse_text(policy.provenance().config_text(), policy.name() + " (provenance)", config, false);
  *policy.mutable_driver() = policy::to_proto(driver_spec(config));
}

// One race copy and everything the rewards need to remember about it.
struct RacingEnv::Race {
  const TrainingTrack* track = nullptr;
  proto::RaceConfig config;
  std::unique_ptr<sim::RaceSim> sim;
  proto::WorldState state;
  std::vector<policy::Observer> observers;
  std::vector<proto::Plan> plan;  // per kart: a waypoint per lap-aware checkpoint counter
  std::optional<TargetSource> targets;
  std::vector<int> arrivals;  // karts that reached each counter value so far
  struct Kart {
    bool done = false;  // finished, retired or the race ended
    double last_progress = 0.0;
    int section = 0;  // checkpoint section the kart is in (for reversing)
    double ret = 0.0;
    int length = 0;
    int checkpoints = 0;
    bool finished = false;
    bool counted = false;
    int collisions = 0;    // charged to this kart
    int track_limits = 0;  // wall contacts charged to this kart
  };
  std::vector<Kart> karts;
  // Scripted traffic (config.traffic): the opposing team's lane followers, else empty.
  std::vector<std::unique_ptr<Tracker>> traffic;
  std::mt19937_64 rng;
};

RacingEnv::RacingEnv(const proto::TrainConfig& config, const std::vector<TrainingTrack>& tracks)
    : config_(config), tracks_(tracks), spec_(driver_spec(config)) {
  if (tracks_.empty()) throw ConfigError("tracks: at least one training track is required");
  if (config_.envs() == 0) throw ConfigError("envs: must be at least 1");
  if (config_.decision_ticks() == 0 || config_.frames() == 0)
    throw ConfigError("frames and decision_ticks: must be at least 1");
  if (!(config_.plan_racing_line() >= 0.0 && config_.plan_racing_line() <= 1.0))
    throw ConfigError("plan_racing_line: must be in [0, 1]");
  for (size_t j = 0; j < ray_edge_.size(); ++j) {
    const double angle = spec_.observation.ray_angles_deg[j];
    ray_forward_[j] = std::abs(angle) <= 30.0;
    ray_edge_[j] = body_edge(config_.physics().length(), config_.physics().width(), angle);
  }
  for (uint32_t e = 0; e < config_.envs(); ++e) races_.push_back(std::make_unique<Race>());
  allocate();
  std::fill(over.begin(), over.end(), 1);
}

RacingEnv::~RacingEnv() = default;

const sim::RaceSim& RacingEnv::race(int e) const { return *races_.at(static_cast<size_t>(e))->sim; }
const proto::WorldState& RacingEnv::state(int e) const { return races_.at(static_cast<size_t>(e))->state; }

bool RacingEnv::draw_race(Race& r, uint64_t seed, std::vector<double>& wear) const {
  r.track = &tracks_[std::uniform_int_distribution<size_t>(0, tracks_.size() - 1)(r.rng)];
  r.config.Clear();
  r.config.set_name("training");
  r.config.set_track(r.track->path);
  r.config.set_laps(config_.laps());
  r.config.set_time_limit_s(config_.time_limit_s());
  r.config.set_seed(seed);
  *r.config.mutable_physics() = config_.physics();
  *r.config.mutable_rules() = config_.rules();
  // Traffic envs put the two lane followers on the front row: slower karts
  // ahead to follow and pass. (No draw when traffic is off, so configs
  // without it see the same episodes as before it existed.)
  const auto& tr = config_.traffic();
  const bool traffic = tr.ratio() > 0.0 && std::uniform_real_distribution<double>(0, 1)(r.rng) < tr.ratio();
  std::array<uint32_t, kKarts> slots{0, 1, 2, 3};
  if (traffic) {
    slots = {2, 3, 0, 1};
    std::shuffle(slots.begin(), slots.begin() + 2, r.rng);
    std::shuffle(slots.begin() + 2, slots.end(), r.rng);
  } else {
    std::shuffle(slots.begin(), slots.end(), r.rng);
  }
  wear.assign(kKarts, 0.0);
  std::uniform_real_distribution<double> wear_dist(config_.wear_min(), config_.wear_max());
  for (int i = 0; i < kKarts; ++i) {
    auto* k = r.config.add_karts();
    k->set_id(static_cast<uint32_t>(i + 1));
    k->set_team(i < 2 ? 1 : 2);
    k->set_controller("training");
    k->set_grid_slot(slots[static_cast<size_t>(i)]);
    wear[static_cast<size_t>(i)] = wear_dist(r.rng);
    if (traffic && i >= 2) {
      k->set_controller("lane-follower");
      const int lane = std::uniform_int_distribution<int>(0, r.track->track.num_lanes() - 1)(r.rng);
      (*k->mutable_params())["lane"] = std::to_string(lane);
      (*k->mutable_params())["max_speed"] =
          std::to_string(std::uniform_real_distribution<double>(tr.min_speed(), tr.max_speed())(r.rng));
    }
  }
  return traffic;
}

// Tactical plans for TARGETS_PLAN: what an MCTS plan looks like - a lateral
// choice per checkpoint (kept with probability 0.75; a new one is a lane, or
// with probability plan_racing_line the racing line, as the planner may
// choose it: docs/mcts.md), a speed band of 6..15 m/s capped by the grip
// limit of that lane on the coming and the last section (on the line: by the
// line's speed there).
void RacingEnv::draw_plans(Race& r, const std::vector<double>& wear, int counters) const {
  const Track& track = r.track->track;
  const RacingLine& line = r.track->line;
  const double vmax = r.config.physics().top_speed();
  const double line_share = config_.plan_racing_line();
  r.plan.assign(kKarts, {});
  if (config_.targets() != proto::TrainConfig::TARGETS_PLAN) return;
  for (int i = 0; i < kKarts; ++i) {
    const auto& ks = r.state.karts(i);
    const double a_lat = lateral_limit_at(r.config.physics(), wear[static_cast<size_t>(i)]);
    int lane = static_cast<int>(ks.lane());
    bool on_line = false;
    auto& plan = r.plan[static_cast<size_t>(i)];
    plan.set_kart(ks.kart());
    for (int p = 0; p < counters; ++p) {
      if (std::uniform_real_distribution<double>(0, 1)(r.rng) < 0.25) {
        lane = std::uniform_int_distribution<int>(0, track.num_lanes() - 1)(r.rng);
        on_line = line_share > 0.0 && std::uniform_real_distribution<double>(0, 1)(r.rng) < line_share;
      }
      const double band = 6.0 + static_cast<double>(std::uniform_int_distribution<int>(0, 9)(r.rng));
      proto::Waypoint& w = *plan.add_waypoints();
      w.set_checkpoint(static_cast<uint32_t>(p % track.num_checkpoints()));
      w.set_passed(static_cast<uint32_t>(p));
      if (on_line) {
        const double s = track.checkpoint(p).s;
        w.set_racing_line(true);
        w.set_offset(line.offset_at(s));
        w.set_lane(static_cast<uint32_t>(track.lane_at(w.offset())));
        w.set_speed(std::min({band, vmax, line.speed_at(s)}));
        continue;
      }
      const double radius = tightest_radius(track, p, track.lane_offset(lane));
      w.set_lane(static_cast<uint32_t>(lane));
      w.set_speed(std::min({band, vmax, radius > 0.0 ? std::sqrt(a_lat * radius) : vmax}));
    }
  }
}

const std::vector<proto::Plan>& RacingEnv::plans(int e) const { return races_.at(static_cast<size_t>(e))->plan; }

void RacingEnv::reset(uint64_t seed) {
  for (size_t e = 0; e < races_.size(); ++e) {
    Race& r = *races_[e];
    r.rng.seed(seed * 1000003ULL + e);
    std::vector<double> wear;
    const bool traffic = draw_race(r, seed, wear);
    r.sim = std::make_unique<sim::RaceSim>(r.track->track, r.config, wear);
    r.traffic.clear();
    if (traffic) {
      r.traffic.resize(kKarts);  // the learners' slots stay empty
      for (int i = 2; i < kKarts; ++i)
        r.traffic[static_cast<size_t>(i)] = make_lane_follower(r.track->track, r.config, i, r.config.karts(i).params(),
                                                               "traffic kart " + std::to_string(i + 1));
    }
    r.sim->fill_state(r.state);
    const Track& track = r.track->track;
    const int counters = static_cast<int>(config_.laps()) * track.num_checkpoints() + spec_.observation.targets + 2;
    r.arrivals.assign(static_cast<size_t>(counters), 0);
    r.karts.assign(kKarts, Race::Kart{});
    for (int i = 0; i < kKarts; ++i)
      r.karts[static_cast<size_t>(i)].section = track.checkpoint_at(r.state.karts(i).s());
    r.observers.assign(kKarts, policy::Observer(spec_));
    r.targets.emplace(spec_.targets, track, &r.track->line, r.config.physics().top_speed());
    draw_plans(r, wear, counters);
    for (int i = 0; i < kKarts; ++i) r.observers[static_cast<size_t>(i)].reset();
    over[e] = 0;
  }
  for (int e = 0; e < envs(); ++e) observe_one(e);
}

void RacingEnv::observe_one(int e) {
  Race& r = *races_[static_cast<size_t>(e)];
  const Track& track = r.track->track;
  const int D = obs_size();
  for (int i = 0; i < kKarts; ++i) {
    const auto& ks = r.state.karts(i);
    const std::vector<Target> targets =
        r.targets->ahead(ks, &r.plan[static_cast<size_t>(i)], spec_.observation.targets);
    const Eigen::VectorXf& x = r.observers[static_cast<size_t>(i)].push(track, r.config, r.state, i, targets);
    const bool acting = !r.karts[static_cast<size_t>(i)].done && !over[static_cast<size_t>(e)];
    const size_t at = slot(e, i) * static_cast<size_t>(D);
    float* dst = i < 2 ? &obs[at] : &opponent_obs[at];
    std::copy(x.data(), x.data() + D, dst);
    (i < 2 ? active : opponent_active)[slot(e, i)] = acting ? 1 : 0;
  }
}

void RacingEnv::step(const std::vector<AgentAction>& learner_actions,
                     const std::vector<AgentAction>& opponent_actions) {
  const int threads = std::max(1, std::min(static_cast<int>(config_.threads()), envs()));
  std::fill(reward.begin(), reward.end(), 0.0f);
  if (threads == 1) {
    for (int e = 0; e < envs(); ++e) step_one(e, learner_actions, opponent_actions);
    return;
  }
  // Envs are independent: each thread steps its own share, so the result
  // does not depend on the thread count.
  std::vector<std::jthread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      for (int e = t; e < envs(); e += threads) step_one(e, learner_actions, opponent_actions);
    });
}

void RacingEnv::apply_actions(int e, const std::vector<AgentAction>& learner_actions,
                              const std::vector<AgentAction>& opponent_actions) {
  Race& r = *races_[static_cast<size_t>(e)];
  for (int i = 0; i < kKarts; ++i) {
    Controls cmd{-1.0, 0.0};  // retired karts brake
    if (!r.traffic.empty() && r.traffic[static_cast<size_t>(i)]) {
      if (!r.karts[static_cast<size_t>(i)].done) cmd = r.traffic[static_cast<size_t>(i)]->control(r.state, nullptr);
    } else if (!r.karts[static_cast<size_t>(i)].done) {
      const AgentAction& a = (i < 2 ? learner_actions : opponent_actions)[slot(e, i)];
      cmd = policy::to_controls(policy::Action{a.steer, std::clamp(a.pedal, 0, 2)});
    }
    r.sim->set_control(i, cmd);
  }
}

CheckpointTerms RacingEnv::passage_reward(Race& r, int i, const proto::Event& ev) const {
  const Track& track = r.track->track;
  proto::KartState ks;
  r.sim->fill_kart(i, ks);
  const uint32_t passed = ks.passed();
  int& arrivals = r.arrivals[std::min(r.arrivals.size() - 1, static_cast<size_t>(passed))];
  CheckpointInput in;
  in.order = arrivals++;
  in.time = ev.time();
  in.time_limit = r.config.time_limit_s();
  const Target target =
      r.targets->at_passage(&r.plan[static_cast<size_t>(i)], passed, static_cast<int>(ev.checkpoint()));
  const Eigen::Vector2d at = track.point(track.checkpoint(static_cast<int>(ev.checkpoint())).s, target.offset);
  const TrackPoint tp = track.project(Eigen::Vector2d(ks.x(), ks.y()), ks.s());
  in.lanes_apart = std::abs(tp.offset - target.offset) / track.lane_distance(0, 1);
  in.target_distance = (Eigen::Vector2d(ks.x(), ks.y()) - at).norm();
  in.speed = ks.speed();
  in.target_speed = target.speed;
  CheckpointTerms terms = checkpoint_reward(config_.rewards(), in);
  if (config_.targets() == proto::TrainConfig::TARGETS_CENTRES) terms.target = 0.0;  // e2e has no targets
  r.karts[static_cast<size_t>(i)].last_progress = ev.time();
  ++r.karts[static_cast<size_t>(i)].checkpoints;
  return terms;
}

double RacingEnv::decision_reward(int e, int i) const {
  const Race& r = *races_[static_cast<size_t>(e)];
  const Track& track = r.track->track;
  const auto& w = config_.rewards();
  const auto& ks = r.state.karts(i);
  const int D = obs_size();
  const int frame = frame_size(spec_.observation, kKarts);
  StepInput in;
  in.speed = ks.speed();
  const double c = std::cos(ks.heading()), s = std::sin(ks.heading());
  in.velocity = Eigen::Vector2d(c * ks.speed() - s * ks.lateral_speed(), s * ks.speed() + c * ks.lateral_speed());
  in.position = Eigen::Vector2d(ks.x(), ks.y());
  in.next_checkpoint = track.checkpoint(static_cast<int>(ks.checkpoint()) + 1).centre;
  in.on_straight = ks.on_straight();
  in.lane_changes = static_cast<int>(ks.lane_changes());
  in.lane_change_limit = lane_change_limit(track, r.config);
  // The rays are the newest frame's last 9 values.
  const float* rays = &obs[slot(e, i) * static_cast<size_t>(D) + static_cast<size_t>(frame - 9)];
  std::copy(rays, rays + 9, in.rays.begin());
  in.forward = ray_forward_;
  in.edge = ray_edge_;
  in.range = spec_.observation.range;
  in.top_speed = r.config.physics().top_speed();
  return step_reward(w, in).total();
}

// Per kart: the event rewards of one decision, whether it finished; the
// learners' shared checkpoint reward.
struct RacingEnv::EventRewards {
  std::array<double, kKarts> kart{};
  double group = 0.0;
  std::array<bool, kKarts> finished{};
};

RacingEnv::EventRewards RacingEnv::run_ticks(Race& r) const {
  const auto& w = config_.rewards();
  EventRewards out;
  for (int t = 0; t < spec_.decision_ticks && !r.sim->over(); ++t) {
    for (const auto& ev : r.sim->step()) {
      const int i = static_cast<int>(ev.kart()) - 1;
      if (i < 0 || i >= kKarts) continue;
      const auto k = static_cast<size_t>(i);
      if (ev.kind() == proto::Event::FINISH) out.finished[k] = true;
      if (ev.kind() == proto::Event::COLLISION) {  // kart = the one at fault
        out.kart[k] -= w.collision_at_fault();
        ++r.karts[k].collisions;
      }
      if (ev.kind() == proto::Event::TRACK_LIMIT) {
        out.kart[k] -= w.track_limit();
        ++r.karts[k].track_limits;
      }
      if (ev.kind() != proto::Event::CHECKPOINT) continue;
      const CheckpointTerms terms = passage_reward(r, i, ev);
      out.kart[k] += terms.total();
      if (i < 2) out.group += terms.group;
    }
  }
  return out;
}

void RacingEnv::settle_learner(int e, int i, const EventRewards& events, bool race_over) {
  Race& r = *races_[static_cast<size_t>(e)];
  auto& k = r.karts[static_cast<size_t>(i)];
  if (k.done) return;
  const Track& track = r.track->track;
  const auto& ks = r.state.karts(i);
  double total = events.kart[static_cast<size_t>(i)] + events.group + decision_reward(e, i);
  // Driving back over a checkpoint.
  const int section = track.checkpoint_at(ks.s());
  const int n = track.num_checkpoints();
  if (section == (k.section - 1 + n) % n) total -= config_.rewards().reverse();
  k.section = section;
  reward[slot(e, i)] = static_cast<float>(total);
  k.ret += total;
  ++k.length;
  const bool stuck = r.sim->time() - k.last_progress > config_.stuck_after_s();
  if (events.finished[static_cast<size_t>(i)] || ks.finished()) k.finished = true;
  if (k.finished || ks.dnf() || stuck || race_over) k.done = true;
}

void RacingEnv::step_one(int e, const std::vector<AgentAction>& learner_actions,
                         const std::vector<AgentAction>& opponent_actions) {
  if (over[static_cast<size_t>(e)]) return;
  Race& r = *races_[static_cast<size_t>(e)];
  apply_actions(e, learner_actions, opponent_actions);
  const EventRewards events = run_ticks(r);
  r.sim->fill_state(r.state);
  const bool race_over = r.sim->over();
  observe_one(e);  // per-decision rewards read the new observation
  for (int i = 0; i < 2; ++i) settle_learner(e, i, events, race_over);
  end_step(e, race_over);
}

void RacingEnv::end_step(int e, bool race_over) {
  Race& r = *races_[static_cast<size_t>(e)];
  for (int i = 2; i < kKarts; ++i) {
    auto& k = r.karts[static_cast<size_t>(i)];
    const auto& ks = r.state.karts(i);
    if (!k.done && (ks.finished() || ks.dnf() || r.sim->time() - k.last_progress > config_.stuck_after_s()))
      k.done = true;
  }
  const bool learners_done = r.karts[0].done && r.karts[1].done;
  if (race_over || learners_done) over[static_cast<size_t>(e)] = 1;
  // Next step's acting flags.
  for (int i = 0; i < kKarts; ++i) {
    const bool acting = !r.karts[static_cast<size_t>(i)].done && !over[static_cast<size_t>(e)];
    (i < 2 ? active : opponent_active)[slot(e, i)] = acting ? 1 : 0;
  }
}

EpisodeStats RacingEnv::stats() const {
  EpisodeStats s;
  for (const auto& r : races_)
    for (int i = 0; i < 2 && !r->karts.empty(); ++i) {
      const auto& k = r->karts[static_cast<size_t>(i)];
      if (!k.done) continue;
      s.return_sum += k.ret;
      s.length_sum += k.length;
      s.checkpoints += k.checkpoints;
      s.collisions += k.collisions;
      s.track_limits += k.track_limits;
      s.finished += k.finished ? 1 : 0;
      ++s.episodes;
    }
  return s;
}

}  // namespace pitwall::train
