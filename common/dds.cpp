#include "common/dds.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <thread>

#include "common/enum_names.h"
#include "common/log.h"
#include "frame.h"

namespace pitwall::dds {
namespace {

dds_entity_t check(dds_entity_t e, const std::string& what) {
  if (e < 0) throw std::runtime_error("DDS: " + what + ": " + dds_strretcode(-e));
  return e;
}

// A publisher or subscriber in one partition.
template <class Create>
dds_entity_t in_partition(dds_entity_t participant, const std::string& partition, Create create) {
  dds_qos_t* qos = dds_create_qos();
  const char* name = partition.c_str();
  dds_qset_partition(qos, 1, &name);
  const dds_entity_t e = create(participant, qos, nullptr);
  dds_delete_qos(qos);
  return check(e, "create publisher/subscriber in partition " + partition);
}

// The single partition of a matched writer, as a kart.
std::optional<uint32_t> partition_kart_of(const dds_builtintopic_endpoint_t& ep) {
  uint32_t n = 0;
  char** names = nullptr;
  if (ep.qos == nullptr || !dds_qget_partition(ep.qos, &n, &names)) return std::nullopt;
  std::optional<uint32_t> kart = n == 1 ? partition_kart(names[0]) : std::nullopt;
  for (uint32_t i = 0; i < n; ++i) dds_free(names[i]);
  dds_free(names);
  return kart;
}

enum class Side { Writer, Reader };

struct Qos {
  Qos(const TopicQos& q, Side side) : qos(dds_create_qos()) {
    if (q.reliable)
      dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    else
      dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
    if (side == Side::Reader && q.keep_all_reader)
      dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
    else
      dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, q.depth);
    dds_qset_durability(qos, q.transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
    if (side == Side::Writer && q.lease)
      dds_qset_liveliness(qos, DDS_LIVELINESS_AUTOMATIC, DDS_MSECS(kLivelinessLease.count()));
  }
  ~Qos() { dds_delete_qos(qos); }
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  dds_qos_t* qos;
};

template <class Status, class Get>
bool wait_count(dds_entity_t e, int count, std::chrono::milliseconds timeout, Get get) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    Status s{};
    if (get(e, &s) == DDS_RETCODE_OK && static_cast<int>(s.current_count) >= count) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

// The handles a matched-endpoints call returns (it says how many there are).
template <class Get>
std::vector<dds_instance_handle_t> matched_handles(dds_entity_t e, Get get) {
  std::vector<dds_instance_handle_t> out(8);
  while (true) {
    const dds_return_t n = get(e, out.data(), out.size());
    if (n < 0) return {};
    if (static_cast<size_t>(n) <= out.size()) {
      out.resize(static_cast<size_t>(n));
      return out;
    }
    out.resize(static_cast<size_t>(n));
  }
}

Guid guid_of(const dds_guid_t& g) {
  Guid out;
  std::copy(std::begin(g.v), std::end(g.v), out.begin());
  return out;
}

}  // namespace

const char* topic_name(Topic t) {
  return enum_name<kLastTopic>(t, {"pitwall_state", "pitwall_control", "pitwall_plan", "pitwall_announce",
                                   "pitwall_results", "pitwall_track", "pitwall_events"});
}

bool is_kart_topic(Topic t) { return t == Topic::Control || t == Topic::Plan || t == Topic::Announce; }

std::string loopback_config() {
  return "<CycloneDDS><Domain id=\"any\">"
         "<General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces></General>"
         "<Discovery><MaxAutoParticipantIndex>99</MaxAutoParticipantIndex></Discovery>"
         "</Domain></CycloneDDS>";
}

std::string interface_config(const std::string& interface, const std::string& peers) {
  std::string peer_xml;
  std::string address;
  for (const char c : peers + ",") {
    if (c != ',' && c != ' ') {
      address += c;
    } else if (!address.empty()) {
      peer_xml += "<Peer address=\"" + address + "\"/>";
      address.clear();
    }
  }
  const bool multicast = peer_xml.empty();
  const std::string attr = interface.find_first_not_of("0123456789.:") == std::string::npos ? "address" : "name";
  return "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface " + attr + "=\"" + interface +
         "\"/></Interfaces><AllowMulticast>" + (multicast ? "true" : "false") +
         "</AllowMulticast></General><Discovery>" +
         (multicast ? "" : "<ParticipantIndex>auto</ParticipantIndex><Peers>" + peer_xml + "</Peers>") +
         "<MaxAutoParticipantIndex>99</MaxAutoParticipantIndex></Discovery></Domain></CycloneDDS>";
}

std::string default_config() {
  const char* interface = std::getenv("PITWALL_DDS_INTERFACE");
  if (interface == nullptr || *interface == '\0') return loopback_config();
  const char* peers = std::getenv("PITWALL_DDS_PEERS");
  return interface_config(interface, peers == nullptr ? "" : peers);
}

Participant::Participant(uint32_t domain, const std::string& cyclone_config, const Identity& identity)
    : domain_id_(domain), identity_(identity) {
  std::string config = cyclone_config;
  const char* env = std::getenv("CYCLONEDDS_URI");
  if (config.empty() && (env == nullptr || *env == '\0')) config = default_config();
  if (!config.empty()) {
    const dds_entity_t d = dds_create_domain(domain, config.c_str());
    if (d >= 0)
      domain_ = d;
    else if (d != DDS_RETCODE_PRECONDITION_NOT_MET)  // already created in this process
      check(d, "create domain");
  }
  if (!identity.secured()) {
    participant_ = check(dds_create_participant(domain, nullptr, nullptr), "create participant");
    return;
  }
  dds_qos_t* qos = secure_participant_qos(identity);
  participant_ = dds_create_participant(domain, qos, nullptr);
  dds_delete_qos(qos);
  check(participant_, "create participant with identity " + identity.name + " of keystore " + identity.keystore);
  kart_subscriber_ = in_partition(participant_, "kart.*", dds_create_subscriber);
  if (const auto kart = identity.kart())
    kart_publisher_ = in_partition(participant_, kart_partition(*kart), dds_create_publisher);
}

dds_entity_t Participant::publisher(Topic t) {
  return is_kart_topic(t) && kart_publisher_ > 0 ? kart_publisher_ : participant_;
}

dds_entity_t Participant::subscriber(Topic t) {
  return is_kart_topic(t) && kart_subscriber_ > 0 ? kart_subscriber_ : participant_;
}

Participant::~Participant() {
  if (participant_ > 0) dds_delete(participant_);
  if (domain_ > 0) dds_delete(domain_);
}

dds_entity_t Participant::topic(Topic t) {
  auto& slot = topics_[static_cast<int>(t)];
  if (slot == 0)
    slot = check(dds_create_topic(participant_, &pitwall_Frame_desc, topic_name(t), nullptr, nullptr), "create topic");
  return slot;
}

TopicQos TopicQos::for_topic(Topic t, bool reliable_state) {
  switch (t) {
    case Topic::State:
      return {reliable_state, false, 1};
    case Topic::Control:
      return {true, false, 4, false, true};  // depth 4: a bad writer on a key cannot push out the agent's sample
    case Topic::Plan:
      return {true, false, 8};  // plans are few: keep every one until taken
    case Topic::Announce:
    case Topic::Results:
    case Topic::Track:
      return {true, true, 1};
    case Topic::Events:
      return {true, true, 4096, true};  // per kart, and readers keep all: a slow reader loses none
  }
  return {};
}

Writer::Writer(Participant& p, Topic t, bool reliable_state) {
  Qos qos(TopicQos::for_topic(t, reliable_state), Side::Writer);
  writer_ = check(dds_create_writer(p.publisher(t), p.topic(t), qos.qos, nullptr),
                  std::string("create writer of ") + topic_name(t) +
                      (p.identity().secured() ? " as " + p.identity().name : std::string()));
}

Writer::~Writer() {
  if (writer_ > 0) dds_delete(writer_);
}

bool Writer::write(uint32_t kart, const google::protobuf::MessageLite& msg) {
  std::lock_guard lock(mutex_);
  buffer_.clear();
  msg.AppendToString(&buffer_);
  return send(kart);
}

bool Writer::write_raw(uint32_t kart, std::string_view payload) {
  std::lock_guard lock(mutex_);
  buffer_.assign(payload);
  return send(kart);
}

bool Writer::send(uint32_t kart) {
  // The payload is lent to Cyclone for the call (no copy, not released).
  pitwall_Frame f{};
  f.kart = kart;
  f.seq = ++seq_;
  f.payload._buffer = reinterpret_cast<uint8_t*>(buffer_.data());
  f.payload._length = f.payload._maximum = static_cast<uint32_t>(buffer_.size());
  f.payload._release = false;
  return dds_write(writer_, &f) == DDS_RETCODE_OK;
}

void Writer::flush() { dds_write_flush(writer_); }

int Writer::matched() const {
  dds_publication_matched_status_t s{};
  return dds_get_publication_matched_status(writer_, &s) == DDS_RETCODE_OK ? static_cast<int>(s.current_count) : 0;
}

bool Writer::wait_matched(int count, std::chrono::milliseconds timeout) const {
  return wait_count<dds_publication_matched_status_t>(writer_, count, timeout, dds_get_publication_matched_status);
}

std::vector<Guid> Writer::matched_participants() const {
  std::vector<Guid> out;
  for (auto h : matched_handles(writer_, dds_get_matched_subscriptions)) {
    dds_builtintopic_endpoint_t* ep = dds_get_matched_subscription_data(writer_, h);
    if (ep == nullptr) continue;
    out.push_back(guid_of(ep->participant_key));
    dds_builtintopic_free_endpoint(ep);
  }
  return out;
}

bool Writer::wait_for_acks(std::chrono::milliseconds timeout) const {
  return dds_wait_for_acks(writer_, DDS_MSECS(timeout.count())) == DDS_RETCODE_OK;
}

KeyFilter::KeyFilter(Keys keys) : keys_(std::move(keys.keys)), max_others_(keys.others) {
  std::sort(keys_.begin(), keys_.end());
}

bool KeyFilter::accepts(uint32_t key) {
  if (std::binary_search(keys_.begin(), keys_.end(), key)) return true;
  if (max_others_ > 0) {
    std::lock_guard lock(others_mutex_);
    if (std::find(others_.begin(), others_.end(), key) != others_.end()) return true;
    if (others_.size() < max_others_) {
      others_.push_back(key);
      return true;
    }
  }
  refused_.fetch_add(1, std::memory_order_relaxed);
  return false;
}

namespace {
bool accepts_key(const void* sample, void* filter) {
  return static_cast<KeyFilter*>(filter)->accepts(static_cast<const pitwall_Frame*>(sample)->kart);
}
}  // namespace

dds_entity_t Reader::topic_for(Participant& p, Topic t, std::optional<Keys> keys) {
  if (!keys) return p.topic(t);
  keys_ = std::make_unique<KeyFilter>(std::move(*keys));
  // A topic entity of its own, filtered before the reader exists (Cyclone's
  // filters sit on topic entities).
  filtered_topic_ =
      check(dds_create_topic(p.handle(), &pitwall_Frame_desc, topic_name(t), nullptr, nullptr), "create topic");
  dds_topic_filter filter{};
  filter.mode = DDS_TOPIC_FILTER_SAMPLE_ARG;
  filter.f.sample_arg = &accepts_key;
  filter.arg = keys_.get();
  check(dds_set_topic_filter_extended(filtered_topic_, &filter), "filter topic");
  return filtered_topic_;
}

void Reader::init_partitioned(Participant& p, Topic t) {
  topic_ = topic_name(t);
  partitioned_ = p.identity().secured() && is_kart_topic(t);
}

Reader::Reader(Participant& p, Topic t, bool reliable_state, std::optional<Keys> keys) {
  init_partitioned(p, t);
  Qos qos(TopicQos::for_topic(t, reliable_state), Side::Reader);
  reader_ =
      check(dds_create_reader(p.subscriber(t), topic_for(p, t, std::move(keys)), qos.qos, nullptr), "create reader");
}

Reader::Reader(Participant& p, Topic t, bool reliable_state, OnData on_data) : on_data_(std::move(on_data)) {
  init_partitioned(p, t);
  Qos qos(TopicQos::for_topic(t, reliable_state), Side::Reader);
  dds_listener_t* listener = dds_create_listener(this);
  dds_lset_data_available(listener, &Reader::on_data_available);
  reader_ = dds_create_reader(p.subscriber(t), p.topic(t), qos.qos, listener);
  dds_delete_listener(listener);
  check(reader_, "create reader");
}

Reader::Reader(Participant& p, Topic t, OnData on_data, OnLiveliness on_liveliness, std::optional<Keys> keys)
    : on_data_(std::move(on_data)), on_liveliness_(std::move(on_liveliness)) {
  init_partitioned(p, t);
  const dds_entity_t topic = topic_for(p, t, std::move(keys));
  Qos qos(TopicQos::for_topic(t, false), Side::Reader);
  dds_listener_t* listener = dds_create_listener(this);
  dds_lset_data_available(listener, &Reader::on_data_available);
  dds_lset_liveliness_changed(listener, &Reader::on_liveliness_changed);
  dds_lset_subscription_matched(listener, &Reader::on_subscription_matched);
  reader_ = dds_create_reader(p.subscriber(t), topic, qos.qos, listener);
  dds_delete_listener(listener);
  check(reader_, "create reader");
}

void Reader::on_liveliness_changed(dds_entity_t reader, const dds_liveliness_changed_status_t status, void* arg) {
  auto* self = static_cast<Reader*>(arg);
  dds_entity_t none = 0;
  self->reader_.compare_exchange_strong(none, reader);
  if (status.alive_count_change != 0)
    self->on_liveliness_(*self, status.last_publication_handle, status.alive_count_change > 0);
}

void Reader::on_subscription_matched(dds_entity_t reader, const dds_subscription_matched_status_t status, void* arg) {
  auto* self = static_cast<Reader*>(arg);
  dds_entity_t none = 0;
  self->reader_.compare_exchange_strong(none, reader);
  if (status.current_count_change < 0) self->on_liveliness_(*self, status.last_publication_handle, false);
}

void Reader::on_data_available(dds_entity_t reader, void* arg) {
  auto* self = static_cast<Reader*>(arg);
  dds_entity_t none = 0;
  self->reader_.compare_exchange_strong(none, reader);  // data before the constructor returned
  self->on_data_(*self);
}

Reader::~Reader() {
  if (reader_ > 0) dds_delete(reader_);
  if (filtered_topic_ > 0) dds_delete(filtered_topic_);  // the filter's last caller is gone with the reader
}

size_t Reader::take(const std::function<void(const Sample&)>& on_sample) { return take(on_sample, SIZE_MAX); }

size_t Reader::take(const std::function<void(const Sample&)>& on_sample, size_t max) {
  constexpr size_t kBatch = 64;
  size_t total = 0, taken = 0;
  while (taken < max) {
    void* samples[kBatch] = {nullptr};
    dds_sample_info_t infos[kBatch];
    const size_t want = std::min(kBatch, max - taken);
    const int n = dds_take(reader_, samples, infos, want, static_cast<uint32_t>(want));
    if (n <= 0) break;
    for (int i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      const auto* f = static_cast<const pitwall_Frame*>(samples[i]);
      const Sample sample{f->kart, f->seq, infos[i].publication_handle, f->payload._buffer, f->payload._length};
      if (partitioned_ && !from_its_kart(sample)) continue;
      on_sample(sample);
      ++total;
    }
    dds_return_loan(reader_, samples, n);
    taken += static_cast<size_t>(n);
    if (static_cast<size_t>(n) < want) break;
  }
  return total;
}

std::optional<uint32_t> Reader::writer_kart(dds_instance_handle_t writer) {
  for (const auto& [h, kart] : writer_karts_)
    if (h == writer) return kart;
  dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader_, writer);
  if (ep == nullptr) return std::nullopt;  // gone: not kept
  const auto kart = partition_kart_of(*ep);
  dds_builtintopic_free_endpoint(ep);
  if (writer_karts_.size() >= 1024) writer_karts_.clear();  // bounded: writers come and go
  writer_karts_.emplace_back(writer, kart);
  return kart;
}

