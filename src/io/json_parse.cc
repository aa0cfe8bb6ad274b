// Parsing JSON with bounded resources (json_reader.h, "parsing"): the input is read in chunks
// while counting its bytes and the length of the string being read, so that a document, a key or
// a string longer than its limit is refused as soon as the parser gets there, and the document is
// built from nlohmann's SAX events with a depth limit and a duplicate-key check that costs O(1)
// per key.
#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <istream>
#include <new>
#include <optional>
#include <streambuf>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "groundcal/error.h"
#include "json_reader.h"

namespace groundcal::internal {
namespace {

// "2 GiB", "1 MiB", "4096 bytes": limits as people write them.
std::string ByteCount(std::uint64_t bytes) {
  if (bytes >= (std::uint64_t{1} << 30) && bytes % (std::uint64_t{1} << 30) == 0) {
    return std::to_string(bytes >> 30) + " GiB";
  }
  if (bytes >= (std::uint64_t{1} << 20) && bytes % (std::uint64_t{1} << 20) == 0) {
    return std::to_string(bytes >> 20) + " MiB";
  }
  return std::to_string(bytes) + " bytes";
}

std::string SizeLimitMessage(std::uint64_t limit) {
  return "the input is longer than " + std::to_string(limit) + " bytes (" + ByteCount(limit) +
         ", the limit for a JSON file)";
}

// Strips nlohmann's "[json.exception.parse_error.101] " and "parse error at line 1, column 5: ".
std::string PlainDescription(const std::string& what) {
  std::string text = what;
  if (!text.empty() && text[0] == '[') {
    const std::size_t end = text.find("] ");
    if (end != std::string::npos) text = text.substr(end + 2);
  }
  if (text.rfind("parse error", 0) == 0) {
    const std::size_t column = text.find("column ");
    const std::size_t colon = text.find(": ", column == std::string::npos ? 0 : column);
    if (colon != std::string::npos) text = text.substr(colon + 2);
  }
  // nlohmann quotes the token it read ("last read: '...'", "number overflow parsing '...'"),
  // which can be as long as the token limit: keep its beginning.
  const std::size_t open = text.find('\'');
  const std::size_t close = text.rfind('\'');
  if (open != std::string::npos && close > open + 1 + kMaxQuotedBytes) {
    std::size_t end = open + 1 + kMaxQuotedBytes;
    while (end > open + 1 && (static_cast<unsigned char>(text[end]) & 0xC0) == 0x80) --end;
    text = text.substr(0, end) + "'... (" + std::to_string(close - open - 1) + " bytes)" +
           text.substr(close + 1);
  }
  return text;
}

// A read-only stream buffer over bytes in memory (ParseJson of a string, without a copy).
class MemoryInput : public std::streambuf {
 public:
  MemoryInput(const char* data, std::size_t size) {
    char* begin = const_cast<char*>(data);  // never written: the get area only
    setg(begin, begin, begin + size);
  }
};

// Hands the bytes of `source` to nlohmann's parser chunk by chunk. It counts them and follows the
// strings and numbers as the lexer will see them (a '"' outside a string opens one; inside, '\'
// escapes the next byte and '"' closes it; a number is a run of its characters), and ends the
// input early, as if the stream ended there, at the document size limit or at the first byte
// past the token limit, in a token or in the run of whitespace and punctuation between two
// values (which nlohmann's lexer keeps in memory too); stop() then says why. It also counts the
// lines, so that an error can give its line and column.
class BoundedInput : public std::streambuf {
 public:
  enum class Stop { kNone, kDocumentSize, kTokenLength, kRunLength };
  enum class Token { kNone, kString, kNumber };

  BoundedInput(std::streambuf* source, const JsonLimits& limits)
      : source_(source), limits_(limits), buffer_(kChunk) {
    setg(buffer_.data(), buffer_.data(), buffer_.data());
  }

  Stop stop() const { return stop_; }
  // The offset of the first byte that was not handed on (valid when stop() != kNone).
  std::uint64_t stop_offset() const { return chunk_start_ + (egptr() - eback()); }
  // The token that was too long (valid when stop() == kTokenLength): a string or a number, and
  // the line and column where it starts (a string: its opening quote).
  Token token() const { return token_; }
  std::pair<std::uint64_t, std::uint64_t> token_line_column() const {
    return {token_line_, token_column_};
  }

