// Small helpers for the hand-written SVG pictures (race renderer, tournament
// charts).
#pragma once

#include <cstdio>
#include <string>

namespace pitwall::svg {

// Text content or attribute value with XML's special characters escaped.
inline std::string escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '&')
      o += "&amp;";
    else if (c == '"')
      o += "&quot;";
    else
      o += c;
  }
  return o;
}

// A number with a fixed count of decimals.
inline std::string num(double v, int decimals = 1) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

}  // namespace pitwall::svg
