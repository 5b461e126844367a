// The name of each value of an enum, written once, as one table in the
// enum's order: for enums whose values run 0, 1, ..., Last.
//
//   const char* describe(PlanProblem p) {
//     return enum_name<PlanProblem::Invalid>(p, {"ok", "too many waypoints", "beyond the horizon", "invalid"});
//   }
//
// `Last` is the enum's last value: a table with a name too few or too many
// does not compile, nor does one whose enum grew in the middle. (A value
// added after Last is the one case the compiler cannot see; the enums using
// this say so beside their last value.) A value outside the enum reads "?".
#pragma once

#include <cstddef>
#include <type_traits>

namespace pitwall {

template <auto Last, std::size_t N>
requires std::is_enum_v<decltype(Last)>
constexpr const char* enum_name(decltype(Last) value, const char* const (&names)[N]) {
  static_assert(static_cast<std::size_t>(Last) + 1 == N, "enum_name: one name for each value 0..Last");
  const auto i = static_cast<std::size_t>(value);
  return i < N ? names[i] : "?";
}

}  // namespace pitwall
