// Referee semantics (what this file implements, exactly):
//
// State. Karts are indexed in config order (index i = config.karts(i)); start[i]
// is the kart's starting track point. Initially s = start s (wrapped), offset =
// start offset, p = checkpoint_at(s), passed = 0, lap = 0, z = lane_at(offset),
// l = 0, y = is_straight(p), checkpoint_times all -1 except the start
// checkpoint = 0.0 (the race starts at time 0), progress = s. progress is the
// lap-aware race progress in metres; the progress of the current checkpoint is
// lap * length + checkpoint(p).s, the next checkpoint's is that plus the
// section length. The finish line is checkpoint 0 after config.laps() laps,
// i.e. progress >= laps * length. The lane-change limit L is
// rules.lane_change_limit when set, else the track's.
//
// observe(). For each kart neither finished nor DNF: s, offset =
// track.project(position, previous s); progress += signed_gap(prev s, new s)
// (reversing reduces progress, so no lap is gained by reversing over the
// line). While progress >= the next checkpoint's progress, the kart passes it:
//   - passage time t and offset are interpolated linearly, by progress,
//     between the previous observation and this one; lane z = lane_at(offset);
//   - l = next_lane_changes(l, is_straight(old p), is_straight(new p), z_old, z);
//     y = is_straight(new p); if y and l > L and l grew: ILLEGAL_LANE_CHANGE
//     (count = l), illegal_lane_changes++ (each change beyond L counts once);
//   - checkpoint_times[p] = t, passed++, CHECKPOINT event;
//   - passing checkpoint 0: lap++, LAP event; lap == laps: finished,
//     finish_time = t. Karts finishing in the same observation get their
//     positions (++finishers) in order of finish time (ties: kart index), then
//     FINISH events.
//   A kart going backwards never un-passes a checkpoint; it has to regain the
//   progress to reach the next one.
// Passage events (CHECKPOINT, LAP, ILLEGAL_LANE_CHANGE, FINISH) carry the
// interpolated passage time and the checkpoint's point at the interpolated
// offset; the tick is the observation's.
//
// Collisions (eq. gen_coll_avoid, follower responsible), judged among karts
// racing at the start of the observation, after their s has been updated. For
// each KartGap (a, b, gap): ds = signed_gap(s_a, s_b) (local, so lapped karts
// are judged by where they physically are). If behind(0, ds, behind_margin),
// a is behind b and is charged when gap < s1 (b never, for this pair); if
// behind(0, -ds, margin), b is charged when gap < s1; otherwise (side by side)
// each is charged when gap < s0. A touching pair of obs.kart_contacts that has
// no entry in obs.gaps is judged with gap 0 (gaps are authoritative when
// present). A charge: COLLISION event (kart = at fault, other, x, y of the
// at-fault kart), collisions_at_fault++, at most once per ordered pair per
// collision_cooldown seconds.
//
// Track limits: a racing kart in obs.wall_contacts or with |offset| > width/2:
// TRACK_LIMIT event, track_limits++, at most once per wall_cooldown seconds
// (and once per observation) per kart.
//
// close(): every kart neither finished nor DNF becomes DNF (DNF event).
// race_over(): every kart finished or DNF.
// Events carry tick, time and kart as the config kart id (other likewise).
//
// results(): finishers by position, then unfinished karts by passed
// checkpoints (desc), then progress (desc), then index. Points from
// points_for_position for finishers, 0 for DNF. Teams: summed points, karts in
// result order; sorted by points desc, then team id.
//
// Hot path: observe() allocates nothing in steady state apart from pushing
// events (all per-pair and per-kart bookkeeping is sized in the constructor).
#include "server/referee.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "common/rules.h"

