// A reader with a key filter (dds::KeyFilter) over real DDS: samples on
// keys outside the filter never reach the reader and never get an
// instance in its cache (a flood of random keys costs the server a count,
// not memory); samples on its keys arrive as before. The writer is a
// child process: Cyclone's instance table is shared by the entities of
// one process, so only then does an instance lookup see the reader alone.
#include <doctest/doctest.h>
#include <dds/dds.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <functional>
#include <optional>
#include <random>
#include <thread>

#include "common/dds.h"
#include "frame.h"
#include "proto/control.pb.h"

using namespace pitwall;

namespace {

constexpr uint32_t kDomain = 151;
constexpr int kRandom = 2000;

// The flood: kRandom controls on random keys (never 1 or 3) with two on
// each of keys 1 and 3 among them.
std::vector<uint32_t> flood_keys() {
  std::mt19937 rng(7);
  std::vector<uint32_t> keys;
  for (int random = 0; random < kRandom;) {
    const uint32_t key = rng();
    if (key == 1 || key == 3) continue;
    keys.push_back(key);
    if (++random % 1000 == 1) keys.insert(keys.end(), {1, 3});
  }
  return keys;
}

// In a child process: writes the flood once `go` says the reader has
// matched it, then keeps its writer (and so the instances it registered)
// until the reader leaves.
struct WriterChild {
  pid_t pid = -1;
  int go = -1;  // write end: one byte when the reader is ready
};

WriterChild start_writer() {
  int fds[2];
  REQUIRE(pipe(fds) == 0);
  const pid_t pid = fork();
  if (pid != 0) {
    close(fds[0]);
    return {pid, fds[1]};
  }
  close(fds[1]);
  dds::Participant client(kDomain, "");
  dds::Writer writer(client, dds::Topic::Control);
  char byte = 0;
  if (read(fds[0], &byte, 1) != 1 || !writer.wait_matched(1, std::chrono::seconds(10))) _exit(2);
  proto::Control c;
  for (auto key : flood_keys()) {
    c.set_kart(key);
    writer.write(key, c);
  }
  writer.wait_for_acks(std::chrono::seconds(5));
  for (int i = 0; i < 200 && writer.matched() > 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  _exit(0);
}

// The reader has matched the child's writer: it may write.
void let_write(dds::Reader& reader, WriterChild& child) {
  REQUIRE(reader.wait_matched(1, std::chrono::seconds(10)));
  const char byte = 1;
  REQUIRE(write(child.go, &byte, 1) == 1);
  close(child.go);
}

// Does `reader` hold an instance for `key`?
bool has_instance(const dds::Reader& reader, uint32_t key) {
  pitwall_Frame f{};
  f.kart = key;
  return dds_lookup_instance(reader.handle(), &f) != DDS_HANDLE_NIL;
}

// Takes until `want` samples arrived or 5 s passed; the keys, in order.
std::vector<uint32_t> take_keys(dds::Reader& reader, size_t want) {
  std::vector<uint32_t> keys;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (keys.size() < want && std::chrono::steady_clock::now() < deadline) {
    reader.take([&](const dds::Sample& s) { keys.push_back(s.kart); });
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // anything more would show now
  reader.take([&](const dds::Sample& s) { keys.push_back(s.kart); });
  return keys;
}

// The random keys of the flood with an instance in `reader`.
size_t random_keys_with_instance(const dds::Reader& reader) {
  size_t n = 0;
  for (auto k : flood_keys()) n += (k != 1 && k != 3 && has_instance(reader, k)) ? 1 : 0;
  return n;
}

bool child_ok(const WriterChild& child) {
  int status = 0;
  return waitpid(child.pid, &status, 0) == child.pid && WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

// A reader on `keys` (nothing: every key) in this process, the flood
// written to it from a child process; `check` looks at the reader.
void against_flood(std::optional<dds::Keys> keys, const std::function<void(dds::Reader&)>& check) {
  auto writer = start_writer();
  {
    dds::Participant server(kDomain, "");
    dds::Reader reader(server, dds::Topic::Control, false, std::move(keys));
    let_write(reader, writer);
    check(reader);
  }
  CHECK(child_ok(writer));
}

}  // namespace

TEST_CASE("a key filter drops samples on other keys before they get an instance, and counts them") {
  against_flood(dds::Keys{{3, 1}, 0}, [](dds::Reader& filtered) {
    const auto keys = take_keys(filtered, 4);
    CHECK(keys == std::vector<uint32_t>{1, 3, 1, 3});
    CHECK(filtered.refused_keys() == kRandom);
    CHECK(has_instance(filtered, 1));
    CHECK(has_instance(filtered, 3));
    CHECK(random_keys_with_instance(filtered) == 0);
  });
}

TEST_CASE("a key filter lets the first `others` other keys through, and no more") {
  against_flood(dds::Keys{{3, 1}, 5}, [](dds::Reader& filtered) {
    const auto keys = take_keys(filtered, 9);
    const auto flood = flood_keys();
    // The first five random keys of the flood, with the kart keys in between.
    CHECK(keys == std::vector<uint32_t>{flood[0], 1, 3, flood[3], flood[4], flood[5], flood[6], 1, 3});
    CHECK(filtered.refused_keys() == kRandom - 5);
    CHECK(random_keys_with_instance(filtered) == 5);
  });
}

TEST_CASE("without a key filter every key arrives and keeps an instance") {
  against_flood(std::nullopt, [](dds::Reader& open) {
    CHECK(take_keys(open, kRandom + 4).size() == kRandom + 4);
    CHECK(open.refused_keys() == 0);
    CHECK(random_keys_with_instance(open) == kRandom);
  });
}
