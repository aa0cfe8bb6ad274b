// groundcal report: a result of a dataset from detect as a page a person checks at a glance
// (cli.h, WriteReport); calibrate writes the same into its folder.
#include <fcntl.h>
#include <gflags/gflags.h>
#include <glog/logging.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "cli.h"
#include "groundcal/calibration_file.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/image_source.h"
#include "groundcal/output_file.h"
#include "groundcal/pose_parameter.h"
#include "groundcal/result.h"

extern char** environ;

DECLARE_string(result);

namespace groundcal::cli {
namespace {

namespace fs = std::filesystem;

// report_plots.py: installed beside the program (../share/groundcal/), else the source tree's.
std::string PlotsScript() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / "share/groundcal/report_plots.py";
    if (fs::exists(installed, ec)) return installed.string();
  }
  return std::string(GROUNDCAL_SOURCE_DIR) + "/tools/report/report_plots.py";
}

// Runs `argv` (no shell), its output to `log`; its exit code, or -1 when it cannot start.
int Run(const std::vector<std::string>& argv, const std::string& log) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = 0;
  const int started = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (started != 0) return -1;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string Html(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// A file name as a relative URL (ids are file names: only '%', '#', '?' and spaces need it).
std::string Url(const std::string& name) {
  std::string out;
  for (const char c : name) {
    char hex[4];
    if (c == '%' || c == '#' || c == '?' || c == ' ' || c == '"') {
      std::snprintf(hex, sizeof hex, "%%%02X", static_cast<unsigned char>(c));
      out += hex;
    } else {
      out += c;
    }
  }
  return out;
}

// "1.3501" and "0.0206", to the sigma's second significant digit; "not observed" without one
// (held at its seed: the sentence under the table says what that means).
std::pair<std::string, std::string> ValueAndSigma(double value, std::optional<double> sigma,
                                                  int digits) {
  digits = DecimalsFor(sigma, digits);
  char v[64], s[64] = "not observed";
  std::snprintf(v, sizeof v, "%.*f", digits, value);
  if (sigma) std::snprintf(s, sizeof s, "%.*f", digits, *sigma);
  return {v, s};
}

}  // namespace

