// Strict, path-aware reading (and careful writing) of JSON files. Internal to the library.
//
// Every reader of a groundcal file (datasets, results, the simulator's scenarios) uses this
// helper so that all of them refuse bad input the same way: every error is an InputError with
// the message
//
//   <source>: <json path>: <what is wrong>
//
// where the JSON path is written as `frames[3].lines[1].points[7]` (keys that are not plain
// identifiers are quoted: `frames[0]["my key"]`; the document itself is `(root)`).
//
// Typical use:
//
//   const internal::Json document = internal::ParseJson(in, source);  // syntax, duplicate keys
//   internal::ObjectReader root(internal::JsonCursor(document, source));
//   const int seed = root.Required("seed").AsInt();                 // "seed: missing ..."
//   const double speed = root.NumberOr("speed", 10.0);              // optional with default
//   for (const internal::JsonCursor& item : root.Required("items").AsArray(1)) {
//     internal::ObjectReader object(item);                          // "items[2]: expected ..."
//     const std::string name = object.Required("name").AsNonEmptyString();
//     if (name == "bad") object.Required("name").Fail("must not be \"bad\"");
//     object.Finish();  // refuses keys that were not read, unless they start with "x-"
//   }
//   root.Finish();
//
// Values are never converted silently: an integer field refuses 1.5 and 1.0 (write 1), a
// number field takes integers and floats but refuses strings such as "NaN", and null is not
// "absent". JSON cannot hold NaN or infinity, and numbers that overflow a double (1e400) are
// refused while parsing, so every number that reaches the caller is finite.
//
// Limits: every reader goes through ParseJson, whose resources are bounded whatever the input:
//   - nesting deeper than kMaxJsonDepth (64) levels is refused at the first level past it;
//   - a key, string or number longer than kMaxJsonTokenBytes (1 MiB, counted as written in the
//     file, escapes included) is refused as soon as the parser is that far into it, and so is a
//     run of whitespace and punctuation as long without a value in it;
//   - an input longer than kMaxJsonBytes (2 GiB) is refused: a regular file before it is read,
//     a stream (a FIFO, `<(...)`, /dev/stdin) when it gets there; parsing reads the stream as it
//     goes and stops at the first error, so /dev/zero is refused at its first byte;
//   - the memory used is linear in the input (see ParseJson) and the time linear in the number
//     of values and keys, duplicate check included;
//   - messages quote at most kMaxQuotedBytes (60) bytes of a key or string: `"abc..."... (N
//     bytes)`.
#pragma once

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <functional>
#include <iosfwd>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "../core/check_util.h"
#include "groundcal/pose.h"

