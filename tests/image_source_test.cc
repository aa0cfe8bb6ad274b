// The image sources of groundcal detect (image_source.h): a directory in name order with the
// non-images left out, a glob, a list in its own order, 16-bit and 4-channel PNGs handled, an
// undecodable file in the middle a refused frame, the input errors (empty directory, missing
// file, a glob matching nothing, two files with one id), and a video written here with
// cv::VideoWriter (MJPG in AVI) read with every / start / end, ending before --start, and cut
// short.
#include "groundcal/image_source.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <utility>
#include <vector>

#include "groundcal/error.h"

namespace groundcal {
namespace {

namespace fs = std::filesystem;

class ImageSourceTest : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("groundcal_image_source_test_" + std::to_string(::getpid()) + "_" +
            testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  // A 32 x 24 grey image of one value.
  void WriteGrey(const std::string& name, int value) const {
    ASSERT_TRUE(cv::imwrite(Path(name), cv::Mat(24, 32, CV_8UC1, cv::Scalar(value))));
  }
  void WriteText(const std::string& name, const std::string& text) const {
    std::ofstream(Path(name), std::ios::binary) << text;
  }
  // A video of `frames` frames, 64 x 48 at 10 fps, frame k of grey level 8 k (MJPG keeps a flat
  // image's level within a grey level or two), so that a frame read tells which it is.
  bool WriteVideo(const std::string& name, int frames) const {
    cv::VideoWriter writer(Path(name), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                           10.0, cv::Size(64, 48), true);
    if (!writer.isOpened()) return false;
    for (int k = 0; k < frames; ++k) writer.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar::all(8 * k)));
    writer.release();
    return true;
  }
  fs::path dir_;
};

std::vector<SourceFrame> ReadAll(ImageSource& source) {
  std::vector<SourceFrame> frames;
  SourceFrame frame;
  while (source.Next(frame)) frames.push_back(frame);
  return frames;
}

std::vector<std::string> Ids(const std::vector<SourceFrame>& frames) {
  std::vector<std::string> ids;
  for (const SourceFrame& f : frames) ids.push_back(f.id);
  return ids;
}

// The InputError's message, "" when none is thrown.
template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

int MeanGrey(const SourceFrame& frame) {
  return static_cast<int>(std::lround(cv::mean(*frame.grey)[0]));
}

TEST_F(ImageSourceTest, DirectoryInNameOrderWithoutOtherFiles) {
  WriteGrey("b.png", 20);
  WriteGrey("a.png", 10);
  WriteGrey("C.JPG", 30);  // upper-case extension: an image; 'C' sorts before 'a'
  WriteGrey("000010.png", 40);
  WriteGrey("000002.png", 50);
  WriteGrey(".hidden.png", 60);              // hidden: left out
  WriteText("dataset.json", "{}");           // not an image: left out
  fs::create_directories(dir_ / "sub.png");  // a directory: left out
  ImageSourceOptions options;
  options.relative_to = dir_.string();
  ImageSource source({dir_.string()}, options);
  EXPECT_FALSE(source.is_video());
  ASSERT_TRUE(source.size().has_value());
  EXPECT_EQ(*source.size(), 5u);
  const std::vector<SourceFrame> frames = ReadAll(source);
  EXPECT_EQ(Ids(frames), (std::vector<std::string>{"000002", "000010", "C", "a", "b"}));
  ASSERT_EQ(frames.size(), 5u);
  EXPECT_EQ(frames[3].image, "a.png");
  EXPECT_EQ(frames[3].file, Path("a.png"));
  EXPECT_EQ(MeanGrey(frames[3]), 10);
  EXPECT_EQ(frames[3].width, 32);
  EXPECT_EQ(frames[3].height, 24);
  EXPECT_FALSE(frames[3].time.has_value());
  EXPECT_FALSE(frames[3].rejected.has_value());
}

