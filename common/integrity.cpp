#include "common/integrity.h"

#include <openssl/evp.h>
#include <spdlog/spdlog.h>

#include "common/json.h"

namespace pitwall {
namespace {

const google::protobuf::FieldDescriptor& digest_field(const google::protobuf::Message& record) {
  const auto* f = record.GetDescriptor()->FindFieldByName("digest");
  if (!f || f->type() != google::protobuf::FieldDescriptor::TYPE_STRING || f->is_repeated())
    throw std::logic_error(record.GetTypeName() + " has no string field `digest`");
  return *f;
}

}  // namespace

int failure_exit(const std::exception& e) { return dynamic_cast<const DamagedFile*>(&e) != nullptr ? 3 : 1; }

void on_damage(const std::string& path, const std::string& what, bool accept) {
  if (!accept) throw DamagedFile(path + ": " + what + " (refused; " + kAcceptDamagedFlag + " reads what is left)");
  spdlog::warn("{}: {} (accepted: {})", path, what, kAcceptDamagedFlag);
}

Sha256::Sha256() : ctx_(EVP_MD_CTX_new(), &EVP_MD_CTX_free) {
  if (!ctx_ || EVP_DigestInit_ex(ctx_.get(), EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("SHA-256: cannot initialise libcrypto");
}

void Sha256::update(std::string_view bytes) {
  if (EVP_DigestUpdate(ctx_.get(), bytes.data(), bytes.size()) != 1) throw std::runtime_error("SHA-256: update");
}

std::string Sha256::digest() const {
  std::unique_ptr<EVP_MD_CTX, void (*)(EVP_MD_CTX*)> copy(EVP_MD_CTX_new(), &EVP_MD_CTX_free);
  unsigned char out[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  if (!copy || EVP_MD_CTX_copy_ex(copy.get(), ctx_.get()) != 1 || EVP_DigestFinal_ex(copy.get(), out, &n) != 1)
    throw std::runtime_error("SHA-256: final");
  return std::string(reinterpret_cast<const char*>(out), n);
}

std::string hex(std::string_view bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  out.reserve(bytes.size() * 2);
  for (const unsigned char c : bytes) {
    out += kDigits[c >> 4];
    out += kDigits[c & 15];
  }
  return out;
}

std::string content_digest(const google::protobuf::Message& record) {
  std::unique_ptr<google::protobuf::Message> copy(record.New());
  copy->CopyFrom(record);
  copy->GetReflection()->ClearField(copy.get(), &digest_field(*copy));
  Sha256 sha;
  sha.update(to_json(*copy));  // compact, .proto names: the digest's one encoding
  return "sha256:" + hex(sha.digest());
}

void seal(google::protobuf::Message& record) {
  const std::string d = content_digest(record);
  record.GetReflection()->SetString(&record, &digest_field(record), d);
}

std::string seal_problem(const google::protobuf::Message& record) {
  const std::string have = record.GetReflection()->GetString(record, &digest_field(record));
  if (have.empty()) return "no digest (written before records carried one, or the field was removed)";
  if (have != content_digest(record)) return "digest mismatch: the content was changed after it was written";
  return "";
}

}  // namespace pitwall
