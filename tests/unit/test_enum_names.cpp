// common/enum_names.h: one table of names per enum, in the enum's order.
#include <doctest/doctest.h>

#include <string>

#include "common/dds.h"
#include "common/enum_names.h"

namespace {
enum class Light { Green, Yellow, Red };
const char* light_name(Light l) { return pitwall::enum_name<Light::Red>(l, {"green", "yellow", "red"}); }
}  // namespace

TEST_CASE("enum_name: each value reads its own name, a value outside the enum reads ?") {
  CHECK(std::string(light_name(Light::Green)) == "green");
  CHECK(std::string(light_name(Light::Yellow)) == "yellow");
  CHECK(std::string(light_name(Light::Red)) == "red");
  CHECK(std::string(light_name(static_cast<Light>(3))) == "?");
  static_assert(std::string_view(pitwall::enum_name<Light::Red>(Light::Yellow, {"g", "y", "r"})) == "y");
}

TEST_CASE("topic names are the wire's (README: The message interface), one per topic") {
  using pitwall::dds::Topic;
  CHECK(pitwall::dds::kNumTopics == 7);
  CHECK(std::string(pitwall::dds::topic_name(Topic::State)) == "pitwall_state");
  CHECK(std::string(pitwall::dds::topic_name(Topic::Control)) == "pitwall_control");
  CHECK(std::string(pitwall::dds::topic_name(Topic::Plan)) == "pitwall_plan");
  CHECK(std::string(pitwall::dds::topic_name(Topic::Announce)) == "pitwall_announce");
  CHECK(std::string(pitwall::dds::topic_name(Topic::Results)) == "pitwall_results");
  CHECK(std::string(pitwall::dds::topic_name(Topic::Track)) == "pitwall_track");
  CHECK(std::string(pitwall::dds::topic_name(Topic::Events)) == "pitwall_events");
}
