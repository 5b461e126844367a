// Tournament schedule: 48 races per pairing per track (4! grid assignments x
// 2), every assignment once per repetition, balanced team placements,
// distinct deterministic seeds, race configs, DDS domains unique among
// races running at once, array-task ranges.
#include <doctest/doctest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "common/config.h"
#include "common/textproto.h"
#include "tools/tournament/schedule.h"
#include "tests/unit/scratch_dir.h"

using namespace pitwall;
using namespace pitwall::tournament;

namespace {

proto::TournamentSpec spec_of(const std::string& text) {
  proto::TournamentSpec spec;
  parse_text(text, "test spec", spec);
  return normalise_spec(spec, std::string(PITWALL_SOURCE_DIR) + "/tracks");
}

const char* kThreeTeams = R"(
  name: "t"
  teams { name: "cautious" controller: "lane-follower" params { key: "max_speed" value: "11" } }
  teams { name: "aggressive" controller: "lane-follower" params { key: "grip_margin" value: "0.95" } }
  teams { name: "third" controller: "lane-follower" }
  tracks { track: "oval.track" }
  tracks { track: "complex.track" }
  base_seed: 42
)";

}  // namespace

TEST_CASE("defaults: 48 races per pairing, oval 4 laps / 120 s, complex 3 laps / 150 s") {
  const auto spec = spec_of(kThreeTeams);
  CHECK(spec.races_per_pairing() == 48);  // 2 x 4! = 2 x 24
  REQUIRE(spec.tracks_size() == 2);
  CHECK(spec.tracks(0).name() == "oval");
  CHECK(spec.tracks(0).laps() == 4);
  CHECK(spec.tracks(0).time_limit_s() == 120.0);
  CHECK(spec.tracks(1).name() == "complex");
  CHECK(spec.tracks(1).laps() == 3);
  CHECK(spec.tracks(1).time_limit_s() == 150.0);
  CHECK(std::filesystem::path(spec.tracks(0).track()).is_absolute());
  CHECK(spec.mode() == proto::MODE_LOCKSTEP);
}

TEST_CASE("bad specs are refused") {
  CHECK_THROWS_AS(spec_of(R"(teams { name: "a" controller: "x" } tracks { track: "oval.track" })"),
                  ConfigError);  // one team
  CHECK_THROWS_AS(
      spec_of(
          R"(teams { name: "a" controller: "x" } teams { name: "A" controller: "y" } tracks { track: "oval.track" })"),
      ConfigError);  // names equal as slugs
  CHECK_THROWS_AS(
      spec_of(
          R"(teams { name: "a" controller: "x" } teams { name: "b" controller: "y" } tracks { track: "nope.track" })"),
      ConfigError);
  CHECK_THROWS_AS(
      spec_of(
          R"(teams { name: "a" controller: "x" } teams { name: "b" controller: "y" karts: 3 } tracks { track: "oval.track" })"),
      ConfigError);
}

TEST_CASE("grid assignments: all 24 for 2v2, each of the 6 team placements in every block of 6") {
  const auto g = grid_assignments(4, 2);
  REQUIRE(g.size() == 24);
  std::set<std::vector<uint32_t>> distinct(g.begin(), g.end());
  CHECK(distinct.size() == 24);
  for (const auto& a : g) {
    std::set<uint32_t> slots(a.begin(), a.end());
    CHECK(slots == std::set<uint32_t>{0, 1, 2, 3});  // a permutation of the 4 slots
  }
  // Team placement = the team in each slot; C(4,2) = 6 of them, 4 assignments each.
  auto placement = [](const std::vector<uint32_t>& a) {
    std::vector<int> p(4);
    for (int k = 0; k < 4; ++k) p[a[static_cast<size_t>(k)]] = k / 2;
    return p;
  };
  for (int block = 0; block < 4; ++block) {
    std::set<std::vector<int>> seen;
    for (int i = 0; i < 6; ++i) seen.insert(placement(g[static_cast<size_t>(block) * 6 + static_cast<size_t>(i)]));
    CHECK(seen.size() == 6);
  }
  // 1v1: 2 assignments; 3v3: 6! = 720 with C(6,3) = 20 placements.
  CHECK(grid_assignments(2, 1).size() == 2);
  CHECK(grid_assignments(6, 3).size() == 720);
}

