#include "server/plan_check.h"

#include <cmath>

#include "common/config.h"
#include "common/enum_names.h"

namespace pitwall::sim {

const char* describe(PlanProblem p) {
  return enum_name<PlanProblem::Invalid>(p,
                                         {"ok", "too many waypoints", "beyond the race's horizon", "invalid waypoint"});
}

uint64_t plan_horizon(const proto::RaceConfig& config, const Track& track) {
  return (static_cast<uint64_t>(config.laps()) + 1) * static_cast<uint64_t>(track.num_checkpoints());
}

namespace {

bool valid(const proto::Waypoint& w, const Track& track) {
  return w.checkpoint() < static_cast<uint32_t>(track.num_checkpoints()) &&
         w.lane() < static_cast<uint32_t>(track.num_lanes()) && std::isfinite(w.speed()) && std::isfinite(w.x()) &&
         std::isfinite(w.y()) && std::isfinite(w.time());
}

PlanProblem check_list(const google::protobuf::RepeatedPtrField<proto::Waypoint>& list, uint64_t horizon,
                       const Track& track) {
  if (list.size() > kMaxPlanWaypoints) return PlanProblem::TooLong;
  if (static_cast<uint64_t>(list.size()) > horizon) return PlanProblem::BeyondHorizon;
  for (const auto& w : list) {
    if (!valid(w, track)) return PlanProblem::Invalid;
    if (w.passed() > horizon) return PlanProblem::BeyondHorizon;
  }
  return PlanProblem::None;
}

}  // namespace

PlanProblem check_plan(const proto::Plan& p, const proto::RaceConfig& config, const Track& track) {
  const uint64_t horizon = plan_horizon(config, track);
  if (auto problem = check_list(p.waypoints(), horizon, track); problem != PlanProblem::None) return problem;
  if (p.others_size() >= config.karts_size()) return PlanProblem::Invalid;
  for (const auto& o : p.others()) {
    if (kart_index(config, o.kart()) < 0 || o.kart() == p.kart()) return PlanProblem::Invalid;
    if (auto problem = check_list(o.waypoints(), horizon, track); problem != PlanProblem::None) return problem;
  }
  return PlanProblem::None;
}

}  // namespace pitwall::sim
