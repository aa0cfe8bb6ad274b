// Tests of the JSON readers' limits (json_reader.h, "Limits"): nesting depth, length of keys,
// strings and numbers, document size, a stream that does not end, and the cost of many keys.
// Every reader of a groundcal file goes through internal::ParseJson; the tests go through the
// public readers where the limit is visible to users.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdint>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <sstream>
#include <streambuf>
#include <string>
#include <thread>

#include "../src/io/json_reader.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/result.h"
#include "groundcal/simulator.h"
#include "test_util.h"

namespace groundcal {
namespace {

using internal::Json;
using internal::JsonLimits;

// A stream that yields `head`, then `count` copies of `fill` (without end when count is -1),
// then `tail`, without holding them in memory; it counts the bytes it gave.
class PatternInput : public std::streambuf {
 public:
  PatternInput(std::string head, char fill, std::int64_t count, std::string tail)
      : head_(std::move(head)), tail_(std::move(tail)), fill_(fill), left_(count) {}
  std::uint64_t given() const { return given_; }

 protected:
  int_type underflow() override {
    if (stage_ == 0) {
      stage_ = 1;
      if (!head_.empty()) return Give(head_.data(), head_.size());
    }
    if (stage_ == 1) {
      if (left_ != 0) {
        const std::size_t n = left_ < 0 ? kChunk : std::min<std::int64_t>(left_, kChunk);
        if (left_ > 0) left_ -= static_cast<std::int64_t>(n);
        chunk_.assign(n, fill_);
        return Give(chunk_.data(), n);
      }
      stage_ = 2;
      if (!tail_.empty()) return Give(tail_.data(), tail_.size());
    }
    return traits_type::eof();
  }

 private:
  static constexpr std::size_t kChunk = 1 << 16;
  int_type Give(const char* data, std::size_t n) {
    char* begin = const_cast<char*>(data);
    setg(begin, begin, begin + n);
    given_ += n;
    return traits_type::to_int_type(*begin);
  }

