// Where groundcal detect's images come from: image files (a directory, a list of files, a glob)
// or a video file, yielded one frame at a time with the id and `image` path of a dataset frame.
// Part of the image layer (src/image/image_source.cc; OpenCV imgcodecs and videoio private).
//
//   ImageSource source({"drive.mp4"}, options);   // throws InputError before reading a frame
//   SourceFrame frame;
//   while (source.Next(frame)) { ... }            // a video that ends early throws InputError
//
// Image files: a directory gives its regular files whose extension is png, jpg, jpeg, bmp, tif,
// tiff, pgm or ppm (any case), sorted by name (byte order, as `LC_ALL=C ls`); other files,
// subdirectories and hidden files (a leading '.') are left out. A path with *, ? or [ is a glob
// (glob(3)): its matches are taken as a directory's files are, sorted by name. Any other path is
// a file, taken in the order given, whatever its extension. A frame's id is the file's stem
// (`000000.jpg` is frame "000000", so a rendered dataset's frames join with detect's); two
// files with the same stem are refused (InputError naming both), before any is read; so is a
// path that is not UTF-8 (the message shows its other bytes as \xNN), whose id and image a
// dataset could not hold. A file's header is read first (PNG, JPEG, BMP, TIFF, PNM, told by the
// first bytes, not the extension; from its first 256 kB, or the whole file when they do not hold
// it), then the file whole, then it is decoded (cv::IMREAD_UNCHANGED): a file that cannot be
// read (missing, permission denied) throws InputError, and so does a header whose size is not
// the options' (the camera's) or beyond kMaxImagePixels, before the rest is read or decoded. A
// file that is read but is none of those formats, whose header is damaged, a JPEG cut short (no
// end-of-image marker: libjpeg would grey the missing rows), one that cannot be decoded, or that
// decodes to a pixel format ToGrey8 refuses, is a refused frame (`rejected`: "cannot decode FILE
// (why)"), not the end of the run.
//
// Video: one file that is not an image (by its extension: not one of those above), read through
// cv::VideoCapture with OpenCV's FFmpeg backend, its frame size (the container's) checked as an
// image header's is when it is opened. Frame k's id is k zero-padded to six digits
// ("000120"), its image "PATH#k" (dataset-format.md: `drive.mp4#120`), its time k / fps. With
// `start` and `end` (seconds) only frames with start <= time < end are read, and of those the
// first and then every `every`-th. Frames are grabbed one by one from the first (no seeking, so
// that frame k is the video's k-th frame whatever its codec). A video that ends before `start`,
// or before the frame count its container gives (a truncated file), throws InputError saying at
// which frame it ended, how many were expected, and the --end that reads what is there: the
// frames already read are not used (groundcal detect writes nothing), since a dataset that
// stops early without saying so would be mistaken for the whole video. An `end` beyond the
// video's length is not an error: the video is read to its end.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace cv {
class Mat;
}

namespace groundcal {

struct ImageSourceOptions {
  int every = 1;              // every N-th frame (video) or file (images) from the first (>= 1)
  double start = 0.0;         // video only: seconds, >= 0
  std::optional<double> end;  // video only: seconds, > start; none: to the end
  // The folder that the frames' `image` paths are relative to (the output dataset's folder).
  std::string relative_to = ".";
  // The size every image must have (the camera's); 0: any. Checked on each file's header (a
  // video's container) before it is decoded: another size throws InputError "FILE: the image
  // is WxH, SIZE_OF is W'xH'", `size_of` naming whose size it is.
  int width = 0;
  int height = 0;
  std::string size_of = "the expected size";
};

// Images of more pixels than this are refused by their header, before decoding (InputError):
// 100 megapixels, a 12000 x 8000 camera's (decoded as 16-bit RGBA, 800 MB).
constexpr long long kMaxImagePixels = 100'000'000;

struct SourceFrame {
  std::string id;     // the file's stem, or the video frame's index (6 digits)
  std::string image;  // the dataset's `image`: the file relative to `relative_to`, or "VIDEO#k"
  std::string file;   // the file as given, or "VIDEO#k": for messages
  std::optional<double> time;  // s: video frames only
  // The image as decoded (8- or 16-bit, 1, 3 or 4 channels: BGR(A)), and as ToGrey8 gives it
  // (8-bit grey; the same Mat when the image is already that). Null when `rejected`.
  std::shared_ptr<const cv::Mat> decoded;
  std::shared_ptr<const cv::Mat> grey;
  int width = 0;  // px, 0 when `rejected`
  int height = 0;
  // Why the frame cannot be used: "cannot decode FILE" (or ToGrey8's reason).
  std::optional<std::string> rejected;
};

// One image file read as ImageSource reads a file (the views' photographs): its header checked
// against `options`' size (when given) and kMaxImagePixels before it is decoded, then decoded
// (cv::IMREAD_UNCHANGED). Throws InputError naming the file, also where ImageSource would give
// a refused frame (not an image groundcal reads, a damaged header, a JPEG cut short).
cv::Mat ReadImageFile(const std::string& file, const ImageSourceOptions& options = {});

class ImageSource {
 public:
  // `paths`: one video, or image files, directories and globs (in any mix). Lists the files
  // (or opens the video) and checks the options; throws InputError naming the path: a path that
  // does not exist, a directory without images, a glob that matches no image, a video OpenCV
  // cannot open, more than one video or a video among images, bad options (`every` < 1; `start`
  // or `end` on images, which have no time, are refused rather than ignored).
  explicit ImageSource(const std::vector<std::string>& paths,
                       const ImageSourceOptions& options = {});
  ~ImageSource();
  ImageSource(const ImageSource&) = delete;
  ImageSource& operator=(const ImageSource&) = delete;

  bool is_video() const;
  // The number of frames Next will give, known before reading them (for a progress bar): the
  // number of files, or the video's frames within start/end/every (nullopt when the container
  // does not say how many frames it has: then no early end can be told either).
  std::optional<std::size_t> size() const;
  // The next frame into `frame`; false after the last. Throws InputError for a file that cannot
  // be read, a video that ends early (see above).
  bool Next(SourceFrame& frame);

  // Whether `path`'s extension is one of the image extensions (any case).
  static bool IsImageFile(const std::string& path);
  // Whether a dataset frame's `image` is a video's frame, "VIDEO#k" (a '#' and digits at its
  // end), rather than an image file: `a#1.png` is a file (its extension is an image's).
  static bool IsVideoFrame(const std::string& image);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace groundcal
