// The training environment: many 2v2 races in one process, headless, on the
// server's own physics and referee (server/race_sim.h), observed exactly as
// the agents observe them (agents/policy/driver.h) and rewarded as in the
// paper's appendix (rewards.h), plus an optional penalty per collision the
// referee charges to the learner.
//
// Each env races one team of learners (karts 0 and 1, team 1) against one
// team driven by the opponent policy (karts 2 and 3, team 2) over `laps`
// laps of a track drawn per episode from the config's tracks, grid slots
// shuffled, every kart's tyre wear drawn from U(wear_min, wear_max). In a
// share of the envs (config.traffic) the opposing team is two scripted lane
// followers instead, slower, on the front row (driven by the controller's
// own code, once per decision on that decision's state: 25 Hz where an
// agent runs it at the state rate, 50 Hz). A
// learner's episode ends when it finishes (absorbing), when it has passed no
// checkpoint for stuck_after_s (retired: it brakes and stays on the track as
// an obstacle), or when the race ends (time limit).
#pragma once

#include <array>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "agents/policy/driver.h"
#include "common/raceline.h"
#include "common/track.h"
#include "proto/policy.pb.h"
#include "proto/train.pb.h"
#include "server/race_sim.h"
#include "tools/train/rewards.h"
#include "tools/train/vec_env.h"

namespace pitwall::train {

// The training tracks with their racing lines (loaded, or optimised when a
// track has no .raceline file beside it).
struct TrainingTrack {
  std::string path;
  Track track;
  RacingLine line;
};
std::vector<TrainingTrack> load_training_tracks(const proto::TrainConfig& config, const std::string& base_dir);

// The driver spec a config trains: its targets, frames, decision ticks and
// kart sensing range, 4 kart slots (the trainer's one conversion from its
// TrainConfig to the spec a policy file carries).
policy::DriverSpec driver_spec(const proto::TrainConfig& config);

// Sets a policy's driver spec from the training config in its provenance
// (policy files written before they carried one).
void add_driver_spec(proto::Policy& policy);

class RacingEnv final : public VecEnv {
 public:
  RacingEnv(const proto::TrainConfig& config, const std::vector<TrainingTrack>& tracks);
  ~RacingEnv() override;

  int envs() const override { return static_cast<int>(races_.size()); }
  int learners() const override { return 2; }
  int opponents() const override { return 2; }
  int obs_size() const override { return spec_.inputs(); }
  int critic_obs_size() const override { return frame_size(spec_.observation, spec_.observation.karts); }
  void reset(uint64_t seed) override;
  void step(const std::vector<AgentAction>& learner_actions, const std::vector<AgentAction>& opponent_actions) override;
  EpisodeStats stats() const override;

  // For tests and pictures: env e's race.
  const sim::RaceSim& race(int e) const;
  const proto::WorldState& state(int e) const;
  // Env e's tactical plans, one per kart (TARGETS_PLAN; empty otherwise).
  const std::vector<proto::Plan>& plans(int e) const;

 private:
  struct Race;
  // A new episode's track, config and wear (one env's draws, in order);
  // returns whether its opponents are scripted traffic.
  bool draw_race(Race& r, uint64_t seed, std::vector<double>& wear) const;
  void draw_plans(Race& r, const std::vector<double>& wear, int counters) const;
  void step_one(int e, const std::vector<AgentAction>& learner_actions,
                const std::vector<AgentAction>& opponent_actions);
  void observe_one(int e);
  void apply_actions(int e, const std::vector<AgentAction>& learner_actions,
                     const std::vector<AgentAction>& opponent_actions);
  // A learner's or opponent's reward terms for a checkpoint passage event.
  CheckpointTerms passage_reward(Race& r, int i, const proto::Event& ev) const;
  // Learner i's per-decision reward terms from the new state and observation.
  double decision_reward(int e, int i) const;
  struct EventRewards;
  // One decision's physics ticks: the referee's events as rewards.
  EventRewards run_ticks(Race& r) const;
  // Learner i's reward for the decision, its return and its episode's end.
  void settle_learner(int e, int i, const EventRewards& events, bool race_over);
  // Opponents' episode ends, the env's end, the next acting flags.
  void end_step(int e, bool race_over);

  proto::TrainConfig config_;
  const std::vector<TrainingTrack>& tracks_;
  policy::DriverSpec spec_;
  // Per ray, fixed by the spec and the kart's size: whether it points ahead
  // (Theta) and how far the kart's body reaches along it.
  std::array<bool, 9> ray_forward_{};
  std::array<double, 9> ray_edge_{};
  std::vector<std::unique_ptr<Race>> races_;
};

}  // namespace pitwall::train
