// Numeric checks for the command line's options. CLI11's own let NaN through a range (every
// comparison with NaN is false) and print the open bound as 309 digits; these refuse NaN and
// infinities and say in words what is expected: "--h: expected a finite number > 0, found 0".
#pragma once
#include <CLI/CLI.hpp>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace app {

// A number in [lo, hi] (open at lo when open_lo); `expect` is the message's "expected …".
inline CLI::Validator number_in(double lo, double hi, bool open_lo, const std::string& expect) {
  return CLI::Validator(
      [=](std::string& s) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(s.c_str(), &end);
        const std::string found = s.size() > 32 ? s.substr(0, 32) + "…" : s;
        if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v))
          return "expected " + expect + ", found '" + found + "'";
        if (v < lo || v > hi || (open_lo && v == lo)) return "expected " + expect + ", found " + found;
        return std::string();
      },
      expect);
}
inline CLI::Validator positive() { return number_in(0, DBL_MAX, true, "a finite number > 0"); }
inline CLI::Validator non_negative() { return number_in(0, DBL_MAX, false, "a finite number >= 0"); }
inline CLI::Validator in_range(double lo, double hi) {
  char b[80];
  std::snprintf(b, sizeof b, "a number in [%g, %g]", lo, hi);
  return number_in(lo, hi, false, b);
}

}  // namespace app
