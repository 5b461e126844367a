// DDS Security for pitwall (Cyclone's builtin authentication, access-control
// and cryptography plugins): which identity of a race's keystore
// (tools/keys/pitwall-keys) a participant takes, the participant QoS
// properties that load it, and the per-kart partitions of the kart topics.
//
// With a keystore, kart k's identity may write the kart topics (control,
// plan, announce) only in partition "kart.<k>", and only the server's
// identity may write state, results, track and events (the permissions
// pitwall-keys signs). A reader of a kart topic in a secured participant
// takes a sample only when its key is the kart of its writer's partition:
// such a sample can only come from that kart's identity.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace pitwall::proto {
class RaceConfig;
}

namespace pitwall::dds {

// A participant's identity; an empty keystore means an open participant
// (no DDS Security: anyone on the domain may write any topic).
struct Identity {
  std::string keystore;  // the keystore's folder
  std::string name;      // "server", "kart.<id>", "spectator", ... (a folder in keystore/identities)
  bool secured() const { return !keystore.empty(); }
  // The kart of a "kart.<id>" identity.
  std::optional<uint32_t> kart() const;
};

inline constexpr const char* kServerIdentity = "server";
inline constexpr const char* kSpectatorIdentity = "spectator";

// "kart.<id>": the partition of kart id's writers, and its identity's name.
std::string kart_partition(uint32_t kart);
// The kart of a "kart.<id>" partition or identity name.
std::optional<uint32_t> partition_kart(std::string_view partition);

// Throws std::runtime_error naming what is missing when the keystore has no
// such identity (or is no keystore).
void check_identity(const Identity& identity);

// The protection the keystore's governance asks for ("sign" or "encrypt",
// from keystore.txt), or "" when it does not say.
std::string keystore_protection(const std::string& keystore);

// The identity `name` of the race's keystore (transport.keystore), or an
// open one when the race has none.
Identity race_identity(const proto::RaceConfig& config, const std::string& name);

// What a race says at its start and in Results.security: "open: ..." or
// "keystore DIR (encrypt)".
std::string security_summary(const proto::RaceConfig& config);

// A participant QoS with the security properties of `identity` (secured).
// The caller deletes it.
dds_qos_t* secure_participant_qos(const Identity& identity);

}  // namespace pitwall::dds