TEST_F(ImageSourceTest, ImagePathRelativeToTheDatasetFolder) {
  WriteGrey("a.png", 10);
  fs::create_directories(dir_ / "out" / "deep");
  ImageSourceOptions options;
  options.relative_to = Path("out/deep");
  ImageSource source({Path("a.png")}, options);
  SourceFrame frame;
  ASSERT_TRUE(source.Next(frame));
  EXPECT_EQ(frame.image, "../../a.png");
  EXPECT_EQ(fs::weakly_canonical(dir_ / "out/deep" / frame.image),
            fs::weakly_canonical(Path("a.png")));
}

TEST_F(ImageSourceTest, GlobSortedAndListInItsOrder) {
  WriteGrey("f2.png", 2);
  WriteGrey("f1.png", 1);
  WriteGrey("f3.jpg", 3);
  WriteGrey("g1.png", 4);
  ImageSource glob({Path("f*.png")});
  EXPECT_EQ(Ids(ReadAll(glob)), (std::vector<std::string>{"f1", "f2"}));
  ImageSource list({Path("g1.png"), Path("f3.jpg"), Path("f1.png")});
  EXPECT_EQ(*list.size(), 3u);
  EXPECT_EQ(Ids(ReadAll(list)), (std::vector<std::string>{"g1", "f3", "f1"}));
  ImageSource mixed({Path("g1.png"), Path("f?.png")});
  EXPECT_EQ(Ids(ReadAll(mixed)), (std::vector<std::string>{"g1", "f1", "f2"}));
  ImageSourceOptions every;
  every.every = 2;
  ImageSource folder({dir_.string()}, every);  // f1 f2 f3 g1: f1 and f3
  EXPECT_EQ(Ids(ReadAll(folder)), (std::vector<std::string>{"f1", "f3"}));
  EXPECT_NE(
      ErrorOf([&] { ImageSource s({Path("h*.png")}); }).find("h*.png: the glob matches nothing"),
      std::string::npos);
  WriteText("notes.txt", "x");
  EXPECT_NE(
      ErrorOf([&] { ImageSource s({Path("notes*")}); }).find("matches 1 paths and no image file"),
      std::string::npos);
}

TEST_F(ImageSourceTest, SixteenBitAndFourChannelPngsAreRead) {
  cv::Mat sixteen(24, 32, CV_16UC1, cv::Scalar(257 * 100));
  ASSERT_TRUE(cv::imwrite(Path("deep.png"), sixteen));
  cv::Mat bgra(24, 32, CV_8UC4, cv::Scalar(200, 200, 200, 0));  // transparent: alpha ignored
  ASSERT_TRUE(cv::imwrite(Path("alpha.png"), bgra));
  cv::Mat sixteen_colour(24, 32, CV_16UC3, cv::Scalar(257 * 50, 257 * 50, 257 * 50));
  ASSERT_TRUE(cv::imwrite(Path("deep_colour.png"), sixteen_colour));
  ImageSource source({Path("deep.png"), Path("alpha.png"), Path("deep_colour.png")});
  const std::vector<SourceFrame> frames = ReadAll(source);
  ASSERT_EQ(frames.size(), 3u);
  for (const SourceFrame& f : frames) {
    ASSERT_FALSE(f.rejected.has_value()) << *f.rejected;
    EXPECT_EQ(f.grey->type(), CV_8UC1) << f.id;
    EXPECT_EQ(f.width, 32);
  }
  EXPECT_EQ(frames[0].decoded->depth(), CV_16U);  // decoded unchanged
  EXPECT_EQ(MeanGrey(frames[0]), 100);
  EXPECT_EQ(frames[1].decoded->channels(), 4);
  EXPECT_EQ(MeanGrey(frames[1]), 200);
  EXPECT_EQ(MeanGrey(frames[2]), 50);
}

