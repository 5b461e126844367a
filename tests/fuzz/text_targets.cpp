// Fuzz targets of the text-format files people write: race configs, tracks,
// tournament specs (tests/fuzz/targets.h).
#include <cmath>
#include <string>

#include "agents/control_loop.h"
#include "common/config.h"
#include "common/limits.h"
#include "common/textproto.h"
#include "common/track.h"
#include "tests/fuzz/targets.h"
#include "tools/tournament/schedule.h"

namespace pitwall::fuzz {

void race_config(std::string_view bytes) {
  proto::RaceConfig config;
  parse_text(std::string(bytes), "fuzz.race", config);
  validate(config);
  // What every process derives from a valid config.
  const auto per_state = static_cast<uint64_t>(ticks_per_state(config));
  const PlanSchedule schedule = PlanSchedule::from_config(config);
  int64_t in_force = 0;
  for (uint64_t k = 0; k < 64; ++k)
    in_force += schedule.source_in_force(k * per_state) + (schedule.is_request(k * per_state) ? 1 : 0);
  (void)in_force;
  (void)physics_dt(config);
  for (int i = 0; i < config.karts_size(); ++i) (void)grid_slot(config, i);
}

void track(std::string_view bytes) {
  proto::Track spec;
  parse_text(std::string(bytes), "fuzz.track", spec, /*require_all=*/false);
  const Track t = Track::from_proto(spec);
  // The queries every process makes of a loaded track.
  for (int i = 0; i < 8; ++i) {
    const double s = t.length() * i / 8.0;
    const TrackPoint p = t.project(t.point(s, t.width() / 4), s);
    (void)t.checkpoint_at(p.s);
    (void)t.lane_at(p.offset);
    (void)t.radius_at(s, p.offset);
  }
  (void)t.checkpoint(-1);
}

void tournament_spec(std::string_view bytes) {
  proto::TournamentSpec spec;
  parse_text(std::string(bytes), "fuzz.spec", spec);
  if (auto bad = range_violation(spec)) throw ConfigError(*bad);
  // Track paths are taken from the source tree's tracks/ ("oval.track").
  spec = tournament::normalise_spec(std::move(spec), PITWALL_SOURCE_DIR "/tracks");
  const proto::Schedule schedule = tournament::make_schedule(spec);
  if (schedule.races_size() == 0) return;
  const auto config = tournament::race_config(spec, schedule.races(0), spec.domain_base());
  validate(config);
  (void)tournament::config_digest(config);
}

}  // namespace pitwall::fuzz
