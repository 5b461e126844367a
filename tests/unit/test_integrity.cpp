// Records carry the SHA-256 of their content: a record read back as written
// passes, one edited by hand (any field, one digit) does not.
#include <doctest/doctest.h>
#include <google/protobuf/util/json_util.h>

#include <cmath>

#include "common/integrity.h"
#include "proto/results.pb.h"
#include "proto/tournament.pb.h"

using namespace pitwall;

namespace {

proto::RaceRecord a_record() {
  proto::RaceRecord r;
  r.mutable_race()->set_id("oval-a-b-0");
  r.set_status("finished");
  auto* k = r.mutable_results()->add_karts();
  k->set_kart(1);
  k->set_points(10);
  k->set_finish_time(61.234567890123);
  r.mutable_results()->set_race_time(std::nan(""));
  r.add_teams()->set_points(10);
  return r;
}

// As the writers print them: the tournament's result.json without default
// values (RaceRecord is proto2: a default printed would be present when read
// back), the server's results.json (proto3) with them.
std::string json_of(const google::protobuf::Message& m, bool defaults) {
  google::protobuf::util::JsonPrintOptions opt;
  opt.add_whitespace = true;
  opt.preserve_proto_field_names = true;
  opt.always_print_primitive_fields = defaults;
  std::string out;
  REQUIRE(google::protobuf::util::MessageToJsonString(m, &out, opt).ok());
  return out;
}

}  // namespace

TEST_CASE("SHA-256 of known text") {
  Sha256 sha;
  sha.update("ab");
  sha.update("c");
  CHECK(hex(sha.digest()) == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST_CASE("a sealed record survives the JSON round trip, NaN and all, an edit does not") {
  proto::RaceRecord r = a_record();
  CHECK(seal_problem(r).find("no digest") == 0);
  seal(r);
  CHECK(r.digest().rfind("sha256:", 0) == 0);
  CHECK(seal_problem(r).empty());
  proto::RaceRecord back;
  REQUIRE(google::protobuf::util::JsonStringToMessage(json_of(r, false), &back).ok());
  CHECK(seal_problem(back).empty());
  proto::Results results = r.results(), results_back;
  seal(results);
  REQUIRE(google::protobuf::util::JsonStringToMessage(json_of(results, true), &results_back).ok());
  CHECK(seal_problem(results_back).empty());

  proto::RaceRecord edited = back;
  edited.mutable_results()->mutable_karts(0)->set_points(11);
  CHECK(seal_problem(edited).find("digest mismatch") == 0);
  edited = back;
  edited.mutable_results()->mutable_karts(0)->set_finish_time(61.234567890124);
  CHECK_FALSE(seal_problem(edited).empty());
  edited = back;
  edited.set_status("failed");
  CHECK_FALSE(seal_problem(edited).empty());
}

TEST_CASE("on_damage refuses unless told to accept") {
  CHECK_THROWS_AS(on_damage("x.replay", "truncated replay", false), DamagedFile);
  CHECK_NOTHROW(on_damage("x.replay", "truncated replay", true));
}
