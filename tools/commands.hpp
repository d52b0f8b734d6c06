#pragma once
// Each subcommand family registers itself on the CLI11 app; qlasim.cpp only wires them together.
// A command's callback throws qlasim::Error on bad input; main() turns it into a message and an
// exit code.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <string>

namespace qlasim::cli {

// For options read into unsigned integers: CLI11 reads "-1" through strtoull, which wraps it to
// 2^64-1. Refuses a negative value (a leading '-'), naming the allowed range ("0..actions-1").
inline CLI::Validator not_negative(const std::string& allowed) {
  return CLI::Validator(
      [allowed](std::string& value) -> std::string {
        const auto first = value.find_first_not_of(" \t");
        if (first != std::string::npos && value[first] == '-') return "is " + value + ", negative; allowed " + allowed;
        return "";
      },
      "");
}

// Refuses a number past 2^64-1 (CLI11 reads it through strtoull, which saturates to 2^64-1).
inline CLI::Validator fits_u64() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        const auto first = value.find_first_not_of(" \t");
        const auto last = value.find_last_not_of(" \t");
        const std::string digits = first == std::string::npos ? "" : value.substr(first, last - first + 1);
        const std::string max = "18446744073709551615";
        const bool plain = !digits.empty() && digits.find_first_not_of("0123456789") == std::string::npos;
        const std::string d = plain ? digits.substr(std::min(digits.find_first_not_of('0'), digits.size() - 1)) : "";
        if (plain && (d.size() > max.size() || (d.size() == max.size() && d > max)))
          return "is " + value + ", out of range; allowed 0..18446744073709551615";
        return "";
      },
      "");
}

// A number in an interval, refused at parse time (a usage error, exit 2) with the interval as the
// learner states it: `open`/`close` are '(' or '[' and ')' or ']' (a round bracket excludes that
// end), `hi_name` names the upper end ("pi") and is then spelt out ("pi = 3.141592653589793").
// --help shows "FLOAT in (0, 1]". NaN is outside every interval. A value that is no number is left
// to CLI11's conversion, which refuses it.
inline CLI::Validator in_interval(char open, double lo, double hi, char close, const std::string& hi_name = "") {
  const auto text = [](double v) {
    char b[32];
    return std::string(b, std::to_chars(b, b + sizeof b, v).ptr);
  };
  const std::string range = std::string(1, open) + text(lo) + ", " + (hi_name.empty() ? text(hi) : hi_name) + close;
  const std::string allowed = range + (hi_name.empty() ? "" : " (" + hi_name + " = " + text(hi) + ")");
  return CLI::Validator(
      [=](std::string& value) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(value.c_str(), &end);
        if (end == value.c_str()) return "";
        const bool above = open == '(' ? v > lo : v >= lo, below = close == ')' ? v < hi : v <= hi;
        return above && below ? "" : "is " + value + ", allowed " + allowed;
      },
      "FLOAT in " + range);
}

// Refuses an empty value (`--phase ""` would otherwise read as the option not given).
inline CLI::Validator not_empty(const std::string& what) {
  return CLI::Validator(
      [what](std::string& value) -> std::string { return value.empty() ? "is empty; give " + what : ""; }, "");
}

void add_info_command(CLI::App& app);
void add_qasm_commands(CLI::App& app);  // run, convert (tools/cmd_qasm.cpp)
void add_compile_commands(CLI::App& app);  // compile, stats (tools/cmd_compile.cpp)
void add_qla_commands(CLI::App& app);      // learn (tools/cmd_qla.cpp)

}  // namespace qlasim::cli