TEST_F(ImageSourceTest, AnUndecodableFileInTheMiddleIsARefusedFrame) {
  WriteGrey("a.png", 10);
  WriteText("b.png", "this is not a PNG");
  WriteText("c.jpg", "");  // empty
  WriteGrey("d.png", 40);
  ImageSource source({dir_.string()});
  const std::vector<SourceFrame> frames = ReadAll(source);
  ASSERT_EQ(Ids(frames), (std::vector<std::string>{"a", "b", "c", "d"}));
  EXPECT_FALSE(frames[0].rejected.has_value());
  ASSERT_TRUE(frames[1].rejected.has_value());
  EXPECT_EQ(*frames[1].rejected,
            "cannot decode " + Path("b.png") +
                " (not a PNG, JPEG, BMP, TIFF or PNM image by its first bytes)");
  EXPECT_EQ(frames[1].grey, nullptr);
  ASSERT_TRUE(frames[2].rejected.has_value());
  EXPECT_EQ(*frames[2].rejected, "cannot decode " + Path("c.jpg") + " (an empty file)");
  EXPECT_FALSE(frames[3].rejected.has_value());
  EXPECT_EQ(MeanGrey(frames[3]), 40);
}

// A PNG's signature and IHDR chunk of `width` x `height` (8-bit RGBA), then a few bytes: what
// a decoder reads before it allocates the pixels (no pixel data: a header is all it takes).
std::string PngHeader(std::uint32_t width, std::uint32_t height, int depth = 8) {
  std::string png = "\x89PNG\r\n\x1a\n";
  png += std::string("\0\0\0\x0d", 4) + "IHDR";
  for (const std::uint32_t v : {width, height}) {
    for (int shift = 24; shift >= 0; shift -= 8) png += static_cast<char>((v >> shift) & 0xFF);
  }
  png += static_cast<char>(depth);
  png += std::string("\x06\0\0\0", 4) + "CRC." + std::string(64, '\0');
  return png;
}

// Issue #27.4: a 3 MB PNG of 32000 x 32000 was decoded (3.1 GB, 25 s) before its size was
// checked; a 16-bit RGBA PNG of 16000^2 took 3.3 GB. The header's size is refused first:
// against the options' (the camera's) size, and beyond kMaxImagePixels.
TEST_F(ImageSourceTest, ImagesAreRefusedByTheirHeadersSizeBeforeDecoding) {
  WriteText("bomb.png", PngHeader(32000, 32000));
  WriteText("deep.png", PngHeader(16000, 16000, 16));
  EXPECT_EQ(ErrorOf([&] {
              ImageSource source({Path("bomb.png")});
              SourceFrame frame;
              source.Next(frame);
            }),
            Path("bomb.png") +
                ": the image is 32000x32000 pixels, beyond the limit of 100000000 pixels (not "
                "decoded)");
  EXPECT_EQ(ErrorOf([&] {
              ImageSource source({Path("deep.png")});
              SourceFrame frame;
              source.Next(frame);
            }),
            Path("deep.png") +
                ": the image is 16000x16000 pixels, beyond the limit of 100000000 pixels (not "
                "decoded)");
  // The views' photographs are read the same way (overlay of a dataset whose image is a bomb).
  EXPECT_EQ(ErrorOf([&] { ReadImageFile(Path("bomb.png")); }),
            Path("bomb.png") +
                ": the image is 32000x32000 pixels, beyond the limit of 100000000 pixels (not "
                "decoded)");
  ImageSourceOptions camera;
  camera.width = 640;
  camera.height = 480;
  camera.size_of = "the camera's (cam.yml)";
  EXPECT_EQ(ErrorOf([&] {
              ImageSource source({Path("bomb.png")}, camera);
              SourceFrame frame;
              source.Next(frame);
            }),
            Path("bomb.png") + ": the image is 32000x32000, the camera's (cam.yml) is 640x480");
  // Every format's header: BMP (a negative height: rows top-down), TIFF of both byte orders,
  // PGM with a comment, JPEG's frame header after an APP0 segment.
  std::string bmp = "BM" + std::string(12, '\0') + std::string("\x28\0\0\0", 4);
  bmp += std::string("\x80\x96\x98\0", 4) + std::string("\x80\x69\x67\xff", 4);  // 1e7, -1e7
  bmp += std::string(40, '\0');
  WriteText("big.bmp", bmp);
  const std::string tiff_le = std::string("II*\0\x08\0\0\0\x02\0", 10) +
                              std::string("\0\x01\x04\0\x01\0\0\0\x40\x9c\0\0", 12) +
                              std::string("\x01\x01\x03\0\x01\0\0\0\x40\x9c\0\0", 12);
  WriteText("big.tif", tiff_le);
  const std::string tiff_be = std::string("MM\0*\0\0\0\x08\0\x02", 10) +
                              std::string("\x01\0\0\x04\0\0\0\x01\0\0\x9c\x40", 12) +
                              std::string("\x01\x01\0\x03\0\0\0\x01\x9c\x40\0\0", 12);
  WriteText("big-be.tiff", tiff_be);
  WriteText("big.pgm", "P5\n# a comment\n40000 40000\n255\n" + std::string(100, '\0'));
  std::string jpeg = std::string("\xFF\xD8\xFF\xE0\0\x10JFIF\0", 11) + std::string(9, '\0');
  jpeg += std::string("\xFF\xC0\0\x11\x08\x7d\0\x7d\0\x03", 10) + std::string(9, '\0');
  jpeg += std::string("\xFF\xDA\0\x08\x01\x01\0\0\x3f\0", 10) + "data" + "\xFF\xD9";
  WriteText("big.jpg", jpeg);
  const std::pair<const char*, const char*> cases[] = {{"big.bmp", "10000000x10000000"},
                                                       {"big.tif", "40000x40000"},
                                                       {"big-be.tiff", "40000x40000"},
                                                       {"big.pgm", "40000x40000"},
                                                       {"big.jpg", "32000x32000"}};
  for (const auto& [name, size] : cases) {
    EXPECT_EQ(ErrorOf([&] {
                ImageSource source({Path(name)});
                SourceFrame frame;
                source.Next(frame);
              }),
              Path(name) + ": the image is " + size +
                  " pixels, beyond the limit of 100000000 pixels (not decoded)")
        << name;
  }
}