namespace groundcal::internal {

// Objects keep the order of their keys, so that files are written in a readable order and
// errors about unknown keys come in the order of the file.
using Json = nlohmann::ordered_json;

// ---- paths and messages ----------------------------------------------------------------------

// Messages quote at most kMaxQuotedBytes (check_util.h, shared with the checks' Quoted) bytes of
// a key or string. `text` quoted as a JSON string, or, when longer than kMaxQuotedBytes, its first
// bytes (cut before a UTF-8 sequence) and its length: `"abc...xyz"... (104857600 bytes)`.
std::string QuoteForMessage(const std::string& text);
// `parent.key` (or `parent["key"]` for keys that are not identifiers or are longer than
// kMaxQuotedBytes, quoted by QuoteForMessage); `key` for the root "".
std::string JsonPathKey(const std::string& parent, const std::string& key);
// `parent[index]`.
std::string JsonPathIndex(const std::string& parent, std::size_t index);
// "(root)" for the root's empty path, otherwise the path itself.
std::string DisplayJsonPath(const std::string& path);
// "<source>: <path>: <what>".
std::string JsonErrorMessage(const std::string& source, const std::string& path,
                             const std::string& what);
// A short description of a value for messages: `string "NaN"`, `number 1.5`, `an array`, ...
// (strings quoted by QuoteForMessage).
std::string DescribeJson(const Json& value);
// The shortest decimal form of a double that reads back exactly ("0.1", "1e-300", "nan").
std::string FormatNumber(double value);

// ---- parsing ---------------------------------------------------------------------------------

// Objects and arrays nested deeper than this are refused as soon as the parser reaches them
// (a dataset nests 7 levels; `x-` extensions may nest a little more).
constexpr std::size_t kMaxJsonDepth = 64;
// Keys, strings and numbers longer than this, in bytes as written in the file (an escape such as
// \u00e9 counts its 6 bytes), are refused when the parser reaches the first byte past it. Ids,
// names and `x-` notes are far shorter (and a double needs 17 digits); the limit keeps a hostile
// key or number from costing memory, time and messages. So is a longer run of whitespace and
// punctuation without a value (a string, number, true, false or null) in it, which nlohmann's
// lexer keeps whole: 1 MiB of spaces after the document, or `[[],[],...]`.
constexpr std::size_t kMaxJsonTokenBytes = std::size_t{1} << 20;  // 1 MiB
// Inputs longer than this are refused. A dataset takes about 1.2 kB per frame, so the 10^6
// frames of the largest recordings planned (issue #14) make about 1.2 GB: 2 GiB leaves room for
// longer lines, while an endless stream (a FIFO, a device) is stopped after at most 2 GiB. This
// bounds the input, not the memory: a document near the limit needs several times its size in
// memory (see ParseJson), and where that is not there the reader fails with std::bad_alloc
// (which the command line reports as "out of memory", exit 3; ScopedJsonRelease below).
constexpr std::uint64_t kMaxJsonBytes = std::uint64_t{2} << 30;  // 2 GiB

// The limits of one parse. The defaults are the constants above; tests use small ones.
struct JsonLimits {
  std::uint64_t max_bytes = kMaxJsonBytes;
  std::size_t max_token_bytes = kMaxJsonTokenBytes;
};

// Parses one JSON document (RFC 8259: no comments, nothing after the document). Throws
// InputError on invalid syntax, truncated input, invalid UTF-8, numbers that overflow a double,
// duplicate keys in an object and input past the limits above; the message gives the path where
// it happened and the line and column:
// `<source>: frames[2].lines: invalid JSON at line 40, column 1: unexpected end of input`,
// `<source>: frames[0].id: a string longer than 1048576 bytes (1 MiB, the limit for keys,
// strings and numbers) at line 9, column 13`. The document costs, in peak memory per byte of
// input, about 3.3 for a dataset as groundcal writes it and 8 for one without whitespace (each
// number, each point is a 16-byte nlohmann value, a point's array one more allocation), and at
// most about 24 for hostile shapes (`[[0],[0],...]`: 4 bytes of text per array of one number).
Json ParseJson(const std::string& text, const std::string& source);
// The same for a stream, read in chunks as the parser goes: it stops at the first error or at
// the end of the document (after checking that only whitespace follows).
Json ParseJson(std::istream& in, const std::string& source);
// The same with other limits (for tests).
Json ParseJson(std::istream& in, const std::string& source, const JsonLimits& limits);

// Each element of the root object's array `array_key` (a dataset's "frames"), handed over as
// soon as it is complete, with its index, and then freed: the document returned holds that
// array empty. A file's long array then costs the memory of one element at a time instead of
// the whole document's (about 3.3 bytes per byte of text); `each` may keep what it needs. Only
// the array of that key in the root object is taken so; anything else as ParseJson.
using JsonElementConsumer = std::function<void(std::size_t index, Json& element)>;
Json ParseJson(std::istream& in, const std::string& source, const std::string& array_key,
               const JsonElementConsumer& each);
// The same, with `start` called once as that array opens, before its first element, with the
// root object's members before it (a copy: an object, usually small): a reader of a dataset's
// header, which a file gives before its frames, can then take each frame as it comes.
using JsonArrayStart = std::function<void(const Json& members_before)>;
Json ParseJson(std::istream& in, const std::string& source, const std::string& array_key,
               const JsonArrayStart& start, const JsonElementConsumer& each);

// Frees `value`'s arrays and objects from the leaves up, allocating nothing. nlohmann's own
// destructor moves the children of a wide array into a vector as long as the array: when memory
// has run out (std::bad_alloc while reading or converting a large document), that allocation
// throws in a noexcept destructor and the program ends in std::terminate. Recursive: for parsed
// documents, whose nesting ParseJson bounds (kMaxJsonDepth).
void ReleaseWithoutAllocating(Json& value) noexcept;

// Releases a parsed document when the reader leaves its scope, normally or by an exception:
//   Json document = internal::ParseJson(in, source);
//   const internal::ScopedJsonRelease release(document);
class ScopedJsonRelease {
 public:
  explicit ScopedJsonRelease(Json& document) : document_(document) {}
  ScopedJsonRelease(const ScopedJsonRelease&) = delete;
  ScopedJsonRelease& operator=(const ScopedJsonRelease&) = delete;
  ~ScopedJsonRelease() { ReleaseWithoutAllocating(document_); }