  // How many bytes the parser has taken.
  std::uint64_t consumed() const { return chunk_start_ + (gptr() - eback()); }
  // The byte at `offset` when it is in the chunk being read.
  std::optional<char> ByteAt(std::uint64_t offset) const {
    if (offset < chunk_start_ || offset - chunk_start_ >= std::uint64_t(egptr() - eback())) {
      return std::nullopt;
    }
    return eback()[offset - chunk_start_];
  }

  // The line and column (both from 1) of the byte at `offset`, which must be in the chunk being
  // read or one past the end of the input.
  std::pair<std::uint64_t, std::uint64_t> LineAndColumn(std::uint64_t offset) const {
    std::uint64_t line = chunk_line_;
    std::uint64_t line_start = chunk_line_start_;
    const std::uint64_t size = static_cast<std::uint64_t>(egptr() - eback());
    const std::uint64_t begin = std::max(offset, chunk_start_) - chunk_start_;
    const std::uint64_t end = std::min(begin, size);
    for (std::uint64_t i = 0; i < end; ++i) {
      if (eback()[i] == '\n') {
        ++line;
        line_start = chunk_start_ + i + 1;
      }
    }
    return {line, std::max(offset, line_start) - line_start + 1};
  }

 protected:
  int_type underflow() override {
    if (gptr() < egptr()) return traits_type::to_int_type(*gptr());
    // The chunk was read whole: its lines are counted, the next one starts after it.
    const std::uint64_t size = static_cast<std::uint64_t>(egptr() - eback());
    chunk_start_ += size;
    chunk_line_ = line_;
    chunk_line_start_ = line_start_;
    setg(buffer_.data(), buffer_.data(), buffer_.data());
    if (stop_ != Stop::kNone) return traits_type::eof();
    if (chunk_start_ >= limits_.max_bytes) {
      // At the limit: the input may end exactly here, or go on.
      if (traits_type::eq_int_type(source_->sgetc(), traits_type::eof())) {
        return traits_type::eof();
      }
      stop_ = Stop::kDocumentSize;
      return traits_type::eof();
    }
    const std::uint64_t want = std::min<std::uint64_t>(kChunk, limits_.max_bytes - chunk_start_);
    const std::streamsize got = source_->sgetn(buffer_.data(), static_cast<std::streamsize>(want));
    if (got <= 0) return traits_type::eof();
    const std::size_t kept = Scan(static_cast<std::size_t>(got));
    setg(buffer_.data(), buffer_.data(), buffer_.data() + kept);
    if (kept == 0) return traits_type::eof();
    return traits_type::to_int_type(buffer_[0]);
  }

 private:
  static constexpr std::size_t kChunk = 64 * 1024;

