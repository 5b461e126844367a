// What pitwall-track prints about a track: length, checkpoints, the pieces and
// the sections the lane-change rule sees.
#pragma once

#include <string>

#include "common/track.h"

namespace pitwall {

// A section of the lane-change rule: consecutive checkpoints of one type.
struct RuleSection {
  bool straight = true;
  int first = 0, last = 0;  // checkpoint indices
  double s0 = 0.0, length = 0.0;
};

// The rule's sections, the one across the start line (if the first and last
// checkpoints share a type) first: from the last type change before s = 0.
std::vector<RuleSection> rule_sections(const Track& track);

// The report: a summary line, one line per piece of the closed spec, one per
// rule section.
std::string describe(const Track& track);

}  // namespace pitwall
