#include "tools/tournament/metrics.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>

#include "agents/parts/plan_reader.h"
#include "common/replay.h"
#include "common/textproto.h"
#include "proto/config.pb.h"
#include "proto/track.pb.h"
#include "tools/tournament/shadow.h"

namespace pitwall::tournament {
namespace {

struct Passage {
  uint32_t kart;
  uint64_t tick;
  uint32_t checkpoint;
  uint32_t passed;  // lap-aware counter after this passage
  double x, y, speed;
};

// The plan's waypoint for this passage, else its waypoint at this checkpoint.
const proto::Waypoint* waypoint_for(const proto::Plan& plan, const Passage& p) {
  if (const proto::Waypoint* w = plan::waypoint_at(plan.waypoints(), p.passed)) return w;
  for (const auto& w : plan.waypoints())
    if (w.checkpoint() == p.checkpoint) return &w;
  return nullptr;
}

// The checkpoint passages of one state, each with its kart's speed and
// lap-aware passage counter.
void add_passages(const proto::WorldState& st, std::vector<Passage>& passages) {
  for (int e = 0; e < st.events_size(); ++e) {
    const auto& ev = st.events(e);
    if (ev.kind() != proto::Event::CHECKPOINT) continue;
    Passage p{ev.kart(), ev.tick() ? ev.tick() : st.tick(), ev.checkpoint(), 0, ev.x(), ev.y(), 0.0};
    uint32_t later = 0;  // later passages of this kart within the same state
    for (int f = e + 1; f < st.events_size(); ++f)
      later += st.events(f).kind() == proto::Event::CHECKPOINT && st.events(f).kart() == ev.kart();
    for (const auto& k : st.karts())
      if (k.kart() == ev.kart()) {
        p.speed = k.speed();
        p.passed = k.passed() >= later ? k.passed() - later : 0;
      }
    passages.push_back(p);
  }
}

// The waypoint a passage is scored against: that of the latest plan with
// effective_tick <= tick (of equal ones the most recent); null if there is
// none, or (lockstep) if that plan's successor was in force but is not in
// the replay.
const proto::Waypoint* waypoint_in_force(const std::vector<const proto::Plan*>& list, const Passage& p, bool lockstep) {
  auto after = std::upper_bound(list.begin(), list.end(), p.tick,
                                [](uint64_t tick, const proto::Plan* q) { return tick < q->effective_tick(); });
  if (after == list.begin()) return nullptr;
  const proto::Plan& in_force = **(after - 1);
  const uint64_t period = in_force.effective_tick() > in_force.tick() ? in_force.effective_tick() - in_force.tick() : 0;
  if (lockstep && period > 0 && p.tick >= in_force.effective_tick() + period) return nullptr;
  return waypoint_for(in_force, p);
}

}  // namespace

std::map<uint32_t, PlanTracking> plan_tracking(const std::vector<proto::ReplayRecord>& records, double dead_zone,
                                               bool lockstep) {
  std::map<uint32_t, std::vector<const proto::Plan*>> plans;
  std::vector<Passage> passages;
  for (const auto& rec : records) {
    if (rec.has_plan())
      plans[rec.plan().kart()].push_back(&rec.plan());
    else if (rec.has_state())
      add_passages(rec.state(), passages);
  }
  std::map<uint32_t, PlanTracking> out;
  for (auto& [kart, list] : plans) {
    std::stable_sort(list.begin(), list.end(), [](const proto::Plan* a, const proto::Plan* b) {
      return a->effective_tick() < b->effective_tick();
    });
    out[kart].planned = true;
  }
  for (const auto& p : passages) {
    auto it = plans.find(p.kart);
    if (it == plans.end()) continue;  // not a planned kart
    auto& t = out[p.kart];
    const proto::Waypoint* w = waypoint_in_force(it->second, p, lockstep);
    if (!w) {
      ++t.unmatched;
      continue;
    }
    const double d = std::hypot(p.x - w->x(), p.y - w->y());
    t.lane_distance_sum += std::max(d - dead_zone, 0.0);
    t.velocity_difference_sum += std::abs(p.speed - w->speed());
    ++t.samples;
  }
  return out;
}

namespace {

// What plan_tracking_file reads from a replay: plans and the states with a
// checkpoint passage, the race's mode and, when shadow plans are asked for,
// the track and the shadow planner's states.
struct ReplayTracking {
  std::vector<proto::ReplayRecord> records;
  bool lockstep = false;
  proto::RaceConfig config;
  std::optional<Track> track;
  std::optional<CheckpointTimes> times;
  std::vector<proto::WorldState> requests;
};

void read_header(const proto::ReplayHeader& header, const std::string& replay_path, int64_t shadow_iterations,
                 ReplayTracking& out) {
  if (header.config_text().empty()) return;
  parse_text(header.config_text(), replay_path + " (config)", out.config);
  out.lockstep = out.config.mode() == proto::MODE_LOCKSTEP;
  if (shadow_iterations > 0 && !header.track_text().empty()) {
    proto::Track spec;
    parse_text(header.track_text(), replay_path + " (track)", spec);
    out.track = Track::from_proto(spec);
    out.times.emplace(out.track->num_checkpoints());
  }
}

// Keeps only what the metric reads: plans, and states with a checkpoint passage.
void read_record(proto::ReplayRecord& rec, ReplayTracking& out) {
  if (rec.has_plan()) {
    out.records.push_back(rec);
    return;
  }
  if (!rec.has_state()) return;
  if (out.times) {
    out.times->restore(*rec.mutable_state());
    if (shadow_request(out.config, rec.state().tick())) out.requests.push_back(rec.state());
  }
  bool any = false;
  for (const auto& e : rec.state().events()) any = any || e.kind() == proto::Event::CHECKPOINT;
  if (any) out.records.push_back(rec);
}

ReplayTracking read_tracking(const std::string& replay_path, bool accept_damaged, int64_t shadow_iterations) {
  ReplayReader reader(replay_path);
  ReplayTracking out;
  proto::ReplayRecord rec;
  while (reader.next(rec)) {
    if (rec.has_header())
      read_header(rec.header(), replay_path, shadow_iterations, out);
    else
      read_record(rec, out);
  }
  if (reader.damaged()) on_damage(replay_path, reader.damage(), accept_damaged);
  return out;
}

// The shadow planner's plans for the karts that sent none, added to the
// records; returns those karts.
std::set<uint32_t> add_shadow_plans(ReplayTracking& r, int64_t shadow_iterations) {
  std::set<uint32_t> unplanned;
  if (!r.track) return unplanned;
  for (const auto& k : r.config.karts()) unplanned.insert(k.id());
  for (const auto& rec : r.records)
    if (rec.has_plan()) unplanned.erase(rec.plan().kart());
  for (auto& p : shadow_plans(r.config, *r.track, r.requests, unplanned, shadow_iterations))
    *r.records.emplace_back().mutable_plan() = std::move(p);
  return unplanned;
}

}  // namespace

std::map<uint32_t, PlanTracking> plan_tracking_file(const std::string& replay_path, bool accept_damaged,
                                                    double dead_zone, int64_t shadow_iterations) {
  ReplayTracking r = read_tracking(replay_path, accept_damaged, shadow_iterations);
  const std::set<uint32_t> unplanned = add_shadow_plans(r, shadow_iterations);
  auto out = plan_tracking(r.records, dead_zone, r.lockstep);
  for (const uint32_t id : unplanned)
    if (auto it = out.find(id); it != out.end()) {
      it->second.planned = false;
      it->second.shadow = true;
    }
  return out;
}

namespace {

proto::TeamRaceMetrics zero_metrics(uint32_t id, const TeamInfo& info) {
  proto::TeamRaceMetrics m;
  m.set_team_id(id);
  m.set_team(info.name);
  m.set_controller(info.controller);
  m.set_points(0);
  m.set_karts(0);
  m.set_collisions(0);
  m.set_lane_changes(0);
  m.set_finished(0);
  m.set_first_place(false);
  m.set_planned(false);
  m.set_shadow(false);
  m.set_plan_samples(0);
  m.set_lane_distance_sum(0);
  m.set_velocity_difference_sum(0);
  m.set_unmatched_passages(0);
  return m;
}

// One kart's result and plan tracking added to its team's metrics.
void add_kart(const proto::KartResult& k, const std::map<uint32_t, PlanTracking>& tracking, proto::TeamRaceMetrics& m) {
  m.set_karts(m.karts() + 1);
  m.set_points(m.points() + k.points());
  m.set_collisions(m.collisions() + k.collisions_at_fault());
  m.set_lane_changes(m.lane_changes() + k.illegal_lane_changes());
  m.set_finished(m.finished() + (k.finished() ? 1 : 0));
  if (k.finished() && k.position() == 1) m.set_first_place(true);
  const auto t = tracking.find(k.kart());
  if (t == tracking.end() || !(t->second.planned || t->second.shadow)) return;
  if (t->second.planned) m.set_planned(true);
  if (t->second.shadow) m.set_shadow(true);
  m.set_plan_samples(m.plan_samples() + t->second.samples);
  m.set_unmatched_passages(m.unmatched_passages() + t->second.unmatched);
  m.set_lane_distance_sum(m.lane_distance_sum() + t->second.lane_distance_sum);
  m.set_velocity_difference_sum(m.velocity_difference_sum() + t->second.velocity_difference_sum);
}

// The teams with the most points win, or tie when there are several.
std::vector<proto::TeamRaceMetrics> with_wins(std::map<uint32_t, proto::TeamRaceMetrics>& by_team) {
  double best = -1;
  for (const auto& [id, m] : by_team) best = std::max(best, m.points());
  int at_best = 0;
  for (const auto& [id, m] : by_team) at_best += m.points() == best;
  std::vector<proto::TeamRaceMetrics> out;
  for (auto& [id, m] : by_team) {
    const bool top = m.points() == best;
    m.set_win(top && at_best == 1);
    m.set_tie(top && at_best > 1);
    out.push_back(m);
  }
  return out;
}

}  // namespace

std::vector<proto::TeamRaceMetrics> race_metrics(const proto::Results& results,
                                                 const std::map<uint32_t, TeamInfo>& teams,
                                                 const std::map<uint32_t, PlanTracking>& tracking) {
  std::map<uint32_t, proto::TeamRaceMetrics> by_team;
  for (const auto& [id, info] : teams) by_team[id] = zero_metrics(id, info);
  for (const auto& k : results.karts())
    if (auto it = by_team.find(k.team()); it != by_team.end()) add_kart(k, tracking, it->second);
  // Team points from the results' team table when present (the referee's sums).
  for (const auto& t : results.teams())
    if (auto it = by_team.find(t.team()); it != by_team.end()) it->second.set_points(t.points());
  return with_wins(by_team);
}

bool clean_result(const proto::RaceRecord& record) {
  if (record.status() != "finished") return false;
  for (const auto& k : record.results().karts())
    if (k.late_controls() > 0 || k.agent_lost() > 0) return false;
  return true;
}

std::string flag_of(const proto::RaceRecord& record) {
  if (record.status() != "finished") return "";
  uint32_t late = 0, lost = 0;
  for (const auto& k : record.results().karts()) {
    late += k.late_controls();
    lost += k.agent_lost();
  }
  std::vector<std::string> why;
  if (late > 0) why.push_back("late controls " + std::to_string(late));
  if (lost > 0) why.push_back("agents lost " + std::to_string(lost));
  if (record.attempts() > 1) why.push_back(std::to_string(record.attempts()) + " attempts");
  std::string out;
  for (const auto& w : why) out += (out.empty() ? "" : ", ") + w;
  return out;
}

std::vector<proto::ControllerRow> aggregate(const std::vector<proto::RaceRecord>& records) {
  struct Acc {
    std::string controller;
    uint32_t races = 0, wins = 0, ties = 0, firsts = 0, kart_races = 0, collisions = 0, lanes = 0, samples = 0,
             unmatched = 0;
    double points = 0, lane_sum = 0, vel_sum = 0;
    bool planned = false, shadow = false;
  };
  std::map<std::string, Acc> acc;
  std::vector<std::string> order;
  for (const auto& r : records) {
    if (!clean_result(r)) continue;
    for (const auto& m : r.teams()) {
      if (!acc.count(m.team())) order.push_back(m.team());
      auto& a = acc[m.team()];
      a.controller = m.controller();
      ++a.races;
      a.wins += m.win();
      a.ties += m.tie();
      a.firsts += m.first_place();
      a.points += m.points();
      a.kart_races += m.karts();
      a.collisions += m.collisions();
      a.lanes += m.lane_changes();
      a.planned = a.planned || m.planned();
      a.shadow = a.shadow || m.shadow();
      a.samples += m.plan_samples();
      a.unmatched += m.unmatched_passages();
      a.lane_sum += m.lane_distance_sum();
      a.vel_sum += m.velocity_difference_sum();
    }
  }
  std::vector<proto::ControllerRow> rows;
  for (const auto& name : order) {
    const auto& a = acc[name];
    proto::ControllerRow row;
    row.set_team(name);
    row.set_controller(a.controller);
    row.set_races(a.races);
    row.set_wins(a.wins);
    row.set_ties(a.ties);
    row.set_losses(a.races - a.wins - a.ties);
    row.set_first_places(a.firsts);
    row.set_points_per_race(a.races ? a.points / a.races : 0.0);
    const double kr = std::max(1u, a.kart_races);
    row.set_collisions(a.collisions / kr);
    row.set_lane_changes(a.lanes / kr);
    row.set_safety((a.collisions + a.lanes) / kr);
    row.set_planned(a.planned);
    row.set_shadow(a.shadow && !a.planned);
    row.set_plan_samples(a.samples);
    row.set_unmatched_passages(a.unmatched);
    if ((a.planned || a.shadow) && a.samples > 0) {
      row.set_lane_distance(a.lane_sum / a.samples);
      row.set_velocity_difference(a.vel_sum / a.samples);
    }
    rows.push_back(row);
  }
  std::stable_sort(rows.begin(), rows.end(), [](const proto::ControllerRow& x, const proto::ControllerRow& y) {
    if (x.wins() != y.wins()) return x.wins() > y.wins();
    return x.points_per_race() > y.points_per_race();
  });
  return rows;
}

namespace {

// Head-to-head rows, one per pair of teams in the order they first met.
class HeadToHeadTable {
 public:
  // One clean race between a and b (a the lower team id in this race).
  void add(const proto::TeamRaceMetrics* a, const proto::TeamRaceMetrics* b) {
    auto it = index_.find({a->team(), b->team()});
    if (it == index_.end()) {
      if (auto rev = index_.find({b->team(), a->team()}); rev != index_.end()) {
        std::swap(a, b);
        it = rev;
      } else {
        it = open(a->team(), b->team());
      }
    }
    auto& h = rows_[it->second];
    h.set_races(h.races() + 1);
    if (a->points() > b->points())
      h.set_wins_a(h.wins_a() + 1);
    else if (b->points() > a->points())
      h.set_wins_b(h.wins_b() + 1);
    else
      h.set_ties(h.ties() + 1);
  }

