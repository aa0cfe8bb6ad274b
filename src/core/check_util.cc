#include "check_util.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <string>
#include <system_error>
#include <tuple>

#include "groundcal/dataset.h"
#include "groundcal/error.h"

namespace groundcal::internal {

std::string Quoted(const std::string& text) {
  // Cut before a UTF-8 sequence, not inside it.
  std::size_t end = std::min(text.size(), kMaxQuotedBytes);
  while (end > 0 && end < text.size() && (static_cast<unsigned char>(text[end]) & 0xC0) == 0x80) {
    --end;
  }
  std::string out = "\"";
  for (const char c : text.substr(0, end)) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\b') {
      out += "\\b";
    } else if (c == '\f') {
      out += "\\f";
    } else if (u < 0x20) {
      static const char kHex[] = "0123456789abcdef";
      out += "\\u00";
      out += kHex[u >> 4];
      out += kHex[u & 15];
    } else {
      out += c;
    }
  }
  out += '"';
  if (end < text.size()) out += "... (" + std::to_string(text.size()) + " bytes)";
  return out;
}

std::string FormatDouble(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  std::string out = std::signbit(value) ? "-" : "";
  value = std::abs(value);
  if (value == 0.0) return out + "0.0";
  // The shortest digits that read back exactly, as d.ddde±x.
  char buffer[64];
  const std::to_chars_result r =
      std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::scientific);
  const std::string scientific(buffer, r.ptr);
  const std::size_t e = scientific.find('e');
  std::string digits = scientific.substr(0, e);
  if (digits.size() > 1) digits.erase(1, 1);  // drop the point
  const int exponent = std::atoi(scientific.c_str() + e + 1);
  // nlohmann's format_buffer: k digits, the point after n of them.
  const int k = static_cast<int>(digits.size());
  const int n = exponent + 1;
  if (k <= n && n <= 15) return out + digits + std::string(n - k, '0') + ".0";
  if (0 < n && n <= 15) return out + digits.substr(0, n) + "." + digits.substr(n);
  if (-4 < n && n <= 0) return out + "0." + std::string(-n, '0') + digits;
  std::string mantissa = digits.substr(0, 1);
  if (k > 1) mantissa += "." + digits.substr(1);
  const int shown = n - 1;
  std::string exponent_text = std::to_string(std::abs(shown));
  if (exponent_text.size() < 2) exponent_text = "0" + exponent_text;
  return out + mantissa + "e" + (shown < 0 ? "-" : "+") + exponent_text;
}

std::string FormatPair(const Eigen::Vector2d& pair) {
  return "[" + FormatDouble(pair.x()) + ", " + FormatDouble(pair.y()) + "]";
}

std::string PathKey(const std::string& parent, const char* key) {
  return parent.empty() ? std::string(key) : parent + "." + key;
}

std::string PathIndex(const std::string& parent, std::size_t index) {
  return parent + "[" + std::to_string(index) + "]";
}

void FailInput(const std::string& source, const std::string& path, const std::string& what) {
  throw InputError(source + ": " + (path.empty() ? std::string("(root)") : path) + ": " + what);
}

void CheckFiniteInput(const std::string& source, const std::string& path, double value) {
  if (!std::isfinite(value)) FailInput(source, path, "must be finite, got " + FormatDouble(value));
}

void CheckGroundDistance(const std::string& source, const std::string& path, double value) {
  CheckFiniteInput(source, path, value);
  if (std::abs(value) > kMaxGroundDistance) {
    FailInput(source, path,
              "a ground length of " + FormatDouble(value) + " m is beyond " +
                  FormatDouble(kMaxGroundDistance) +
                  " m, the limit of every ground length (a unit " + "error?)");
  }
}

void CheckMinimumCount(const std::string& source, const std::string& path, std::size_t size,
                       std::size_t min_size) {
  if (size >= min_size) return;
  FailInput(source, path,
            "expected an array of at least " + std::to_string(min_size) +
                (min_size == 1 ? " element" : " elements") + ", got " + std::to_string(size));
}

void CheckGroundPose(const std::string& source, const std::string& path, const GroundPose& pose) {
  for (const auto& [key, value, limit] :
       {std::tuple<const char*, double, double>{"yaw", pose.yaw, kMaxPoseAngle},
        {"pitch", pose.pitch, kMaxPosePitch},
        {"roll", pose.roll, kMaxPoseAngle}}) {
    CheckFiniteInput(source, PathKey(path, key), value);
    if (std::abs(value) > limit) {
      FailInput(source, PathKey(path, key),
                "must be within [-" + FormatDouble(limit) + ", " + FormatDouble(limit) +
                    "] deg, got " + FormatDouble(value) +
                    (limit == kMaxPosePitch ? " (pitch is the optical axis's elevation)"
                                            : " (angles are in degrees)"));
    }
  }
  CheckGroundDistance(source, PathKey(path, "height"), pose.height);
  if (!(pose.height > 0.0)) {
    FailInput(source, PathKey(path, "height"), "must be > 0, got " + FormatDouble(pose.height));
  }
  CheckGroundDistance(source, PathKey(path, "lateral"), pose.lateral);
  if (pose.x) CheckGroundDistance(source, PathKey(path, "x"), *pose.x);
}

}  // namespace groundcal::internal