  static bool IsNumberByte(char c) {
    return (c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.' || c == 'e' || c == 'E';
  }

  // Follows strings, numbers and lines through the first `size` bytes of the buffer; returns how
  // many of them may be handed on (fewer when a token grows past the limit).
  std::size_t Scan(std::size_t size) {
    const char* data = buffer_.data();
    for (std::size_t i = 0; i < size; ++i) {
      const char c = data[i];
      const std::uint64_t offset = chunk_start_ + i;
      if (c == '\n') {
        ++line_;
        line_start_ = offset + 1;
      }
      if (token_ == Token::kNone || (token_ == Token::kNumber && !IsNumberByte(c))) {
        token_ = Token::kNone;
        if (c != '"' && !IsNumberByte(c)) {
          // Between values. nlohmann keeps these bytes too (as the token it would quote in an
          // error) until a string, a number or a literal (true, false, null) starts.
          if (c == 't' || c == 'f' || c == 'n') {
            run_ = 0;
          } else if (++run_ > limits_.max_token_bytes) {
            stop_ = Stop::kRunLength;
            return i;
          }
          continue;
        }
        run_ = 0;
        token_ = c == '"' ? Token::kString : Token::kNumber;
        token_begin_ = c == '"' ? offset + 1 : offset;  // a string's bytes are inside the quotes
        token_line_ = line_;
        token_column_ = offset - line_start_ + 1;
        if (c == '"') continue;
      } else if (token_ == Token::kString) {
        if (escape_) {
          escape_ = false;
        } else if (c == '\\') {
          escape_ = true;
        } else if (c == '"') {
          token_ = Token::kNone;
          continue;
        }
      }
      // `c` is the token's byte number offset - token_begin_ + 1.
      if (offset - token_begin_ + 1 > limits_.max_token_bytes) {
        stop_ = Stop::kTokenLength;
        return i;
      }
    }
    return size;
  }

  std::streambuf* source_;
  JsonLimits limits_;
  std::vector<char> buffer_;
  Stop stop_ = Stop::kNone;

  std::uint64_t chunk_start_ = 0;       // offset of buffer_[0] in the input
  std::uint64_t chunk_line_ = 1;        // line of buffer_[0]
  std::uint64_t chunk_line_start_ = 0;  // offset where that line starts
  std::uint64_t line_ = 1;              // the same after the bytes scanned so far
  std::uint64_t line_start_ = 0;

  Token token_ = Token::kNone;  // the string or number that the last byte scanned is part of
  bool escape_ = false;         // in a string, after a backslash
  std::uint64_t run_ = 0;       // bytes since the last value started (whitespace, punctuation)
  std::uint64_t token_begin_ = 0;
  std::uint64_t token_line_ = 0;  // where the token starts (a string: its opening quote)
  std::uint64_t token_column_ = 0;
};

using Member = std::pair<std::string, Json>;

// Builds the document from nlohmann's SAX events while keeping track of the JSON path, so that a
// syntax error or a number overflow can say where it happened, and refusing duplicate keys
// (which nlohmann's own parser silently overwrites).
//
// The cost is linear in the input: an object's members are collected in a vector (with a hash
// set of their keys once there are more than a few, for the duplicate check) and moved into the
// ordered_json object when it closes, instead of ordered_json's insertion, which searches the
// keys one by one; paths are built only for messages.
class DocumentBuilder {
 public:
  explicit DocumentBuilder(Json* root) : root_(root) { stack_.reserve(kMaxJsonDepth); }
  // The root object's array `key`: its elements to `each` as each is complete (ParseJson).
  // `start`, when not null, is called as the array opens, with the root's members before it.
  void HandOver(const std::string* key, const JsonElementConsumer* each,
                const JsonArrayStart* start) {
    hand_over_key_ = key;
    hand_over_ = each;
    hand_over_start_ = start;
  }

  bool null() { return Insert(Json(nullptr)); }
  bool boolean(bool value) { return Insert(Json(value)); }
  bool number_integer(Json::number_integer_t value) { return Insert(Json(value)); }
  bool number_unsigned(Json::number_unsigned_t value) { return Insert(Json(value)); }
  bool number_float(Json::number_float_t value, const Json::string_t& /*text*/) {
    return Insert(Json(value));
  }
  bool string(Json::string_t& value) { return Insert(Json(std::move(value))); }
  bool binary(Json::binary_t& value) { return Insert(Json::binary(std::move(value))); }

  bool start_object(std::size_t /*elements*/) { return Open(/*object=*/true); }
  bool start_array(std::size_t /*elements*/) { return Open(/*object=*/false); }
  bool end_object() { return Close(); }
  bool end_array() { return Close(); }

  bool key(Json::string_t& key) {
    Level& top = stack_.back();
    top.members.emplace_back(std::move(key), Json());
    top.has_key = true;
    if (!top.AddLastKey()) {
      error_path_ = JsonPathKey(PathOf(stack_.size() - 1), top.members.back().first);
      error_ = "duplicate key";
      return false;
    }
    return true;
  }

  bool parse_error(std::size_t position, const std::string& /*last_token*/,
                   const nlohmann::json::exception& exception) {
    error_path_ = CurrentPath();
    position_ = position;
    error_ = PlainDescription(exception.what());
    next_string_is_key_ = !stack_.empty() && stack_.back().object && !stack_.back().has_key;
    last_value_path_ = LastValuePath();
    return false;
  }

