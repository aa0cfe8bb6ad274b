// Fuzz harness: the image decoder front, through the project's image loading (ImageSource, as
// groundcal detect reads an image file): each input is written to a file of this process
// (fuzz::WriteScratchFile) named by its first bytes (image.jpg for JPEG's FF D8, .bmp for "BM",
// .tif for TIFF's byte orders, .pgm/.ppm for P5/P6, .png otherwise: an image extension, so that
// the file is never taken for a video), then read as one frame. The only exception allowed is
// groundcal::Error; a frame either is refused (`rejected`, with a reason, and no image) or
// holds a decoded image and its 8-bit grey of the frame's size. libFuzzer's -malloc_limit_mb and
// -rss_limit_mb catch an image decoded whole whatever its header claims (the header's size check
// comes before decoding).
#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

#include "fuzz_common.h"
#include "groundcal/image_source.h"

namespace {

const char* Extension(const std::uint8_t* data, std::size_t size) {
  const auto starts = [&](const char* magic, std::size_t n) {
    return size >= n && std::string(reinterpret_cast<const char*>(data), n) == magic;
  };
  if (starts("\xff\xd8", 2)) return ".jpg";
  if (starts("BM", 2)) return ".bmp";
  if (starts("II*", 3) || starts("MM\0*", 4)) return ".tif";
  if (starts("P5", 2) || starts("P2", 2)) return ".pgm";
  if (starts("P6", 2) || starts("P3", 2)) return ".ppm";
  return ".png";
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace groundcal;
  static const bool quiet = (fuzz::QuietLogging(), true);
  (void)quiet;
  const std::string path =
      fuzz::WriteScratchFile(std::string("image") + Extension(data, size), data, size);
  fuzz::ExpectOnlyGroundcalErrors("ImageSource", [&] {
    ImageSource source({path});
    SourceFrame frame;
    if (!source.Next(frame)) fuzz::Fail("ImageSource: no frame from one image file");
    if (frame.rejected) {
      if (frame.decoded || frame.grey) fuzz::Fail("ImageSource: a refused frame with an image");
      if (frame.rejected->empty()) fuzz::Fail("ImageSource: a refused frame without a reason");
      return;
    }
    if (!frame.decoded || !frame.grey) fuzz::Fail("ImageSource: a frame without its image");
    const cv::Mat& decoded = *frame.decoded;
    const cv::Mat& grey = *frame.grey;
    if (frame.width <= 0 || frame.height <= 0 || decoded.cols != frame.width ||
        decoded.rows != frame.height || grey.cols != frame.width || grey.rows != frame.height) {
      fuzz::Fail("ImageSource: a frame whose size is not its image's");
    }
    if (grey.type() != CV_8UC1) fuzz::Fail("ImageSource: a grey image that is not 8-bit grey");
    if (source.Next(frame)) fuzz::Fail("ImageSource: a second frame from one image file");
  });
  return 0;
}
