// Races with a DDS Security keystore (tools/keys/pitwall-keys) and races
// across rehearsed hosts (tools/netns.sh: a network namespace per process):
// the 2v2 lockstep race finishes with the same results and replay as on
// loopback, with and without a keystore; impostors with no identity,
// another kart's identity or a spectator's change nothing. The namespace
// tests need root (ip netns) and say so when skipped.
#include <doctest/doctest.h>
#include <unistd.h>

#include <filesystem>

#include "common/replay.h"
#include "race_harness.h"
#include "tools/lib/process.h"

using namespace pitwall;
using namespace pitwall::testing;

namespace {

// A keystore for karts 1-4 of the 2v2 configs in DIR/keystore.
std::string make_keystore(const std::string& dir, const std::string& protect) {
  const std::string ks = dir + "/keystore";
  ChildProcess keys({bin_dir() + "/pitwall-keys", "create", ks, "--karts", "1-4", "--protect", protect},
                    dir + "/keys.log");
  const auto st = keys.wait();
  INFO(read_file(dir + "/keys.log"));
  REQUIRE(st.ok());
  return ks;
}

// The 2v2 race on the complex track, with `keystore` when not empty.
std::string race_config(const std::string& dir, const std::string& keystore) {
  auto c = load_race_config(source("configs/race-2v2-complex.race"));
  if (!keystore.empty()) c.mutable_transport()->set_keystore(keystore);
  return write_config(c, dir);
}

LaunchResult race_on(const std::string& config, const std::string& out, int domain, const std::string& netns) {
  LaunchOptions opt;
  opt.config_path = config;
  opt.out_dir = out;
  opt.domain = domain;
  opt.bin_dir = bin_dir();
  opt.timeout_s = 240;
  opt.netns = netns;
  return launch_race(opt);
}

// tools/netns.sh's hosts for the length of a test; removed in any case.
struct Hosts {
  Hosts(const std::string& prefix, int agents, const std::string& log) : prefix(prefix), log(log) {
    run({"up", std::to_string(agents), prefix});
  }
  ~Hosts() { run({"down", prefix}); }
  void run(std::vector<std::string> args) {
    args.insert(args.begin(), source("tools/netns.sh"));
    ChildProcess p(args, log);
    up = p.wait().ok();
  }
  std::string prefix, log;
  bool up = false;
};

bool can_make_namespaces() {
  if (geteuid() == 0) return true;
  MESSAGE("skipped: races across network namespaces need root (ip netns); run ctest as root");
  return false;
}

void check_same_race(const LaunchResult& a, const LaunchResult& b, const std::string& dir_a, const std::string& dir_b) {
  INFO(a.error << b.error);
  REQUIRE(a.ok);
  REQUIRE(b.ok);
  REQUIRE(a.results.completed());
  REQUIRE(a.results.karts_size() == b.results.karts_size());
  for (int i = 0; i < a.results.karts_size(); ++i) {
    CHECK(a.results.karts(i).kart() == b.results.karts(i).kart());
    CHECK(a.results.karts(i).finish_time() == b.results.karts(i).finish_time());
    CHECK(a.results.karts(i).points() == b.results.karts(i).points());
  }
  const std::string x = read_file(dir_a + "/race.replay", 1u << 30), y = read_file(dir_b + "/race.replay", 1u << 30);
  CHECK(x.size() > 100000);
  const bool identical = x == y;
  CHECK(identical);
}

// The loopback race and the same race across namespaces (one domain: the
// replays hold it), multicast discovery or unicast to `peers`; the control
// latency of each.
void across_hosts(const std::string& name, const std::string& protect, const std::string& prefix, int domain,
                  bool unicast = false) {
  const auto dir = out_dir(name);
  const std::string ks = protect.empty() ? "" : make_keystore(dir, protect);
  const auto config = race_config(dir, ks);
  const auto local = race_on(config, dir + "/loopback", domain, "");
  Hosts hosts(prefix, 4, dir + "/netns.log");
  INFO(read_file(dir + "/netns.log"));
  REQUIRE(hosts.up);
  if (unicast) {  // the hosts' addresses, from tools/netns.sh peers
    ChildProcess peers({source("tools/netns.sh"), "peers", "4", prefix}, dir + "/peers.txt");
    REQUIRE(peers.wait().ok());
    std::string list = read_file(dir + "/peers.txt");
    list.erase(list.find_last_not_of('\n') + 1);
    CHECK(list == "198.18.0.10,198.18.0.11,198.18.0.12,198.18.0.13,198.18.0.14");
    setenv("PITWALL_DDS_PEERS", list.c_str(), 1);
  }
  const auto remote = race_on(config, dir + "/netns", domain, prefix);
  unsetenv("PITWALL_DDS_PEERS");
  check_same_race(local, remote, dir + "/loopback", dir + "/netns");
  CHECK(remote.results.security() == local.results.security());
  CHECK((remote.results.security().rfind(protect.empty() ? "open" : "keystore", 0) == 0));
  MESSAGE(name << ": control latency p50/p99 loopback " << local.results.control_latency().p50_us() << "/"
               << local.results.control_latency().p99_us() << " us, across namespaces "
               << remote.results.control_latency().p50_us() << "/" << remote.results.control_latency().p99_us()
               << " us; wall " << local.results.wall_time() << " s / " << remote.results.wall_time() << " s");
}

}  // namespace

