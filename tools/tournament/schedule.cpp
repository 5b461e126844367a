#include "tools/tournament/schedule.h"

#include "common/limits.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <numeric>
#include <set>
#include <stdexcept>

#include "common/config.h"
#include "common/textproto.h"

namespace pitwall::tournament {
namespace {

namespace fs = std::filesystem;

uint64_t factorial(int n) {
  uint64_t f = 1;
  for (int i = 2; i <= n; ++i) f *= static_cast<uint64_t>(i);
  return f;
}

}  // namespace

std::string slug(const std::string& name) {
  std::string s;
  for (char c : name) {
    if (c >= 'A' && c <= 'Z')
      s += static_cast<char>(c - 'A' + 'a');
    else if ((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9'))
      s += c;
    else if (!s.empty() && s.back() != '-')
      s += '-';
  }
  while (!s.empty() && s.back() == '-') s.pop_back();
  return s.empty() ? "x" : s;
}

namespace {

[[noreturn]] void fail(const std::string& what) { throw ConfigError("tournament spec: " + what); }

// Every team named once, with a controller and the same number (1..4) of
// karts; returns that number.
uint32_t check_teams(const proto::TournamentSpec& spec) {
  std::set<std::string> names;
  const uint32_t per_team = spec.teams(0).karts();
  for (int i = 0; i < spec.teams_size(); ++i) {
    const auto& t = spec.teams(i);
    const std::string f = "teams[" + std::to_string(i) + "]";
    if (!names.insert(slug(t.name())).second) fail(f + ".name: \"" + t.name() + "\" is used twice");
    if (t.controller().empty()) fail(f + ".controller: required");
    if (t.karts() < 1 || t.karts() > 4) fail(f + ".karts: must be 1..4");
    if (t.karts() != per_team) fail(f + ".karts: every team must have the same number of karts");
  }
  return per_team;
}

// Track files made absolute against base_dir and readable, names unique,
// laps and time limit defaulted by the kind of circuit (ovals: 4 laps, 120 s).
void normalise_tracks(proto::TournamentSpec& spec, const std::string& base_dir) {
  std::set<std::string> track_names;
  for (int i = 0; i < spec.tracks_size(); ++i) {
    auto* t = spec.mutable_tracks(i);
    const std::string f = "tracks[" + std::to_string(i) + "]";
    fs::path p(t->track());
    if (p.is_relative()) p = fs::path(base_dir) / p;
    p = p.lexically_normal();
    if (auto bad = unreadable(p.string())) fail(f + ".track: " + *bad);
    t->set_track(fs::absolute(p).string());
    if (!t->has_name()) t->set_name(p.stem().string());
    if (!track_names.insert(slug(t->name())).second) fail(f + ".name: \"" + t->name() + "\" is used twice");
    const bool oval = slug(t->name()).rfind("oval", 0) == 0;
    if (!t->has_laps()) t->set_laps(oval ? 4 : 3);
    if (!t->has_time_limit_s()) t->set_time_limit_s(oval ? 120.0 : 150.0);
    if (t->laps() < 1 || !(t->time_limit_s() > 0)) fail(f + ": laps and time_limit_s must be positive");
  }
}

// Races per pairing defaulted (twice the grid orders of one pairing) and the
// whole schedule within kMaxScheduledRaces; workers, batch and the DDS
// domains in range.
void normalise_schedule(proto::TournamentSpec& spec, uint32_t per_team) {
  if (!spec.has_races_per_pairing())
    spec.set_races_per_pairing(static_cast<uint32_t>(2 * factorial(static_cast<int>(2 * per_team))));
  if (spec.races_per_pairing() < 1) fail("races_per_pairing: must be at least 1");
  const uint64_t teams = static_cast<uint64_t>(spec.teams_size());
  const uint64_t races = teams * (teams - 1) / 2 * static_cast<uint64_t>(spec.tracks_size()) * spec.races_per_pairing();
  if (races > kMaxScheduledRaces)
    fail("races_per_pairing: " + std::to_string(spec.races_per_pairing()) + " races per pairing and track make " +
         std::to_string(races) + " races, at most " + std::to_string(kMaxScheduledRaces) + " allowed");
  if (spec.workers() < 1) fail("workers: must be at least 1");
  if (spec.batch() < 1) fail("batch: must be at least 1");
  if (spec.domain_span() < 1 || spec.domain_base() + spec.domain_span() > 233)
    fail("domain_base + domain_span must stay within DDS domains 0..232");
}

// keystore or make_keystore ("encrypt" or "sign"), not both; a keystore
// folder made absolute against base_dir.
void normalise_keystore(proto::TournamentSpec& spec, const std::string& base_dir) {
  if (spec.has_keystore() && spec.has_make_keystore()) fail("keystore, make_keystore: one or the other");
  if (spec.has_make_keystore() && spec.make_keystore() != "encrypt" && spec.make_keystore() != "sign")
    fail("make_keystore: \"encrypt\" or \"sign\", not \"" + spec.make_keystore() + "\"");
  if (spec.has_keystore()) {
    fs::path p(spec.keystore());
    if (p.is_relative()) p = fs::path(base_dir) / p;
    spec.set_keystore(fs::absolute(p).lexically_normal().string());
  }
}

}  // namespace

proto::TournamentSpec normalise_spec(proto::TournamentSpec spec, const std::string& base_dir) {
  if (spec.teams_size() < 2) fail("teams: at least two teams are needed");
  if (spec.tracks_size() < 1) fail("tracks: at least one track is needed");
  const uint32_t per_team = check_teams(spec);
  normalise_tracks(spec, base_dir);
  normalise_schedule(spec, per_team);
  if (!spec.has_name()) spec.set_name("tournament");
  normalise_keystore(spec, base_dir);
  return spec;
}

proto::TournamentSpec load_spec(const std::string& path) {
  proto::TournamentSpec spec;
  parse_text_file(path, spec);
  if (auto bad = range_violation(spec)) throw std::runtime_error(path + ": " + *bad);
  return normalise_spec(std::move(spec), fs::absolute(fs::path(path)).parent_path().string());
}

std::vector<std::vector<uint32_t>> grid_assignments(int karts, int per_team) {
  std::vector<uint32_t> slot(static_cast<size_t>(karts));
  std::iota(slot.begin(), slot.end(), 0u);
  // Group by team placement: the team of the kart in each slot.
  std::map<std::vector<int>, std::vector<std::vector<uint32_t>>> groups;
  std::vector<std::vector<int>> order;  // placements in order of first appearance
  do {
    std::vector<int> placement(static_cast<size_t>(karts));
    for (int k = 0; k < karts; ++k) placement[slot[static_cast<size_t>(k)]] = k / per_team;
    auto& g = groups[placement];
    if (g.empty()) order.push_back(placement);
    g.push_back(slot);
  } while (std::next_permutation(slot.begin(), slot.end()));
  std::vector<std::vector<uint32_t>> out;
  const size_t per_group = groups.begin()->second.size();
  for (size_t j = 0; j < per_group; ++j)
    for (const auto& p : order) out.push_back(groups[p][j]);
  return out;
}

uint64_t race_seed(uint64_t base_seed, uint64_t index) {
  uint64_t z = base_seed + index + 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

proto::Schedule make_schedule(const proto::TournamentSpec& spec) {
  proto::Schedule schedule;
  *schedule.mutable_spec() = spec;
  const int per_team = static_cast<int>(spec.teams(0).karts());
  const auto grids = grid_assignments(2 * per_team, per_team);
  uint32_t index = 0;
  for (const auto& track : spec.tracks()) {
    uint32_t pairing = 0;
    for (int a = 0; a < spec.teams_size(); ++a)
      for (int b = a + 1; b < spec.teams_size(); ++b, ++pairing)
        for (uint32_t r = 0; r < spec.races_per_pairing(); ++r, ++index) {
          auto* race = schedule.add_races();
          const uint32_t perm = r % static_cast<uint32_t>(grids.size());
          race->set_index(index);
          race->set_track(track.name());
          race->set_team_a(spec.teams(a).name());
          race->set_team_b(spec.teams(b).name());
          race->set_pairing(pairing);
          race->set_repetition(r / static_cast<uint32_t>(grids.size()));
          race->set_permutation(perm);
          for (uint32_t s : grids[perm]) race->add_grid_slots(s);
          race->set_seed(race_seed(spec.base_seed(), index));
          char id[64];
          std::snprintf(id, sizeof id, "%05u-", index);
          race->set_id(id + slug(track.name()) + "-" + slug(spec.teams(a).name()) + "-vs-" +
                       slug(spec.teams(b).name()) + "-g" + std::to_string(perm) + "-r" +
                       std::to_string(race->repetition()));
        }
  }
  schedule.set_tasks((index + spec.batch() - 1) / spec.batch());
  return schedule;
}

proto::RaceConfig race_config(const proto::TournamentSpec& spec, const proto::ScheduledRace& race, uint32_t domain) {
  const proto::TrackSpec* track = nullptr;
  for (const auto& t : spec.tracks())
    if (t.name() == race.track()) track = &t;
  const proto::TeamSpec* teams[2] = {nullptr, nullptr};
  for (const auto& t : spec.teams()) {
    if (t.name() == race.team_a()) teams[0] = &t;
    if (t.name() == race.team_b()) teams[1] = &t;
  }
  if (!track || !teams[0] || !teams[1]) throw ConfigError("race " + race.id() + ": track or team not in the spec");
  proto::RaceConfig c;
  c.set_name(race.id());
  c.set_track(track->track());
  c.set_laps(track->laps());
  c.set_time_limit_s(track->time_limit_s());
  c.set_seed(race.seed());
  c.set_mode(spec.mode());
  if (spec.has_timing()) *c.mutable_timing() = spec.timing();
  if (spec.has_rules()) *c.mutable_rules() = spec.rules();
  if (spec.has_physics()) *c.mutable_physics() = spec.physics();
  c.mutable_transport()->set_domain(domain);
  if (spec.has_keystore()) c.mutable_transport()->set_keystore(spec.keystore());
  uint32_t id = 1;
  for (int t = 0; t < 2; ++t)
    for (uint32_t j = 0; j < teams[t]->karts(); ++j, ++id) {
      auto* k = c.add_karts();
      k->set_id(id);
      k->set_team(static_cast<uint32_t>(t + 1));
      k->set_controller(teams[t]->controller());
      if (teams[t]->external()) k->set_external(true);
      *k->mutable_params() = teams[t]->params();
      k->set_name(slug(teams[t]->name()) + "-" + std::to_string(j + 1));
      if (static_cast<int>(id - 1) >= race.grid_slots_size())
        throw ConfigError("race " + race.id() + ": grid_slots do not cover every kart");
      k->set_grid_slot(race.grid_slots(static_cast<int>(id - 1)));
    }
  validate(c);
  return c;
}

std::string config_digest(proto::RaceConfig config) {
  config.mutable_transport()->clear_domain();
  const std::string text = to_text(config);
  uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char ch : text) h = (h ^ ch) * 0x100000001b3ULL;
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

std::pair<uint32_t, uint32_t> task_range(uint32_t task, uint32_t batch, uint32_t total) {
  const uint64_t begin = static_cast<uint64_t>(task) * batch;
  if (begin >= total) return {total, total};
  return {static_cast<uint32_t>(begin), static_cast<uint32_t>(std::min<uint64_t>(total, begin + batch))};
}

std::string default_lock_dir() {
  const char* xdg = std::getenv("XDG_RUNTIME_DIR");
  if (xdg != nullptr && *xdg == '/') return std::string(xdg) + "/pitwall";
  return "/tmp/pitwall-" + std::to_string(::geteuid());
}

int open_private_dir(const std::string& dir) {
  if (::mkdir(dir.c_str(), 0700) != 0 && errno != EEXIST)
    throw std::runtime_error("DDS domain locks: cannot create " + dir + ": " + std::strerror(errno));
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("DDS domain locks: " + dir + " is not a directory (or is a symbolic link)");
  struct stat st {};
  std::string problem;
  if (::fstat(fd, &st) != 0)
    problem = std::strerror(errno);
  else if (st.st_uid != ::geteuid())
    problem = "it belongs to uid " + std::to_string(st.st_uid) + ", not to this user";
  else if ((st.st_mode & 077) != 0)
    problem = "other users can enter it (mode " + std::to_string((st.st_mode >> 6) & 7) +
              std::to_string((st.st_mode >> 3) & 7) + std::to_string(st.st_mode & 7) + ", want 700)";
  if (problem.empty()) return fd;
  ::close(fd);
  throw std::runtime_error("DDS domain locks: refusing " + dir + ": " + problem +
                           " (set XDG_RUNTIME_DIR to a folder of your own)");
}

DomainLease::DomainLease(uint32_t base, uint32_t span, uint32_t preferred, const std::string& lock_dir) {
  const int dir = open_private_dir(lock_dir);
  const uint32_t start = preferred >= base && preferred < base + span ? preferred - base : 0;
  for (uint32_t i = 0; i < span; ++i) {
    const uint32_t d = base + (start + i) % span;
    const std::string name = "pitwall-dds-domain-" + std::to_string(d) + ".lock";
    const int fd = ::openat(dir, name.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0600);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
      ::close(dir);
      fd_ = fd;
      domain_ = d;
      return;
    }
    ::close(fd);
  }
  ::close(dir);
  throw std::runtime_error("no free DDS domain in " + std::to_string(base) + ".." + std::to_string(base + span - 1) +
                           " (locks in " + lock_dir + ")");
}

DomainLease::~DomainLease() {
  if (fd_ >= 0) ::close(fd_);  // closing releases the flock
}

DomainLease::DomainLease(DomainLease&& other) noexcept : fd_(other.fd_), domain_(other.domain_) { other.fd_ = -1; }

}  // namespace pitwall::tournament