// Files longer than the first bytes read for the header: a TIFF whose directory follows its
// pixels (libtiff's order) and a JPEG are read whole and decoded, their size still checked.
TEST_F(ImageSourceTest, LargeFilesAreReadWholeAfterTheirHeader) {
  cv::Mat noise(600, 700, CV_8UC1);
  cv::randu(noise, 0, 255);
  ASSERT_TRUE(cv::imwrite(Path("a.tif"), noise));
  ASSERT_TRUE(cv::imwrite(Path("b.jpg"), noise, {cv::IMWRITE_JPEG_QUALITY, 100}));
  ASSERT_GT(fs::file_size(Path("a.tif")), 256u << 10);
  ASSERT_GT(fs::file_size(Path("b.jpg")), 256u << 10);
  ImageSourceOptions options;
  options.width = 700;
  options.height = 600;
  ImageSource source({dir_.string()}, options);
  const std::vector<SourceFrame> frames = ReadAll(source);
  ASSERT_EQ(frames.size(), 2u);
  for (const SourceFrame& frame : frames) {
    EXPECT_FALSE(frame.rejected) << *frame.rejected;
    EXPECT_EQ(frame.width, 700);
  }
  EXPECT_EQ(cv::norm(*frames[0].grey, noise, cv::NORM_INF), 0.0);
  options.width = 640;
  options.height = 480;
  options.size_of = "the camera's";
  EXPECT_EQ(ErrorOf([&] {
              ImageSource other({Path("a.tif")}, options);
              SourceFrame frame;
              other.Next(frame);
            }),
            Path("a.tif") + ": the image is 700x600, the camera's is 640x480");
}