  // Frees the open levels' members without allocating (after std::bad_alloc).
  void Release() noexcept {
    for (Level& level : stack_) {
      for (Member& member : level.members) ReleaseWithoutAllocating(member.second);
    }
  }

  const std::string& error() const { return error_; }
  const std::string& error_path() const { return error_path_; }
  std::optional<std::size_t> position() const { return position_; }
  // At the parse error: whether a string there would have been a key.
  bool next_string_is_key() const { return next_string_is_key_; }
  // At the parse error: the path of the last scalar value read (a number cut by the limit was
  // read before the parser met the end of its input).
  const std::string& last_value_path() const { return last_value_path_; }

 private:
  struct Level {
    Json* value = nullptr;  // where the array is built, or the object goes when it closes
    bool object = false;
    std::size_t count = 0;  // arrays: elements so far
    // Objects: the members so far; the last one is the key whose value comes next or is open.
    std::vector<Member> members;
    bool has_key = false;
    // Objects with many keys: the keys' index, for the duplicate check.
    KeyIndex index;

    // Whether the last member's key is new.
    bool AddLastKey() {
      constexpr std::size_t kLinearSearch = 16;
      const std::size_t last = members.size() - 1;
      if (members.size() <= kLinearSearch) {
        for (std::size_t i = 0; i < last; ++i) {
          if (members[i].first == members[last].first) return false;
        }
        return true;
      }
      const auto key_at = [this](std::size_t i) -> std::string_view { return members[i].first; };
      while (index.size() < last) index.Add(index.size(), key_at);  // distinct, checked above
      return !index.Add(last, key_at).has_value();
    }
  };

  // The path of the value that level `depth` holds ("" for the root).
  std::string PathOf(std::size_t depth) const {
    std::string path;
    for (std::size_t i = 0; i < depth; ++i) {
      const Level& parent = stack_[i];
      path = parent.object ? JsonPathKey(path, parent.members.back().first)
                           : JsonPathIndex(path, parent.count - 1);
    }
    return path;
  }

  // The path of the last value placed in the innermost open level (or of the root).
  std::string LastValuePath() const {
    if (stack_.empty()) return "";
    const Level& top = stack_.back();
    const std::string path = PathOf(stack_.size() - 1);
    if (!top.object) return top.count == 0 ? path : JsonPathIndex(path, top.count - 1);
    return top.members.empty() ? path : JsonPathKey(path, top.members.back().first);
  }

  // The path of the value that comes next.
  std::string CurrentPath() const {
    if (stack_.empty()) return "";
    const Level& top = stack_.back();
    const std::string path = PathOf(stack_.size() - 1);
    if (!top.object) return JsonPathIndex(path, top.count);
    return top.has_key ? JsonPathKey(path, top.members.back().first) : path;
  }

  // Puts `value` where the next value goes; returns where it is.
  Json* Place(Json value) {
    if (stack_.empty()) {
      *root_ = std::move(value);
      return root_;
    }
    Level& top = stack_.back();
    if (!top.object) {
      top.value->get_ref<Json::array_t&>().push_back(std::move(value));
      ++top.count;
      return &top.value->get_ref<Json::array_t&>().back();
    }
    Json& slot = top.members.back().second;
    slot = std::move(value);
    if (!slot.is_structured()) top.has_key = false;
    return &slot;
  }

  bool Insert(Json value) {
    Place(std::move(value));
    if (IsHandedOver(stack_.size())) HandOverLast();
    return true;
  }

  // Whether the level at `depth` (an open one, or stack_.size() for the value just placed) is an
  // element of the array that is handed over: the root object's member `hand_over_key_`.
  bool IsHandedOver(std::size_t depth) const {
    return hand_over_ != nullptr && depth == 2 && stack_[0].object && !stack_[1].object &&
           stack_[0].members.back().first == *hand_over_key_;
  }

  // The handed-over array's last element to the consumer, then freed.
  void HandOverLast() {
    Json::array_t& array = stack_[1].value->get_ref<Json::array_t&>();
    (*hand_over_)(stack_[1].count - 1, array.back());
    array.pop_back();
  }