namespace pitwall::sim {
namespace {

constexpr double kNever = -std::numeric_limits<double>::infinity();
constexpr double kEps = 1e-9;
constexpr double kDefaultPoints[] = {10.0, 7.5, 6.0, 4.0};

// Centre-line distance from checkpoint k to checkpoint k + 1 (> 0).
double section_length(const Track& track, int k) {
  double d = track.forward_distance(track.checkpoint(k).s, track.checkpoint(k + 1).s);
  if (d <= kEps) d += track.length();
  return d;
}

bool cooled_down(double last, double now, double cooldown) {
  if (last == kNever) return true;
  return now > last && now - last >= cooldown - kEps;
}

// Appends an event with the fields every event has.
proto::Event& add_event(std::vector<proto::Event>& events, proto::Event::Kind kind, uint64_t tick, double time,
                        uint32_t kart, int checkpoint, int lap, const Eigen::Vector2d& at) {
  proto::Event& e = events.emplace_back();
  e.set_kind(kind);
  e.set_tick(tick);
  e.set_time(time);
  e.set_kart(kart);
  e.set_checkpoint(static_cast<uint32_t>(checkpoint));
  e.set_lap(static_cast<uint32_t>(lap));
  e.set_x(at.x());
  e.set_y(at.y());
  return e;
}

}  // namespace

double points_for_position(const proto::Rules& rules, int position) {
  if (position < 1) return 0.0;
  const size_t i = static_cast<size_t>(position - 1);
  if (rules.points_size() > 0)
    return i < static_cast<size_t>(rules.points_size()) ? rules.points(static_cast<int>(i)) : 0.0;
  return i < std::size(kDefaultPoints) ? kDefaultPoints[i] : 0.0;
}

Referee::Referee(const Track& track, const proto::RaceConfig& config, const std::vector<TrackPoint>& start)
    : track_(track), config_(config) {
  const int n = config.karts_size();
  if (static_cast<int>(start.size()) != n)
    throw std::invalid_argument("Referee: " + std::to_string(start.size()) + " start points for " + std::to_string(n) +
                                " karts");
  limit_ = pitwall::lane_change_limit(track, config);
  const int tau = track.num_checkpoints();
  karts_.resize(static_cast<size_t>(n));
  last_pos_.resize(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    KartRaceState& k = karts_[static_cast<size_t>(i)];
    k.s = track.wrap(start[static_cast<size_t>(i)].s);
    k.offset = start[static_cast<size_t>(i)].offset;
    k.checkpoint = track.checkpoint_at(k.s);
    k.lane = track.lane_at(k.offset);
    k.on_straight = track.is_straight(k.checkpoint);
    k.checkpoint_times.assign(static_cast<size_t>(tau), -1.0);
    if (tau > 0) k.checkpoint_times[static_cast<size_t>(k.checkpoint)] = 0.0;
    k.progress = k.s;
    last_pos_[static_cast<size_t>(i)] = track.point(k.s, k.offset);
  }
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      if (a != b) last_collision_.emplace(std::make_pair(a, b), kNever);
  last_wall_.assign(static_cast<size_t>(n), kNever);
  racing_.assign(static_cast<size_t>(n), 0);
  finishing_.reserve(static_cast<size_t>(n));
}

void Referee::move_kart(int i, uint64_t tick, double time, const StepObservation& obs,
                        std::vector<proto::Event>& events) {
  const int tau = track_.num_checkpoints();
  const int laps = static_cast<int>(config_.laps());
  const double t0 = last_time_;
  KartRaceState& k = karts_[static_cast<size_t>(i)];
  const bool racing = !k.finished && !k.dnf && i < static_cast<int>(obs.karts.size()) &&
                      obs.karts[static_cast<size_t>(i)].position.allFinite();
  racing_[static_cast<size_t>(i)] = racing ? 1 : 0;
  if (!racing || tau == 0) return;

  const Eigen::Vector2d& pos = obs.karts[static_cast<size_t>(i)].position;
  const TrackPoint tp = track_.project(pos, k.s);
  const double prev_progress = k.progress;
  const double prev_offset = k.offset;
  k.progress += track_.signed_gap(k.s, tp.s);
  k.s = tp.s;
  k.offset = tp.offset;
  last_pos_[static_cast<size_t>(i)] = pos;
  const double moved = k.progress - prev_progress;
  const uint32_t id = config_.karts(i).id();

  while (!k.finished) {
    const double next_progress =
        race_progress(track_, k.lap, track_.checkpoint(k.checkpoint).s) + section_length(track_, k.checkpoint);
    if (k.progress < next_progress) break;
    const int next = (k.checkpoint + 1) % tau;
    double frac = moved > 0.0 ? (next_progress - prev_progress) / moved : 1.0;
    frac = std::clamp(frac, 0.0, 1.0);
    const double t = t0 + frac * (time - t0);
    const double off = prev_offset + frac * (k.offset - prev_offset);
    const int lane_now = track_.lane_at(off);
    const int l_prev = k.lane_changes;
    k.lane_changes =
        next_lane_changes(l_prev, track_.is_straight(k.checkpoint), track_.is_straight(next), k.lane, lane_now);
    k.lane = lane_now;
    k.on_straight = track_.is_straight(next);
    k.checkpoint = next;
    ++k.passed;
    k.checkpoint_times[static_cast<size_t>(next)] = t;
    const Eigen::Vector2d at = track_.point(track_.checkpoint(next).s, off);

    auto push = [&](proto::Event::Kind kind) -> proto::Event& {
      return add_event(events, kind, tick, t, id, next, k.lap, at);
    };

    if (illegal_lane_change(l_prev, k.lane_changes, k.on_straight, limit_)) {
      ++k.illegal_lane_changes;
      push(proto::Event::ILLEGAL_LANE_CHANGE).set_count(static_cast<uint32_t>(k.lane_changes));
    }
    if (next == 0) ++k.lap;  // the CHECKPOINT event of the line already carries the new lap
    push(proto::Event::CHECKPOINT);
    if (next == 0) {
      push(proto::Event::LAP);
      if (k.lap >= laps) {
        k.finished = true;
        k.finish_time = t;
        finishing_.emplace_back(t, i);
      }
    }
  }
}

void Referee::observe(uint64_t tick, double time, const StepObservation& obs, std::vector<proto::Event>& events) {
  const int n = num_karts();
  finishing_.clear();

  for (int i = 0; i < n; ++i) move_kart(i, tick, time, obs, events);

  // Finishing positions in order of finish time within this observation.
  if (!finishing_.empty()) {
    std::sort(finishing_.begin(), finishing_.end());
    for (const auto& [t, i] : finishing_) {
      KartRaceState& k = karts_[static_cast<size_t>(i)];
      k.position = ++finishers_;
      const Eigen::Vector2d at = track_.point(track_.checkpoint(0).s, k.offset);
      add_event(events, proto::Event::FINISH, tick, t, config_.karts(i).id(), 0, k.lap, at)
          .set_position(static_cast<uint32_t>(k.position));
    }
  }

  // Collisions: gaps are authoritative; touching pairs without a gap entry count as gap 0.
  for (const KartGap& g : obs.gaps) judge_pair(tick, time, g.a, g.b, g.gap, obs, events);
  for (const auto& contact : obs.kart_contacts) {
    const int a = contact.first, b = contact.second;  // not a structured binding: clang 14 cannot capture one
    const bool listed = std::any_of(obs.gaps.begin(), obs.gaps.end(),
                                    [&](const KartGap& g) { return (g.a == a && g.b == b) || (g.a == b && g.b == a); });
    if (!listed) judge_pair(tick, time, a, b, 0.0, obs, events);
  }

  // Track limits.
  for (int i : obs.wall_contacts) charge_wall(tick, time, i, events);
  const double half_width = 0.5 * track_.width();
  for (int i = 0; i < n; ++i)
    if (racing_[static_cast<size_t>(i)] && std::abs(karts_[static_cast<size_t>(i)].offset) > half_width)
      charge_wall(tick, time, i, events);

  last_time_ = time;
}

void Referee::judge_pair(uint64_t tick, double time, int a, int b, double gap, const StepObservation& obs,
                         std::vector<proto::Event>& events) {
  const int n = num_karts();
  if (a < 0 || b < 0 || a >= n || b >= n || a == b) return;
  if (!racing_[static_cast<size_t>(a)] || !racing_[static_cast<size_t>(b)]) return;
  if (!std::isfinite(gap)) return;
  const double ds = track_.signed_gap(karts_[static_cast<size_t>(a)].s, karts_[static_cast<size_t>(b)].s);
  const Fault fault = at_fault(ds, gap, config_.rules());
  if (fault.a) charge_collision(tick, time, a, b, obs, events);
  if (fault.b) charge_collision(tick, time, b, a, obs, events);
}

void Referee::charge_collision(uint64_t tick, double time, int at_fault, int other, const StepObservation& obs,
                               std::vector<proto::Event>& events) {
  auto it = last_collision_.find({at_fault, other});
  if (it == last_collision_.end()) it = last_collision_.emplace(std::make_pair(at_fault, other), kNever).first;
  if (!cooled_down(it->second, time, config_.rules().collision_cooldown())) return;
  it->second = time;
  KartRaceState& k = karts_[static_cast<size_t>(at_fault)];
  ++k.collisions_at_fault;
  const Eigen::Vector2d& pos = obs.karts[static_cast<size_t>(at_fault)].position;
  add_event(events, proto::Event::COLLISION, tick, time, config_.karts(at_fault).id(), k.checkpoint, k.lap, pos)
      .set_other(config_.karts(other).id());
}

void Referee::charge_wall(uint64_t tick, double time, int i, std::vector<proto::Event>& events) {
  if (i < 0 || i >= num_karts() || !racing_[static_cast<size_t>(i)]) return;
  double& last = last_wall_[static_cast<size_t>(i)];
  if (!cooled_down(last, time, config_.rules().wall_cooldown())) return;
  last = time;
  KartRaceState& k = karts_[static_cast<size_t>(i)];
  ++k.track_limits;
  const Eigen::Vector2d& pos = last_pos_[static_cast<size_t>(i)];
  add_event(events, proto::Event::TRACK_LIMIT, tick, time, config_.karts(i).id(), k.checkpoint, k.lap, pos);
}

void Referee::close(uint64_t tick, double time, std::vector<proto::Event>& events) {
  for (int i = 0; i < num_karts(); ++i) {
    KartRaceState& k = karts_[static_cast<size_t>(i)];
    if (k.finished || k.dnf) continue;
    k.dnf = true;
    const Eigen::Vector2d& pos = last_pos_[static_cast<size_t>(i)];
    add_event(events, proto::Event::DNF, tick, time, config_.karts(i).id(), k.checkpoint, k.lap, pos);
  }
}

bool Referee::race_over() const {
  return std::all_of(karts_.begin(), karts_.end(), [](const KartRaceState& k) { return k.finished || k.dnf; });
}

void Referee::fill(int i, proto::KartState& out) const {
  const KartRaceState& k = kart(i);
  const proto::KartConfig& kc = config_.karts(i);
  out.set_kart(kc.id());
  out.set_team(kc.team());
  out.set_s(k.s);
  out.set_offset(k.offset);
  out.set_checkpoint(static_cast<uint32_t>(k.checkpoint));
  out.set_passed(static_cast<uint32_t>(k.passed));
  out.set_lap(static_cast<uint32_t>(k.lap));
  out.set_lane(static_cast<uint32_t>(k.lane));
  out.set_lane_changes(static_cast<uint32_t>(k.lane_changes));
  out.set_on_straight(k.on_straight);
  auto* times = out.mutable_checkpoint_times();
  const int m = static_cast<int>(k.checkpoint_times.size());
  times->Resize(m, 0.0);
  for (int c = 0; c < m; ++c) times->Set(c, k.checkpoint_times[static_cast<size_t>(c)]);
  out.set_finished(k.finished);
  out.set_dnf(k.dnf);
  out.set_finish_time(k.finish_time);
}

proto::Results Referee::results() const {
  const int n = num_karts();
  std::vector<int> order(static_cast<size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    const KartRaceState& ka = karts_[static_cast<size_t>(a)];
    const KartRaceState& kb = karts_[static_cast<size_t>(b)];
    if (ka.finished != kb.finished) return ka.finished;
    if (ka.finished) return ka.position < kb.position;
    if (ka.passed != kb.passed) return ka.passed > kb.passed;
    return ka.progress > kb.progress;
  });

