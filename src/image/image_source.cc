// Image files and video frames, one at a time (image_source.h).
#include "groundcal/image_source.h"

#include <glob.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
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

// The offset of the first byte of `text` that is not well-formed UTF-8 (no overlong forms, no
// surrogates, at most U+10FFFF: what a JSON writer takes), or npos.
std::size_t InvalidUtf8(const std::string& text) {
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(text[i]); };
  for (std::size_t i = 0; i < text.size();) {
    const unsigned c = byte(i);
    std::size_t length = 1;
    unsigned low = 0x80, high = 0xBF;  // the second byte's range
    if (c < 0x80) {
      ++i;
      continue;
    } else if (c >= 0xC2 && c <= 0xDF) {
      length = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      length = 3;
      if (c == 0xE0) low = 0xA0;
      if (c == 0xED) high = 0x9F;
    } else if (c >= 0xF0 && c <= 0xF4) {
      length = 4;
      if (c == 0xF0) low = 0x90;
      if (c == 0xF4) high = 0x8F;
    } else {
      return i;
    }
    if (i + length > text.size() || byte(i + 1) < low || byte(i + 1) > high) return i;
    for (std::size_t k = 2; k < length; ++k) {
      if ((byte(i + k) & 0xC0) != 0x80) return i;
    }
    i += length;
  }
  return std::string::npos;
}

// `path` for a message: bytes that are not UTF-8 shown as \xNN.
std::string ShownPath(const std::string& path) {
  std::string shown;
  std::string rest = path;
  for (std::size_t bad = InvalidUtf8(rest); bad != std::string::npos; bad = InvalidUtf8(rest)) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "\\x%02x", static_cast<unsigned char>(rest[bad]));
    shown += rest.substr(0, bad) + hex;
    rest = rest.substr(bad + 1);
  }
  return shown + rest;
}

// Throws InputError unless `path` is UTF-8: a frame's id and image are JSON strings.
void RequireUtf8Name(const std::string& path) {
  if (InvalidUtf8(path) == std::string::npos) return;
  throw InputError(ShownPath(path) +
                   ": the file's name is not UTF-8 text (a frame's id and image are JSON "
                   "strings, which are): rename the file");
}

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
  // Read in one piece of the file's size (not grown as it is read, which held twice the file).
  std::vector<unsigned char> bytes;
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(path, ec);
  if (!ec && size > 0 && size < (std::uintmax_t{1} << 40)) {
    bytes.resize(static_cast<std::size_t>(size));
    in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size));
    bytes.resize(static_cast<std::size_t>(in.gcount()));
  }
  // What is left (a file that grew, or one whose size the file system does not tell).
  bytes.insert(bytes.end(), std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(path + ": cannot read: " + ErrnoText(errno));
  return bytes;
}

// The first `count` bytes of a file (fewer when it is shorter); InputError when it cannot be
// read.
std::vector<unsigned char> ReadHead(const std::string& path, std::size_t count) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot read: " + ErrnoText(errno));
  std::vector<unsigned char> bytes(count);
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(count));
  if (in.bad()) throw InputError(path + ": cannot read: " + ErrnoText(errno));
  bytes.resize(static_cast<std::size_t>(in.gcount()));
  return bytes;
}

// The bytes read first, for the header: every PNG, BMP and PNM header, and a JPEG's frame header
// behind its metadata segments (EXIF, ICC: up to 64 kB each), lie within them.
constexpr std::size_t kHeadBytes = 256 << 10;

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

// ---- image headers: the size before decoding ---------------------------------------------------

// What an image file's first bytes say: its format, and the size its header gives (or why none
// can be read). Decoders allocate the header's size before they read the pixels, so a 3 MB PNG
// that declares 32000 x 32000 pixels took 3.1 GB; the size is checked here first.
struct ImageHeader {
  const char* format = nullptr;  // "PNG", "JPEG", "BMP", "TIFF", "PNM"; null: none of them
  long long width = 0;           // px, as the header gives them (up to 2^32 - 1)
  long long height = 0;
  std::string problem;     // non-empty: no size can be read ("the PNG header is cut short")
  bool cut_short = false;  // a JPEG whose scan has no end-of-image marker after it
};

