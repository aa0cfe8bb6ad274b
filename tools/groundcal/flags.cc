// The command line's flags: gflags defines them (each in the file of the verb it belongs to, its
// default taken from the options struct it sets, so that every default is written once), holds
// their values, types, defaults and descriptions; this file sets them from the arguments of one
// verb and prints a verb's help.
//
// Why not gflags::ParseCommandLineFlags: it knows one flag set for the whole program (every
// verb's flags, and glog's), prints its --help for all of them, and exits with status 1 after
// --help, on an unknown flag and on a bad value, where groundcal promises a verb's own flags in
// its --help, exit 0 after it, and exit 2 for bad usage. A different flag library (CLI11, say)
// would give subcommands, but it is another dependency for every build and CI machine, and
// gflags stays anyway (glog uses it, and the benchmarks' flags are gflags). So the arguments are
// walked here, once, and each value goes through gflags::SetCommandLineOption, which parses and
// checks it as ParseCommandLineFlags would (and marks the flag as set: `is_default` is false).
#include <gflags/gflags.h>
#include <glog/logging.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "cli.h"
#include "groundcal/error.h"

DEFINE_string(dataset, "", "the dataset file (JSON, dataset-format.md)");
DEFINE_string(out, "",
              "where to write: a dataset (simulate, detect), a result (solve, refine), a "
              "directory (compare, render), a file (export)");
DEFINE_bool(log, false,
            "messages on stderr with glog's prefix (severity, date, time, thread, file:line), as "
            "for a log; without it a message starts with `groundcal VERB:`");
DECLARE_int32(v);  // glog's

namespace groundcal::cli {
namespace fs = std::filesystem;
namespace {

// The flags that every verb takes, after its own in its --help, each with the description
// --help gives it (nullptr: gflags').
struct CommonFlag {
  const char* name;
  const char* description;
};
constexpr CommonFlag kCommonFlags[] = {
    {"log", nullptr},
    {"v",
     "glog's verbosity: the VLOG(N) messages for N <= this (1: Ceres' reports, the online "
     "calibrator's figures; 2: each iteration), and glog's prefix as with --log"}};

bool Takes(const Verb& verb, const std::string& name) {
  return std::any_of(verb.flags.begin(), verb.flags.end(),
                     [&](const char* f) { return name == f; }) ||
         std::any_of(std::begin(kCommonFlags), std::end(kCommonFlags),
                     [&](const CommonFlag& f) { return name == f.name; });
}

// The flags that name a file or folder read or written. Their names go into what is written (a
// result's `dataset`, calibrate's command line), as JSON strings, which are UTF-8.
constexpr const char* kPathFlags[] = {"dataset", "out",    "result",         "scenario",
                                      "camera",  "target", "dataset_header", "debug_dir"};

// The length of the well-formed UTF-8 sequence at text[i] (no overlong forms, no surrogates, at
// most U+10FFFF), or 0.
std::size_t Utf8Length(const std::string& text, std::size_t i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char c = byte(i);
  if (c < 0x80) return 1;
  const std::size_t n = c >= 0xF0 ? 4 : c >= 0xE0 ? 3 : c >= 0xC2 ? 2 : 0;
  if (n == 0 || c > 0xF4 || i + n > text.size()) return 0;
  for (std::size_t k = 1; k < n; ++k) {
    if ((byte(i + k) & 0xC0) != 0x80) return 0;
  }
  const unsigned char d = byte(i + 1);
  if ((c == 0xE0 && d < 0xA0) || (c == 0xED && d > 0x9F) || (c == 0xF0 && d < 0x90) ||
      (c == 0xF4 && d > 0x8F)) {
    return 0;
  }
  return n;
}

// `text` with the bytes that are not UTF-8 shown as \xNN; nullopt when it is UTF-8.
std::optional<std::string> NotUtf8(const std::string& text) {
  std::string shown;
  bool bad = false;
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t n = Utf8Length(text, i);
    if (n == 0) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02X", static_cast<unsigned char>(text[i]));
      shown += hex;
      bad = true;
      ++i;
    } else {
      shown.append(text, i, n);
      i += n;
    }
  }
  return bad ? std::optional<std::string>(shown) : std::nullopt;
}

std::vector<std::string>& Positional() {
  static std::vector<std::string> arguments;
  return arguments;
}

bool IsBool(const std::string& name) {
  gflags::CommandLineFlagInfo info;
  return gflags::GetCommandLineFlagInfo(name.c_str(), &info) && info.type == "bool";
}

}  // namespace

namespace {
std::string& CommandLineText() {
  static std::string text;
  return text;
}
}  // namespace

const std::string& CommandLine() { return CommandLineText(); }

