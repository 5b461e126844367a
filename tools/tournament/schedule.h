// Tournament schedule: every pairing of teams x track x grid assignment x
// repetition, each race with its own deterministic seed; the race config of
// a scheduled race; DDS domains unique among races running at once.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "proto/config.pb.h"
#include "proto/tournament.pb.h"

namespace pitwall::tournament {

// The races a schedule may hold (pairings x tracks x races_per_pairing),
// checked before the schedule is built.
inline constexpr uint64_t kMaxScheduledRaces = 100'000;

// Loads a spec (text format): fills defaults (track names, laps, time limits,
// races per pairing) and makes track paths absolute. Throws ConfigError.
proto::TournamentSpec load_spec(const std::string& path);
// The same on an already parsed spec; `base_dir` resolves relative track paths.
proto::TournamentSpec normalise_spec(proto::TournamentSpec spec, const std::string& base_dir);

// Every assignment of `karts` karts (the first `per_team` of team A, then
// team B, ...) to the grid slots, as slot_of_kart vectors. Ordered so that
// any prefix of length m * P (P = number of ways to place the teams on the
// slots, 6 for 2v2) holds every team placement m times.
std::vector<std::vector<uint32_t>> grid_assignments(int karts, int per_team);

// splitmix64(base + index): distinct for distinct indices (a bijection).
uint64_t race_seed(uint64_t base_seed, uint64_t index);

proto::Schedule make_schedule(const proto::TournamentSpec& normalised_spec);

// The race config of one scheduled race on DDS domain `domain`.
proto::RaceConfig race_config(const proto::TournamentSpec& spec, const proto::ScheduledRace& race, uint32_t domain);
// FNV-1a 64 of the config's text with the DDS domain cleared (hex).
std::string config_digest(proto::RaceConfig config);

// The races array task `task` runs: [task * batch, min(total, (task + 1) * batch)).
std::pair<uint32_t, uint32_t> task_range(uint32_t task, uint32_t batch, uint32_t total);

// The folder of this user's DDS domain locks: $XDG_RUNTIME_DIR/pitwall when
// XDG_RUNTIME_DIR is set, else /tmp/pitwall-<uid>.
std::string default_lock_dir();

// An exclusive claim on a DDS domain for as long as the object lives: an
// flock on DIR/pitwall-dds-domain-<D>.lock, so races of different runners or
// array tasks of one user on one host never share a domain. DIR is created
// mode 0700 and refused unless it is a real directory of this user that no
// one else can enter (another user could otherwise hold the locks).
// Tries `preferred` first, then the rest of [base, base + span).
class DomainLease {
 public:
  DomainLease(uint32_t base, uint32_t span, uint32_t preferred,
              const std::string& lock_dir = default_lock_dir());  // throws when all are taken
  ~DomainLease();
  DomainLease(DomainLease&& other) noexcept;
  DomainLease& operator=(DomainLease&&) = delete;
  DomainLease(const DomainLease&) = delete;
  uint32_t domain() const { return domain_; }

 private:
  int fd_ = -1;
  uint32_t domain_ = 0;
};

// Lower-case [a-z0-9-] form of a name for race ids.
std::string slug(const std::string& name);

}  // namespace pitwall::tournament