unsigned Be16(const unsigned char* p) { return (unsigned{p[0]} << 8) | p[1]; }
unsigned Le16(const unsigned char* p) { return (unsigned{p[1]} << 8) | p[0]; }
unsigned long Be32(const unsigned char* p) {
  return (static_cast<unsigned long>(Be16(p)) << 16) | Be16(p + 2);
}
unsigned long Le32(const unsigned char* p) {
  return (static_cast<unsigned long>(Le16(p + 2)) << 16) | Le16(p);
}

void ReadPngHeader(const std::vector<unsigned char>& b, ImageHeader& h) {
  // The signature, then the IHDR chunk: length, "IHDR", width, height (big-endian).
  if (b.size() < 24 || std::memcmp(b.data() + 12, "IHDR", 4) != 0) {
    h.problem = "the PNG header (IHDR) is cut short or missing";
    return;
  }
  h.width = static_cast<long long>(Be32(b.data() + 16));
  h.height = static_cast<long long>(Be32(b.data() + 20));
}

// JPEG: the markers up to the first scan (SOS); the frame header (SOFn) gives the size. The
// entropy-coded data stuffs every 0xFF with a 0x00, so the end-of-image marker 0xFFD9 after the
// scan's start is the file's end: a file without one was cut short (libjpeg decodes what is
// there, greys the rest, and says so only on stderr).
void ReadJpegHeader(const std::vector<unsigned char>& b, ImageHeader& h) {
  const std::size_t n = b.size();
  std::size_t i = 2;
  bool sized = false;
  for (;;) {
    while (i < n && b[i] != 0xFF) ++i;  // bytes between segments: libjpeg skips them too
    while (i < n && b[i] == 0xFF) ++i;
    if (i >= n) {
      h.problem = "the JPEG data is cut short before its image data";
      return;
    }
    const unsigned marker = b[i++];
    if (marker == 0xD8 || marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) continue;
    if (marker == 0xD9) {
      h.problem = "the JPEG data ends before its image data";
      return;
    }
    if (i + 2 > n || Be16(b.data() + i) < 2 || i + Be16(b.data() + i) > n) {
      h.problem = "the JPEG data is cut short before its image data";
      return;
    }
    const std::size_t length = Be16(b.data() + i);
    const bool frame_header =
        marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (frame_header && length >= 7 && !sized) {
      h.height = Be16(b.data() + i + 3);
      h.width = Be16(b.data() + i + 5);
      sized = true;
    }
    i += length;
    if (marker == 0xDA) break;  // the first scan: its data follow
  }
  if (!sized) {
    h.problem = "the JPEG data has no frame header (SOF) before its image data";
    return;
  }
  const unsigned char eoi[] = {0xFF, 0xD9};
  h.cut_short = std::search(b.begin() + static_cast<std::ptrdiff_t>(i), b.end(), std::begin(eoi),
                            std::end(eoi)) == b.end();
}

void ReadBmpHeader(const std::vector<unsigned char>& b, ImageHeader& h) {
  // The file header (14 bytes), then the DIB header: its size, then width and height (16-bit
  // in OS/2's 12-byte header, else signed 32-bit, a negative height for rows top-down).
  if (b.size() < 26) {
    h.problem = "the BMP header is cut short";
    return;
  }
  if (Le32(b.data() + 14) == 12) {
    h.width = Le16(b.data() + 18);
    h.height = Le16(b.data() + 20);
    return;
  }
  h.width = static_cast<std::int32_t>(Le32(b.data() + 18));
  h.height = std::llabs(static_cast<std::int32_t>(Le32(b.data() + 22)));
}

void ReadTiffHeader(const std::vector<unsigned char>& b, ImageHeader& h) {
  // The first image file directory's ImageWidth (256) and ImageLength (257) entries.
  if (b.size() < 8) {
    h.problem = "the TIFF header is cut short";
    return;
  }
  const bool little = b[0] == 'I';
  const auto u16 = [&](std::size_t at) { return little ? Le16(&b[at]) : Be16(&b[at]); };
  const auto u32 = [&](std::size_t at) { return little ? Le32(&b[at]) : Be32(&b[at]); };
  const unsigned long ifd = u32(4);
  if (ifd + 2 > b.size()) {
    h.problem = "the TIFF header is cut short";
    return;
  }
  const unsigned entries = u16(ifd);
  h.width = h.height = -1;
  for (unsigned k = 0; k < entries; ++k) {
    const std::size_t e = ifd + 2 + 12 * std::size_t{k};
    if (e + 12 > b.size()) break;
    const unsigned tag = u16(e);
    const unsigned type = u16(e + 2);
    if (tag != 256 && tag != 257) continue;
    const long long value = type == 3   ? u16(e + 8)
                            : type == 4 ? static_cast<long long>(u32(e + 8))
                                        : -1;
    (tag == 256 ? h.width : h.height) = value;
  }
  if (h.width < 0 || h.height < 0) h.problem = "the TIFF header gives no image width and length";
}