std::optional<int> ParseVerbFlags(const Verb& verb, int argc, char** argv) {
  // The command line as a shell would take it back: arguments with anything but letters,
  // digits and -_./=,:+ single-quoted.
  std::string& line = CommandLineText();
  line.clear();
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    const bool plain = !a.empty() && a.find_first_not_of(
                                         "abcdefghijklmnopqrstuvwxyz"
                                         "ABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                         "0123456789-_./=,:+") == std::string::npos;
    std::string quoted = "'";
    for (const char c : a) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
    line += (i ? " " : "") + (plain ? a : quoted + "'");
  }
  // The verb's own defaults become its flags' defaults: FLAGS_NAME holds them, FlagIsSet stays
  // false, and --help prints them.
  for (const VerbDefault& d : verb.defaults) {
    CHECK(Takes(verb, d.flag)) << verb.name << "'s default of a flag it does not take: " << d.flag;
    if (d.value.empty()) continue;
    CHECK(!gflags::SetCommandLineOptionWithMode(d.flag.c_str(), d.value.c_str(),
                                                gflags::SET_FLAGS_DEFAULT)
               .empty())
        << verb.name << "'s default --" << d.flag << "=" << d.value;
  }
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h" || a == "--helpfull") {
      PrintVerbHelp(verb, std::cout);
      return kExitOk;
    }
  }
  const auto bad = [&](const std::string& what) {
    std::cerr << "groundcal " << verb.name << ": " << what << '\n';
    return kExitBadInput;
  };
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--", 0) != 0) {
      if (verb.positional == nullptr) return bad("unexpected argument '" + a + "'");
      Positional().push_back(a);
      continue;
    }
    // --NAME=VALUE, --NAME VALUE, --BOOL, --noBOOL; gflags names use underscores, and users
    // type dashes too (--multi-set): both are taken.
    const std::size_t equals = a.find('=');
    std::string name = a.substr(2, equals == std::string::npos ? std::string::npos : equals - 2);
    std::replace(name.begin(), name.end(), '-', '_');
    std::optional<std::string> value;
    if (equals != std::string::npos) value = a.substr(equals + 1);
    if (!Takes(verb, name)) {
      // --noBOOL (or --no-BOOL) sets a boolean flag to false.
      std::string negated;
      if (name.rfind("no", 0) == 0) negated = name.substr(name.rfind("no_", 0) == 0 ? 3 : 2);
      if (negated.empty() || value || !Takes(verb, negated) || !IsBool(negated)) {
        return bad("unknown flag --" + name + " (see groundcal " + verb.name + " --help)");
      }
      name = negated;
      value = "false";
    }
    gflags::CommandLineFlagInfo info;
    CHECK(gflags::GetCommandLineFlagInfo(name.c_str(), &info)) << "verb flag --" << name;
    if (!value) {
      if (info.type == "bool") {
        value = "true";
      } else if (i + 1 < argc) {
        value = argv[++i];
      } else {
        return bad("--" + name + " needs a value");
      }
    }
    if (gflags::SetCommandLineOption(name.c_str(), value->c_str()).empty()) {
      return bad("--" + name + ": '" + *value + "' is not a valid " + info.type);
    }
    const bool path = std::any_of(std::begin(kPathFlags), std::end(kPathFlags),
                                  [&](const char* f) { return name == f; });
    if (const std::optional<std::string> shown = path ? NotUtf8(*value) : std::nullopt) {
      return bad("--" + name + " '" + *shown +
                 "': the name is not UTF-8 text (the outputs record file names as JSON strings, "
                 "which are): rename it");
    }
    if (*value == "-" && (name == "debug_dir" || (name == "out" && !verb.out_may_be_stdout))) {
      return bad("--" + name + " -: " + verb.name + " writes to a path, not to '-' (" +
                 (name == "out" ? "a file's contents go to the standard output with --out "
                                  "/dev/stdout; "
                                : "") +
                 "a file named - would be ./-)");
    }
  }
  return std::nullopt;
}

const std::vector<std::string>& PositionalArguments() { return Positional(); }

void PrintVerbHelp(const Verb& verb, std::ostream& out) {
  out << "Usage: " << verb.usage << "\nExample: " << verb.example << "\n\nFlags:\n";
  std::vector<std::pair<const char*, const char*>> flags;  // name, description (or nullptr)
  for (const char* flag : verb.flags) flags.emplace_back(flag, nullptr);
  for (const CommonFlag& f : kCommonFlags) flags.emplace_back(f.name, f.description);
  for (const auto& [flag, description] : flags) {
    gflags::CommandLineFlagInfo info;
    if (!gflags::GetCommandLineFlagInfo(flag, &info)) continue;
    if (description) info.description = description;
    std::string name = info.name;
    std::replace(name.begin(), name.end(), '_', '-');  // both spellings are accepted
    out << "  --" << name;
    if (info.type != "bool") out << "=" << (info.type == "string" ? "VALUE" : info.type);
    out << "\n      " << info.description;
    const auto own = std::find_if(verb.defaults.begin(), verb.defaults.end(),
                                  [&](const VerbDefault& d) { return d.flag == info.name; });
    if (own != verb.defaults.end()) {
      // The value is the flag's default now (ParseVerbFlags), or a rule without one.
      if (own->value.empty()) {
        out << " (without it: " << own->note << ")";
      } else {
        out << " (default: " << own->value << (own->note.empty() ? "" : "; " + own->note) << ")";
      }
    } else if (info.type == "double") {
      out << " (default: " << ShortestText(std::stod(info.default_value)) << ")";
    } else if (!info.default_value.empty()) {
      out << " (default: " << info.default_value << ")";
    }
    out << '\n';
  }
}