TEST_CASE(
    "schedule: every pairing x track x 48, each assignment once per repetition, seeds distinct and deterministic") {
  const auto spec = spec_of(kThreeTeams);
  const auto s = make_schedule(spec);
  // 3 teams -> 3 pairings; 2 tracks; 48 races each: 288.
  REQUIRE(s.races_size() == 3 * 2 * 48);
  CHECK(s.tasks() == 288);  // batch 1
  std::map<std::tuple<std::string, std::string, std::string, uint32_t>, std::set<std::vector<uint32_t>>> per_rep;
  std::map<std::tuple<std::string, std::string, std::string>, int> per_pairing;
  std::set<uint64_t> seeds;
  std::set<std::string> ids;
  for (int i = 0; i < s.races_size(); ++i) {
    const auto& r = s.races(i);
    CHECK(r.index() == static_cast<uint32_t>(i));
    CHECK(r.seed() == race_seed(42, static_cast<uint64_t>(i)));
    seeds.insert(r.seed());
    ids.insert(r.id());
    CHECK(r.team_a() != r.team_b());
    CHECK(r.repetition() < 2);
    per_pairing[{r.track(), r.team_a(), r.team_b()}]++;
    std::vector<uint32_t> grid(r.grid_slots().begin(), r.grid_slots().end());
    CHECK(per_rep[{r.track(), r.team_a(), r.team_b(), r.repetition()}]
              .insert(grid)
              .second);  // never twice in one repetition
  }
  CHECK(seeds.size() == 288);
  CHECK(ids.size() == 288);
  CHECK(per_pairing.size() == 6);
  for (const auto& [k, n] : per_pairing) CHECK(n == 48);
  CHECK(per_rep.size() == 12);
  for (const auto& [k, grids] : per_rep) CHECK(grids.size() == 24);
  // Deterministic: the same spec gives the same schedule; another base seed other seeds.
  const auto again = make_schedule(spec_of(kThreeTeams));
  CHECK(again.SerializeAsString() == s.SerializeAsString());
  auto other = spec;
  other.set_base_seed(43);
  CHECK(make_schedule(other).races(0).seed() != s.races(0).seed());
  // splitmix64 of 0 (the published first output of splitmix64 seeded with 0).
  CHECK(race_seed(0, 0) == 0xe220a8397b1dcdafULL);
  CHECK(race_seed(42, 1) == race_seed(43, 0));  // base + index
}

TEST_CASE("the race config of a scheduled race: teams, grid slots, seed, laps, domain") {
  const auto spec = spec_of(kThreeTeams);
  const auto s = make_schedule(spec);
  const auto& r = s.races(7);
  const auto c = race_config(spec, r, 151);
  CHECK(c.transport().domain() == 151);
  CHECK(c.seed() == r.seed());
  CHECK(c.laps() == 4);
  CHECK(c.time_limit_s() == 120.0);
  CHECK(c.mode() == proto::MODE_LOCKSTEP);
  REQUIRE(c.karts_size() == 4);
  CHECK(c.karts(0).team() == 1);
  CHECK(c.karts(1).team() == 1);
  CHECK(c.karts(2).team() == 2);
  CHECK(c.karts(0).controller() == "lane-follower");
  CHECK(c.karts(0).params().at("max_speed") == "11");  // cautious = team_a of pairing 0
  CHECK(c.karts(2).params().at("grip_margin") == "0.95");
  for (int k = 0; k < 4; ++k) CHECK(c.karts(k).grid_slot() == r.grid_slots(k));
  CHECK_NOTHROW(validate(c));
  // The digest ignores the domain and sees everything else.
  CHECK(config_digest(c) == config_digest(race_config(spec, r, 99)));
  CHECK(config_digest(c) != config_digest(race_config(spec, s.races(8), 151)));
}

TEST_CASE("array tasks: batches cover every race exactly once") {
  CHECK(task_range(0, 4, 10) == std::pair<uint32_t, uint32_t>{0, 4});
  CHECK(task_range(2, 4, 10) == std::pair<uint32_t, uint32_t>{8, 10});
  CHECK(task_range(3, 4, 10) == std::pair<uint32_t, uint32_t>{10, 10});  // beyond: empty
  std::vector<int> covered(10, 0);
  for (uint32_t t = 0; t < 3; ++t)
    for (auto [b, e] = task_range(t, 4, 10); b < e; ++b) covered[b]++;
  for (int c : covered) CHECK(c == 1);
}