 private:
  Json& document_;
};

// Opens `path` for reading a `what` ("dataset", "result", "scenario"); InputError naming the
// path when it is a directory, a regular file longer than kMaxJsonBytes, or cannot be opened.
// FIFOs and devices are opened (the parser bounds what it reads from them).
std::ifstream OpenInputFile(const std::string& path, const std::string& what);

// Writes `text` to `path`, replacing it atomically (groundcal::WriteFileAtomically: a temporary
// beside it, fsync'ed and renamed over it, so that `path` holds the previous file or the new one
// whole, never a part); Error "<path>: cannot write: <reason>" when that fails.
void WriteTextFile(const std::string& path, const std::string& text);

// ---- reading ---------------------------------------------------------------------------------

class ObjectReader;

// A hash index of distinct strings held elsewhere (the keys of an object), by their position:
// open addressing with one 64-bit slot per entry (32 bits of the hash and the position), so that
// a lookup costs one memory access or two. `key_at(i)` returns the i-th string. For fewer than
// 2^32 strings (a document of at most kMaxJsonBytes holds fewer members than that).
class KeyIndex {
 public:
  std::size_t size() const { return size_; }

  // The position of the string equal to `key`, if one was added.
  template <typename KeyAt>
  std::optional<std::size_t> Find(std::string_view key, const KeyAt& key_at) const {
    if (slots_.empty()) return std::nullopt;
    const std::uint32_t tag = Tag(key);
    const std::size_t mask = slots_.size() - 1;
    for (std::size_t s = tag & mask;; s = (s + 1) & mask) {
      const std::uint64_t slot = slots_[s];
      if (slot == 0) return std::nullopt;
      const std::size_t i = static_cast<std::uint32_t>(slot) - 1;
      if (static_cast<std::uint32_t>(slot >> 32) == tag && key_at(i) == key) return i;
    }
  }

  // Adds position `i` unless an equal string is there already; returns that one's position.
  template <typename KeyAt>
  std::optional<std::size_t> Add(std::size_t i, const KeyAt& key_at) {
    if (2 * (size_ + 1) > slots_.size()) Grow();
    const std::string_view key = key_at(i);
    const std::uint32_t tag = Tag(key);
    const std::size_t mask = slots_.size() - 1;
    for (std::size_t s = tag & mask;; s = (s + 1) & mask) {
      const std::uint64_t slot = slots_[s];
      if (slot == 0) {
        slots_[s] = (std::uint64_t{tag} << 32) | static_cast<std::uint32_t>(i + 1);
        ++size_;
        return std::nullopt;
      }
      const std::size_t j = static_cast<std::uint32_t>(slot) - 1;
      if (static_cast<std::uint32_t>(slot >> 32) == tag && key_at(j) == key) return j;
    }
  }