  std::vector<proto::HeadToHead> rows() && { return std::move(rows_); }

 private:
  using Key = std::pair<std::string, std::string>;

  std::map<Key, size_t>::iterator open(const std::string& team_a, const std::string& team_b) {
    auto& h = rows_.emplace_back();
    h.set_team_a(team_a);
    h.set_team_b(team_b);
    h.set_races(0);
    h.set_wins_a(0);
    h.set_wins_b(0);
    h.set_ties(0);
    return index_.emplace(Key{team_a, team_b}, rows_.size() - 1).first;
  }

  std::vector<proto::HeadToHead> rows_;
  std::map<Key, size_t> index_;  // (team_a, team_b) -> position in rows_
};

}  // namespace

std::vector<proto::HeadToHead> head_to_head(const std::vector<proto::RaceRecord>& records) {
  HeadToHeadTable table;
  for (const auto& r : records) {
    if (!clean_result(r)) continue;
    std::vector<const proto::TeamRaceMetrics*> teams;
    for (const auto& m : r.teams()) teams.push_back(&m);
    std::stable_sort(teams.begin(), teams.end(),
                     [](const auto* x, const auto* y) { return x->team_id() < y->team_id(); });
    for (size_t i = 0; i < teams.size(); ++i)
      for (size_t j = i + 1; j < teams.size(); ++j) table.add(teams[i], teams[j]);
  }
  return std::move(table).rows();
}

proto::TournamentReport build_report(const proto::Schedule& schedule, const std::vector<proto::RaceRecord>& records) {
  proto::TournamentReport report;
  report.set_name(schedule.spec().name());
  report.set_shadow_iterations(schedule.spec().shadow_iterations());
  report.set_scheduled(static_cast<uint32_t>(schedule.races_size()));
  std::set<std::string> seen;
  uint32_t finished = 0, failed = 0;
  for (const auto& r : records) {
    if (!seen.insert(r.race().id()).second) continue;
    if (r.status() == "finished") {
      ++finished;
      if (const auto flag = flag_of(r); !flag.empty()) report.add_flagged_races(r.race().id() + ": " + flag);
      report.set_unclean(report.unclean() + !clean_result(r));
      report.set_retried(report.retried() + (r.attempts() > 1));
    } else {
      ++failed;
      report.add_failed_races(r.race().id());
    }
  }
  uint32_t missing = 0;
  for (const auto& r : schedule.races()) missing += !seen.count(r.id());
  report.set_finished(finished);
  report.set_failed(failed);
  report.set_missing(missing);
  for (const auto& row : aggregate(records)) *report.add_overall() = row;
  for (const auto& h : head_to_head(records)) *report.add_head_to_head() = h;
  for (const auto& t : schedule.spec().tracks()) {
    std::vector<proto::RaceRecord> on_track;
    for (const auto& r : records)
      if (r.race().track() == t.name()) on_track.push_back(r);
    auto* tr = report.add_tracks();
    tr->set_track(t.name());
    uint32_t n = 0;
    for (const auto& r : on_track) n += clean_result(r);
    tr->set_races(n);
    for (const auto& row : aggregate(on_track)) *tr->add_rows() = row;
    for (const auto& h : head_to_head(on_track)) *tr->add_head_to_head() = h;
  }
  return report;
}

}  // namespace pitwall::tournament
