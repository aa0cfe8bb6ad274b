// Image files and video frames, one at a time (image_source.h).
#include "groundcal/image_source.h"

#include <glob.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "groundcal/detect.h"
#include "groundcal/error.h"

namespace groundcal {
namespace fs = std::filesystem;
namespace {

constexpr const char* kImageExtensions[] = {".png", ".jpg",  ".jpeg", ".bmp",
                                            ".tif", ".tiff", ".pgm",  ".ppm"};
constexpr const char* kExtensionList = "png, jpg, jpeg, bmp, tif, tiff, pgm, ppm";

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool HasGlobCharacters(const std::string& path) {
  return path.find_first_of("*?[") != std::string::npos;
}

bool IsHidden(const fs::path& path) {
  const std::string name = path.filename().string();
  return !name.empty() && name[0] == '.';
}

// `file` relative to the folder `base`, both with their folders' symbolic links resolved (not the
// file's own: a link in an image folder keeps its name), so that joining the dataset's folder and
// the result finds the file.
std::string RelativePath(const std::string& file, const std::string& base) {
  std::error_code ec;
  const fs::path absolute = fs::absolute(file, ec);
  if (ec) return file;
  fs::path folder = fs::weakly_canonical(absolute.parent_path(), ec);
  if (ec) folder = absolute.parent_path();
  fs::path base_folder = fs::weakly_canonical(fs::absolute(base.empty() ? "." : base, ec), ec);
  if (ec) return file;
  const fs::path relative = (folder / absolute.filename()).lexically_relative(base_folder);
  return relative.empty() ? (folder / absolute.filename()).generic_string()
                          : relative.generic_string();
}

std::string ErrnoText(int error) { return std::strerror(error); }

// The image files of a folder, sorted by name (byte order).
std::vector<std::string> FolderImages(const std::string& folder) {
  std::error_code ec;
  fs::directory_iterator it(folder, ec);
  if (ec) throw InputError(folder + ": cannot list the directory: " + ec.message());
  std::vector<std::string> names;
  for (; it != fs::directory_iterator(); it.increment(ec)) {
    const fs::path& path = it->path();
    std::error_code type_ec;
    if (IsHidden(path) || !ImageSource::IsImageFile(path.string()) ||
        !fs::is_regular_file(it->status(type_ec))) {
      continue;
    }
    names.push_back(path.filename().string());
  }
  if (ec) throw InputError(folder + ": cannot list the directory: " + ec.message());
  std::sort(names.begin(), names.end());
  std::vector<std::string> files;
  files.reserve(names.size());
  for (const std::string& name : names) files.push_back((fs::path(folder) / name).string());
  return files;
}

// The image files a glob matches, sorted by name (byte order).
std::vector<std::string> GlobImages(const std::string& pattern) {
  glob_t matches{};
  const int status = ::glob(pattern.c_str(), GLOB_ERR, nullptr, &matches);
  std::vector<std::string> all;
  for (std::size_t k = 0; status == 0 && k < matches.gl_pathc; ++k) {
    all.emplace_back(matches.gl_pathv[k]);
  }
  globfree(&matches);
  if (status == GLOB_NOMATCH) throw InputError(pattern + ": the glob matches nothing");
  if (status != 0)
    throw InputError(pattern + ": the glob cannot be expanded (a folder unreadable?)");
  std::vector<std::string> files;
  for (const std::string& path : all) {
    std::error_code ec;
    if (ImageSource::IsImageFile(path) && fs::is_regular_file(path, ec)) files.push_back(path);
  }
  if (files.empty()) {
    throw InputError(pattern + ": the glob matches " + std::to_string(all.size()) +
                     " paths and no image file (" + kExtensionList + ")");
  }
  std::sort(files.begin(), files.end());
  return files;
}

// The bytes of a file; InputError when it cannot be read.
std::vector<unsigned char> ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot read: " + ErrnoText(errno));
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                   std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(path + ": cannot read: " + ErrnoText(errno));
  return bytes;
}

std::string FrameNumber(long long k) {
  char text[32];
  std::snprintf(text, sizeof text, "%06lld", k);
  return text;
}

// Seconds as the user would type them back: "2.5", "0.0333333".
std::string Seconds(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", s);
  return text;
}

// Fills `frame` from a decoded image (or marks it refused).
void SetPixels(SourceFrame& frame, const cv::Mat& decoded, const std::string& file) {
  frame.decoded.reset();
  frame.grey.reset();
  frame.width = 0;
  frame.height = 0;
  frame.rejected.reset();
  if (decoded.empty()) {
    frame.rejected = "cannot decode " + file;
    return;
  }
  try {
    auto owned = std::make_shared<const cv::Mat>(decoded);
    const cv::Mat grey = ToGrey8(*owned, file);
    frame.grey = grey.data == owned->data ? owned : std::make_shared<const cv::Mat>(grey);
    frame.decoded = std::move(owned);
    frame.width = decoded.cols;
    frame.height = decoded.rows;
  } catch (const InputError& e) {
    frame.rejected = e.what();
  }
}

}  // namespace