bool Reader::from_its_kart(const Sample& s) {
  std::lock_guard lock(kart_mutex_);
  const auto kart = writer_kart(s.writer);
  if (kart && *kart == s.kart) return true;
  ++foreign_;
  if (refuse_log_.allow())
    spdlog::warn(
        "{}: refused a sample for kart {} from a writer in {} (a sample in partition kart.K must be for kart K)",
        topic_, s.kart, kart ? "partition " + kart_partition(*kart) : std::string("no kart's partition"));
  return false;
}

std::optional<Guid> Reader::writer_participant(dds_instance_handle_t writer) const {
  dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader_, writer);
  if (ep == nullptr) return std::nullopt;
  const Guid g = guid_of(ep->participant_key);
  dds_builtintopic_free_endpoint(ep);
  return g;
}

std::vector<dds_instance_handle_t> Reader::matched_writers() const {
  return matched_handles(reader_.load(), dds_get_matched_publications);
}

int Reader::matched() const {
  dds_subscription_matched_status_t s{};
  return dds_get_subscription_matched_status(reader_, &s) == DDS_RETCODE_OK ? static_cast<int>(s.current_count) : 0;
}

bool Reader::wait_matched(int count, std::chrono::milliseconds timeout) const {
  return wait_count<dds_subscription_matched_status_t>(reader_, count, timeout, dds_get_subscription_matched_status);
}

