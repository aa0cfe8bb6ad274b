// groundcal overlay and groundcal bev: the pictures of a dataset that came from detect (frames
// with `image`) and a result, each into a folder written whole (OutputFolder); calibrate writes
// the same into its overlays/ and bev/.
#include "groundcal/views.h"

#include <gflags/gflags.h>
#include <glog/logging.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "cli.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/image_source.h"
#include "groundcal/output_file.h"
#include "groundcal/result.h"
#include "progress.h"

DECLARE_string(result);
DECLARE_bool(quiet);
DEFINE_double(bev_near, groundcal::ViewOptions{}.near,
              "overlay, bev, calibrate: the ground shown from this far ahead of the camera, m");
DEFINE_double(bev_far, groundcal::ViewOptions{}.far,
              "overlay, bev, calibrate: ... to this far ahead of the camera, m");
DEFINE_double(bev_half_width, groundcal::ViewOptions{}.half_width,
              "overlay, bev, calibrate: ... and this far either side of Y = 0, m");
DEFINE_double(bev_resolution, groundcal::ViewOptions{}.metres_per_pixel,
              "bev, calibrate: the bird's-eye view's metres per pixel");
DEFINE_int32(pictures_every, 1,
             "overlay, bev, report, calibrate: pictures of every N-th frame (0: none)");

