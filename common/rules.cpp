// The paper's rule functions (see rules.h).
#include "common/rules.h"

#include <stdexcept>
#include <string>

namespace pitwall {

bool behind(double progress_i, double progress_j, double margin) { return progress_j - progress_i > margin; }

double required_gap(double progress_i, double progress_j, double margin, double s0, double s1) {
  return behind(progress_i, progress_j, margin) ? s1 : s0;
}

Fault at_fault(double ds, double gap, const proto::Rules& rules) {
  const double m = rules.behind_margin();
  if (behind(0.0, ds, m)) return Fault{gap < required_gap(0.0, ds, m, rules.s0(), rules.s1()), false};
  if (behind(0.0, -ds, m)) return Fault{false, gap < required_gap(0.0, -ds, m, rules.s0(), rules.s1())};
  const bool close = gap < required_gap(0.0, ds, m, rules.s0(), rules.s1());
  return Fault{close, close};
}

int next_lane_changes(int l_prev, bool straight_prev, bool straight_now, int lane_prev, int lane_now) {
  if (straight_prev != straight_now) return 0;  // entered a new contiguous section
  if (lane_prev != lane_now) return l_prev + 1;
  return l_prev;
}

int illegal_changes_per_lap(const Track& track, const std::vector<double>& offsets, int limit) {
  const int n = track.num_checkpoints();
  if (static_cast<int>(offsets.size()) != n)
    throw std::invalid_argument("illegal_changes_per_lap: " + std::to_string(offsets.size()) + " offsets for " +
                                std::to_string(n) + " checkpoints");
  int l = 0, lane = track.lane_at(offsets[0]), illegal = 0;
  for (int i = 0; i < 2 * n; ++i) {  // the first lap sets the count the second starts from
    const int k = i % n, next = (k + 1) % n;
    const int lane_next = track.lane_at(offsets[static_cast<size_t>(next)]);
    const int l_prev = l;
    l = next_lane_changes(l, track.is_straight(k), track.is_straight(next), lane, lane_next);
    lane = lane_next;
    if (i >= n && illegal_lane_change(l_prev, l, track.is_straight(next), limit)) ++illegal;
  }
  return illegal;
}

int lane_change_limit(const Track& track, const proto::RaceConfig& config) {
  return config.rules().has_lane_change_limit() ? static_cast<int>(config.rules().lane_change_limit())
                                                : track.lane_change_limit();
}

}  // namespace pitwall
