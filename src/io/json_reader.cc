#include "json_reader.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <memory>
#include <ostream>
#include <string_view>
#include <utility>

#include "groundcal/error.h"
#include "groundcal/output_file.h"

namespace groundcal::internal {
namespace {

bool IsIdentifier(const std::string& key) {
  if (key.empty()) return false;
  const auto first = static_cast<unsigned char>(key[0]);
  if (!std::isalpha(first) && key[0] != '_') return false;
  return std::all_of(key.begin(), key.end(), [](char c) {
    const auto u = static_cast<unsigned char>(c);
    return std::isalnum(u) || c == '_' || c == '-';
  });
}

std::string ElementCount(std::size_t n) {
  return std::to_string(n) + (n == 1 ? " element" : " elements");
}

constexpr std::size_t kNoLimit = std::numeric_limits<std::size_t>::max();

void EmitScalar(const Json& value, std::string* out) {
  if (value.is_number_float() && !std::isfinite(value.get<double>())) {
    throw Error("cannot write the non-finite number " + FormatNumber(value.get<double>()));
  }
  *out += value.dump();
}

// Appends `value` on one line; gives up (returns false) once `out` is longer than `limit`.
bool EmitCompact(const Json& value, std::size_t limit, std::string* out) {
  if (!value.is_structured()) {
    EmitScalar(value, out);
    return out->size() <= limit;
  }
  const bool object = value.is_object();
  *out += object ? '{' : '[';
  bool first = true;
  for (const auto& item : value.items()) {
    if (!first) *out += ", ";
    first = false;
    if (object) {
      *out += Json(item.key()).dump();
      *out += ": ";
    }
    if (!EmitCompact(item.value(), limit, out)) return false;
  }
  *out += object ? '}' : ']';
  return out->size() <= limit;
}

bool HoldsOnlyScalars(const Json& value) {
  return std::none_of(value.begin(), value.end(),
                      [](const Json& element) { return element.is_structured(); });
}

constexpr std::size_t kLineWidth = 100;

// `column` is where the value starts on its line. Scalars, and arrays and objects of scalars, go
// on one line; other arrays and objects too when they fit in kLineWidth.
void EmitPretty(const Json& value, std::size_t indent, std::size_t column, std::string* out) {
  if (!value.is_structured() || value.empty() || HoldsOnlyScalars(value)) {
    EmitCompact(value, kNoLimit, out);
    return;
  }
  std::string compact;
  if (column < kLineWidth && EmitCompact(value, kLineWidth - column, &compact)) {
    *out += compact;
    return;
  }
  const std::string pad(indent + 2, ' ');
  const bool object = value.is_object();
  // An array of small arrays (a list of points) is filled, several to a line.
  if (!object && std::all_of(value.begin(), value.end(), [](const Json& item) {
        return item.is_array() && HoldsOnlyScalars(item);
      })) {
    *out += "[\n" + pad;
    std::size_t col = pad.size();
    bool first_item = true;
    for (const Json& item : value) {
      std::string piece;
      EmitCompact(item, kNoLimit, &piece);
      if (!first_item) {
        if (col + 2 + piece.size() + 1 > kLineWidth) {
          *out += ",\n" + pad;
          col = pad.size();
        } else {
          *out += ", ";
          col += 2;
        }
      }
      first_item = false;
      *out += piece;
      col += piece.size();
    }
    *out += '\n';
    *out += std::string(indent, ' ');
    *out += ']';
    return;
  }
  *out += object ? "{\n" : "[\n";
  bool first = true;
  for (const auto& item : value.items()) {
    if (!first) *out += ",\n";
    first = false;
    *out += pad;
    std::size_t start = pad.size();
    if (object) {
      const std::string key = Json(item.key()).dump() + ": ";
      *out += key;
      start += key.size();
    }
    EmitPretty(item.value(), indent + 2, start, out);
  }
  *out += '\n';
  *out += std::string(indent, ' ');
  *out += object ? '}' : ']';
}

}  // namespace

// ---- paths and messages ----------------------------------------------------------------------

std::string QuoteForMessage(const std::string& text) {
  const auto quote = [](const std::string& piece) {
    return Json(piece).dump(-1, ' ', false, Json::error_handler_t::replace);
  };
  if (text.size() <= kMaxQuotedBytes) return quote(text);
  std::size_t end = kMaxQuotedBytes;
  // Cut before a UTF-8 sequence, not inside it.
  while (end > 0 && (static_cast<unsigned char>(text[end]) & 0xC0) == 0x80) --end;
  return quote(text.substr(0, end)) + "... (" + std::to_string(text.size()) + " bytes)";
}

std::string JsonPathKey(const std::string& parent, const std::string& key) {
  if (key.size() <= kMaxQuotedBytes && IsIdentifier(key)) {
    return parent.empty() ? key : parent + "." + key;
  }
  return parent + "[" + QuoteForMessage(key) + "]";
}

std::string JsonPathIndex(const std::string& parent, std::size_t index) {
  return parent + "[" + std::to_string(index) + "]";
}

std::string DisplayJsonPath(const std::string& path) { return path.empty() ? "(root)" : path; }

std::string JsonErrorMessage(const std::string& source, const std::string& path,
                             const std::string& what) {
  return source + ": " + DisplayJsonPath(path) + ": " + what;
}

std::string DescribeJson(const Json& value) {
  switch (value.type()) {
    case Json::value_t::null:
      return "null";
    case Json::value_t::boolean:
      return value.get<bool>() ? "true" : "false";
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
      return "integer " + value.dump();
    case Json::value_t::number_float:
      return "number " + FormatNumber(value.get<double>());
    case Json::value_t::string:
      return "string " + QuoteForMessage(value.get_ref<const std::string&>());
    case Json::value_t::array:
      return "an array of " + ElementCount(value.size());
    case Json::value_t::object:
      return "an object";
    default:
      return "a binary value";
  }
}

std::string FormatNumber(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return Json(value).dump();
}

// ---- JsonCursor ------------------------------------------------------------------------------

JsonCursor::JsonCursor(const Json& document, std::string source)
    : value_(&document), source_(std::move(source)) {}

JsonCursor::JsonCursor(const Json& value, std::string source, std::string path)
    : value_(&value), source_(std::move(source)), path_(std::move(path)) {}

JsonCursor::JsonCursor(const Json* value, std::string source, std::string path)
    : value_(value), source_(std::move(source)), path_(std::move(path)) {}

void JsonCursor::Fail(const std::string& what) const {
  throw InputError(JsonErrorMessage(source_, path_, what));
}

double JsonCursor::AsNumber() const {
  if (!value_->is_number()) Fail("expected a number, got " + DescribeJson(*value_));
  const double value = value_->get<double>();
  if (!std::isfinite(value)) Fail("expected a finite number, got " + FormatNumber(value));
  return value;
}

double JsonCursor::AsPositiveNumber() const {
  const double value = AsNumber();
  if (!(value > 0.0)) Fail("must be > 0, got " + FormatNumber(value));
  return value;
}

double JsonCursor::AsNonNegativeNumber() const {
  const double value = AsNumber();
  if (value < 0.0) Fail("must be >= 0, got " + FormatNumber(value));
  return value;
}

std::int64_t JsonCursor::AsInt64() const {
  if (value_->is_number_unsigned()) {
    const auto value = value_->get<std::uint64_t>();
    if (value > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
      Fail("integer " + value_->dump() + " is out of range");
    }
    return static_cast<std::int64_t>(value);
  }
  if (value_->is_number_integer()) return value_->get<std::int64_t>();
  if (value_->is_number_float()) {
    const double value = value_->get<double>();
    if (std::isfinite(value) && value == std::floor(value)) {
      Fail("expected an integer (written without fraction or exponent), got " +
           DescribeJson(*value_));
    }
  }
  Fail("expected an integer, got " + DescribeJson(*value_));
}

std::uint64_t JsonCursor::AsUInt64() const {
  if (value_->is_number_unsigned()) return value_->get<std::uint64_t>();
  const std::int64_t value = AsInt64();  // fails on non-integers
  if (value >= 0) return static_cast<std::uint64_t>(value);
  Fail("must be >= 0, got " + std::to_string(value));
}

int JsonCursor::AsInt() const {
  const std::int64_t value = AsInt64();
  if (value < std::numeric_limits<int>::min() || value > std::numeric_limits<int>::max()) {
    Fail("integer " + std::to_string(value) + " is out of range");
  }
  return static_cast<int>(value);
}

int JsonCursor::AsIntInRange(int min, int max) const {
  const int value = AsInt();
  if (value < min || value > max) {
    Fail("must be in [" + std::to_string(min) + ", " + std::to_string(max) + "], got " +
         std::to_string(value));
  }
  return value;
}

bool JsonCursor::AsBool() const {
  if (!value_->is_boolean()) Fail("expected true or false, got " + DescribeJson(*value_));
  return value_->get<bool>();
}

std::string JsonCursor::AsString() const {
  if (!value_->is_string()) Fail("expected a string, got " + DescribeJson(*value_));
  return value_->get<std::string>();
}

std::string JsonCursor::AsNonEmptyString() const {
  std::string value = AsString();
  if (value.empty()) Fail("must not be empty");
  return value;
}

std::vector<JsonCursor> JsonCursor::AsArray(std::size_t min_size, std::size_t max_size) const {
  if (!value_->is_array()) Fail("expected an array, got " + DescribeJson(*value_));
  const std::size_t size = value_->size();
  if (size < min_size || size > max_size) {
    std::string expected;
    if (min_size == max_size) {
      expected = "exactly " + ElementCount(min_size);
    } else if (size < min_size) {
      expected = "at least " + ElementCount(min_size);
    } else {
      expected = "at most " + ElementCount(max_size);
    }
    Fail("expected an array of " + expected + ", got " + std::to_string(size));
  }
  std::vector<JsonCursor> elements;
  elements.reserve(size);
  for (std::size_t i = 0; i < size; ++i) {
    elements.push_back(JsonCursor(&(*value_)[i], source_, JsonPathIndex(path_, i)));
  }
  return elements;
}

std::vector<double> JsonCursor::AsNumbers(std::size_t min_size, std::size_t max_size) const {
  std::vector<double> numbers;
  for (const JsonCursor& element : AsArray(min_size, max_size)) {
    numbers.push_back(element.AsNumber());
  }
  return numbers;
}

JsonCursor JsonCursor::Element(std::size_t index) const {
  if (!value_->is_array()) Fail("expected an array, got " + DescribeJson(*value_));
  if (index >= value_->size()) {
    Fail("expected an array of at least " + ElementCount(index + 1) + ", got " +
         std::to_string(value_->size()));
  }
  return JsonCursor(&(*value_)[index], source_, JsonPathIndex(path_, index));
}

ObjectReader JsonCursor::AsObject() const { return ObjectReader(*this); }

// ---- ObjectReader ----------------------------------------------------------------------------

ObjectReader::ObjectReader(const JsonCursor& object) : cursor_(object) {
  if (!cursor_.json().is_object()) {
    cursor_.Fail("expected an object, got " + DescribeJson(cursor_.json()));
  }
}

const Json* ObjectReader::Find(const std::string& key) const {
  const Json::object_t& object = cursor_.json().get_ref<const Json::object_t&>();
  // ordered_json searches its keys one by one: fine for the few keys of a groundcal object, not
  // for an object with thousands of "x-" keys, which gets an index on first use.
  constexpr std::size_t kLinearSearch = 16;
  if (object.size() <= kLinearSearch) {
    const auto it = cursor_.json().find(key);
    return it == cursor_.json().end() ? nullptr : &*it;
  }
  const auto key_at = [&object](std::size_t i) -> std::string_view {
    return (object.begin() + static_cast<std::ptrdiff_t>(i))->first;
  };
  if (!index_) {
    index_ = std::make_shared<KeyIndex>();
    for (std::size_t i = 0; i < object.size(); ++i) index_->Add(i, key_at);
  }
  const std::optional<std::size_t> i = index_->Find(key, key_at);
  return i ? &(object.begin() + static_cast<std::ptrdiff_t>(*i))->second : nullptr;
}

bool ObjectReader::Has(const std::string& key) const { return Find(key) != nullptr; }

std::string ObjectReader::PathOf(const std::string& key) const {
  return JsonPathKey(cursor_.path(), key);
}

void ObjectReader::FailAt(const std::string& key, const std::string& what) const {
  throw InputError(JsonErrorMessage(cursor_.source(), PathOf(key), what));
}

std::optional<JsonCursor> ObjectReader::Optional(const std::string& key) {
  read_.insert(key);
  const Json* value = Find(key);
  if (value == nullptr) return std::nullopt;
  return JsonCursor(value, cursor_.source(), PathOf(key));
}

JsonCursor ObjectReader::Required(const std::string& key) {
  std::optional<JsonCursor> value = Optional(key);
  if (!value) FailAt(key, "missing required key");
  return *value;
}

std::optional<double> ObjectReader::OptionalNumber(const std::string& key) {
  const std::optional<JsonCursor> value = Optional(key);
  if (!value) return std::nullopt;
  return value->AsNumber();
}

double ObjectReader::NumberOr(const std::string& key, double default_value) {
  return OptionalNumber(key).value_or(default_value);
}

std::optional<int> ObjectReader::OptionalInt(const std::string& key) {
  const std::optional<JsonCursor> value = Optional(key);
  if (!value) return std::nullopt;
  return value->AsInt();
}

std::optional<std::string> ObjectReader::OptionalString(const std::string& key) {
  const std::optional<JsonCursor> value = Optional(key);
  if (!value) return std::nullopt;
  return value->AsString();
}

std::optional<bool> ObjectReader::OptionalBool(const std::string& key) {
  const std::optional<JsonCursor> value = Optional(key);
  if (!value) return std::nullopt;
  return value->AsBool();
}

void ObjectReader::Finish() const {
  for (const auto& member : cursor_.json().get_ref<const Json::object_t&>()) {
    const std::string& key = member.first;
    if (read_.count(key) > 0 || key.rfind("x-", 0) == 0) continue;
    std::string known;
    for (const std::string& name : read_) known += (known.empty() ? "" : ", ") + name;
    FailAt(key,
           "unknown key (known keys here: " + known + "; keys of your own must start with \"x-\")");
  }
}

void WriteTextFile(const std::string& path, const std::string& text) {
  WriteFileAtomically(path, text);
}

// ---- writing ---------------------------------------------------------------------------------

double FiniteForWriting(double value, const std::string& path) {
  if (!std::isfinite(value)) {
    throw Error("cannot write " + DisplayJsonPath(path) + ": the number is " + FormatNumber(value) +
                " (JSON has no NaN or infinity)");
  }
  return value;
}

void EmitJson(const Json& value, std::size_t indent, std::size_t column, std::string* out) {
  try {
    EmitPretty(value, indent, column, out);
  } catch (const nlohmann::json::exception& e) {
    throw Error(std::string("cannot write JSON: ") + e.what());
  }
}

void WriteJson(const Json& document, std::ostream& out) {
  std::string text;
  try {
    EmitPretty(document, 0, 0, &text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(std::string("cannot write JSON: ") + e.what());
  }
  text += '\n';
  out << text;
  out.flush();
  if (!out) throw Error("cannot write JSON: the output stream failed");
}

StreamedJsonRoot::StreamedJsonRoot(Json before, std::string array_key, std::ostream& out)
    : before_(std::move(before)), array_key_(std::move(array_key)), out_(out) {}

std::string StreamedJsonRoot::Prefix() const {
  std::string text = "{\n";
  for (const auto& item : before_.items()) {
    const std::string key = Json(item.key()).dump() + ": ";
    text += std::string(kIndent, ' ') + key;
    EmitJson(item.value(), kIndent, kIndent + key.size(), &text);
    text += ",\n";
  }
  return text + std::string(kIndent, ' ') + Json(array_key_).dump() + ": ";
}

// One element of the array laid out over several lines: the array's elements are indented by 4.
void StreamedJsonRoot::WriteElement(const Json& element, bool first) {
  std::string text = first ? "[\n" : ",\n";
  text += std::string(2 * kIndent, ' ');
  EmitJson(element, 2 * kIndent, 2 * kIndent, &text);
  out_ << text;
}

bool StreamedJsonRoot::HeldFitOnOneLine() const {
  std::string text;
  EmitJson(Json(held_), kIndent, kIndent + Json(array_key_).dump().size() + 2, &text);
  return text.find('\n') == std::string::npos;
}

void StreamedJsonRoot::Add(Json element) {
  if (streaming_) {
    WriteElement(element, /*first=*/false);
  } else {
    held_.push_back(std::move(element));
    if (!HeldFitOnOneLine()) {
      streaming_ = true;
      out_ << Prefix();
      for (std::size_t k = 0; k < held_.size(); ++k) WriteElement(held_[k], k == 0);
      held_.clear();
    }
  }
}

void StreamedJsonRoot::Finish(const Json& after) {
  if (!streaming_) {  // small enough for WriteJson to lay out whole
    Json root = before_;
    root[array_key_] = Json(std::move(held_));
    for (const auto& item : after.items()) root[item.key()] = item.value();
    WriteJson(root, out_);
    return;
  }
  std::string text = "\n" + std::string(kIndent, ' ') + "]";
  for (const auto& item : after.items()) {
    const std::string key = Json(item.key()).dump() + ": ";
    text += ",\n" + std::string(kIndent, ' ') + key;
    EmitJson(item.value(), kIndent, kIndent + key.size(), &text);
  }
  out_ << text << "\n}\n";
  out_.flush();
}

// ---- poses -----------------------------------------------------------------------------------

void ReadFormatAndVersion(ObjectReader& root, const std::string& format, int version) {
  const JsonCursor format_cursor = root.Required("format");
  const std::string actual_format = format_cursor.AsString();
  if (actual_format != format) {
    format_cursor.Fail("expected " + Json(format).dump() + ", got " +
                       DescribeJson(format_cursor.json()));
  }
  const JsonCursor version_cursor = root.Required("version");
  const int actual_version = version_cursor.AsInt();
  if (actual_version != version) {
    version_cursor.Fail("unsupported version " + std::to_string(actual_version) +
                        " (this reader knows version " + std::to_string(version) + ")");
  }
}

GroundPose ReadGroundPose(ObjectReader& object, bool positive_height) {
  GroundPose pose;
  pose.yaw = object.Required("yaw").AsNumber();
  pose.pitch = object.Required("pitch").AsNumber();
  pose.roll = object.Required("roll").AsNumber();
  const JsonCursor height = object.Required("height");
  pose.height = positive_height ? height.AsPositiveNumber() : height.AsNumber();
  pose.lateral = object.Required("lateral").AsNumber();
  pose.x = object.OptionalNumber("x");
  return pose;
}

Json GroundPoseToJson(const GroundPose& pose, const std::string& path) {
  Json json = Json::object();
  json["yaw"] = FiniteForWriting(pose.yaw, JsonPathKey(path, "yaw"));
  json["pitch"] = FiniteForWriting(pose.pitch, JsonPathKey(path, "pitch"));
  json["roll"] = FiniteForWriting(pose.roll, JsonPathKey(path, "roll"));
  json["height"] = FiniteForWriting(pose.height, JsonPathKey(path, "height"));
  json["lateral"] = FiniteForWriting(pose.lateral, JsonPathKey(path, "lateral"));
  if (pose.x) json["x"] = FiniteForWriting(*pose.x, JsonPathKey(path, "x"));
  return json;
}

}  // namespace groundcal::internal