struct ImageSource::Impl {
  ImageSourceOptions options;
  // Image files.
  std::vector<std::string> files;
  std::size_t next_file = 0;
  // Video.
  bool video = false;
  std::string video_path;
  std::string video_image;  // video_path relative to options.relative_to
  cv::VideoCapture capture;
  double fps = 0.0;                                       // 0: unknown
  std::optional<long long> count;                         // the container's frame count
  long long first = 0;                                    // the first frame read
  long long end = std::numeric_limits<long long>::max();  // first frame not read
  long long position = 0;                                 // the next frame to grab

  void OpenVideo(const std::string& path);
  bool NextFile(SourceFrame& frame);
  bool NextVideoFrame(SourceFrame& frame);
};

bool ImageSource::IsImageFile(const std::string& path) {
  const std::string extension = Lower(fs::path(path).extension().string());
  return std::any_of(std::begin(kImageExtensions), std::end(kImageExtensions),
                     [&](const char* e) { return extension == e; });
}

ImageSource::ImageSource(const std::vector<std::string>& paths, const ImageSourceOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  if (options.every < 1) {
    throw InputError("--every " + std::to_string(options.every) + ": must be 1 or more");
  }
  if (!std::isfinite(options.start) || options.start < 0.0) {
    throw InputError("--start " + Seconds(options.start) + ": must be 0 or more seconds");
  }
  if (options.end && (!std::isfinite(*options.end) || *options.end <= options.start)) {
    throw InputError("--end " + Seconds(*options.end) + ": must be after --start " +
                     Seconds(options.start));
  }
  if (paths.empty()) throw InputError("no image, directory, glob or video given");
  std::vector<std::string> videos;
  for (const std::string& path : paths) {
    if (path.empty()) throw InputError("an empty path among the images");
    std::error_code ec;
    const fs::file_status status = fs::status(path, ec);
    if (!fs::exists(status) && HasGlobCharacters(path)) {
      const std::vector<std::string> matched = GlobImages(path);
      impl_->files.insert(impl_->files.end(), matched.begin(), matched.end());
      continue;
    }
    // (A loop of symbolic links is not "missing": status() says why it cannot follow it.)
    if (ec && ec != std::errc::no_such_file_or_directory) {
      throw InputError(
          path + ": " + ec.message() +
          (ec == std::errc::too_many_symbolic_link_levels ? " (a loop of symbolic links?)" : ""));
    }
    if (!fs::exists(status)) throw InputError(path + ": no such file or directory");
    if (fs::is_directory(status)) {
      const std::vector<std::string> listed = FolderImages(path);
      if (listed.empty()) {
        throw InputError(path + ": the directory has no image file (" +
                         std::string(kExtensionList) + ")");
      }
      impl_->files.insert(impl_->files.end(), listed.begin(), listed.end());
    } else if (IsImageFile(path)) {
      impl_->files.push_back(path);
    } else {
      videos.push_back(path);
    }
  }
  if (videos.size() > 1) {
    throw InputError(videos[0] + ", " + videos[1] +
                     ": one video at a time (their frames' ids would collide)");
  }
  if (!videos.empty() && !impl_->files.empty()) {
    throw InputError(videos[0] + ": a video among image files (not an image: " +
                     std::string(kExtensionList) + "); give the video alone");
  }
  if (!videos.empty()) {
    impl_->OpenVideo(videos[0]);
    return;
  }
  if (options.start != 0.0 || options.end) {
    throw InputError(
        "--start and --end are for a video; images have no time (use --every, or "
        "name the files)");
  }
  if (options.every > 1) {
    std::vector<std::string> kept;
    for (std::size_t k = 0; k < impl_->files.size(); k += options.every) {
      kept.push_back(impl_->files[k]);
    }
    impl_->files = std::move(kept);
  }
  std::map<std::string, std::string> by_id;
  for (const std::string& file : impl_->files) {
    const std::string id = fs::path(file).stem().string();
    const auto [it, inserted] = by_id.emplace(id, file);
    if (!inserted) {
      throw InputError(it->second + ", " + file + ": two images with the frame id '" + id +
                       "' (a frame's id is its file's name without the extension)");
    }
  }
}

ImageSource::~ImageSource() = default;

