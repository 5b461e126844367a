// Cyclone DDS transport (C API) for pitwall: every topic carries the keyed
// envelope pitwall::Frame {kart, seq, payload} whose payload is a serialized
// protobuf message. RAII wrappers for participant, writers, readers, waitsets.
#pragma once

#include <dds/dds.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <google/protobuf/message_lite.h>

#include "common/dds_security.h"
#include "common/log.h"

namespace pitwall::dds {

enum class Topic {
  State,     // server -> agents: WorldState; best-effort keep-last 1 (reliable in lockstep)
  Control,   // agents -> server: Control; reliable, keep-last 4 per kart; writers: automatic liveliness,
             // lease kLivelinessLease (the server's reader accepts any lease)
  Plan,      // agents -> server/viewers: Plan; reliable, keep-last 8 per kart
  Announce,  // agents -> server: Announce; reliable, transient-local, keep-last 1 per kart
  Results,   // server -> anyone: Results; reliable, transient-local, keep-last 1
  Track,     // server -> anyone: TrackInfo; reliable, transient-local, keep-last 1
  Events,    // server -> anyone: Event, one per sample; reliable, transient-local, writer keep-last 4096 per
             // kart, readers keep all
};
constexpr Topic kLastTopic = Topic::Events;  // keep it the last value
constexpr int kNumTopics = static_cast<int>(kLastTopic) + 1;

// The liveliness lease of every control writer (automatic liveliness: the
// DDS library asserts it while the process runs). The server sees a dead
// agent's writer lose its liveliness within this time.
constexpr std::chrono::milliseconds kLivelinessLease{500};

// A DDS participant's GUID (the same for all its endpoints).
using Guid = std::array<uint8_t, 16>;

const char* topic_name(Topic t);
// Control, plan and announce: written by the karts' agents (with a keystore,
// each in its kart's partition, common/dds_security.h).
bool is_kart_topic(Topic t);

// The default Cyclone configuration: loopback only, unicast discovery with
// room for 100 processes on a host (participant indices 0..99: a 64-kart race
// is 65; Cyclone allows indices below 120, which keeps each domain's ports
// apart from the next one's).
std::string loopback_config();

// The configuration for a network interface, for races across hosts:
// `interface` is a name or an address; with no `peers` discovery is by
// multicast, with peers (addresses, comma or space separated) it is unicast
// to them and multicast is off (networks without multicast).
std::string interface_config(const std::string& interface, const std::string& peers);

// interface_config($PITWALL_DDS_INTERFACE, $PITWALL_DDS_PEERS) when
// PITWALL_DDS_INTERFACE is set, else loopback_config().
std::string default_config();

// A participant on one domain. `cyclone_config` is Cyclone XML; empty means
// $CYCLONEDDS_URI when set, otherwise default_config(). With a secured
// identity, DDS Security (common/dds_security.h) and the kart partitions.
class Participant {
 public:
  Participant(uint32_t domain, const std::string& cyclone_config, const Identity& identity = {});
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  dds_entity_t handle() const { return participant_; }
  dds_entity_t topic(Topic t);
  uint32_t domain() const { return domain_id_; }
  const Identity& identity() const { return identity_; }
  // Where a writer / reader of topic t goes: the participant itself, or with
  // a keystore a publisher in its kart's partition / a subscriber of every
  // kart's partition (kart topics).
  dds_entity_t publisher(Topic t);
  dds_entity_t subscriber(Topic t);

 private:
  uint32_t domain_id_;
  Identity identity_;
  dds_entity_t domain_ = 0;
  dds_entity_t participant_ = 0;
  dds_entity_t kart_publisher_ = 0, kart_subscriber_ = 0;
  dds_entity_t topics_[kNumTopics] = {};
};

// QoS choices per topic; `reliable_state` selects reliable state (lockstep).
struct TopicQos {
  bool reliable = true;
  bool transient_local = false;
  int depth = 1;                 // keep-last depth per kart (writers; readers unless keep_all_reader)
  bool keep_all_reader = false;  // readers keep every sample until taken (events: a slow reader loses none)
  bool lease = false;            // writers: automatic liveliness with kLivelinessLease
  static TopicQos for_topic(Topic t, bool reliable_state);
};

class Writer {
 public:
  Writer(Participant& p, Topic t, bool reliable_state = false);
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Serializes `msg` into the envelope and writes it. Thread-safe.
  bool write(uint32_t kart, const google::protobuf::MessageLite& msg);
  // Writes raw bytes as the payload (for tools that test bad input).
  bool write_raw(uint32_t kart, std::string_view payload);
  // Sends what batched writes hold (dds_write_set_batch).
  void flush();
  int matched() const;
  bool wait_matched(int count, std::chrono::milliseconds timeout) const;
  // The participants of the matched readers.
  std::vector<Guid> matched_participants() const;
  // Until every matched reliable reader has acknowledged what was written
  // (true), or the timeout (false). Immediate for best-effort writers.
  bool wait_for_acks(std::chrono::milliseconds timeout) const;

