// Tournament tables and charts: markdown, CSV, JSON (protobuf JSON mapping of
// TournamentReport) and one hand-written SVG bar chart per track.
#pragma once

#include <string>

#include "proto/tournament.pb.h"

namespace pitwall::tournament {

// "controller | races | wins | ties | 1st places | points/race | collisions |
// lane changes | safety | lane dist | vel diff"; lane dist and vel diff are
// empty for teams without plan metrics, marked * when against the shadow
// planner. The CSV's plan_source says "plans", "shadow" or nothing.
std::string markdown_table(const google::protobuf::RepeatedPtrField<proto::ControllerRow>& rows);
// Head to head as a matrix: rows and columns the teams of `rows` (in that
// order, then any others), a cell "W-L-T" of the row team against the column
// team, empty when they never met.
std::string head_to_head_markdown(const google::protobuf::RepeatedPtrField<proto::HeadToHead>& pairs,
                                  const google::protobuf::RepeatedPtrField<proto::ControllerRow>& rows);
std::string report_markdown(const proto::TournamentReport& report);
// One line per row, the first column the track ("all" for the overall rows).
std::string report_csv(const proto::TournamentReport& report);
std::string report_json(const proto::TournamentReport& report);
proto::TournamentReport parse_report_json(const std::string& json);  // throws
// Bar charts of team points per race, wins (and ties) and safety per team on one track.
std::string track_chart_svg(const proto::TrackReport& track);
// Writes report.md, report.csv, report.json and chart-<track>.svg into `dir` (atomically).
void write_report(const proto::TournamentReport& report, const std::string& dir);

// Writes `text` to `path` through `path`.tmp + rename (never a half file).
void write_atomically(const std::string& path, const std::string& text);

}  // namespace pitwall::tournament