  bool Open(bool object) {
    // Refused at once: a deeper document is no file of ours.
    if (stack_.size() >= kMaxJsonDepth) {
      error_path_ = CurrentPath();
      error_ = "nested deeper than " + std::to_string(kMaxJsonDepth) +
               " levels (the limit; a groundcal file needs at most 8)";
      return false;
    }
    Level level;
    level.value = Place(object ? Json::object() : Json::array());
    level.object = object;
    stack_.push_back(std::move(level));
    if (hand_over_start_ != nullptr && !object && IsHandedOver(stack_.size())) {
      // The root's members before the array (the last member is the array's own key).
      Json before = Json::object();
      const std::vector<Member>& members = stack_[0].members;
      for (std::size_t i = 0; i + 1 < members.size(); ++i) {
        before.get_ref<Json::object_t&>().Container::emplace_back(members[i].first,
                                                                  members[i].second);
      }
      (*hand_over_start_)(before);
    }
    return true;
  }

  bool Close() {
    Level& top = stack_.back();
    if (top.object) {
      Json::object_t& object = top.value->get_ref<Json::object_t&>();
      object.reserve(top.members.size());
      // Keys were checked for duplicates: append to the ordered map's vector directly.
      for (Member& member : top.members) {
        object.Container::emplace_back(std::move(member.first), std::move(member.second));
      }
    }
    stack_.pop_back();
    if (!stack_.empty()) stack_.back().has_key = false;
    if (IsHandedOver(stack_.size())) HandOverLast();
    return true;
  }

