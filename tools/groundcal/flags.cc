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

namespace groundcal::cli {
namespace {

bool Takes(const Verb& verb, const std::string& name) {
  return std::any_of(verb.flags.begin(), verb.flags.end(),
                     [&](const char* f) { return name == f; });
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
  }
  return std::nullopt;
}

const std::vector<std::string>& PositionalArguments() { return Positional(); }

void PrintVerbHelp(const Verb& verb, std::ostream& out) {
  out << "Usage: " << verb.usage << "\nExample: " << verb.example << "\n\nFlags:\n";
  for (const char* flag : verb.flags) {
    gflags::CommandLineFlagInfo info;
    if (!gflags::GetCommandLineFlagInfo(flag, &info)) continue;
    std::string name = info.name;
    std::replace(name.begin(), name.end(), '_', '-');  // both spellings are accepted
    out << "  --" << name;
    if (info.type != "bool") out << "=" << (info.type == "string" ? "VALUE" : info.type);
    out << "\n      " << info.description;
    if (!info.default_value.empty()) out << " (default: " << info.default_value << ")";
    out << '\n';
  }
}

void RequireFlag(const std::string& value, const char* flag) {
  if (value.empty()) throw InputError(std::string("--") + flag + " is required");
}

void RefuseOutputOverInput(const std::vector<FlagPath>& inputs,
                           const std::vector<FlagPath>& outputs, bool stdout_is_output) {
  std::vector<std::pair<FlagPath, struct stat>> files;  // the inputs that exist
  for (const FlagPath& in : inputs) {
    struct stat st {};
    if (!in.path.empty() && ::stat(in.path.c_str(), &st) == 0) files.push_back({in, st});
  }
  const auto refuse_if_input = [&](const struct stat& out, const std::string& what) {
    for (const auto& [in, st] : files) {
      if (st.st_dev == out.st_dev && st.st_ino == out.st_ino) {
        throw InputError(what + " is the same file as " + in.flag + " " + in.path +
                         ": refusing to write over an input");
      }
    }
  };
  for (const FlagPath& out : outputs) {
    struct stat st {};
    // Devices and FIFOs (--out /dev/null) are written, not replaced: only files count.
    if (!out.path.empty() && ::stat(out.path.c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
      refuse_if_input(st, out.flag + " " + out.path);
    }
  }
  struct stat st {};
  if (stdout_is_output && ::fstat(STDOUT_FILENO, &st) == 0 && S_ISREG(st.st_mode)) {
    refuse_if_input(st, "the standard output");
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
