// The DDS Security naming, the race config's keystore and the Cyclone
// configuration for an interface (common/dds_security.h, common/dds.h).
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>

#include "common/config.h"
#include "common/dds.h"
#include "common/dds_security.h"
#include "tests/unit/scratch_dir.h"

using namespace pitwall;

TEST_CASE("kart partitions name their kart and nothing else") {
  CHECK(dds::kart_partition(7) == "kart.7");
  CHECK(dds::partition_kart("kart.7") == 7u);
  CHECK(dds::partition_kart("kart.1000000") == 1000000u);
  CHECK_FALSE(dds::partition_kart("kart.").has_value());
  CHECK_FALSE(dds::partition_kart("kart.7x").has_value());
  CHECK_FALSE(dds::partition_kart("kart.-1").has_value());
  CHECK_FALSE(dds::partition_kart("kart.*").has_value());
  CHECK_FALSE(dds::partition_kart("kart.99999999999").has_value());
  CHECK_FALSE(dds::partition_kart("").has_value());
  CHECK_FALSE(dds::partition_kart("server").has_value());
  CHECK(dds::Identity{"/ks", "kart.3"}.kart() == 3u);
  CHECK_FALSE(dds::Identity{"/ks", "spectator"}.kart().has_value());
  CHECK_FALSE(dds::Identity{}.secured());
}

TEST_CASE("only the kart topics are partitioned") {
  using dds::Topic;
  CHECK(dds::is_kart_topic(Topic::Control));
  CHECK(dds::is_kart_topic(Topic::Plan));
  CHECK(dds::is_kart_topic(Topic::Announce));
  for (auto t : {Topic::State, Topic::Results, Topic::Track, Topic::Events}) CHECK_FALSE(dds::is_kart_topic(t));
}

TEST_CASE("an interface config: multicast without peers, unicast with them") {
  const auto multicast = dds::interface_config("pwkv", "");
  CHECK(multicast.find("<NetworkInterface name=\"pwkv\"/>") != std::string::npos);
  CHECK(multicast.find("<AllowMulticast>true</AllowMulticast>") != std::string::npos);
  CHECK(multicast.find("<Peers>") == std::string::npos);
  const auto unicast = dds::interface_config("198.18.0.10", "198.18.0.10, 198.18.0.11,,198.18.0.12");
  CHECK(unicast.find("<NetworkInterface address=\"198.18.0.10\"/>") != std::string::npos);
  CHECK(unicast.find("<AllowMulticast>false</AllowMulticast>") != std::string::npos);
  CHECK(unicast.find("<Peers><Peer address=\"198.18.0.10\"/><Peer address=\"198.18.0.11\"/>"
                     "<Peer address=\"198.18.0.12\"/></Peers>") != std::string::npos);
}

TEST_CASE("a race config's keystore: made absolute, checked, and said") {
  namespace fs = std::filesystem;
  const fs::path dir = test::scratch_dir("pitwall-test-dds-security");
  fs::create_directories(dir / "keys");
  const std::string track = std::string(PITWALL_SOURCE_DIR) + "/tracks/oval.track";
  const auto write = [&](const std::string& transport) {
    std::ofstream(dir / "race.race") << "track: \"" << track << "\"\nkarts { id: 1 team: 1 controller: \"x\" }\n"
                                     << transport;
    return (dir / "race.race").string();
  };
  const auto open = load_race_config(write(""));
  CHECK_FALSE(open.transport().has_keystore());
  CHECK(dds::security_summary(open).rfind("open: no keystore", 0) == 0);
  CHECK_FALSE(dds::race_identity(open, "server").secured());
  // Not a keystore: refused at load, with the file it lacks.
  CHECK_THROWS_WITH_AS(load_race_config(write("transport { keystore: \"keys\" }")),
                       doctest::Contains("is no keystore (no ca.cert.pem"), ConfigError);
  for (const char* f : {"ca.cert.pem", "governance.p7s"}) std::ofstream(dir / "keys" / f) << "x";
  std::ofstream(dir / "keys" / "keystore.txt") << "protection encrypt\nkarts 1\n";
  const auto secured = load_race_config(write("transport { keystore: \"keys\" }"));
  CHECK(secured.transport().keystore() == (dir / "keys").string());
  CHECK(dds::security_summary(secured) == "keystore " + (dir / "keys").string() + " (encrypt)");
  const auto id = dds::race_identity(secured, "kart.1");
  CHECK(id.secured());
  // Its identity is missing: a clear error before any DDS call.
  CHECK_THROWS_WITH_AS(dds::check_identity(id), doctest::Contains("no identity kart.1"), std::runtime_error);
  fs::remove_all(dir);
}