 private:
  bool send(uint32_t kart);  // buffer_ as the payload; mutex_ held
  dds_entity_t writer_ = 0;
  std::mutex mutex_;
  std::string buffer_;
  uint64_t seq_ = 0;
};

// A sample handed to take() callbacks: the envelope key and the payload
// bytes (valid during the callback only).
struct Sample {
  uint32_t kart = 0;
  uint64_t seq = 0;
  dds_instance_handle_t writer = 0;  // the publication handle of its writer
  const uint8_t* data = nullptr;
  uint32_t size = 0;
  bool parse(google::protobuf::MessageLite& msg) const { return msg.ParseFromArray(data, static_cast<int>(size)); }
};

// The envelope keys a reader takes: a race's karts, and the first
// `others` other keys it meets (so that the server can answer those).
// Cyclone drops a sample on any further key as it arrives, before the
// reader's cache would give the key an instance: a flood of random keys
// costs a count, never memory. `accepts` runs on Cyclone's receive threads.
struct Keys {
  std::vector<uint32_t> keys;
  size_t others = 0;
};

class KeyFilter {
 public:
  explicit KeyFilter(Keys keys);
  bool accepts(uint32_t key);  // counts what it refuses
  uint64_t refused() const { return refused_.load(); }

 private:
  std::vector<uint32_t> keys_;  // sorted
  size_t max_others_;
  std::mutex others_mutex_;
  std::vector<uint32_t> others_;  // others_mutex_
  std::atomic<uint64_t> refused_{0};
};

// A matched writer's liveliness changed (listener, on a DDS thread): `alive`
// false when it lost its liveliness or went away (unmatched).
class Reader;
using OnLiveliness = std::function<void(Reader& reader, dds_instance_handle_t writer, bool alive)>;

class Reader {
 public:
  using OnData = std::function<void(Reader&)>;
  // `keys`: take only samples on these keys (KeyFilter); the others are
  // counted in refused_keys(). Nothing: every key.
  Reader(Participant& p, Topic t, bool reliable_state = false, std::optional<Keys> keys = std::nullopt);
  // With a listener: `on_data` runs on Cyclone's receive thread whenever data
  // arrives (one wake-up less than a waitset); it should take() the samples.
  // Calls are serialised; the destructor waits for a running call.
  Reader(Participant& p, Topic t, bool reliable_state, OnData on_data);
  // With a data listener and a liveliness listener (matched writers gaining
  // or losing liveliness, writers unmatched).
  Reader(Participant& p, Topic t, OnData on_data, OnLiveliness on_liveliness, std::optional<Keys> keys = std::nullopt);
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  // Takes every available sample (loaned, no copy); returns how many.
  size_t take(const std::function<void(const Sample&)>& on_sample);
  // At most `max` samples (bounded work per call); returns how many.
  size_t take(const std::function<void(const Sample&)>& on_sample, size_t max);
  int matched() const;
  bool wait_matched(int count, std::chrono::milliseconds timeout) const;
  // The participant of a matched writer (nothing once it is unmatched).
  std::optional<Guid> writer_participant(dds_instance_handle_t writer) const;
  // The handles of the matched writers.
  std::vector<dds_instance_handle_t> matched_writers() const;
  dds_entity_t handle() const { return reader_; }
  // With a keystore, on a kart topic: samples dropped because their key is
  // not the kart of their writer's partition (identity).
  uint64_t foreign() const { return foreign_.load(); }
  // Samples on keys outside `keys` (none without keys).
  uint64_t refused_keys() const { return keys_ ? keys_->refused() : 0; }

 private:
  // Secured kart topics: is this sample's key its writer's kart? (counted
  // and logged when not).
  bool from_its_kart(const Sample& s);
  void init_partitioned(Participant& p, Topic t);
  // The topic entity to read `t` from: the participant's, or with `keys` a
  // filtered one of this reader's own.
  dds_entity_t topic_for(Participant& p, Topic t, std::optional<Keys> keys);
  std::optional<uint32_t> writer_kart(dds_instance_handle_t writer);
  static void on_data_available(dds_entity_t reader, void* arg);
  static void on_liveliness_changed(dds_entity_t reader, const dds_liveliness_changed_status_t status, void* arg);
  static void on_subscription_matched(dds_entity_t reader, const dds_subscription_matched_status_t status, void* arg);
  std::unique_ptr<KeyFilter> keys_;
  dds_entity_t filtered_topic_ = 0;  // with keys_; deleted after reader_
  std::atomic<dds_entity_t> reader_{0};
  OnData on_data_;
  OnLiveliness on_liveliness_;
  bool partitioned_ = false;
  const char* topic_ = "";
  std::atomic<uint64_t> foreign_{0};
  std::mutex kart_mutex_;
  std::vector<std::pair<dds_instance_handle_t, std::optional<uint32_t>>> writer_karts_;  // kart_mutex_
  RateLimit refuse_log_{10, 10000};                                                      // kart_mutex_
};

// Waits for data on any attached reader, or a wake() from another thread.
class WaitSet {
 public:
  explicit WaitSet(Participant& p);
  ~WaitSet();
  WaitSet(const WaitSet&) = delete;
  WaitSet& operator=(const WaitSet&) = delete;
  void attach(const Reader& r);
  // True when something is available (or woken); false on timeout.
  bool wait(std::chrono::microseconds timeout);
  void wake();

 private:
  dds_entity_t waitset_ = 0;
  dds_entity_t guard_ = 0;
  std::vector<dds_entity_t> conditions_;
};

}  // namespace pitwall::dds
