// Validation of a control message from an agent: the server applies only
// controls that pass, and counts the others by reason.
#pragma once

#include <cstdint>

#include "proto/config.pb.h"
#include "proto/control.pb.h"

namespace pitwall::sim {

enum class ControlProblem {
  None,
  Malformed,    // the payload did not parse, or its kart differs from the envelope's key
  UnknownKart,  // no such kart in the race
  NonFinite,    // NaN or infinite throttle or steer
  OutOfRange,   // throttle or steer outside [-1, 1]
};

const char* describe(ControlProblem p);

// `parsed` says whether the payload parsed into `c`; `key` is the envelope's kart.
ControlProblem check_control(bool parsed, const proto::Control& c, uint32_t key, const proto::RaceConfig& config);

}  // namespace pitwall::sim