std::string ShortestText(double value) {
  char text[64];
  // Fixed point where it is short ("20", "0.03"), else the exponent form ("1e-06").
  const bool fixed = value != 0.0 && std::fabs(value) >= 1e-4 && std::fabs(value) < 1e15;
  for (int digits = fixed ? 0 : 1; digits <= 17; ++digits) {
    std::snprintf(text, sizeof text, fixed ? "%.*f" : "%.*g", digits, value);
    if (ParseNumber(text) == value) return text;
  }
  std::snprintf(text, sizeof text, "%.17g", value);
  return text;
}

void RequireFlag(const std::string& value, const char* flag) {
  if (value.empty()) throw InputError(std::string("--") + flag + " is required");
}

OutputCheck::OutputCheck(const std::vector<FlagPath>& inputs) { AddInputs(inputs); }

void OutputCheck::AddInputs(const std::vector<FlagPath>& inputs) {
  for (const FlagPath& in : inputs) {
    struct stat st {};
    if (!in.path.empty() && ::stat(in.path.c_str(), &st) == 0) {
      inputs_.emplace(std::make_pair(st.st_dev, st.st_ino), in);
    }
  }
}

void OutputCheck::RefuseInput(const FlagPath& out) const {
  struct stat st {};
  // Devices and FIFOs (--out /dev/null) are written, not replaced: only files count.
  if (!out.path.empty() && ::stat(out.path.c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
    RefuseInput(st, out.flag + " " + out.path);
  }
}

void OutputCheck::RefuseInput(const struct stat& out, const std::string& what) const {
  const auto found = inputs_.find(std::make_pair(out.st_dev, out.st_ino));
  if (found != inputs_.end()) {
    throw InputError(what + " is the same file as " + found->second.flag + " " +
                     found->second.path + ": refusing to write over an input");
  }
}

void OutputCheck::Claim(const FlagPath& out) {
  RefuseInput(out);
  // The same file as another output by its path, its folders' links resolved (it need not
  // exist yet).
  std::error_code ec;
  const fs::path absolute = fs::absolute(out.path, ec);
  fs::path folder = fs::weakly_canonical(absolute.parent_path(), ec);
  if (ec) folder = absolute.parent_path();
  const std::string key = (folder / absolute.filename()).lexically_normal().string();
  const auto [it, inserted] = outputs_.emplace(key, out);
  if (!inserted) {
    throw InputError(out.flag + " " + out.path + " is the same file as " + it->second.flag + " " +
                     it->second.path + ", which this run writes too: refusing to write it twice");
  }
}

void RefuseOutputOverInput(const std::vector<FlagPath>& inputs,
                           const std::vector<FlagPath>& outputs, bool stdout_is_output) {
  const OutputCheck check(inputs);
  for (const FlagPath& out : outputs) check.RefuseInput(out);
  struct stat st {};
  if (stdout_is_output && ::fstat(STDOUT_FILENO, &st) == 0 && S_ISREG(st.st_mode)) {
    check.RefuseInput(st, "the standard output");
  }
}

void FailedFrames::Add(const FrameResult& frame) {
  if (frame.ok) return;
  if (first_.size() < kShown) first_.push_back(frame.error);
  ++count_;
}

void FailedFrames::Warn() const {
  for (const std::string& error : first_) LOG(WARNING) << error;
  if (count_ > kShown) LOG(WARNING) << "... and " << count_ - kShown << " more frames failed";
}

void WarnAboutFailedFrames(const Result& result) {
  FailedFrames failed;
  for (const FrameResult& f : result.frames) failed.Add(f);
  failed.Warn();
}

int ReportRejectedFrames(const Dataset& dataset, const Result& result) {
  std::size_t rejected = 0;
  for (const Frame& frame : dataset.frames) rejected += frame.rejected ? 1 : 0;
  return ReportRejectedFrames(rejected, dataset.frames.size(), result.frames.size());
}

int ReportRejectedFrames(std::size_t rejected, std::size_t frames, std::size_t solved) {
  if (rejected > 0) {
    LOG(INFO) << rejected << " of " << frames
              << " frames are marked rejected (by detect) and are left out";
  }
  if (solved == 0) {
    LOG(ERROR) << "no frame to solve: every frame of the dataset is marked rejected";
    return kExitFramesFailed;
  }
  return -1;
}

}  // namespace groundcal::cli
