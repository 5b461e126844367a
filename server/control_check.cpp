#include "server/control_check.h"

#include <cmath>

#include "common/config.h"

namespace pitwall::sim {

const char* describe(ControlProblem p) {
  switch (p) {
    case ControlProblem::None:
      return "ok";
    case ControlProblem::Malformed:
      return "malformed";
    case ControlProblem::UnknownKart:
      return "unknown kart";
    case ControlProblem::NonFinite:
      return "non-finite";
    case ControlProblem::OutOfRange:
      return "out of range";
  }
  return "?";
}

ControlProblem check_control(bool parsed, const proto::Control& c, uint32_t key, const proto::RaceConfig& config) {
  if (!parsed || c.kart() != key) return ControlProblem::Malformed;
  if (kart_index(config, c.kart()) < 0) return ControlProblem::UnknownKart;
  if (!std::isfinite(c.throttle()) || !std::isfinite(c.steer())) return ControlProblem::NonFinite;
  if (std::abs(c.throttle()) > 1.0 || std::abs(c.steer()) > 1.0) return ControlProblem::OutOfRange;
  return ControlProblem::None;
}

}  // namespace pitwall::sim
