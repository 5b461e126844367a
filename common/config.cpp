#include "common/config.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "common/limits.h"
#include "common/textproto.h"

namespace pitwall {
namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw ConfigError(what);
}

// transport.keystore made absolute like the track, and checked to be a
// keystore (pitwall-keys made it) before any process starts.
void resolve_keystore(proto::RaceConfig& config, const std::string& path) {
  namespace fs = std::filesystem;
  fs::path ks(config.transport().keystore());
  require(!ks.empty(), path + ": transport.keystore: empty (leave it out for an open race)");
  if (ks.is_relative()) ks = fs::absolute(fs::path(path).parent_path() / ks);
  config.mutable_transport()->set_keystore(ks.lexically_normal().string());
  for (const char* f : {"ca.cert.pem", "governance.p7s", "keystore.txt"})
    require(fs::is_regular_file(ks / f), path + ": transport.keystore: " + ks.string() + " is no keystore (no " + f +
                                             "; make one with pitwall-keys create)");
}

}  // namespace

// Ranges of single fields are declared in the schema and checked by
// range_violation; what is left here relates fields to each other.
void validate(const proto::RaceConfig& c) {
  require(!c.track().empty(), "track: required");
  if (auto bad = range_violation(c)) throw ConfigError(*bad);
  require(c.karts_size() >= 1, "karts: at least one kart is required");
  std::set<uint32_t> ids, slots;
  for (int i = 0; i < c.karts_size(); ++i) {
    const auto& k = c.karts(i);
    const std::string f = "karts[" + std::to_string(i) + "]";
    require(ids.insert(k.id()).second, f + ".id: " + std::to_string(k.id()) + " is used twice");
    require(!k.controller().empty(), f + ".controller: required");
    const uint32_t slot = k.has_grid_slot() ? k.grid_slot() : static_cast<uint32_t>(i);
    require(slot < static_cast<uint32_t>(c.karts_size()),
            f + ".grid_slot: " + std::to_string(slot) + " is beyond the grid");
    require(slots.insert(slot).second, f + ".grid_slot: " + std::to_string(slot) + " is used twice");
  }
  const auto& t = c.timing();
  require(t.state_hz() <= t.physics_hz(), "timing.state_hz: must be in (0, physics_hz]");
  const double ratio = t.physics_hz() / t.state_hz();
  require(std::abs(ratio - std::round(ratio)) < 1e-9, "timing.state_hz: must divide physics_hz");
  require(t.planner_hz() <= t.state_hz(), "timing.planner_hz: must be in (0, state_hz]");
  require(c.physics().max_g() >= c.physics().min_g(), "physics: need 0 < min_g <= max_g");
  require(c.rules().s1() >= c.rules().s0(), "rules: need 0 <= s0 <= s1");
}

proto::RaceConfig load_race_config(const std::string& path) {
  proto::RaceConfig config;
  try {
    parse_text_file(path, config);
  } catch (const TextProtoError& e) {
    throw ConfigError(e.what());
  }
  try {
    validate(config);
  } catch (const ConfigError& e) {
    throw ConfigError(path + ": " + e.what());
  }
  std::filesystem::path track(config.track());
  if (track.is_relative()) track = std::filesystem::absolute(std::filesystem::path(path).parent_path() / track);
  config.set_track(track.lexically_normal().string());
  // A device or a directory is refused here, before any process reads it.
  if (auto bad = unreadable(config.track())) throw ConfigError(path + ": track: " + *bad);
  if (config.transport().has_keystore()) resolve_keystore(config, path);
  return config;
}

int ticks_per_state(const proto::RaceConfig& c) {
  return static_cast<int>(std::lround(c.timing().physics_hz() / c.timing().state_hz()));
}

double physics_dt(const proto::RaceConfig& c) { return 1.0 / c.timing().physics_hz(); }

int kart_index(const proto::RaceConfig& c, uint32_t kart_id) {
  for (int i = 0; i < c.karts_size(); ++i)
    if (c.karts(i).id() == kart_id) return i;
  return -1;
}

std::string kart_name(const proto::KartConfig& k) {
  return k.has_name() && !k.name().empty() ? k.name() : "kart" + std::to_string(k.id());
}

int grid_slot(const proto::RaceConfig& c, int index) {
  const auto& k = c.karts(index);
  return k.has_grid_slot() ? static_cast<int>(k.grid_slot()) : index;
}

bool is_external(const proto::KartConfig& k) { return k.external() || k.controller() == kHumanController; }

void check_controllers(const proto::RaceConfig& c, const std::vector<std::string>& registered) {
  for (int i = 0; i < c.karts_size(); ++i) {
    const auto& k = c.karts(i);
    if (is_external(k) || std::find(registered.begin(), registered.end(), k.controller()) != registered.end()) continue;
    std::string known;
    for (const auto& name : registered) known += (known.empty() ? "" : ", ") + name;
    throw ConfigError("karts[" + std::to_string(i) + "].controller: unknown controller '" + k.controller() +
                      "' (known: " + known + "; mark the kart `external: true` if its owner starts its agent)");
  }
}

}  // namespace pitwall