// A damaged header is a refused frame that says what is wrong; so is a format OpenCV could
// decode but groundcal does not read (a WebP named .png: its decoder could allocate any size).
TEST_F(ImageSourceTest, DamagedHeadersAreRefusedFrames) {
  WriteText("a.png", PngHeader(32, 24).substr(0, 20));
  WriteText("b.jpg", std::string("\xFF\xD8\xFF\xE0\0\x10JFIF", 9));
  WriteText("c.pgm", "P5\n32\n");
  WriteText("d.png", "RIFF\x10\0\0\0WEBPVP8 ");
  WriteText("e.tif", std::string("II*\0\x08", 5));
  WriteText("f.png", PngHeader(0, 24));
  ImageSource source({dir_.string()});
  const std::vector<SourceFrame> frames = ReadAll(source);
  ASSERT_EQ(frames.size(), 6u);
  EXPECT_EQ(*frames[4].rejected,
            "cannot decode " + Path("e.tif") + " (the TIFF header is cut short)");
  EXPECT_EQ(*frames[5].rejected,
            "cannot decode " + Path("f.png") + " (the PNG header gives a size of 0x24)");
  EXPECT_EQ(*frames[0].rejected,
            "cannot decode " + Path("a.png") + " (the PNG header (IHDR) is cut short or missing)");
  EXPECT_EQ(*frames[1].rejected, "cannot decode " + Path("b.jpg") +
                                     " (the JPEG data is cut short before its image data)");
  EXPECT_EQ(*frames[2].rejected,
            "cannot decode " + Path("c.pgm") + " (the PNM header gives no width and height)");
  EXPECT_EQ(*frames[3].rejected,
            "cannot decode " + Path("d.png") +
                " (not a PNG, JPEG, BMP, TIFF or PNM image by its first bytes)");
}