void WriteReport(const Dataset& dataset, const std::string& dataset_path, const Result& result,
                 const std::string& result_path, const Calibration& c, const std::string& out,
                 bool views_written, const ViewOptions& views) {
  if (!views_written) {
    WriteViews(dataset, dataset_path, result, (fs::path(out) / "overlays").string(),
               ViewKind::kOverlay, views);
    WriteViews(dataset, dataset_path, result, (fs::path(out) / "bev").string(), ViewKind::kBirdsEye,
               views);
  }
  // The plots, made in a temporary folder and put in place whole.
  std::string plots_note;
  {
    std::string scratch = (fs::temp_directory_path() / "groundcal-plots-XXXXXX").string();
    if (mkdtemp(scratch.data()) == nullptr) throw Error("cannot make a temporary folder");
    const std::string log = scratch + "/log.txt";
    // The python3 on the PATH, then Debian's (where python3-matplotlib installs), if that fails.
    int code = Run({"python3", PlotsScript(), result_path, scratch}, log);
    if (code != 0 && fs::exists("/usr/bin/python3")) {
      code = Run({"/usr/bin/python3", PlotsScript(), result_path, scratch}, log);
    }
    if (code == 0 && fs::exists(scratch + "/pose.png")) {
      OutputFolder plots((fs::path(out) / "plots").string());
      for (const char* name : {"pose.png", "residuals.png"})
        plots.Write(name, ReadFile(scratch + "/" + name));
      plots.Commit();
    } else {
      plots_note =
          "The plots are missing: python3 with matplotlib (Debian's python3-matplotlib) "
          "could not draw them: " +
          ReadFile(log);
      LOG(WARNING) << plots_note;
    }
    std::error_code ec;
    fs::remove_all(scratch, ec);
  }

  std::map<std::string, const FrameResult*> by_id;
  for (const FrameResult& f : result.frames) by_id[f.id] = &f;
  std::map<std::string, int> reasons;
  for (const auto& [id, reason] : c.refused) ++reasons[reason];
  std::ostringstream html, md;
  html << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
       << "<title>groundcal: camera to ground</title>\n<style>\n"
       << "body{font-family:sans-serif;margin:2em;max-width:1200px}"
       << "table{border-collapse:collapse}td,th{padding:3px 10px;text-align:right}"
       << "th{background:#eee}td.l,th.l{text-align:left}.answer td{font-size:1.2em}"
       << ".frames{display:flex;flex-wrap:wrap;gap:10px}.frame{width:250px;font-size:0.8em}"
       << ".frame img{width:250px}.refused{color:#c00}.note{color:#a60}\n"
       << "</style></head>\n<body>\n<h1>Camera to ground</h1>\n";
  md << "# Camera to ground\n\n";
  // The self-check first (calibrate: CheckModel): a model that does not fit is no answer.
  if (!c.problem.empty()) {
    html << "<p class=\"refused\"><strong>Not an answer: " << Html(c.problem) << ".</strong></p>\n";
    md << "**Not an answer: " << c.problem << ".**\n\n";
  }
  if (!c.model_choice.empty()) {
    html << "<p class=\"note\">Model: " << Html(c.model_choice) << ".</p>\n";
    md << "Model: " << c.model_choice << ".\n\n";
  }
  html << "<p>" << Html(c.pose_from == "mount" ? "The static mount" : "The " + c.pose_from)
       << ", 1&sigma;:</p>\n<table class=\"answer\"><tr><th class=\"l\"></th><th>value</th>"
       << "<th>1&sigma;</th><th class=\"l\">unit</th></tr>\n";
  md << (c.pose_from == "mount" ? "The static mount" : "The " + c.pose_from)
     << ", 1σ:\n\n| | value | 1σ | unit |\n|---|---|---|---|\n";
  for (const PoseParameter p : kAllPoseParameters) {
    const auto [v, s] = ValueAndSigma(Get(c.pose, p), SigmaOf(c, p), IsAngle(p) ? 3 : 4);
    html << "<tr><td class=\"l\">" << PoseParameterName(p) << "</td><td>" << v << "</td><td>" << s
         << "</td><td class=\"l\">" << PoseParameterUnit(p) << "</td></tr>\n";
    md << "| " << PoseParameterName(p) << " | " << v << " | " << s << " | " << PoseParameterUnit(p)
       << " |\n";
  }
  html << "</table>\n";
  if (!c.unobservable.empty()) {
    const std::string held = HeldAtSeedSentence(c.unobservable);
    html << "<p class=\"note\">" << Html(held) << "</p>\n";
    md << "\n" << held << "\n";
  }
  char summary[256];
  std::snprintf(summary, sizeof summary, "Frames: %zu of %d used, %zu refused%s", c.used.size(),
                c.frames, c.refused.size(), c.rms_px ? "; residual RMS " : "");
  std::string rms;
  if (c.rms_px) {
    char text[32];
    std::snprintf(text, sizeof text, "%.2f px", *c.rms_px);
    rms = text;
  }
  html << "<p>" << summary << rms << ". Method: " << Html(result.method) << " (" << c.model
       << " model). Data: <code>" << Html(dataset_path) << "</code>, <code>" << Html(result_path)
       << "</code>.</p>\n";
  md << "\n"
     << summary << rms << ". Method: " << result.method << " (" << c.model << " model). Data: `"
     << dataset_path << "`, `" << result_path << "`.\n\n";
  html << "<h2>Over the recording</h2>\n";
  md << "## Over the recording\n\n";
  if (plots_note.empty()) {
    html << "<p><img src=\"plots/pose.png\" alt=\"pose per frame\"></p>\n"
         << "<p><img src=\"plots/residuals.png\" alt=\"residual histogram\"></p>\n";
    md << "![pose per frame](plots/pose.png)\n\n![residual histogram](plots/residuals.png)\n\n";
  } else {
    html << "<p class=\"note\">" << Html(plots_note) << "</p>\n";
    md << plots_note << "\n\n";
  }
  if (!reasons.empty()) {
    html << "<h2>Refused frames, by reason</h2>\n<table><tr><th>frames</th>"
         << "<th class=\"l\">reason</th></tr>\n";
    md << "## Refused frames, by reason\n\n| frames | reason |\n|---|---|\n";
    for (const auto& [reason, n] : reasons) {
      html << "<tr><td>" << n << "</td><td class=\"l\">" << Html(reason) << "</td></tr>\n";
      md << "| " << n << " | " << reason << " |\n";
    }
    html << "</table>\n";
    md << "\n";
  }
  html << "<h2>Frames</h2>\n<div class=\"frames\">\n";
  md << "## Frames\n\n| frame | overlay | bird's-eye view | |\n|---|---|---|---|\n";
  for (const std::size_t k : PictureFrames(dataset, result)) {
    const Frame& frame = dataset.frames[k];
    if (!frame.image || ImageSource::IsVideoFrame(*frame.image)) continue;
    const auto found = by_id.find(frame.id);
    const bool solved = !frame.rejected && found != by_id.end() && found->second->ok;
    const std::string overlay = "overlays/" + Url(frame.id) + ".png";
    const std::string bev = "bev/" + Url(frame.id) + ".png";
    std::string words = solved ? ""
                               : (frame.rejected         ? *frame.rejected
                                  : found != by_id.end() ? found->second->error
                                                         : "not in the result");
    html << "<div class=\"frame\"><a href=\"" << overlay << "\"><img src=\"" << overlay
         << "\" alt=\"" << Html(frame.id) << "\" loading=\"lazy\"></a><br>" << Html(frame.id);
    if (solved) html << " &middot; <a href=\"" << bev << "\">bird's-eye view</a>";
    if (!words.empty()) html << "<br><span class=\"refused\">" << Html(words) << "</span>";
    html << "</div>\n";
    md << "| " << frame.id << " | [overlay](" << overlay << ") | "
       << (solved ? "[bird's-eye view](" + bev + ")" : "—") << " | " << words << " |\n";
  }
  html << "</div>\n<p>" << Html(c.command_line) << "<br>groundcal " << Html(c.version)
       << "</p>\n"
       // Say in the console which images did not load (a test opens the page in a browser).
       << "<script>\nwindow.addEventListener('load', function () {\n"
       << "  var missing = 0, images = document.images;\n"
       << "  for (var i = 0; i < images.length; ++i) {\n"
       << "    if (images[i].loading === 'lazy') images[i].loading = 'eager';\n"
       << "  }\n"
       << "  setTimeout(function () {\n"
       << "    for (var i = 0; i < images.length; ++i) {\n"
       << "      if (!images[i].complete || images[i].naturalWidth === 0) {\n"
       << "        ++missing; console.error('missing image: ' + images[i].getAttribute('src'));\n"
       << "      }\n"
       << "    }\n"
       << "    document.body.setAttribute('data-images', images.length);\n"
       << "    document.body.setAttribute('data-missing', missing);\n"
       << "  }, 200);\n"
       << "});\n</script>\n</body></html>\n";
  md << "\n`" << c.command_line << "`, groundcal " << c.version << "\n";
  OutputFolder folder(out);
  folder.Write("report.html", html.str());
  folder.Write("report.md", md.str());
  folder.Commit();
}