  std::string head_, tail_, chunk_;
  char fill_;
  std::int64_t left_;
  int stage_ = 0;
  std::uint64_t given_ = 0;
};

std::string ReadSource(const std::string& relative) {
  std::ifstream in(testing::SourcePath(relative));
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// The minimal dataset with `member` (`"key": value`) as the root's first member.
std::string MinimalWith(const std::string& member) {
  std::string text = ReadSource("tests/data/good/minimal.json");
  EXPECT_EQ(text.front(), '{');
  return "{" + member + ", " + text.substr(1);
}

// The message of the InputError that `read` throws ("" and a test failure when none).
template <typename Read>
std::string ErrorOf(Read read) {
  try {
    read();
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not an InputError: " << e.what();
  }
  return "";
}

// The CPU time of this thread that `run` takes: unlike wall-clock time, hardly changed by other
// processes on a loaded machine.
double SecondsOf(const std::function<void()>& run) {
  const auto now = [] {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
  };
  const double start = now();
  run();
  return now() - start;
}

Json ParseWith(const std::string& text, const JsonLimits& limits) {
  std::istringstream in(text);
  return internal::ParseJson(in, "t.json", limits);
}

// ---- nesting -----------------------------------------------------------------------------

// Refused at the first level past the limit, with the depth in the message; the limit itself is
// accepted. (Before the limit, 100 000 levels took 20 s and 14.7 GB: every level kept its path.)
TEST(JsonLimits, NestingDeeperThanTheLimitIsRefusedAtOnce) {
  const std::size_t limit = internal::kMaxJsonDepth;
  const std::string at_limit = std::string(limit, '[') + std::string(limit, ']');
  EXPECT_NO_THROW(internal::ParseJson(at_limit, "deep"));
  for (const std::size_t depth : {limit + 1, std::size_t{100000}}) {
    const std::string deep = std::string(depth, '[') + std::string(depth, ']');
    const std::string message = ErrorOf([&] { internal::ParseJson(deep, "deep"); });
    EXPECT_NE(message.find("nested deeper than 64 levels"), std::string::npos) << message;
  }
  // A dataset with user data nested below the limit still reads.
  std::istringstream in(MinimalWith(R"("x-deep": [[[[[[[[[[[[1]]]]]]]]]]]])"));
  EXPECT_NO_THROW(ReadDataset(in, "x-deep"));
}

// ---- keys, strings and numbers -------------------------------------------------------------

// A 100 MB unknown key was read whole (24 s, 830 MB through `groundcal solve`) and then echoed
// whole into the message. Now it is refused once the parser is 1 MiB into it, with a short
// message that names the limit and where the key starts.
TEST(JsonLimits, HugeUnknownKeyIsRefusedQuicklyWithAShortMessage) {
  const std::int64_t size = std::int64_t{100} << 20;
  PatternInput input("{\"", 'a', size, "\": 1}");
  std::istream in(&input);
  std::string message;
  message = ErrorOf([&] { ReadDataset(in, "key.json"); });
  EXPECT_EQ(message,
            "key.json: (root): a key longer than 1048576 bytes (1 MiB, the limit for keys, "
            "strings and numbers) at line 1, column 2");
  EXPECT_LT(input.given(), std::uint64_t{2} << 20) << "read on past the limit";
}

TEST(JsonLimits, LongStringValueIsRefusedWithItsPath) {
  const std::int64_t size = std::int64_t{100} << 20;
  PatternInput input(R"({"format": "groundcal-dataset", "x-note": ")", 'b', size, "\"}");
  std::istream in(&input);
  const std::string message = ErrorOf([&] { ReadDataset(in, "note.json"); });
  EXPECT_NE(message.find("note.json: x-note: a string longer than 1048576 bytes"),
            std::string::npos)
      << message;
  EXPECT_LT(message.size(), 200u);
  EXPECT_LT(input.given(), std::uint64_t{2} << 20);
}

// The limit counts the bytes inside the quotes as written: a string of exactly the limit reads,
// one byte more is refused, and an escape counts its bytes.
TEST(JsonLimits, TokenLimitIsExactAndCountsEscapes) {
  JsonLimits limits;
  limits.max_token_bytes = 8;
  EXPECT_EQ(ParseWith(R"({"abcdefgh": "12345678", "n": 12345678})", limits)["abcdefgh"],
            "12345678");
  EXPECT_EQ(ParseWith(R"(["a\"b\\c"])", limits)[0], "a\"b\\c");  // 7 bytes as written
  const std::string key = ErrorOf([&] { ParseWith(R"({"a": {"abcdefghi": 1}})", limits); });
  EXPECT_EQ(key,
            "t.json: a: a key longer than 8 bytes (8 bytes, the limit for keys, strings and "
            "numbers) at line 1, column 8");
  const std::string value = ErrorOf([&] { ParseWith("{\"a\": [1,\n \"123456789\"]}", limits); });
  EXPECT_NE(value.find("t.json: a[1]: a string longer than 8 bytes"), std::string::npos) << value;
  EXPECT_NE(value.find("at line 2, column 2"), std::string::npos) << value;
  const std::string escaped = ErrorOf([&] { ParseWith(R"(["\u0041\u0042"])", limits); });
  EXPECT_NE(escaped.find("[0]: a string longer than 8 bytes"), std::string::npos) << escaped;
  const std::string number = ErrorOf([&] { ParseWith(R"({"n": 1.0000000001})", limits); });
  EXPECT_NE(number.find("t.json: n: a number longer than 8 bytes"), std::string::npos) << number;
}

// A number of 100 MB digits took 21 s and 930 MB, and its overflow message quoted it whole.
TEST(JsonLimits, HugeNumberIsRefusedQuickly) {
  PatternInput input(R"({"x-n": 1)", '1', std::int64_t{100} << 20, "}");
  std::istream in(&input);
  const std::string message = ErrorOf([&] { ReadDataset(in, "n.json"); });
  EXPECT_NE(message.find("n.json: x-n: a number longer than 1048576 bytes"), std::string::npos)
      << message;
  EXPECT_LT(input.given(), std::uint64_t{2} << 20);
}

// Messages quote at most 60 bytes of a key or string, and say how long it was.
TEST(JsonLimits, MessagesQuoteLongKeysAndStringsShortly) {
  const std::string long_key = "k" + std::string(9999, 'e');
  std::istringstream unknown(MinimalWith("\"" + long_key + "\": 1"));
  const std::string message = ErrorOf([&] { ReadDataset(unknown, "u.json"); });
  EXPECT_EQ(
      message.rfind("u.json: [\"k" + std::string(59, 'e') + "\"... (10000 bytes)]: unknown key", 0),
      0u)
      << message.substr(0, 300);
  EXPECT_LT(message.size(), 400u);

  std::istringstream format("{\"format\": \"" + std::string(5000, 'f') + "\", \"version\": 1}");
  const std::string described = ErrorOf([&] { ReadDataset(format, "f.json"); });
  EXPECT_NE(described.find("got string \"" + std::string(60, 'f') + "\"... (5000 bytes)"),
            std::string::npos)
      << described.substr(0, 300);
  EXPECT_LT(described.size(), 300u);

  EXPECT_EQ(internal::QuoteForMessage("short"), "\"short\"");
  // Cut before a UTF-8 sequence: 59 ASCII bytes, then "é" (2 bytes) across the 60th byte.
  const std::string utf8 = std::string(59, 'x') + "\xc3\xa9" + std::string(10, 'y');
  EXPECT_EQ(internal::QuoteForMessage(utf8), "\"" + std::string(59, 'x') + "\"... (71 bytes)");
  EXPECT_EQ(internal::JsonPathKey("a", std::string(61, 'z')),
            "a[\"" + std::string(60, 'z') + "\"... (61 bytes)]");
  EXPECT_EQ(internal::JsonPathKey("a", std::string(60, 'z')), "a." + std::string(60, 'z'));

  // nlohmann's own message quotes the token it read: cut too.
  const std::string bad_escape =
      ErrorOf([&] { internal::ParseJson("[\"" + std::string(5000, 'q') + "\\x\"]", "e.json"); });
  EXPECT_NE(bad_escape.find("(5003 bytes)"), std::string::npos) << bad_escape.substr(0, 300);
  EXPECT_LT(bad_escape.size(), 300u);
}

// ---- document size and streams ---------------------------------------------------------------

// /dev/zero was read without end (6.5 GB in 2 minutes, then killed); a NUL byte, which nlohmann
// takes for the end of the input, is now named as such at its place.
TEST(JsonLimits, DevZeroIsRefusedAtItsFirstByte) {
  if (!std::filesystem::exists("/dev/zero")) GTEST_SKIP() << "no /dev/zero";
  std::string message;
  message = ErrorOf([&] { ReadDatasetFile("/dev/zero"); });
  EXPECT_EQ(message,
            "/dev/zero: (root): invalid JSON at line 1, column 1: a NUL byte (0x00), which JSON "
            "text cannot hold");
  EXPECT_NE(ErrorOf([&] { ReadResultFile("/dev/zero"); }).find("NUL byte"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { ReadScenarioFile("/dev/zero"); }).find("NUL byte"), std::string::npos);
}

TEST(JsonLimits, NulBytesAreRefusedInsideAndAfterTheDocument) {
  const std::string text = ReadSource("tests/data/good/minimal.json");
  std::istringstream after(text + std::string(1, '\0') + "anything");
  const std::string trailing = ErrorOf([&] { ReadDataset(after, "t.json"); });
  EXPECT_NE(trailing.find("t.json: (root): invalid JSON at line 21, column 1: a NUL byte (0x00), "
                          "which JSON text cannot hold after the document"),
            std::string::npos)
      << trailing;
  const std::string inside = ErrorOf([&] { internal::ParseJson(std::string("[1,\0 2]", 7), "i"); });
  EXPECT_EQ(inside,
            "i: [1]: invalid JSON at line 1, column 4: a NUL byte (0x00), which JSON text "
            "cannot hold");
}

// An endless stream (a FIFO, `<(yes ' ')`) is stopped at the size limit, here a small one.
TEST(JsonLimits, EndlessStreamStopsAtTheSizeLimit) {
  JsonLimits limits;
  limits.max_bytes = 100000;
  PatternInput spaces("", ' ', -1, "");
  std::istream in(&spaces);
  const std::string message = ErrorOf([&] { internal::ParseJson(in, "fifo", limits); });
  EXPECT_EQ(message,
            "fifo: (root): the input is longer than 100000 bytes (100000 bytes, the limit for a "
            "JSON file)");
  EXPECT_LT(spaces.given(), 200000u);

  // A complete document followed by endless whitespace is refused too: the input goes on.
  PatternInput tail("[1, 2]", ' ', -1, "");
  std::istream tail_in(&tail);
  EXPECT_NE(ErrorOf([&] { internal::ParseJson(tail_in, "fifo", limits); }).find("longer than"),
            std::string::npos);

  // Exactly the limit reads; one byte more is refused.
  PatternInput exact("[1,", ' ', 100000 - 5, "2]");
  std::istream exact_in(&exact);
  EXPECT_EQ(internal::ParseJson(exact_in, "exact", limits), Json::parse("[1, 2]"));
  PatternInput over("[1,", ' ', 100000 - 4, "2]");
  std::istream over_in(&over);
  EXPECT_EQ(ErrorOf([&] { internal::ParseJson(over_in, "over", limits); }),
            "over: [2]: the input is longer than 100000 bytes (100000 bytes, the limit for a "
            "JSON file)");  // the path where the reading stopped, after the 2
}

// nlohmann's lexer keeps the bytes between two values (as the token it would quote): 2 GiB of
// spaces from a FIFO took 95 s and 6 GB before the size limit stopped them. A run of whitespace
// and punctuation is limited as a token is.
TEST(JsonLimits, LongRunWithoutAValueIsRefused) {
  PatternInput spaces("[1, 2]", ' ', -1, "");
  std::istream in(&spaces);
  std::string message;
  message = ErrorOf([&] { internal::ParseJson(in, "fifo"); });
  EXPECT_EQ(message,
            "fifo: (root): more than 1048576 bytes of whitespace and punctuation without a value "
            "(1 MiB, the limit) at line 1, column 1048582");
  EXPECT_LT(spaces.given(), std::uint64_t{2} << 20);

  std::string empty_arrays = "[[]";
  while (empty_arrays.size() < (std::size_t{2} << 20)) empty_arrays += ",[]";
  const std::string arrays = ErrorOf([&] { internal::ParseJson(empty_arrays + "]", "a.json"); });
  EXPECT_NE(arrays.find("a.json: [349525]: more than 1048576 bytes of whitespace and punctuation"),
            std::string::npos)
      << arrays;
  // Values in between restart the count: the same arrays holding a number each read.
  std::string zeros = "[[0]";
  while (zeros.size() < (std::size_t{2} << 20)) zeros += ",[0]";
  EXPECT_EQ(internal::ParseJson(zeros + "]", "z.json").size(), 524288u);
}

// The default limit, through a real file: a (sparse) regular file over 2 GiB is refused before
// it is read; the same reader still opens FIFOs (`<(...)`).
TEST(JsonLimits, RegularFileOverTheLimitIsRefusedUnread) {
  const std::string path = ::testing::TempDir() + "/json_limits_huge.json";
  {
    std::ofstream out(path);
    out << "{";
  }
  std::filesystem::resize_file(path, internal::kMaxJsonBytes + 1);
  std::string message;
  message = ErrorOf([&] { ReadDatasetFile(path); });
  std::filesystem::remove(path);
  EXPECT_EQ(message, path +
                         ": cannot read a dataset: the input is longer than 2147483648 bytes (2 "
                         "GiB, the limit for a JSON file); the file has 2147483649 bytes");

  const std::string fifo = ::testing::TempDir() + "/json_limits_fifo.json";
  std::filesystem::remove(fifo);
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  const std::string text = ReadSource("tests/data/good/minimal.json");
  std::thread writer([&] { std::ofstream(fifo) << text; });
  Dataset dataset;
  EXPECT_NO_THROW(dataset = ReadDatasetFile(fifo));
  EXPECT_EQ(dataset.frames.size(), 1u);
  if (dataset.frames.empty()) std::ifstream unblock(fifo);  // lets the writer finish
  writer.join();
  std::filesystem::remove(fifo);
}

// The line and column of an error are right after many chunks of input.
TEST(JsonLimits, LineAndColumnAcrossChunks) {
  std::string text = "[\n";
  for (int i = 0; i < 50000; ++i) text += "  1,\n";  // 250 kB: several 64 kB chunks
  text += "  tru]";
  std::istringstream in(text);
  const std::string message = ErrorOf([&] { internal::ParseJson(in, "c.json"); });
  EXPECT_NE(message.find("c.json: [50000]: invalid JSON at line 50002, column 6"),
            std::string::npos)
      << message;
}

// ---- many keys -------------------------------------------------------------------------------

std::string ManyKeys(int n, const std::string& extra) {
  std::string members;
  for (int i = 0; i < n; ++i)
    members += "\"x-k" + std::to_string(i) + "\": " + std::to_string(i) + ", ";
  return MinimalWith(members + extra);
}

// 10^5 "x-" keys in one object took 14 to 23 s: ordered_json searched the keys one by one on
// every insertion. Now the duplicate check and the insertion cost O(1) each, and so do the
// reader's lookups; duplicates among many keys are still found.
TEST(JsonLimits, ManyKeysCostLinearTime) {
  // A ratio measured in the same run, not a wall-clock limit: ten times the keys cost about ten
  // times the time when each key is O(1), a hundred times when it is O(n) (14 s for 10^5).
  const auto read = [](int keys) {
    const std::string text = ManyKeys(keys, "\"x-last\": 0");
    return SecondsOf([&] {
      std::istringstream in(text);
      EXPECT_EQ(ReadDataset(in, "many.json").frames.size(), 1u);
    });
  };
  read(2000);  // warm up
  // The fastest of a few runs each: what the reader costs, without the machine's hiccups.
  double small = read(10000), large = read(100000);
  for (int k = 0; k < 4; ++k) small = std::min(small, read(10000));
  for (int k = 0; k < 2; ++k) large = std::min(large, read(100000));
  EXPECT_LT(large, 40.0 * small) << "10^4 keys: " << small << " s, 10^5 keys: " << large << " s";

  std::istringstream twice(ManyKeys(100000, "\"x-k77777\": 1"));
  EXPECT_EQ(ErrorOf([&] { ReadDataset(twice, "twice.json"); }),
            "twice.json: x-k77777: duplicate key");
  std::istringstream unknown(ManyKeys(1000, "\"frame\": 1"));
  EXPECT_NE(ErrorOf([&] { ReadDataset(unknown, "u.json"); }).find("u.json: frame: unknown key"),
            std::string::npos);
}

// The reader's lookups in an object large enough for its index.
TEST(JsonLimits, ObjectReaderOnALargeObject) {
  std::string text = "{";
  for (int i = 0; i < 100; ++i)
    text += "\"k" + std::to_string(i) + "\": " + std::to_string(i) + ", ";
  text += "\"x-mine\": true}";
  const Json document = internal::ParseJson(text, "big.json");
  ASSERT_EQ(document.size(), 101u);
  EXPECT_EQ(document.begin().key(), "k0");  // file order kept
  internal::ObjectReader object(internal::JsonCursor(document, "big.json"));
  EXPECT_TRUE(object.Has("k99"));
  EXPECT_FALSE(object.Has("k100"));
  EXPECT_FALSE(object.Optional("k100").has_value());
  for (int i = 0; i < 99; ++i) EXPECT_EQ(object.Required("k" + std::to_string(i)).AsInt(), i);
  EXPECT_EQ(ErrorOf([&] { object.Finish(); }).rfind("big.json: k99: unknown key", 0), 0u);
  EXPECT_EQ(object.Required("k99").AsInt(), 99);
  EXPECT_NO_THROW(object.Finish());
}

// The root object's array handed over element by element (a dataset's frames, read one at a
// time): in order with their indices, scalars too, the document left with the array empty, and
// a member of the same name deeper in the document, or under another key, kept as it is.
TEST(JsonLimits, AnArrayHandedOverElementByElement) {
  const std::string text =
      R"({"a": {"frames": [1, 2]}, "frames": [{"id": "x", "n": [1, [2]]}, 7, [3]], "b": [4]})";
  std::istringstream in(text);
  std::vector<std::pair<std::size_t, std::string>> seen;
  const internal::Json document =
      internal::ParseJson(in, "<test>", "frames", [&](std::size_t index, internal::Json& element) {
        seen.emplace_back(index, element.dump());
      });
  ASSERT_EQ(seen.size(), 3u);
  EXPECT_EQ(seen[0], std::make_pair(std::size_t{0}, std::string(R"({"id":"x","n":[1,[2]]})")));
  EXPECT_EQ(seen[1], std::make_pair(std::size_t{1}, std::string("7")));
  EXPECT_EQ(seen[2], std::make_pair(std::size_t{2}, std::string("[3]")));
  EXPECT_EQ(document.dump(), R"({"a":{"frames":[1,2]},"frames":[],"b":[4]})");
  // Errors keep their paths: a syntax error in the third element.
  std::istringstream bad(R"({"frames": [{}, {}, {"id": }]})");
  try {
    internal::ParseJson(bad, "<bad>", "frames", [](std::size_t, internal::Json&) {});
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("<bad>: frames[2].id: invalid JSON"), std::string::npos)
        << e.what();
  }
}