// Issue #27.4: JPEGs cut at 50 to 95 % were decoded (libjpeg greys the missing rows) and used.
// They are refused frames that say so; a PNG cut short is one too (libpng fails); the whole
// files are read.
TEST_F(ImageSourceTest, ImagesCutShortAreRefusedFrames) {
  cv::Mat noise(240, 320, CV_8UC1);
  cv::randu(noise, 0, 255);
  ASSERT_TRUE(cv::imwrite(Path("whole.jpg"), noise));
  ASSERT_TRUE(cv::imwrite(Path("whole-png.png"), noise));
  const auto bytes = [&](const std::string& name) {
    std::ifstream in(Path(name), std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  const std::string jpeg = bytes("whole.jpg");
  const std::string png = bytes("whole-png.png");
  for (const int percent : {30, 50, 80, 95, 99}) {
    const std::string p = std::to_string(percent);
    WriteText("jpeg" + p + ".jpg", jpeg.substr(0, jpeg.size() * percent / 100));
    WriteText("png" + p + ".png", png.substr(0, png.size() * percent / 100));
  }
  ImageSource source({dir_.string()});
  const std::vector<SourceFrame> frames = ReadAll(source);
  ASSERT_EQ(frames.size(), 12u);
  for (const SourceFrame& frame : frames) {
    if (frame.id.rfind("whole", 0) == 0) {
      EXPECT_FALSE(frame.rejected) << frame.file << ": " << *frame.rejected;
      continue;
    }
    ASSERT_TRUE(frame.rejected) << frame.file << " was used";
    EXPECT_EQ(frame.rejected->rfind("cannot decode " + frame.file, 0), 0u) << *frame.rejected;
    if (fs::path(frame.file).extension() == ".jpg") {
      EXPECT_EQ(*frame.rejected, "cannot decode " + frame.file +
                                     " (the JPEG data is cut short: no end-of-image marker; a "
                                     "partial copy?)");
    }
  }
}

// Issue #27 (smaller): a file name that is not UTF-8 failed at the end ("invalid UTF-8 byte",
// no file named); track wrote "b\uFFFD" as the id. It is refused up front, named.
TEST_F(ImageSourceTest, AFileNameThatIsNotUtf8IsRefusedUpFront) {
  WriteGrey("a.png", 10);
  WriteGrey("b\xff.png", 20);
  WriteGrey("\xc3\xa9t\xc3\xa9.png", 30);  // "été": UTF-8, read
  EXPECT_EQ(ErrorOf([&] { ImageSource s({dir_.string()}); }),
            Path("b\\xff.png") +
                ": the file's name is not UTF-8 text (a frame's id and image are JSON strings, "
                "which are): rename the file");
  fs::remove(Path("b\xff.png"));
  ImageSource source({dir_.string()});
  EXPECT_EQ(Ids(ReadAll(source)), (std::vector<std::string>{"a", "\xc3\xa9t\xc3\xa9"}));
}

// Issue #27 (smaller): `#` in a file's name made its frame a video's, which the views skip.
TEST(ImageSourceNames, AVideoFrameIsHashAndDigitsAtTheEnd) {
  EXPECT_TRUE(ImageSource::IsVideoFrame("drive.mp4#120"));
  EXPECT_TRUE(ImageSource::IsVideoFrame("../a#b/drive.mp4#0"));
  EXPECT_FALSE(ImageSource::IsVideoFrame("a#1.png"));
  EXPECT_FALSE(ImageSource::IsVideoFrame("frames/#12.jpg"));
  EXPECT_FALSE(ImageSource::IsVideoFrame("drive.mp4#"));
  EXPECT_FALSE(ImageSource::IsVideoFrame("000001.png"));
}

TEST_F(ImageSourceTest, InputErrorsNameThePath) {
  fs::create_directories(dir_ / "empty");
  EXPECT_EQ(ErrorOf([&] { ImageSource s({Path("empty")}); }),
            Path("empty") +
                ": the directory has no image file (png, jpg, jpeg, bmp, tif, tiff, pgm, ppm)");
  fs::create_directories(dir_ / "json");
  std::ofstream((dir_ / "json" / "dataset.json").string()) << "{}";
  EXPECT_NE(ErrorOf([&] { ImageSource s({Path("json")}); }).find("has no image file"),
            std::string::npos);
  EXPECT_EQ(ErrorOf([&] { ImageSource s({Path("none.png")}); }),
            Path("none.png") + ": no such file or directory");
  WriteGrey("a.png", 1);
  WriteGrey("a.jpg", 1);
  EXPECT_EQ(ErrorOf([&] { ImageSource s({dir_.string()}); }),
            Path("a.jpg") + ", " + Path("a.png") +
                ": two images with the frame id 'a' (a frame's id is its file's name without the "
                "extension)");
  EXPECT_NE(ErrorOf([&] {
              ImageSourceOptions o;
              o.start = 1.0;
              ImageSource s({Path("a.png")}, o);
            }).find("--start and --end are for a video"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              ImageSourceOptions o;
              o.every = 0;
              ImageSource s({Path("a.png")}, o);
            }).find("--every 0: must be 1 or more"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ImageSource s({}); }).find("no image"), std::string::npos);
  // A file that exists and is neither an image nor a video.
  WriteText("notes.txt", "hello");
  EXPECT_EQ(ErrorOf([&] { ImageSource s({Path("notes.txt")}); }),
            Path("notes.txt") +
                ": not an image (png, jpg, jpeg, bmp, tif, tiff, pgm, ppm) and not a video that "
                "OpenCV's FFmpeg backend can open");
  // A file that cannot be read: an InputError when its turn comes, not a refused frame.
  if (::geteuid() != 0) {
    WriteGrey("locked.png", 1);
    fs::permissions(Path("locked.png"), fs::perms::none);
    ImageSource s({Path("locked.png")});
    SourceFrame frame;
    EXPECT_EQ(ErrorOf([&] { s.Next(frame); }),
              Path("locked.png") + ": cannot read: Permission denied");
  }
}