  proto::Results out;
  out.set_race(config_.name());
  out.set_track(track_.name());
  out.set_seed(config_.seed());
  out.set_laps(config_.laps());

  std::map<uint32_t, proto::TeamResult> teams;
  for (int i : order) {
    const KartRaceState& k = karts_[static_cast<size_t>(i)];
    const proto::KartConfig& kc = config_.karts(i);
    proto::KartResult& r = *out.add_karts();
    r.set_kart(kc.id());
    r.set_team(kc.team());
    r.set_controller(kc.controller());
    r.set_name(kc.has_name() ? kc.name() : "kart" + std::to_string(kc.id()));
    r.set_position(k.finished ? static_cast<uint32_t>(k.position) : 0u);
    r.set_finished(k.finished);
    r.set_finish_time(k.finished ? k.finish_time : 0.0);
    r.set_laps(static_cast<uint32_t>(k.lap));
    r.set_checkpoints(static_cast<uint32_t>(k.passed));
    r.set_points(k.finished ? points_for_position(config_.rules(), k.position) : 0.0);
    r.set_collisions_at_fault(static_cast<uint32_t>(k.collisions_at_fault));
    r.set_illegal_lane_changes(static_cast<uint32_t>(k.illegal_lane_changes));
    r.set_track_limits(static_cast<uint32_t>(k.track_limits));
    r.set_grid_slot(kc.has_grid_slot() ? kc.grid_slot() : static_cast<uint32_t>(i));
    proto::TeamResult& t = teams[kc.team()];
    t.set_team(kc.team());
    t.set_points(t.points() + r.points());
    t.add_karts(kc.id());
  }
  std::vector<proto::TeamResult> sorted;
  sorted.reserve(teams.size());
  for (auto& [id, t] : teams) sorted.push_back(std::move(t));
  std::stable_sort(sorted.begin(), sorted.end(), [](const proto::TeamResult& a, const proto::TeamResult& b) {
    if (a.points() != b.points()) return a.points() > b.points();
    return a.team() < b.team();
  });
  for (auto& t : sorted) *out.add_teams() = std::move(t);
  return out;
}

}  // namespace pitwall::sim
