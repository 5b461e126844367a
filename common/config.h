// Race configuration: loading, validation and the values derived from it.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "proto/config.pb.h"

namespace pitwall {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Loads a race config (text format). The track path is made absolute
// (relative paths are taken from the config file's folder). Throws
// ConfigError naming the file and field.
proto::RaceConfig load_race_config(const std::string& path);

// Checks a config; throws ConfigError("field: reason").
void validate(const proto::RaceConfig& config);

// Physics ticks between two state messages (physics_hz / state_hz).
int ticks_per_state(const proto::RaceConfig& config);
double physics_dt(const proto::RaceConfig& config);
// Index of the kart with this id in config.karts(), or -1.
int kart_index(const proto::RaceConfig& config, uint32_t kart_id);
std::string kart_name(const proto::KartConfig& kart);
int grid_slot(const proto::RaceConfig& config, int index);

// The controller of karts driven from pitwall-view's page.
inline constexpr const char* kHumanController = "human";
// A kart whose agent the launchers do not start: marked `external`, or
// driven by a human (controller "human").
bool is_external(const proto::KartConfig& kart);
// Every kart the launchers start needs a controller in `registered`;
// external karts need none. Throws ConfigError("karts[i].controller: ...").
void check_controllers(const proto::RaceConfig& config, const std::vector<std::string>& registered);

}  // namespace pitwall