WaitSet::WaitSet(Participant& p) {
  waitset_ = check(dds_create_waitset(p.handle()), "create waitset");
  guard_ = check(dds_create_guardcondition(p.handle()), "create guard condition");
  check(dds_waitset_attach(waitset_, guard_, 0), "attach guard");
}

WaitSet::~WaitSet() {
  for (auto c : conditions_) dds_delete(c);
  if (guard_ > 0) dds_delete(guard_);
  if (waitset_ > 0) dds_delete(waitset_);
}

void WaitSet::attach(const Reader& r) {
  const dds_entity_t c = check(dds_create_readcondition(r.handle(), DDS_ANY_STATE), "create read condition");
  check(dds_waitset_attach(waitset_, c, static_cast<dds_attach_t>(conditions_.size() + 1)), "attach reader");
  conditions_.push_back(c);
}

bool WaitSet::wait(std::chrono::microseconds timeout) {
  dds_attach_t triggered[8];
  const dds_return_t n = dds_waitset_wait(waitset_, triggered, 8, DDS_USECS(timeout.count()));
  bool woken = false;
  for (dds_return_t i = 0; i < n; ++i)
    if (triggered[i] == 0) woken = true;
  if (woken) dds_set_guardcondition(guard_, false);
  return n > 0;
}

void WaitSet::wake() { dds_set_guardcondition(guard_, true); }

}  // namespace pitwall::dds
