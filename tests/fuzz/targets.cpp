#include "tests/fuzz/targets.h"

#include <stdexcept>

namespace pitwall::fuzz {

const std::vector<Target>& targets() {
  static const std::vector<Target> all = {
      {"race_config", &race_config},         {"track", &track},
      {"tournament_spec", &tournament_spec}, {"replay", &replay},
      {"replay_view", &replay_view},         {"record", &record},
      {"server_wire", &server_wire},         {"agent_wire", &agent_wire},
  };
  return all;
}

void run(void (*fn)(std::string_view), std::string_view bytes) {
  try {
    fn(bytes);
  } catch (const std::runtime_error&) {
    // A refusal: the decoder's documented answer to bad input.
  }
}

}  // namespace pitwall::fuzz
