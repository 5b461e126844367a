// Tracks written as protobuf text for the track tests (test_track.cpp,
// test_track_author.cpp): parsing, the loader's error message, and a box
// with a notch whose depth decides whether two parts come too close.
#pragma once

#include <doctest/doctest.h>
#include <google/protobuf/text_format.h>

#include <string>

#include "common/track.h"

namespace pitwall::test {

inline proto::Track parse_track(const std::string& text) {
  proto::Track spec;
  google::protobuf::TextFormat::Parser parser;
  parser.AllowPartialMessage(true);
  REQUIRE(parser.ParseFromString(text, &spec));
  return spec;
}

// The message of the TrackError thrown by Track::from_proto(text), or "" if none.
inline std::string track_error(const std::string& text) {
  try {
    Track::from_proto(parse_track(text));
  } catch (const TrackError& e) {
    return e.what();
  }
  return "";
}

inline bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// A CCW box 100 x 60 (the first straight along y = 0 from x = 10) with a
// notch from the top: a straight of `depth` metres down, a hairpin of radius
// 10 and back up. The hairpin's centre line comes down to y = 40 - depth:
// at depth 35 its walls overlap the first straight's.
inline std::string notch_track(const std::string& depth) {
  return R"(name: "notch"
start_x: 10
segments { straight { length: 90 } }
segments { arc { radius: 10 angle_deg: 90 } }
segments { straight { length: 40 } }
segments { arc { radius: 10 angle_deg: 90 } }
segments { straight { length: 20 } }
segments { arc { radius: 10 angle_deg: 90 } }
segments { straight { length: )" +
         depth + R"( } }
segments { arc { radius: 10 angle_deg: -180 } }
segments { straight { length: )" +
         depth + R"( } }
segments { arc { radius: 10 angle_deg: 90 } }
segments { straight { length: 30 } }
segments { arc { radius: 10 angle_deg: 90 } }
segments { straight { length: 40 } }
segments { arc { radius: 10 angle_deg: 90 } }
)";
}

}  // namespace pitwall::test
