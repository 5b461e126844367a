// The fuzz targets: one function per decoder of outside input, each taking
// any bytes. A decoder may refuse its input with the error it documents (a
// std::runtime_error: ConfigError, TrackError, TextProtoError, DamagedFile);
// anything else is a finding: a crash, a sanitizer report, another exception
// (bad_alloc, out_of_range, ...), a hang. The libFuzzer executables
// (tests/fuzz/main.cpp, built with -DPITWALL_FUZZ=ON) and the normal build's
// unit test of the committed inputs (tests/unit/test_fuzz_inputs.cpp) call
// the same functions through run().
#pragma once

#include <string_view>
#include <vector>

namespace pitwall::fuzz {

// Text-format files people write.
void race_config(std::string_view bytes);      // a race config: parse, validate, derived values
void track(std::string_view bytes);            // a track: parse, build the model, query it
void tournament_spec(std::string_view bytes);  // a spec: parse, range check, normalise, schedule
// Files the tools read back.
void replay(std::string_view bytes);       // a replay: records, header texts, the plan metric
void replay_view(std::string_view bytes);  // a replay into pitwall-view's frames (track built)
void record(std::string_view bytes);       // a result.json / results.json: parse, digest, report
// Wire messages (the payload of a DDS sample and its envelope key), as the
// server and the agents decode and check them, without DDS.
void server_wire(std::string_view bytes);  // samples: control, announce, plan, tick steps
void agent_wire(std::string_view bytes);   // a state message into an agent's control loop

struct Target {
  const char* name;
  void (*fn)(std::string_view);
};
const std::vector<Target>& targets();

// Calls `fn` on `bytes`; a documented refusal (std::runtime_error) is an
// answer, anything else propagates (the fuzzer reports it).
void run(void (*fn)(std::string_view), std::string_view bytes);

}  // namespace pitwall::fuzz