void ReadPnmHeader(const std::vector<unsigned char>& b, ImageHeader& h) {
  // P1..P6: the magic, then width and height as decimal text, with white space and '#'
  // comments between; P7 (PAM): "WIDTH w" and "HEIGHT h" lines before ENDHDR.
  std::size_t i = 2;
  const auto skip = [&] {
    for (;;) {
      while (i < b.size() && std::isspace(b[i])) ++i;
      if (i >= b.size() || b[i] != '#') return;
      while (i < b.size() && b[i] != '\n') ++i;
    }
  };
  const auto token = [&] {
    skip();
    std::string text;
    while (i < b.size() && !std::isspace(b[i]) && b[i] != '#' && text.size() < 32) {
      text += static_cast<char>(b[i++]);
    }
    return text;
  };
  const auto number = [](const std::string& text) -> long long {
    if (text.empty() || text.size() > 10 ||
        !std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      return -1;
    }
    return std::stoll(text);
  };
  h.width = h.height = -1;
  if (b[1] == '7') {
    for (std::string key = token(); !key.empty() && key != "ENDHDR"; key = token()) {
      if (key == "WIDTH") h.width = number(token());
      if (key == "HEIGHT") h.height = number(token());
    }
  } else {
    h.width = number(token());
    h.height = number(token());
  }
  if (h.width < 0 || h.height < 0) h.problem = "the PNM header gives no width and height";
}

ImageHeader ReadImageHeader(const std::vector<unsigned char>& b) {
  ImageHeader h;
  const auto starts = [&](const char* magic, std::size_t size) {
    return b.size() >= size && std::memcmp(b.data(), magic, size) == 0;
  };
  if (starts("\x89PNG\r\n\x1a\n", 8)) {
    h.format = "PNG";
    ReadPngHeader(b, h);
  } else if (starts("\xFF\xD8\xFF", 3)) {
    h.format = "JPEG";
    ReadJpegHeader(b, h);
  } else if (starts("BM", 2)) {
    h.format = "BMP";
    ReadBmpHeader(b, h);
  } else if (starts("II*\0", 4) || starts("MM\0*", 4)) {
    h.format = "TIFF";
    ReadTiffHeader(b, h);
  } else if (b.size() >= 3 && b[0] == 'P' && b[1] >= '1' && b[1] <= '7' && std::isspace(b[2])) {
    h.format = "PNM";
    ReadPnmHeader(b, h);
  }
  if (h.format && h.problem.empty() && (h.width <= 0 || h.height <= 0)) {
    h.problem = "the " + std::string(h.format) + " header gives a size of " +
                std::to_string(h.width) + "x" + std::to_string(h.height);
  }
  return h;
}

// Throws InputError naming `file` when a size (a header's, before decoding) is not the
// options' size, or beyond kMaxImagePixels.
void CheckImageSize(const ImageSourceOptions& options, const std::string& file, long long width,
                    long long height) {
  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  if (options.width > 0 && (width != options.width || height != options.height)) {
    throw InputError(file + ": the image is " + size + ", " + options.size_of + " is " +
                     std::to_string(options.width) + "x" + std::to_string(options.height));
  }
  if (width <= 0 || height <= 0 || width > kMaxImagePixels / height) {
    throw InputError(file + ": the image is " + size + " pixels, beyond the limit of " +
                     std::to_string(kMaxImagePixels) + " pixels (not decoded)");
  }
}