namespace {

int RunReport() {
  RequireFlag(FLAGS_dataset, "dataset");
  RequireFlag(FLAGS_result, "result");
  RequireFlag(FLAGS_out, "out");
  RefuseOutputOverInput({{"--dataset", FLAGS_dataset}, {"--result", FLAGS_result}},
                        {{"--out", FLAGS_out},
                         {"--out", FLAGS_out + "/report.html"},
                         {"--out", FLAGS_out + "/report.md"}});
  const ViewOptions views = ViewOptionsFromFlags();
  const Dataset dataset = ReadDatasetFile(FLAGS_dataset);
  const Result result = ReadResultFile(FLAGS_result);
  CheckResultOfDataset(dataset, FLAGS_dataset, result, FLAGS_result);
  WriteReport(dataset, FLAGS_dataset, result, FLAGS_result,
              CalibrationOfRun(dataset, result, dataset.camera), FLAGS_out,
              /*views_written=*/false, views);
  std::cout << "-> " << (fs::path(FLAGS_out) / "report.html").string() << std::endl;
  return kExitOk;
}

}  // namespace

const Verb& ReportVerb() {
  static const Verb verb =
      PictureVerb("report", "groundcal report --dataset D --result R --out DIR",
                  "groundcal report --dataset left-calibration/dataset.json --result "
                  "left-calibration/refined.json --out left-report",
                  &RunReport);
  return verb;
}

}  // namespace groundcal::cli