void ImageSource::Impl::OpenVideo(const std::string& path) {
  video = true;
  video_path = path;
  video_image = RelativePath(path, options.relative_to);
  {
    std::ifstream in(path, std::ios::binary);  // readable at all (permissions)?
    if (!in) throw InputError(path + ": cannot read: " + ErrnoText(errno));
  }
  if (!capture.open(path, cv::CAP_FFMPEG) || !capture.isOpened()) {
    throw InputError(path + ": not an image (" + std::string(kExtensionList) +
                     ") and not a video that OpenCV's FFmpeg backend can open");
  }
  fps = capture.get(cv::CAP_PROP_FPS);
  if (!std::isfinite(fps) || fps <= 0.0 || fps > 1e6) fps = 0.0;
  const double frames = capture.get(cv::CAP_PROP_FRAME_COUNT);
  if (std::isfinite(frames) && frames >= 1.0 && frames < 1e12) {
    count = static_cast<long long>(std::llround(frames));
  }
  if (fps == 0.0 && (options.start > 0.0 || options.end)) {
    throw InputError(path + ": the video has no frame rate; --start and --end cannot be used");
  }
  // Frame k is at k / fps: the first frame at or after start, the first at or after end.
  constexpr double kTolerance = 1e-6;  // frames: 2.0 s at 30 fps is frame 60, not 61
  if (fps > 0.0) {
    first = static_cast<long long>(std::ceil(options.start * fps - kTolerance));
    if (options.end) end = static_cast<long long>(std::ceil(*options.end * fps - kTolerance));
  }
  if (first >= end) {
    throw InputError(path + ": no frame between --start " + Seconds(options.start) + " and --end " +
                     Seconds(*options.end) + " s (" + Seconds(fps) + " fps)");
  }
  if (count && first >= *count) {
    throw InputError(path + ": the video ends before --start " + Seconds(options.start) +
                     " s: " + std::to_string(*count) + " frames at " + Seconds(fps) + " fps (" +
                     Seconds(*count / fps) + " s)");
  }
}

std::optional<std::size_t> ImageSource::size() const {
  if (!impl_->video) return impl_->files.size();
  if (!impl_->count) return std::nullopt;
  const long long last = std::min(*impl_->count, impl_->end);
  if (last <= impl_->first) return 0;
  return static_cast<std::size_t>((last - impl_->first + impl_->options.every - 1) /
                                  impl_->options.every);
}

bool ImageSource::is_video() const { return impl_->video; }

bool ImageSource::Next(SourceFrame& frame) {
  return impl_->video ? impl_->NextVideoFrame(frame) : impl_->NextFile(frame);
}

bool ImageSource::Impl::NextFile(SourceFrame& frame) {
  if (next_file >= files.size()) return false;
  const std::string& file = files[next_file++];
  frame = SourceFrame();
  frame.id = fs::path(file).stem().string();
  frame.image = RelativePath(file, options.relative_to);
  frame.file = file;
  const std::vector<unsigned char> bytes = ReadBytes(file);
  cv::Mat decoded;
  try {
    if (!bytes.empty()) decoded = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    decoded = cv::Mat();
  }
  SetPixels(frame, decoded, file);
  return true;
}

bool ImageSource::Impl::NextVideoFrame(SourceFrame& frame) {
  while (position < end) {
    const long long k = position;
    if (!capture.grab()) {
      const std::string ended = video_path + ": the video ended at frame " + std::to_string(k);
      if (k == 0) {
        throw InputError(video_path + ": no frame can be read from the video (empty or damaged)");
      }
      if (k <= first) {
        throw InputError(ended + ", before --start " + Seconds(options.start) + " s (frame " +
                         std::to_string(first) + ")");
      }
      if (count && k < std::min(*count, end)) {
        const std::string at = fps > 0.0 ? " (" + Seconds(k / fps) + " s)" : "";
        const std::string retry =
            fps > 0.0 ? "; --end " + Seconds(k / fps) + " reads the frames before it" : "";
        throw InputError(ended + at + ", its container says " + std::to_string(*count) +
                         " frames: the file is cut short? Nothing is used" + retry);
      }
      end = k;  // no frame count, or end beyond the count: the video's end
      return false;
    }
    ++position;
    if (k < first || (k - first) % options.every != 0) continue;
    frame = SourceFrame();
    frame.id = FrameNumber(k);
    frame.image = video_image + "#" + std::to_string(k);
    frame.file = video_path + "#" + std::to_string(k);
    if (fps > 0.0) frame.time = k / fps;
    cv::Mat decoded;
    try {
      if (!capture.retrieve(decoded)) decoded = cv::Mat();
    } catch (const cv::Exception&) {
      decoded = cv::Mat();
    }
    SetPixels(frame, decoded, frame.file);
    return true;
  }
  return false;
}

}  // namespace groundcal
