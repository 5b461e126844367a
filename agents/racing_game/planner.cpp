#include "agents/racing_game/planner.h"

#include <algorithm>
#include <cstdlib>

namespace pitwall::racing {

namespace {

mcts::Config search_config(const SearchParams& p) {
  mcts::Config c;
  c.max_iterations = p.iterations;
  c.max_seconds = p.seconds;
  c.exploration = p.exploration;
  c.max_nodes = p.max_nodes;
  return c;
}

}  // namespace

int32_t continuation_action(const RacingGame& game) {
  int32_t buf[RacingGame::kMaxActions];
  const int n = game.legal_actions(buf);
  const int lane = game.player(game.current_player()).choice;
  int32_t best = buf[0];
  int best_key = -1000000;
  for (int i = 0; i < n; ++i) {
    const int32_t a = buf[i];
    const int dl = std::abs(game.lane_of(a) - lane);
    // Keeping the lane first, then the fastest band, then the nearest lane.
    const int key = (dl == 0 ? 100000 : 0) + game.band_of(a) * 100 - dl;
    if (key > best_key) {
      best_key = key;
      best = a;
    }
  }
  return best;
}

namespace {

// The fastest legal action of the player to move that keeps its lateral
// choice, or -1.
int32_t keep_action(const RacingGame& g) {
  int32_t buf[RacingGame::kMaxActions];
  const int n = g.legal_actions(buf);
  const int choice = g.player(g.current_player()).choice;
  int32_t best = -1;
  for (int i = 0; i < n; ++i)
    if (g.lane_of(buf[i]) == choice && (best < 0 || g.band_of(buf[i]) > g.band_of(best))) best = buf[i];
  return best;
}

void continue_line(RacingGame& g, std::vector<PlannedMove>& line) {
  while (!g.terminal()) {
    const int p = g.current_player();
    const int32_t a = continuation_action(g);
    g.apply(a);
    line.push_back(PlannedMove{p, a, g.player(p), false});
  }
}

}  // namespace

void TacticalPlanner::keep_unless_better(const RacingGame& root, std::vector<PlannedMove>& line, RacingGame& end) {
  for (size_t i = 0; i < line.size(); ++i) {
    if (line[i].player != 0) continue;
    RacingGame g = root;
    for (size_t j = 0; j < i; ++j) g.apply(line[j].action);
    if (g.lane_of(line[i].action) == g.player(0).choice) continue;
    const int32_t keep = keep_action(g);
    if (keep < 0) continue;
    std::vector<PlannedMove> alt(line.begin(), line.begin() + static_cast<std::ptrdiff_t>(i));
    g.apply(keep);
    alt.push_back(PlannedMove{0, keep, g.player(0), false});
    continue_line(g, alt);
    // The objective charges lane_change_margin_s per change: the change is
    // kept only when it gains more than that.
    if (g.score(0) <= end.score(0)) {
      line = std::move(alt);
      end = g;
    }
  }
}

TacticalPlanner::TacticalPlanner(const SearchParams& params) : params_(params), search_(search_config(params)) {}

TacticalPlan TacticalPlanner::plan(const RacingGame& root, uint64_t seed) {
  TacticalPlan out;
  if (root.terminal()) return out;
  search_.reseed(seed);
  out.search = search_.run(root);
  RacingGame g = root;
  std::vector<mcts::Action> path;
  while (!g.terminal()) {
    const std::vector<mcts::ChildStats> children = search_.children_at(path);
    const mcts::ChildStats* pick = nullptr;
    for (const auto& c : children)
      if (pick == nullptr || c.visits > pick->visits) pick = &c;
    if (pick == nullptr || pick->visits < params_.min_pv_visits) break;
    const int p = g.current_player();
    g.apply(pick->action);
    path.push_back(pick->action);
    out.line.push_back(PlannedMove{p, pick->action, g.player(p), true});
  }
  continue_line(g, out.line);
  if (root.model().params.lane_change_margin_s > 0.0) keep_unless_better(root, out.line, g);
  for (int i = 0; i < g.num_players(); ++i) out.final_scores.push_back(g.score(i));
  return out;
}

proto::Plan to_proto(const TacticalPlan& plan, const RacingGame& root, const Track& track,
                     const proto::WorldState& state, const char* planner_name, const RacingLine* line) {
  const Model& m = root.model();
  proto::Plan out;
  out.set_planner(planner_name);
  out.set_tick(state.tick());
  out.set_kart(state.karts(m.kart[0]).kart());
  std::vector<proto::KartPlan*> others(static_cast<size_t>(root.num_players()), nullptr);
  for (int i = 1; i < root.num_players(); ++i) {
    others[static_cast<size_t>(i)] = out.add_others();
    others[static_cast<size_t>(i)]->set_kart(state.karts(m.kart[i]).kart());
  }
  for (const auto& mv : plan.line) {
    const int step = mv.after.step;
    const int k = ((m.ego_abs + step) % m.tau + m.tau) % m.tau;
    proto::Waypoint* w = mv.player == 0 ? out.add_waypoints() : others[static_cast<size_t>(mv.player)]->add_waypoints();
    const auto& kart = state.karts(m.kart[mv.player]);
    const int start_step = root.player(mv.player).step;
    w->set_checkpoint(static_cast<uint32_t>(k));
    w->set_passed(kart.passed() + static_cast<uint32_t>(step - start_step));
    w->set_lane(static_cast<uint32_t>(mv.after.lane));
    w->set_speed(mv.after.speed_cms / 100.0);
    const bool on_line = mv.after.choice == m.racing_line && line != nullptr;
    const double offset = on_line ? line->offset_at(track.checkpoint(k).s) : track.lane_offset(mv.after.lane);
    w->set_racing_line(on_line);
    w->set_offset(offset);
    const Eigen::Vector2d p = track.point(track.checkpoint(k).s, offset);
    w->set_x(p.x());
    w->set_y(p.y());
    w->set_time(m.time0 + mv.after.time_cs / 100.0);
  }
  return out;
}

}  // namespace pitwall::racing