 private:
  static std::uint32_t Tag(std::string_view key) {
    const std::size_t hash = std::hash<std::string_view>()(key);
    return static_cast<std::uint32_t>(hash ^ (static_cast<std::uint64_t>(hash) >> 32));
  }
  // Doubles the table (at least 4 slots per string, so that at most half of them are in use).
  void Grow() {
    std::size_t size = 64;
    while (size < 4 * (size_ + 1)) size *= 2;
    std::vector<std::uint64_t> old(size, 0);
    old.swap(slots_);
    const std::size_t mask = size - 1;
    for (const std::uint64_t slot : old) {
      if (slot == 0) continue;
      std::size_t s = static_cast<std::uint32_t>(slot >> 32) & mask;
      while (slots_[s] != 0) s = (s + 1) & mask;
      slots_[s] = slot;
    }
  }

  std::vector<std::uint64_t> slots_;  // 0: empty; else hash tag << 32 | (position + 1)
  std::size_t size_ = 0;
};

// One value of a parsed document together with its source and path. It refers to the document,
// which must outlive it. Cheap enough to copy.
class JsonCursor {
 public:
  // The root of `document`; `source` names the input in messages (usually a file name).
  JsonCursor(const Json& document, std::string source);
  // `value`, found at `path` of `source`'s document (an element ParseJson handed over).
  JsonCursor(const Json& value, std::string source, std::string path);

  const Json& json() const { return *value_; }
  const std::string& source() const { return source_; }
  const std::string& path() const { return path_; }  // "" for the root

  // Throws InputError "<source>: <path>: <what>".
  [[noreturn]] void Fail(const std::string& what) const;

  // Scalars. Each fails with "expected ..., got ..." on a wrong type.
  double AsNumber() const;             // any JSON number (always finite)
  double AsPositiveNumber() const;     // > 0
  double AsNonNegativeNumber() const;  // >= 0
  int AsInt() const;                   // an integer written without fraction or exponent
  int AsIntInRange(int min, int max) const;
  std::int64_t AsInt64() const;
  std::uint64_t AsUInt64() const;  // e.g. random seeds
  bool AsBool() const;
  std::string AsString() const;
  std::string AsNonEmptyString() const;

  // Arrays: the elements, after checking that there are between `min_size` and `max_size`.
  std::vector<JsonCursor> AsArray(
      std::size_t min_size = 0,
      std::size_t max_size = std::numeric_limits<std::size_t>::max()) const;
  // An array of numbers, with the same size check.
  std::vector<double> AsNumbers(
      std::size_t min_size = 0,
      std::size_t max_size = std::numeric_limits<std::size_t>::max()) const;
  // The element `index` of an array (unchecked beyond the array type and the bounds).
  JsonCursor Element(std::size_t index) const;

  // An object, to read field by field.
  ObjectReader AsObject() const;

 private:
  friend class ObjectReader;
  JsonCursor(const Json* value, std::string source, std::string path);

  const Json* value_;
  std::string source_;
  std::string path_;
};

// Reads the fields of one JSON object and remembers which keys were read, so that Finish() can
// refuse the others. Keys that start with "x-" are the users' own annotations and always allowed.
class ObjectReader {
 public:
  // Fails unless the cursor holds an object.
  explicit ObjectReader(const JsonCursor& object);

  const JsonCursor& cursor() const { return cursor_; }
  [[noreturn]] void Fail(const std::string& what) const { cursor_.Fail(what); }

  // Whether the key is present (does not count as reading it).
  bool Has(const std::string& key) const;
  // The value at `key`; fails with "<path>.<key>: missing required key" when absent.
  JsonCursor Required(const std::string& key);
  // The value at `key`, or nullopt when the key is absent. (null is a value, not absence.)
  std::optional<JsonCursor> Optional(const std::string& key);
  // The path that `key` has or would have, for messages about a missing or inconsistent key.
  std::string PathOf(const std::string& key) const;
  // Fails at `key` (present or not).
  [[noreturn]] void FailAt(const std::string& key, const std::string& what) const;