TEST_CASE("the 2v2 race across network namespaces is the loopback race (open)") {
  if (!can_make_namespaces()) return;
  across_hosts("netns-open", "", "pwka", 150);
}

TEST_CASE("the 2v2 race across network namespaces is the loopback race (keystore, encrypted)") {
  if (!can_make_namespaces()) return;
  across_hosts("netns-encrypt", "encrypt", "pwkb", 151);
}

TEST_CASE("the 2v2 race across network namespaces is the loopback race (keystore, signed, unicast peers)") {
  if (!can_make_namespaces()) return;
  across_hosts("netns-sign-unicast", "sign", "pwkc", 153, true);
}

TEST_CASE("with a keystore, impostors change nothing: no identity, another kart's, a spectator's") {
  const auto dir = out_dir("keystore-impostors");
  const auto ks = make_keystore(dir, "sign");
  const auto config = race_config(dir, ks);
  const auto reference = race_on(config, dir + "/ref", 152, "");
  INFO(reference.error);
  REQUIRE(reference.ok);
  CHECK(reference.results.security().rfind("keystore " + ks + " (sign)", 0) == 0);

  // Kart 1 is the target. Each impostor (pitwall-inject --attack) answers
  // every state of the server with announces of the karts (kart 2's identity:
  // of the others), a full-lock control and a plan for kart 1, a forged state
  // (finished, huge tick, NaN speeds, huge lanes, NaN arc lengths) and every
  // tenth time forged results. The one without credentials never sees the
  // race: it forges blind, every 100 ms for 40 s.
  const auto impostor = [&](const std::string& name, std::vector<std::string> identity) {
    const bool open = identity.empty();
    std::vector<std::string> argv{bin_dir() + "/pitwall-inject", "--domain", "152", "--kart", "1", "--attack"};
    for (const char* a : {"--wait", open ? "3" : "30", "--attack-seconds", open ? "40" : "200"}) argv.push_back(a);
    argv.insert(argv.end(), identity.begin(), identity.end());
    return ChildProcess(argv, dir + "/" + name + ".log");
  };
  std::vector<ChildProcess> impostors;
  impostors.push_back(impostor("open", {}));
  impostors.push_back(impostor("kart2", {"--keystore", ks, "--identity", "kart.2"}));
  impostors.push_back(impostor("spectator", {"--keystore", ks, "--identity", "spectator"}));
  const auto attacked = race_on(config, dir + "/attacked", 152, "");
  for (auto& i : impostors) CHECK(i.wait().ok());
  const std::string open_log = read_file(dir + "/open.log"), kart2_log = read_file(dir + "/kart2.log"),
                    spectator_log = read_file(dir + "/spectator.log");
  INFO(attacked.error << "\n-- open:\n"
                      << open_log << "\n-- kart.2:\n"
                      << kart2_log << "\n-- spectator:\n"
                      << spectator_log);
  REQUIRE(attacked.ok);
  check_same_race(reference, attacked, dir + "/ref", dir + "/attacked");

  // What reached the server: kart 2's identity writing for kart 1 in its own
  // partition, dropped and counted per topic; nothing else (the desk's
  // counters are those of the undisturbed race).
  const auto& rej = attacked.results.rejected();
  MESSAGE("dropped foreign samples: " << rej.foreign_control() << " controls, " << rej.foreign_plan() << " plans, "
                                      << rej.foreign_announce() << " announces");
  CHECK(rej.foreign_control() > 100);
  CHECK(rej.foreign_plan() > 100);
  CHECK(rej.foreign_announce() >= 1);
  auto desk = rej;
  desk.clear_foreign_control();
  desk.clear_foreign_plan();
  desk.clear_foreign_announce();
  CHECK(desk.SerializeAsString() == reference.results.rejected().SerializeAsString());
  CHECK(read_file(dir + "/attacked/logs/server.log")
            .find("refused a sample for kart 1 from a writer in partition "
                  "kart.2") != std::string::npos);
  // The impostors were told: the writers beyond their permissions were refused.
  CHECK(kart2_log.find("as kart.2: 2 writers refused by DDS") != std::string::npos);  // state, results
  CHECK(spectator_log.find("as spectator: 5 writers refused by DDS") != std::string::npos);
  CHECK(open_log.find("forging blind") != std::string::npos);  // it never saw the race
  CHECK(open_log.find("as an open participant: 0 writers refused by DDS") != std::string::npos);
}
