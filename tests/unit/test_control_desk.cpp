// Which controls the server applies, and why it rejects the others.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>

#include "server/control_desk.h"

using namespace pitwall;
using sim::ControlProblem;

TEST_CASE("control validation: malformed, unknown kart, non-finite, out of range") {
  proto::RaceConfig cfg;
  for (uint32_t id : {3u, 5u}) {
    auto* k = cfg.add_karts();
    k->set_id(id);
    k->set_team(1);
    k->set_controller("x");
  }
  proto::Control c;
  c.set_kart(3);
  c.set_throttle(0.5);
  c.set_steer(-1.0);  // the limit itself is allowed
  CHECK(sim::check_control(true, c, 3, cfg) == ControlProblem::None);
  CHECK(sim::check_control(false, c, 3, cfg) == ControlProblem::Malformed);  // did not parse
  CHECK(sim::check_control(true, c, 5, cfg) == ControlProblem::Malformed);   // key says another kart
  c.set_kart(4);
  CHECK(sim::check_control(true, c, 4, cfg) == ControlProblem::UnknownKart);
  c.set_kart(3);
  c.set_throttle(std::numeric_limits<double>::quiet_NaN());
  CHECK(sim::check_control(true, c, 3, cfg) == ControlProblem::NonFinite);
  c.set_throttle(std::numeric_limits<double>::infinity());
  CHECK(sim::check_control(true, c, 3, cfg) == ControlProblem::NonFinite);
  c.set_throttle(1.0000001);
  CHECK(sim::check_control(true, c, 3, cfg) == ControlProblem::OutOfRange);
  c.set_throttle(0.0);
  c.set_steer(-1.5);
  CHECK(sim::check_control(true, c, 3, cfg) == ControlProblem::OutOfRange);
  CHECK(std::string(sim::describe(ControlProblem::NonFinite)) == "non-finite");
}
