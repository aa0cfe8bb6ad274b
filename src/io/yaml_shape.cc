#include "yaml_shape.h"

#include <cctype>
#include <cstddef>
#include <cstdio>
#include <string>
#include <string_view>

#include "groundcal/error.h"

namespace groundcal::internal {
namespace {

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r'; }

bool StartsKey(char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_'; }

// Whether `line` is `marker` alone, or followed by a space or a comment.
bool IsMarker(std::string_view line, std::string_view marker) {
  return line.substr(0, marker.size()) == marker &&
         (line.size() == marker.size() || IsBlank(line[marker.size()]) ||
          line[marker.size()] == '#');
}

}  // namespace

bool LooksLikeYaml(const std::string& text) {
  for (const char c : text) {
    if (IsBlank(c) || c == '\n') continue;
    return c != '<' && c != '{';
  }
  return true;
}

void CheckYamlIsOneMapping(const std::string& path, const std::string& text) {
  const auto fail = [&](std::size_t line, const std::string& what) {
    throw InputError(path + ": line " + std::to_string(line) + ": " + what +
                     " (a YAML camera file is one mapping whose keys start at column 0)");
  };
  bool in_mapping = false;
  std::size_t number = 0;
  for (std::size_t start = 0; start <= text.size();) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string_view line(text.data() + start, end - start);
    start = end + 1;
    ++number;
    std::size_t first = 0;
    while (first < line.size() && IsBlank(line[first])) ++first;
    if (first == line.size() || line[first] == '#') continue;  // blank or a comment
    if (first > 0) {
      if (!in_mapping) fail(number, "the first entry is indented");
      continue;  // a value of the current key
    }
    if (!in_mapping && line[0] == '%') continue;  // a directive
    if (!in_mapping && IsMarker(line, "---")) continue;
    if (IsMarker(line, "---") || IsMarker(line, "...")) {
      fail(number, "a second YAML document");
    }
    if (!StartsKey(line[0])) {
      const auto byte = static_cast<unsigned char>(line[0]);
      char shown[16];
      std::snprintf(shown, sizeof shown, std::isprint(byte) ? "'%c'" : "byte 0x%02x", byte);
      fail(number, std::string(shown) + " at column 0 does not start a key");
    }
    in_mapping = true;
  }
}

}  // namespace groundcal::internal