TEST_F(ImageSourceTest, VideoWithEveryStartAndEnd) {
  if (!WriteVideo("v.avi", 30)) GTEST_SKIP() << "OpenCV here cannot write MJPG in AVI";
  ImageSourceOptions all;
  all.relative_to = dir_.string();
  ImageSource whole({Path("v.avi")}, all);
  EXPECT_TRUE(whole.is_video());
  ASSERT_TRUE(whole.size().has_value());
  EXPECT_EQ(*whole.size(), 30u);
  const std::vector<SourceFrame> frames = ReadAll(whole);
  ASSERT_EQ(frames.size(), 30u);
  for (int k = 0; k < 30; ++k) {
    EXPECT_EQ(frames[k].id, cv::format("%06d", k));
    EXPECT_EQ(frames[k].image, "v.avi#" + std::to_string(k));
    ASSERT_TRUE(frames[k].time.has_value());
    EXPECT_NEAR(*frames[k].time, k / 10.0, 1e-12);
    EXPECT_NEAR(MeanGrey(frames[k]), 8 * k, 2) << k;
    EXPECT_EQ(frames[k].decoded->channels(), 3);
    EXPECT_EQ(frames[k].width, 64);
  }

  ImageSourceOptions some;
  some.every = 3;
  some.start = 1.0;
  some.end = 2.0;  // [1, 2): frames 10 ... 19, every third
  ImageSource part({Path("v.avi")}, some);
  EXPECT_EQ(*part.size(), 4u);
  const std::vector<SourceFrame> read = ReadAll(part);
  EXPECT_EQ(Ids(read), (std::vector<std::string>{"000010", "000013", "000016", "000019"}));
  for (const SourceFrame& f : read) EXPECT_NEAR(MeanGrey(f), 8 * std::stoi(f.id), 2) << f.id;

  // --end beyond the video: read to its end.
  ImageSourceOptions late;
  late.start = 2.5;
  late.end = 100.0;
  ImageSource tail({Path("v.avi")}, late);
  EXPECT_EQ(*tail.size(), 5u);
  EXPECT_EQ(Ids(ReadAll(tail)),
            (std::vector<std::string>{"000025", "000026", "000027", "000028", "000029"}));

  ImageSourceOptions beyond;
  beyond.start = 5.0;
  EXPECT_EQ(ErrorOf([&] { ImageSource s({Path("v.avi")}, beyond); }),
            Path("v.avi") + ": the video ends before --start 5 s: 30 frames at 10 fps (3 s)");
  WriteGrey("a.png", 1);
  EXPECT_NE(ErrorOf([&] {
              ImageSource s({Path("v.avi"), Path("a.png")});
            }).find("a video among image files"),
            std::string::npos);
  fs::copy_file(Path("v.avi"), Path("w.avi"));
  EXPECT_NE(ErrorOf([&] {
              ImageSource s({Path("v.avi"), Path("w.avi")});
            }).find("one video at a time"),
            std::string::npos);
}

TEST_F(ImageSourceTest, AVideoCutShortIsAnInputError) {
  if (!WriteVideo("v.avi", 30)) GTEST_SKIP() << "OpenCV here cannot write MJPG in AVI";
  const auto bytes = fs::file_size(Path("v.avi"));
  fs::copy_file(Path("v.avi"), Path("cut.avi"));
  fs::resize_file(Path("cut.avi"), bytes * 3 / 4);  // 18 of 30 frames here
  ImageSource source({Path("cut.avi")});
  ASSERT_TRUE(source.size().has_value());
  EXPECT_EQ(*source.size(), 30u);  // what the container's header says
  SourceFrame frame;
  int read = 0;
  const std::string error = ErrorOf([&] {
    while (source.Next(frame)) ++read;
  });
  EXPECT_GT(read, 5);
  EXPECT_LT(read, 30);
  EXPECT_EQ(error, Path("cut.avi") + ": the video ended at frame " + std::to_string(read) + " (" +
                       cv::format("%.6g", read / 10.0) +
                       " s), its container says 30 frames: the "
                       "file is cut short? Nothing is used; --end " +
                       cv::format("%.6g", read / 10.0) + " reads the frames before it");
  // The frames before the cut are there: --end reads them without an error.
  ImageSourceOptions before;
  before.end = read / 10.0;
  ImageSource head({Path("cut.avi")}, before);
  EXPECT_EQ(ReadAll(head).size(), static_cast<std::size_t>(read));
  // Cut within its header: not opened, or no frame to read.
  fs::copy_file(Path("v.avi"), Path("stub.avi"));
  fs::resize_file(Path("stub.avi"), bytes * 3 / 10);
  EXPECT_NE(ErrorOf([&] {
              ImageSource s({Path("stub.avi")});
              ReadAll(s);
            }).find(Path("stub.avi") + ": "),
            std::string::npos);
}

}  // namespace
}  // namespace groundcal