// A dataset read so holds every frame whole: the example files, written by WriteDataset, come
// back byte for byte, and each frame is the one ReadFrameJson makes of its object alone.
TEST(JsonLimits, ADatasetsFramesReadOneByOne) {
  for (const char* name : {"undulating_road", "floor_grid", "paper_track"}) {
    const std::string path =
        testing::SourcePath(std::string("datasets/examples/") + name + ".json");
    std::ifstream file(path);
    const std::string text((std::istreambuf_iterator<char>(file)),
                           std::istreambuf_iterator<char>());
    const Dataset dataset = ReadDatasetFile(path);
    std::ostringstream again;
    WriteDataset(dataset, again);
    EXPECT_EQ(again.str(), text) << name;
    const internal::Json whole = internal::ParseJson(text, path);
    ASSERT_EQ(whole["frames"].size(), dataset.frames.size());
    for (std::size_t i = 0; i < dataset.frames.size(); i += 37) {
      Dataset one = dataset;
      one.frames = {ReadFrameJson(whole["frames"][i].dump(), path)};
      Dataset streamed = dataset;
      streamed.frames = {dataset.frames[i]};
      std::ostringstream a, b;
      WriteDataset(one, a);
      WriteDataset(streamed, b);
      EXPECT_EQ(a.str(), b.str()) << name << " frame " << i;
    }
  }
}

}  // namespace
}  // namespace groundcal
