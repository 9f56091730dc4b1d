#pragma once

// Small string helpers over std::string_view.
//
// Debian 12's abseil is built without ABSL_USES_STD_STRING_VIEW, so
// absl::string_view is a class of its own that std::string_view does not
// convert to: absl::StrCat, StrSplit, AsciiStrToLower etc. do not accept
// std::string_view arguments. vantage therefore formats with fmt (shipped with
// spdlog) and keeps these few helpers here. absl::Status is still used; pass
// it std::string messages.

#include <fmt/format.h>

#include <cstdint>
#include <iterator>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

// fmt cannot format absl::string_view (a distinct class here, see above) or
// absl::Status on its own.
template <>
struct fmt::formatter<absl::string_view> : fmt::formatter<std::string_view> {
  template <typename Ctx>
  auto format(absl::string_view s, Ctx& ctx) const {
    return fmt::formatter<std::string_view>::format(
        std::string_view(s.data(), s.size()), ctx);
  }
};
template <>
struct fmt::formatter<absl::Status> : fmt::formatter<std::string_view> {
  template <typename Ctx>
  auto format(const absl::Status& s, Ctx& ctx) const {
    return fmt::formatter<std::string_view>::format(s.ToString(), ctx);
  }
};

namespace vantage {

// Concatenates the `{}` formatting of each argument (numbers in their
// shortest round-trip form).
template <typename... Args>
std::string StrCat(const Args&... args) {
  std::string out;
  (fmt::format_to(std::back_inserter(out), "{}", args), ...);
  return out;
}

std::string_view StripWhitespace(std::string_view s);
std::string ToLower(std::string_view s);
std::string ToUpper(std::string_view s);
bool EqualsIgnoreCase(std::string_view a, std::string_view b);
bool StartsWithIgnoreCase(std::string_view s, std::string_view prefix);
// The words of `s` separated by runs of spaces and tabs; none for a blank
// line. Views into `s`.
std::vector<std::string_view> SplitWhitespace(std::string_view s);
// Splits on every `sep`; "a,,b" gives {"a", "", "b"}, "" gives {""}.
std::vector<std::string_view> Split(std::string_view s, char sep);
// The whole of `s` as a base-10 integer, or nullopt.
std::optional<int64_t> ParseInt(std::string_view s);
// The whole of `s` (surrounding spaces allowed) as a finite double, or
// nullopt. Rejects nan, inf and trailing garbage.
std::optional<double> ParseFiniteDouble(std::string_view s);
// `s` safe for a log line: control and non-ASCII bytes as \xNN, quotes and
// backslashes escaped, cut to `max_len` bytes (then "...").
std::string EscapeForLog(std::string_view s, size_t max_len = 200);

}  // namespace vantage