TEST_CASE("DDS domains: unique among leases held at once, preferred slot first, freed on release") {
  // The first lease creates the folder, mode 0700.
  const auto dir = (test::scratch_dir("pitwall-test-domains") / "locks").string();
  {
    // Four workers of one runner ask for base + slot; a fifth finds what is left.
    std::vector<DomainLease> held;
    for (uint32_t w = 0; w < 4; ++w) held.emplace_back(200, 5, 200 + w, dir);
    for (uint32_t w = 0; w < 4; ++w) CHECK(held[w].domain() == 200 + w);
    // Another runner on the same host asking for slot 0 gets the free one, 204.
    DomainLease other(200, 5, 200, dir);
    CHECK(other.domain() == 204);
    CHECK_THROWS(DomainLease(200, 5, 200, dir));  // all five taken
  }
  DomainLease again(200, 5, 202, dir);  // released when they went away
  CHECK(again.domain() == 202);
}

TEST_CASE("DDS domain locks live in a folder no other user can enter") {
  namespace fs = std::filesystem;
  const auto base = test::scratch_dir("pitwall-test-lockdirs");
  const auto error_of = [](const std::string& dir) {
    try {
      DomainLease lease(200, 2, 200, dir);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string fresh = (base / "fresh").string();
  CHECK(error_of(fresh) == "");
  CHECK((fs::status(fresh).permissions() & fs::perms::all) == fs::perms::owner_all);
  CHECK((fs::status(fresh + "/pitwall-dds-domain-200.lock").permissions() & fs::perms::all) ==
        (fs::perms::owner_read | fs::perms::owner_write));
  const std::string open = (base / "open").string();
  fs::create_directories(open);
  fs::permissions(open, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec | fs::perms::others_read |
                            fs::perms::others_exec);
  CHECK(error_of(open).find("other users can enter it (mode 755, want 700)") != std::string::npos);
  const std::string link = (base / "link").string();
  fs::create_directory_symlink(fresh, link);
  CHECK(error_of(link).find("symbolic link") != std::string::npos);
  if (::geteuid() == 0) {  // root can make a folder of another user's
    const std::string theirs = (base / "theirs").string();
    fs::create_directories(theirs);
    fs::permissions(theirs, fs::perms::owner_all);
    REQUIRE(::chown(theirs.c_str(), 65534, 65534) == 0);
    CHECK(error_of(theirs).find("belongs to uid 65534") != std::string::npos);
  }
  // The default: the user's runtime folder, else a /tmp folder named by uid.
  const char* xdg = std::getenv("XDG_RUNTIME_DIR");
  const bool had = xdg != nullptr;
  const std::string saved = had ? xdg : "";
  ::setenv("XDG_RUNTIME_DIR", "/run/user/4242", 1);
  CHECK(default_lock_dir() == "/run/user/4242/pitwall");
  ::unsetenv("XDG_RUNTIME_DIR");
  CHECK(default_lock_dir() == "/tmp/pitwall-" + std::to_string(::geteuid()));
  if (had) ::setenv("XDG_RUNTIME_DIR", saved.c_str(), 1);
}

TEST_CASE("an external team: its karts are external in every race config, its controller is free text") {
  const auto spec = spec_of(R"(
    teams { name: "ours" controller: "lane-follower" }
    teams { name: "visitors" controller: "their C agent" external: true }
    tracks { track: "oval.track" }
  )");
  const auto s = make_schedule(spec);
  const auto c = race_config(spec, s.races(0), 151);
  REQUIRE(c.karts_size() == 4);
  CHECK_FALSE(is_external(c.karts(0)));
  CHECK_FALSE(c.karts(1).has_external());  // unchanged configs (and digests) for the other teams
  CHECK(is_external(c.karts(2)));
  CHECK(is_external(c.karts(3)));
  CHECK(c.karts(3).controller() == "their C agent");
  CHECK_NOTHROW(check_controllers(c, {"lane-follower"}));
}

TEST_CASE("a keystore: given (made absolute) or made per run, every race config names it") {
  const auto given = spec_of(std::string(kThreeTeams) + "keystore: \"../keys/race\"");
  CHECK(given.keystore() == std::filesystem::path(std::string(PITWALL_SOURCE_DIR) + "/keys/race").lexically_normal());
  const auto schedule = make_schedule(given);
  const auto c = race_config(given, schedule.races(0), 150);
  CHECK(c.transport().keystore() == given.keystore());
  CHECK_FALSE(race_config(spec_of(kThreeTeams), schedule.races(0), 150).transport().has_keystore());
  CHECK_NOTHROW(spec_of(std::string(kThreeTeams) + "make_keystore: \"sign\""));
  CHECK_THROWS_WITH(spec_of(std::string(kThreeTeams) + "make_keystore: \"none\""),
                    doctest::Contains("make_keystore: \"encrypt\" or \"sign\""));
  CHECK_THROWS_WITH(spec_of(std::string(kThreeTeams) + "keystore: \"k\" make_keystore: \"sign\""),
                    doctest::Contains("one or the other"));
}