// The image file decoded, its header read and checked first (CheckImageSize throws); empty,
// with `rejected` saying why, when it is no image groundcal reads, or cannot be decoded.
cv::Mat DecodeFile(const std::string& file, const ImageSourceOptions& options,
                   std::string* rejected) {
  // The header first, from the file's first bytes: its size against the options' and the pixel
  // limit before the rest is read (a file of 2 GB that declares 32000 x 32000 pixels is not
  // read whole). A header the first bytes do not hold (a TIFF's directory at its end) is read
  // from the whole file, still before decoding.
  std::vector<unsigned char> bytes = ReadHead(file, kHeadBytes);
  {
    const ImageHeader head = ReadImageHeader(bytes);
    if (head.format && head.problem.empty()) {
      CheckImageSize(options, file, head.width, head.height);
    }
  }
  if (bytes.size() == kHeadBytes) bytes = ReadBytes(file);
  const ImageHeader header = ReadImageHeader(bytes);
  const std::string cannot = "cannot decode " + file;
  if (bytes.empty()) {
    *rejected = cannot + " (an empty file)";
    return cv::Mat();
  }
  if (!header.format) {
    *rejected = cannot + " (not a PNG, JPEG, BMP, TIFF or PNM image by its first bytes)";
    return cv::Mat();
  }
  if (!header.problem.empty()) {
    *rejected = cannot + " (" + header.problem + ")";
    return cv::Mat();
  }
  CheckImageSize(options, file, header.width, header.height);
  if (header.cut_short) {
    *rejected = cannot + " (the JPEG data is cut short: no end-of-image marker; a partial copy?)";
    return cv::Mat();
  }
  cv::Mat decoded;
  try {
    decoded = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    decoded = cv::Mat();
  }
  if (decoded.empty()) *rejected = cannot;
  if (!decoded.empty()) CheckImageSize(options, file, decoded.cols, decoded.rows);
  return decoded;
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
  // Throws InputError naming `file` when a size (a header's, before decoding) is not the
  // options' size, or beyond kMaxImagePixels.
  void CheckSize(const std::string& file, long long width, long long height) const;
  bool NextFile(SourceFrame& frame);
  bool NextVideoFrame(SourceFrame& frame);
};

void ImageSource::Impl::CheckSize(const std::string& file, long long width,
                                  long long height) const {
  CheckImageSize(options, file, width, height);
}

cv::Mat ReadImageFile(const std::string& file, const ImageSourceOptions& options) {
  std::string rejected;
  cv::Mat decoded = DecodeFile(file, options, &rejected);
  if (decoded.empty()) throw InputError(rejected.empty() ? "cannot decode " + file : rejected);
  return decoded;
}

bool ImageSource::IsVideoFrame(const std::string& image) {
  const std::size_t hash = image.rfind('#');
  return hash != std::string::npos && hash + 1 < image.size() &&
         std::all_of(image.begin() + static_cast<std::ptrdiff_t>(hash) + 1, image.end(),
                     [](char c) { return c >= '0' && c <= '9'; });
}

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
  for (const std::string& file : impl_->files) RequireUtf8Name(file);
  for (const std::string& video : videos) RequireUtf8Name(video);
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
  RequireUtf8Name(video_image);
  {
    std::ifstream in(path, std::ios::binary);  // readable at all (permissions)?
    if (!in) throw InputError(path + ": cannot read: " + ErrnoText(errno));
  }
  if (!capture.open(path, cv::CAP_FFMPEG) || !capture.isOpened()) {
    throw InputError(path + ": not an image (" + std::string(kExtensionList) +
                     ") and not a video that OpenCV's FFmpeg backend can open");
  }
  // The frames' size as the container gives it, before a frame is decoded.
  const double width = capture.get(cv::CAP_PROP_FRAME_WIDTH);
  const double height = capture.get(cv::CAP_PROP_FRAME_HEIGHT);
  if (std::isfinite(width) && std::isfinite(height) && width >= 1.0 && height >= 1.0) {
    CheckSize(path, std::llround(std::min(width, 1e12)), std::llround(std::min(height, 1e12)));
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
  RequireUtf8Name(frame.image);  // its folders, relative to the dataset's
  std::string rejected;
  SetPixels(frame, DecodeFile(file, options, &rejected), file);
  if (!rejected.empty()) frame.rejected = rejected;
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
    if (!decoded.empty()) CheckSize(frame.file, decoded.cols, decoded.rows);
    SetPixels(frame, decoded, frame.file);
    return true;
  }
  return false;
}

}  // namespace groundcal