namespace groundcal::cli {
namespace fs = std::filesystem;

ViewOptions ViewOptionsFromFlags() {
  ViewOptions o;
  o.near = FLAGS_bev_near;
  o.far = FLAGS_bev_far;
  o.half_width = FLAGS_bev_half_width;
  o.metres_per_pixel = FLAGS_bev_resolution;
  o.Check();
  if (FLAGS_pictures_every < 0) throw InputError("--pictures-every must be 0 or more");
  return o;
}

const std::vector<VerbDefault>& ViewDefaults() {
  static const std::vector<VerbDefault> defaults = {
      {"pictures_every", "",
       std::to_string(kDefaultPictures) +
           " frames spread over the recording, and every refused or unsolved frame"}};
  return defaults;
}

const std::vector<const char*>& ViewFlags() {
  static const std::vector<const char*> flags = {"bev_near", "bev_far", "bev_half_width",
                                                 "bev_resolution", "pictures_every"};
  return flags;
}

std::vector<std::size_t> PictureFrames(const Dataset& dataset, const Result& result) {
  std::vector<std::size_t> frames;
  const std::size_t n = dataset.frames.size();
  if (FlagIsSet("pictures_every")) {
    if (FLAGS_pictures_every == 0) return frames;
    for (std::size_t k = 0; k < n; k += static_cast<std::size_t>(FLAGS_pictures_every)) {
      frames.push_back(k);
    }
    return frames;
  }
  std::map<std::string, const FrameResult*> by_id;
  for (const FrameResult& f : result.frames) by_id[f.id] = &f;
  const std::size_t step = (n + kDefaultPictures - 1) / kDefaultPictures;
  for (std::size_t k = 0; k < n; ++k) {
    const Frame& frame = dataset.frames[k];
    const auto found = by_id.find(frame.id);
    const bool solved = !frame.rejected && found != by_id.end() && found->second->ok;
    if (k % std::max<std::size_t>(step, 1) == 0 || !solved) frames.push_back(k);
  }
  return frames;
}

void CheckResultOfDataset(const Dataset& dataset, const std::string& dataset_path,
                          const Result& result, const std::string& result_path) {
  std::set<std::string> ids;
  for (const Frame& f : dataset.frames) ids.insert(f.id);
  std::size_t unknown = 0;
  const std::string* first_unknown = nullptr;
  std::set<std::string> in_result;
  for (const FrameResult& f : result.frames) {
    in_result.insert(f.id);
    if (ids.count(f.id) > 0) continue;
    if (unknown++ == 0) first_unknown = &f.id;
  }
  const std::string counts = std::to_string(result.frames.size()) + " frames; " + dataset_path +
                             " has " + std::to_string(dataset.frames.size());
  if (unknown > 0 && unknown == result.frames.size()) {
    throw InputError(result_path + ": none of its frames is a frame of the dataset (" + counts +
                     "; its first frame is \"" + *first_unknown +
                     "\"): the result is of another dataset");
  }
  if (unknown > 0) {
    throw InputError(result_path + ": " + std::to_string(unknown) +
                     " of its frames are not frames of the dataset (" + counts +
                     "; the first is \"" + *first_unknown +
                     "\"): the result's frames do not match the dataset's");
  }
  // A result of some of the frames (another run's, or the dataset grew since): drawn, said.
  std::size_t missing = 0;
  const std::string* first_missing = nullptr;
  for (const Frame& f : dataset.frames) {
    if (f.rejected || in_result.count(f.id) > 0) continue;
    if (missing++ == 0) first_missing = &f.id;
  }
  if (missing > 0) {
    LOG(WARNING) << dataset_path << ": " << missing << " of its " << dataset.frames.size()
                 << " frames (not rejected) are not in " << result_path << " (the first is \""
                 << *first_missing << "\"; the result has " << result.frames.size()
                 << " frames): they are drawn without a pose, as \"not in the result\"";
  }
}

int WriteViews(const Dataset& dataset, const std::string& dataset_path, const Result& result,
               const std::string& out, ViewKind kind, const ViewOptions& options) {
  const std::vector<std::size_t> drawn = PictureFrames(dataset, result);
  if (drawn.empty()) return 0;
  std::map<std::string, const FrameResult*> by_id;
  for (const FrameResult& f : result.frames) by_id[f.id] = &f;
  const fs::path base = fs::path(dataset_path).parent_path();
  // The frames to draw: every --pictures-every-th, with an image file (a video's frames are not
  // read back yet); bird's-eye views of the solved frames only.
  struct Job {
    const Frame* frame;
    const FrameResult* result;
    std::string file;
  };
  std::vector<Job> jobs;
  int no_image = 0;
  for (const std::size_t k : drawn) {
    const Frame& frame = dataset.frames[k];
    const auto found = by_id.find(frame.id);
    const FrameResult* r = found == by_id.end() ? nullptr : found->second;
    if (kind == ViewKind::kBirdsEye && (frame.rejected || r == nullptr || !r->ok)) continue;
    if (!frame.image || ImageSource::IsVideoFrame(*frame.image)) {
      ++no_image;
      continue;
    }
    const fs::path file =
        fs::path(*frame.image).is_absolute() ? fs::path(*frame.image) : base / *frame.image;
    jobs.push_back({&frame, r, file.string()});
  }
  // No picture over an image of the dataset (--out the images' folder), before one is written.
  const OutputCheck check(ImageFilesOf(dataset, base.empty() ? "." : base.string()));
  for (const Job& job : jobs)
    check.RefuseInput({"--out", (fs::path(out) / (job.frame->id + ".png")).string()});
  OutputFolder folder(out);
  ProgressBar progress(kind == ViewKind::kOverlay ? "overlays" : "bird's-eye views", jobs.size(),
                       !FLAGS_quiet);
  // Drawn on every core, a batch at a time (a batch's PNGs held: a few MB each), written in order.
  const std::size_t threads = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t batch = 8 * threads;
  for (std::size_t begin = 0; begin < jobs.size(); begin += batch) {
    const std::size_t end = std::min(jobs.size(), begin + batch);
    std::vector<std::string> png(end - begin);
    std::vector<std::exception_ptr> failed(end - begin);
    std::atomic<std::size_t> next{begin};
    const auto work = [&] {
      for (std::size_t k = next++; k < end; k = next++) {
        const Job& job = jobs[k];
        try {
          png[k - begin] = kind == ViewKind::kOverlay
                               ? OverlayPng(job.file, dataset, *job.frame, job.result, options)
                               : BirdsEyePng(job.file, dataset.camera, job.result->pose,
                                             dataset.camera_x, dataset.line_sets, options);
        } catch (...) {
          failed[k - begin] = std::current_exception();
        }
      }
    };
    std::vector<std::thread> pool;
    for (std::size_t t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
    for (std::thread& t : pool) t.join();
    for (std::size_t k = begin; k < end; ++k) {
      if (failed[k - begin]) std::rethrow_exception(failed[k - begin]);
      folder.Write(jobs[k].frame->id + ".png", png[k - begin]);
    }
    progress.Update(end);
  }
  progress.Finish();
  folder.Commit();
  if (no_image > 0) {
    LOG(WARNING) << no_image << " frames have no image file to draw on (a video's frames are "
                 << "not drawn yet)";
  }
  return static_cast<int>(jobs.size());
}

namespace {

int RunViews(ViewKind kind) {
  RequireFlag(FLAGS_dataset, "dataset");
  RequireFlag(FLAGS_result, "result");
  RequireFlag(FLAGS_out, "out");
  RefuseOutputOverInput({{"--dataset", FLAGS_dataset}, {"--result", FLAGS_result}},
                        {{"--out", FLAGS_out}});
  const ViewOptions options = ViewOptionsFromFlags();
  const Dataset dataset = ReadDatasetFile(FLAGS_dataset);
  const Result result = ReadResultFile(FLAGS_result);
  CheckResultOfDataset(dataset, FLAGS_dataset, result, FLAGS_result);
  const int written = WriteViews(dataset, FLAGS_dataset, result, FLAGS_out, kind, options);
  LOG(INFO) << written << (kind == ViewKind::kOverlay ? " overlays" : " bird's-eye views") << " -> "
            << FLAGS_out;
  return kExitOk;
}

int RunOverlay() { return RunViews(ViewKind::kOverlay); }
int RunBev() { return RunViews(ViewKind::kBirdsEye); }

}  // namespace

Verb PictureVerb(const char* name, const char* usage, const char* example, int (*run)()) {
  Verb v = {name, usage, example, {"dataset", "result", "out"}, run};
  v.flags.insert(v.flags.end(), ViewFlags().begin(), ViewFlags().end());
  v.flags.push_back("quiet");
  v.defaults = ViewDefaults();
  return v;
}

const Verb& OverlayVerb() {
  static const Verb verb = PictureVerb(
      "overlay", "groundcal overlay --dataset D --result R --out DIR [--pictures-every N]",
      "groundcal overlay --dataset left-calibration/dataset.json --result "
      "left-calibration/refined.json "
      "--out left-overlays",
      &RunOverlay);
  return verb;
}

const Verb& BevVerb() {
  static const Verb verb =
      PictureVerb("bev",
                  "groundcal bev --dataset D --result R --out DIR [--bev-near M --bev-far M "
                  "--bev-half-width M --bev-resolution M] [--pictures-every N]",
                  "groundcal bev --dataset left-calibration/dataset.json --result "
                  "left-calibration/refined.json --out left-bev",
                  &RunBev);
  return verb;
}

}  // namespace groundcal::cli