  // Shortcuts for the common optional scalars.
  std::optional<double> OptionalNumber(const std::string& key);
  double NumberOr(const std::string& key, double default_value);
  std::optional<int> OptionalInt(const std::string& key);
  std::optional<std::string> OptionalString(const std::string& key);
  std::optional<bool> OptionalBool(const std::string& key);

  // Fails at the first key (in file order) that was neither read nor starts with "x-".
  void Finish() const;

 private:
  // The value at `key`, or nullptr. Constant time on average (large objects get an index).
  const Json* Find(const std::string& key) const;

  JsonCursor cursor_;
  std::set<std::string> read_;
  // Objects with many keys: their keys' index, built on the first lookup, shared by copies.
  mutable std::shared_ptr<KeyIndex> index_;
};

// ---- writing ---------------------------------------------------------------------------------

// Returns `value` when it is finite; otherwise throws groundcal::Error
// "cannot write <path>: the number is nan" (JSON has no NaN or infinity).
double FiniteForWriting(double value, const std::string& path);

// Writes `document` as indented JSON (2 spaces) followed by a newline. Arrays and objects that
// hold only scalars go on one line (`[101.5, 470.25]`, a pose), and so does any other array or
// object that fits in 100 columns; numbers are nlohmann's shortest form that reads back bit for
// bit ("0.1", "-0.0", "1e-300"). Throws groundcal::Error on a non-finite number, a string that
// is not UTF-8, or a failing stream.
void WriteJson(const Json& document, std::ostream& out);
// WriteJson's layout of one value that starts at `column` of a line whose items are indented by
// `indent` (the root: 0, 0), appended to `out`, without a final newline. For writers that put a
// document together piece by piece (DatasetWriter) and must give WriteJson's text.
void EmitJson(const Json& value, std::size_t indent, std::size_t column, std::string* out);

// A root object written with one of its arrays given element by element, for documents too long
// to hold whole (DatasetWriter's frames, ResultWriter's): the text is WriteJson's of the whole
// document byte for byte, and the memory one element's (while the array may still fit on one line
// after its key, the few elements so far are held, so that a tiny array gets WriteJson's one-line
// layout).
//
//   StreamedJsonRoot root(before, "frames", out);  // before: the root's members before the array
//   for (...) root.Add(element);
//   root.Finish(after);                            // after: the members after it
class StreamedJsonRoot {
 public:
  StreamedJsonRoot(Json before, std::string array_key, std::ostream& out);
  // The caller checks the stream after each (WriteJson's Error when Finish writes the document
  // whole).
  void Add(Json element);
  void Finish(const Json& after);  // once

 private:
  static constexpr std::size_t kIndent = 2;  // of the root's items
  std::string Prefix() const;                // from "{" to `"<array_key>": `
  void WriteElement(const Json& element, bool first);
  bool HeldFitOnOneLine() const;

  Json before_;
  std::string array_key_;
  std::ostream& out_;
  std::vector<Json> held_;
  bool streaming_ = false;
};

// ---- groundcal's own objects, shared by the dataset, result and scenario files ---------------

// Reads the keys "format" and "version" of a groundcal file and fails unless they are exactly
// `format` and `version` ("format: expected \"groundcal-dataset\", got \"groundcal-result\"").
void ReadFormatAndVersion(ObjectReader& root, const std::string& format, int version);

// Reads the keys yaw, pitch, roll (deg), height, lateral (m), all required, and the optional x
// of a GroundPose from `object` (other keys are left to the caller, who calls Finish()). With
// `positive_height`, a height <= 0 is an error.
GroundPose ReadGroundPose(ObjectReader& object, bool positive_height);
// The same keys as a JSON object (x only when present); non-finite numbers throw Error.
Json GroundPoseToJson(const GroundPose& pose, const std::string& path);

}  // namespace groundcal::internal
