#include "common/dds_security.h"

#include <charconv>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "proto/config.pb.h"

namespace pitwall::dds {
namespace {

namespace fs = std::filesystem;

// Where Cyclone's security plugins are: $PITWALL_DDS_SECURITY_LIBS when set,
// else the folder CMake found them in (Debian: the libddsc0debian folder).
std::string plugin_dir() {
  const char* env = std::getenv("PITWALL_DDS_SECURITY_LIBS");
  if (env != nullptr && *env != '\0') return env;
  return PITWALL_DDS_SECURITY_DIR;
}

std::string uri(const fs::path& p) { return "file:" + fs::absolute(p).lexically_normal().string(); }

fs::path identity_dir(const Identity& id) { return fs::path(id.keystore) / "identities" / id.name; }

void set_plugin(dds_qos_t* qos, const std::string& kind, const std::string& lib, const std::string& init,
                const std::string& fini) {
  const std::string prefix = "dds.sec." + kind + ".library.";
  dds_qset_prop(qos, (prefix + "path").c_str(), (fs::path(plugin_dir()) / lib).c_str());
  dds_qset_prop(qos, (prefix + "init").c_str(), init.c_str());
  dds_qset_prop(qos, (prefix + "finalize").c_str(), fini.c_str());
}

}  // namespace

std::optional<uint32_t> Identity::kart() const { return partition_kart(name); }

std::string kart_partition(uint32_t kart) { return "kart." + std::to_string(kart); }

std::optional<uint32_t> partition_kart(std::string_view partition) {
  constexpr std::string_view prefix = "kart.";
  if (partition.substr(0, prefix.size()) != prefix || partition.size() == prefix.size()) return std::nullopt;
  uint32_t kart = 0;
  const char* end = partition.data() + partition.size();
  const auto [p, ec] = std::from_chars(partition.data() + prefix.size(), end, kart);
  if (ec != std::errc() || p != end) return std::nullopt;
  return kart;
}

void check_identity(const Identity& id) {
  const fs::path ks(id.keystore), dir = identity_dir(id);
  for (const fs::path& f : {ks / "ca.cert.pem", ks / "governance.p7s"})
    if (!fs::is_regular_file(f)) throw std::runtime_error("keystore " + id.keystore + ": no " + f.filename().string());
  for (const char* f : {"cert.pem", "key.pem", "permissions.p7s"})
    if (!fs::is_regular_file(dir / f))
      throw std::runtime_error("keystore " + id.keystore + ": no identity " + id.name + " (" + (dir / f).string() +
                               " missing; pitwall-keys create ... --karts lists the karts)");
  if (!fs::is_regular_file(fs::path(plugin_dir()) / "libdds_security_auth.so"))
    throw std::runtime_error("no Cyclone DDS security plugins in " + plugin_dir() + " (set PITWALL_DDS_SECURITY_LIBS)");
}

std::string keystore_protection(const std::string& keystore) {
  std::ifstream in(fs::path(keystore) / "keystore.txt");
  std::string key, value;
  while (in >> key >> value)
    if (key == "protection") return value;
  return "";
}

Identity race_identity(const proto::RaceConfig& config, const std::string& name) {
  if (!config.transport().has_keystore()) return {};
  return {config.transport().keystore(), name};
}

std::string security_summary(const proto::RaceConfig& config) {
  if (!config.transport().has_keystore())
    return "open: no keystore, any process on DDS domain " + std::to_string(config.transport().domain()) +
           " may drive any kart and write the server's topics";
  const std::string protection = keystore_protection(config.transport().keystore());
  return "keystore " + config.transport().keystore() + " (" + (protection.empty() ? "protection unknown" : protection) +
         ")";
}

dds_qos_t* secure_participant_qos(const Identity& id) {
  check_identity(id);
  const fs::path ks(id.keystore), dir = identity_dir(id);
  dds_qos_t* qos = dds_create_qos();
  set_plugin(qos, "auth", "libdds_security_auth.so", "init_authentication", "finalize_authentication");
  set_plugin(qos, "access", "libdds_security_ac.so", "init_access_control", "finalize_access_control");
  set_plugin(qos, "crypto", "libdds_security_crypto.so", "init_crypto", "finalize_crypto");
  dds_qset_prop(qos, "dds.sec.auth.identity_ca", uri(ks / "ca.cert.pem").c_str());
  dds_qset_prop(qos, "dds.sec.auth.identity_certificate", uri(dir / "cert.pem").c_str());
  dds_qset_prop(qos, "dds.sec.auth.private_key", uri(dir / "key.pem").c_str());
  dds_qset_prop(qos, "dds.sec.access.permissions_ca", uri(ks / "ca.cert.pem").c_str());
  dds_qset_prop(qos, "dds.sec.access.governance", uri(ks / "governance.p7s").c_str());
  dds_qset_prop(qos, "dds.sec.access.permissions", uri(dir / "permissions.p7s").c_str());
  return qos;
}

}  // namespace pitwall::dds
