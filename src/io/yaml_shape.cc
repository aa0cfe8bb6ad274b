#include "yaml_shape.h"

#include <cctype>
#include <cstddef>
#include <cstdio>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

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

// The key that `line` (from its first non-blank character at `first`) starts, "" when it
// starts none: `name:` followed by a blank, a comment or the line's end.
std::string_view KeyOf(std::string_view line, std::size_t first) {
  std::size_t end = first;
  while (end < line.size() && line[end] != ':' && !IsBlank(line[end]) && line[end] != '#' &&
         line[end] != '[' && line[end] != '{' && line[end] != ',') {
    ++end;
  }
  std::size_t colon = end;
  while (colon < line.size() && IsBlank(line[colon])) ++colon;
  if (end == first || colon >= line.size() || line[colon] != ':') return {};
  if (colon + 1 < line.size() && !IsBlank(line[colon + 1]) && line[colon + 1] != '#') return {};
  return line.substr(first, end - first);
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
  // The keys of the mappings open at each indentation (key -> its line), the outermost first:
  // a key twice in one mapping is refused (OpenCV would keep one of them silently).
  std::vector<std::pair<std::size_t, std::map<std::string, std::size_t, std::less<>>>> keys;
  const auto key_at = [&](std::string_view line, std::size_t indent) {
    while (!keys.empty() && keys.back().first > indent) keys.pop_back();
    const std::string_view key = KeyOf(line, indent);
    if (key.empty()) return;
    if (keys.empty() || keys.back().first < indent) keys.push_back({indent, {}});
    const auto [it, inserted] = keys.back().second.emplace(std::string(key), number);
    if (!inserted) {
      throw InputError(path + ": line " + std::to_string(number) + ": the key '" +
                       std::string(key) + "' again (first on line " + std::to_string(it->second) +
                       "): each key is given once");
    }
  };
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
      // A value of the current key: a nested mapping's key, or a list item ("- key: v").
      if (line[first] == '-' && first + 1 < line.size() && IsBlank(line[first + 1])) {
        std::size_t item = first + 1;
        while (item < line.size() && IsBlank(line[item])) ++item;
        while (!keys.empty() && keys.back().first > first) keys.pop_back();
        if (item < line.size()) key_at(line, item);
      } else {
        key_at(line, first);
      }
      continue;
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
    key_at(line, 0);
  }
}

}  // namespace groundcal::internal
