// The groundcal command line: simulate, solve, refine, compare, evaluate,
// render, detect, calibrate, overlay, bev, report, track, export; one file per verb
// (tools/groundcal/VERB.cc), the flags in flags.cc.
//
//   groundcal simulate --scenario S --out D
//   groundcal solve    --dataset D --out R [--situation auto|a|b|c|d|e] [--multi-set all|best]
//   groundcal refine   --dataset D --out R [--model per_frame|mount] [--loss cauchy ...]
//   groundcal compare  --dataset D --out DIR [--methods closed_form,refined,...]
//   groundcal evaluate --dataset D --result R [--csv] [--poses]
//   groundcal render   --scenario S --out DIR
//   groundcal detect   --images PATH... --camera CAM --target T --out D [--every N ...]
//   groundcal track    --dataset D --out R.jsonl | --stdin --dataset-header H | --images ...
//   groundcal export   --result R --format ros|urdf|opencv|json|camera_info --out F [--frame ID]
//
// Exit codes (guard.h): 0 success, 1 some frames could not be solved (the run went through), 2 bad
// input or usage (flags, files, an output that is an input), 3 internal error (an exception that
// is not a groundcal error: a bug, or out of memory).
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "cli.h"
#include "groundcal/error.h"
#include "groundcal/output_file.h"
#include "guard.h"

DECLARE_bool(log);  // flags.cc
DECLARE_int32(v);   // glog's

namespace groundcal::cli {
namespace {

// The verb that runs, for the messages' prefix.
std::string& VerbName() {
  static std::string name;
  return name;
}

// Whether messages take glog's prefix: --log or --v (or glog's own log_prefix turned off).
bool LogPrefix() { return FLAGS_log || FLAGS_v > 0; }

#ifdef GLOG_CUSTOM_PREFIX_SUPPORT
// A message's prefix (glog adds a space after it). For a person: "groundcal VERB:", with
// "warning:" or "error:" for those. With --log or --v (and for a fatal error, a bug): glog's own,
// "I20261225 10:52:04.123456  1234 refine.cc:12]".
void Prefix(std::ostream& s, const google::LogMessageInfo& m, void* /*data*/) {
  const char severity = m.severity[0];
  if (LogPrefix() || severity == 'F') {
    const google::LogMessageTime& t = m.time;
    char year[16] = "";
    if (FLAGS_log_year_in_prefix) std::snprintf(year, sizeof year, "%04d", 1900 + t.year());
    char text[64];
    std::snprintf(text, sizeof text, "%c%s%02d%02d %02d:%02d:%02d.%06d %5d", severity, year,
                  1 + t.month(), t.day(), t.hour(), (t.min)(), t.sec(), static_cast<int>(t.usec()),
                  m.thread_id);
    s << text << ' ' << m.filename << ':' << m.line_number << ']';
    return;
  }
  s << "groundcal" << (VerbName().empty() ? "" : " ") << VerbName() << ':';
  if (severity == 'W') s << " warning:";
  if (severity == 'E') s << " error:";
}
#endif

// In the order of the usage.
const std::vector<const Verb*>& Verbs() {
  static const std::vector<const Verb*> verbs = {
      &SimulateVerb(), &SolveVerb(),  &RefineVerb(),    &CompareVerb(), &EvaluateVerb(),
      &RenderVerb(),   &DetectVerb(), &CalibrateVerb(), &OverlayVerb(), &BevVerb(),
      &ReportVerb(),   &TrackVerb(),  &ExportVerb()};
  return verbs;
}

void PrintUsage(std::ostream& out) {
  out << "groundcal: calibrate a camera against parallel ground lines.\n\nUsage:\n";
  for (const Verb* v : Verbs()) out << "  " << v->usage << '\n';
  out << "\nRun `groundcal VERB --help` for a verb's flags. Exit codes: 0 ok, 1 some frames "
         "failed, 2 bad input or usage, 3 internal error.\n";
}

int Main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h" ||
      std::string(argv[1]) == "help") {
    PrintUsage(argc < 2 ? std::cerr : std::cout);
    return argc < 2 ? kExitBadInput : kExitOk;
  }
  const Verb* verb = nullptr;
  for (const Verb* v : Verbs()) {
    if (argv[1] == std::string(v->name)) verb = v;
  }
  if (verb == nullptr) {
    std::cerr << "groundcal: unknown verb '" << argv[1] << "'\n\n";
    PrintUsage(std::cerr);
    return kExitBadInput;
  }
  return RunGuarded(
      verb->name,
      [&] {
        VerbName() = verb->name;
        if (const std::optional<int> exit_code = ParseVerbFlags(*verb, argc, argv)) {
          return *exit_code;
        }
#ifndef GLOG_CUSTOM_PREFIX_SUPPORT
        FLAGS_log_prefix = LogPrefix();  // no prefix of ours: glog's or none
#endif
        return verb->run();
      },
      std::cerr);
}

}  // namespace
}  // namespace groundcal::cli

int main(int argc, char** argv) {
#ifdef GLOG_CUSTOM_PREFIX_SUPPORT
  google::InitGoogleLogging(argv[0], &groundcal::cli::Prefix);
#else
  google::InitGoogleLogging(argv[0]);
#endif
  FLAGS_logtostderr = true;
  // SIGTERM, SIGINT, SIGHUP: the hidden temporaries of the outputs removed, then the same end.
  groundcal::RemoveTemporariesOnSignals();
  // Main guards the verbs; this catches what the usage and the verb lookup could throw.
  return groundcal::cli::RunGuarded(
      "", [&] { return groundcal::cli::Main(argc, argv); }, std::cerr);
}
