// Parameter tables (agents/parts/params.h): declared keys only, defaults
// read from the table, exactly.
#include <doctest/doctest.h>

#include <stdexcept>

#include "agents/parts/params.h"
#include "common/config.h"

using namespace pitwall;

namespace {

const PartSpec& tracker() {
  static const PartSpec part{"tracker",
                             "test",
                             "a tracker",
                             {{"lane", "grid lane", "lane id"},
                              {"gain", "0.5", "a gain"},
                              {"bad", "1", "set to text below"},
                              {"steps", "3", "a count"},
                              {"wear", num(1e-5), "a small default"}}};
  return part;
}
const PartSpec& reflex() {
  static const PartSpec part{"reflex", "other", "a reflex", {{"stuck_s", "1", "seconds"}}};
  return part;
}

google::protobuf::Map<std::string, std::string> values(std::initializer_list<std::pair<std::string, std::string>> kv) {
  google::protobuf::Map<std::string, std::string> m;
  for (const auto& [k, v] : kv) m[k] = v;
  return m;
}

}  // namespace

TEST_CASE("params: typed, defaults from the table, a misspelt key is an error") {
  const Params p(values({{"lane", "2"}, {"bad", "fast"}, {"stuck_s", "0"}}), "karts[0]", {&tracker(), &reflex()});
  CHECK(p.integer("lane", -1) == 2);
  CHECK(p.number("gain") == 0.5);  // the table's default
  CHECK(p.integer("steps") == 3);
  CHECK(p.number("wear") == 1e-5);  // num() reads back exactly
  CHECK(p.number("stuck_s") == 0.0);
  CHECK_THROWS_WITH_AS(p.number("bad"), "karts[0]: params[\"bad\"]: 'fast' is not a number", ConfigError);
  // A part reading a key it did not declare is a programming error.
  CHECK_THROWS_AS(p.number("absent", 3.25), std::logic_error);
  CHECK_THROWS_WITH_AS(Params(values({{"lnae", "1"}, {"lane", "1"}}), "karts[0]", {&tracker()}),
                       "karts[0]: unknown parameter(s): lnae", ConfigError);
  // A key of a part the controller is not built from is unknown too.
  CHECK_THROWS_AS(Params(values({{"stuck_s", "1"}}), "karts[0]", {&tracker()}), ConfigError);
  CHECK_THROWS_AS(Params(values({}), "karts[0]", {&tracker(), &tracker()}), std::logic_error);
}

TEST_CASE("num: the shortest text that reads back as the value") {
  for (double v : {0.85, 0.1, 1e-5, 20000.0, 1048576.0, 0.25, 2.0 / 3.0}) {
    CAPTURE(v);
    CHECK(std::stod(num(v)) == v);
  }
  CHECK(num(0.85) == "0.85");
  CHECK(num(20000.0) == "20000");
}

TEST_CASE("describe: a part's table, one line a parameter") {
  const std::string d = describe(reflex());
  CHECK(d.find("reflex other: a reflex") != std::string::npos);
  CHECK(d.find("stuck_s") != std::string::npos);
  CHECK(d.find("seconds") != std::string::npos);
}