  Json* root_;
  const std::string* hand_over_key_ = nullptr;
  const JsonElementConsumer* hand_over_ = nullptr;
  const JsonArrayStart* hand_over_start_ = nullptr;
  std::vector<Level> stack_;
  std::string error_;
  std::string error_path_;
  std::optional<std::size_t> position_;
  bool next_string_is_key_ = false;
  std::string last_value_path_;
};

Json Parse(std::streambuf* source, const std::string& source_name, const JsonLimits& limits,
           const std::string* hand_over_key = nullptr,
           const JsonElementConsumer* hand_over = nullptr,
           const JsonArrayStart* hand_over_start = nullptr) {
  BoundedInput input(source, limits);
  std::istream stream(&input);
  Json document;
  DocumentBuilder builder(&document);
  builder.HandOver(hand_over_key, hand_over, hand_over_start);
  bool ok = false;
  try {
    ok = Json::sax_parse(stream, &builder);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(JsonErrorMessage(source_name, "", std::string("invalid JSON: ") + e.what()));
  } catch (const std::bad_alloc&) {
    // Out of memory: the partial document must not be freed by nlohmann's destructor, which
    // allocates (ReleaseWithoutAllocating).
    builder.Release();
    ReleaseWithoutAllocating(document);
    throw;
  }
  // The parser got as far as the cut (it read every byte before it; after a number it may have
  // put back the end of input): the limit is the error. When it is the document size, even a
  // document complete before it is refused (the input went on).
  const bool at_cut = builder.position() && *builder.position() >= input.stop_offset();
  if (input.stop() == BoundedInput::Stop::kDocumentSize && (ok || at_cut)) {
    throw InputError(JsonErrorMessage(source_name, ok ? "" : builder.error_path(),
                                      SizeLimitMessage(limits.max_bytes)));
  }
  if (input.stop() == BoundedInput::Stop::kRunLength && (ok || at_cut)) {
    const auto [line, column] = input.LineAndColumn(input.stop_offset());
    throw InputError(JsonErrorMessage(source_name, ok ? "" : builder.error_path(),
                                      "more than " + std::to_string(limits.max_token_bytes) +
                                          " bytes of whitespace and punctuation without a value (" +
                                          ByteCount(limits.max_token_bytes) +
                                          ", the limit) at line " + std::to_string(line) +
                                          ", column " + std::to_string(column)));
  }
  if (input.stop() == BoundedInput::Stop::kTokenLength && !ok && at_cut) {
    const bool number = input.token() == BoundedInput::Token::kNumber;
    const auto [line, column] = input.token_line_column();
    const char* kind = number ? "a number" : builder.next_string_is_key() ? "a key" : "a string";
    throw InputError(JsonErrorMessage(
        source_name, number ? builder.last_value_path() : builder.error_path(),
        std::string(kind) + " longer than " + std::to_string(limits.max_token_bytes) + " bytes (" +
            ByteCount(limits.max_token_bytes) +
            ", the limit for keys, strings and numbers) at line " + std::to_string(line) +
            ", column " + std::to_string(column)));
  }
  // nlohmann takes a NUL byte for the end of the input: say what it is (/dev/zero, a binary file)
  // and refuse one after the document, where nlohmann would stop reading and accept.
  const auto at = [&](std::uint64_t offset, const std::string& what) {
    const auto [line, column] = input.LineAndColumn(offset);
    return "invalid JSON at line " + std::to_string(line) + ", column " + std::to_string(column) +
           ": " + what;
  };
  constexpr const char* kNul = "a NUL byte (0x00), which JSON text cannot hold";
  if (ok) {
    if (stream.eof()) return document;
    throw InputError(JsonErrorMessage(
        source_name, "", at(input.consumed() - 1, kNul + std::string(" after the document"))));
  }
  std::string what = builder.error();
  if (builder.position()) {
    // nlohmann's position counts the characters read, so the culprit is the last one read (one
    // past the end at the end of input).
    const std::size_t position = *builder.position();
    const std::uint64_t culprit = position == 0 ? 0 : position - 1;
    if (input.ByteAt(culprit) == '\0' &&
        what.find("unexpected end of input") != std::string::npos) {
      what = kNul;
    }
    what = at(culprit, what);
  }
  throw InputError(JsonErrorMessage(source_name, builder.error_path(), what));
}

}  // namespace

void ReleaseWithoutAllocating(Json& value) noexcept {
  if (value.is_array()) {
    Json::array_t& array = value.get_ref<Json::array_t&>();
    for (Json& element : array) ReleaseWithoutAllocating(element);
    array.clear();  // each element is now a scalar or empty: its destructor allocates nothing
  } else if (value.is_object()) {
    Json::object_t& object = value.get_ref<Json::object_t&>();
    for (auto& member : object) ReleaseWithoutAllocating(member.second);
    object.clear();
  }
}

Json ParseJson(const std::string& text, const std::string& source) {
  MemoryInput input(text.data(), text.size());
  return Parse(&input, source, JsonLimits());
}

Json ParseJson(std::istream& in, const std::string& source) {
  return ParseJson(in, source, JsonLimits());
}

Json ParseJson(std::istream& in, const std::string& source, const JsonLimits& limits) {
  if (in.fail() || in.rdbuf() == nullptr) throw InputError(source + ": cannot read the input");
  return Parse(in.rdbuf(), source, limits);
}

Json ParseJson(std::istream& in, const std::string& source, const std::string& array_key,
               const JsonElementConsumer& each) {
  if (in.fail() || in.rdbuf() == nullptr) throw InputError(source + ": cannot read the input");
  return Parse(in.rdbuf(), source, JsonLimits(), &array_key, &each);
}

Json ParseJson(std::istream& in, const std::string& source, const std::string& array_key,
               const JsonArrayStart& start, const JsonElementConsumer& each) {
  if (in.fail() || in.rdbuf() == nullptr) throw InputError(source + ": cannot read the input");
  return Parse(in.rdbuf(), source, JsonLimits(), &array_key, &each, &start);
}

std::ifstream OpenInputFile(const std::string& path, const std::string& what) {
  std::error_code error;
  const std::filesystem::file_status status = std::filesystem::status(path, error);
  if (std::filesystem::is_directory(status)) {
    throw InputError(path + ": cannot read a " + what + ": this is a directory");
  }
  // A regular file too large is refused before reading it (streams are counted as they are read).
  if (std::filesystem::is_regular_file(status)) {
    const std::uintmax_t size = std::filesystem::file_size(path, error);
    if (!error && size > kMaxJsonBytes) {
      throw InputError(path + ": cannot read a " + what + ": " + SizeLimitMessage(kMaxJsonBytes) +
                       "; the file has " + std::to_string(size) + " bytes");
    }
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the " + what + ": " + std::strerror(errno));
  return in;
}

}  // namespace groundcal::internal
