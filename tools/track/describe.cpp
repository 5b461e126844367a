// pitwall-track's report (see describe.h).
#include "tools/track/describe.h"

#include <cmath>
#include <cstdio>
#include <numbers>

namespace pitwall {
namespace {

std::string line(const char* format, auto... args) {
  char b[256];
  std::snprintf(b, sizeof b, format, args...);
  return b;
}

// One line per segment of the closed spec: its length, turn, checkpoints
// (those whose s lies on it) and how the lane-change rule counts it.
std::string pieces(const Track& track) {
  std::string out = "pieces:\n";
  const proto::Track& spec = track.spec();
  double s0 = 0.0;
  int cp = 0;
  for (int i = 0; i < spec.segments_size(); ++i) {
    const proto::Segment& seg = spec.segments(i);
    const double len = seg.has_straight()
                           ? seg.straight().length()
                           : seg.arc().radius() * std::abs(seg.arc().angle_deg()) * std::numbers::pi / 180;
    const int first = cp;
    while (cp < track.num_checkpoints() && track.checkpoint(cp).s < s0 + len - 1e-9) ++cp;
    const Checkpoint& c = track.checkpoint(first);
    const char* rule = c.type == SectionType::Straight ? "straight" : "curve";
    if (seg.has_straight())
      out += line("  segments[%d]  straight %8.2f m                    checkpoints %d-%d, %.2f m apart  %s\n", i, len,
                  first, cp - 1, c.length, rule);
    else
      out += line("  segments[%d]  arc      %8.2f m  %+7.1f deg r %6.1f  checkpoints %d-%d, %.2f m apart  %s\n", i, len,
                  seg.arc().angle_deg(), seg.arc().radius(), first, cp - 1, c.length, rule);
    s0 += len;
  }
  return out;
}

}  // namespace

std::vector<RuleSection> rule_sections(const Track& track) {
  const int n = track.num_checkpoints();
  // Start at a type change (the section across the start line stays whole).
  int start = 0;
  for (int k = 0; k < n; ++k)
    if (track.is_straight(k) != track.is_straight(k - 1)) {
      start = k;
      break;
    }
  std::vector<RuleSection> out;
  for (int i = 0; i < n; ++i) {
    const int k = (start + i) % n;
    const Checkpoint& c = track.checkpoint(k);
    if (out.empty() || out.back().straight != track.is_straight(k)) {
      out.push_back(RuleSection{track.is_straight(k), k, k, c.s, 0.0});
    }
    out.back().last = k;
    out.back().length += c.length;
  }
  return out;
}

std::string describe(const Track& track) {
  int straight = 0;
  for (const Checkpoint& c : track.checkpoints()) straight += c.type == SectionType::Straight ? 1 : 0;
  std::string out = line(
      "%s: length %.3f m, width %.1f m, %d checkpoints (%d straight, %d curve for the lane rule), "
      "lane-change limit %d, bends under %.0f deg count as straight (unless they turn that much within %.0f m)\n",
      track.name().c_str(), track.length(), track.width(), track.num_checkpoints(), straight,
      track.num_checkpoints() - straight, track.lane_change_limit(), track.spec().straight_bend_deg(),
      track.spec().bend_window());
  out += pieces(track);
  out += "sections (lane-change rule):\n";
  for (const RuleSection& r : rule_sections(track))
    out += line("  %-8s s %8.2f  %7.2f m  checkpoints %d-%d\n", r.straight ? "straight" : "curve", r.s0, r.length,
                r.first, r.last);
  return out;
}

}  // namespace pitwall
