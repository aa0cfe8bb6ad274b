// Tests that the library's file writers (WriteDatasetFile, WriteResultFile, through
// internal::WriteTextFile) replace a file atomically, as groundcal::WriteFileAtomically does:
// a reader of the previous file never sees it cut short or mixed with the new one.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/result.h"
#include "test_util.h"

namespace groundcal {
namespace {

std::string ReadAll(int fd) {
  std::string text;
  char buffer[4096];
  ssize_t n = 0;
  while ((n = read(fd, buffer, sizeof(buffer))) > 0) text.append(buffer, static_cast<size_t>(n));
  return text;
}

// Writes over a file that a reader holds open: the reader still reads the previous contents
// whole (an in-place writer truncated them under it), the path has the new file, and no
// temporary is left beside it.
void ExpectAtomicReplacement(const std::function<void(const std::string&)>& write,
                             const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / ("writers_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "out.json").string();
  std::string previous;
  for (int i = 0; i < 1000; ++i)
    previous += "the previous good file, line " + std::to_string(i) + "\n";
  std::ofstream(path) << previous;
  const int fd = open(path.c_str(), O_RDONLY);
  ASSERT_GE(fd, 0);
  write(path);
  const std::string held = ReadAll(fd);  // compared without printing 40 kB on failure
  EXPECT_TRUE(held == previous) << name
                                << ": the previous file changed under its reader: " << held.size()
                                << " bytes, " << held.substr(0, 40);
  close(fd);
  std::ifstream in(path);
  const std::string now((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(now, previous) << name;
  EXPECT_EQ(now.rfind("{", 0), 0u) << name;
  int entries = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    ++entries;
    EXPECT_EQ(entry.path().filename(), "out.json") << name;
  }
  EXPECT_EQ(entries, 1) << name;
  std::filesystem::remove_all(dir);
}

TEST(JsonWriters, DatasetAndResultFilesAreReplacedAtomically) {
  const Dataset dataset = ReadDatasetFile(testing::SourcePath("tests/data/good/minimal.json"));
  ExpectAtomicReplacement([&](const std::string& path) { WriteDatasetFile(dataset, path); },
                          "dataset");
  Result result;
  result.dataset = "minimal.json";
  result.method = "closed_form";
  result.UpdateCounts();
  ExpectAtomicReplacement([&](const std::string& path) { WriteResultFile(result, path); },
                          "result");
}

TEST(JsonWriters, FailureNamesThePath) {
  const std::string path = ::testing::TempDir() + "/no/such/folder/out.json";
  Result result;
  result.method = "closed_form";
  try {
    WriteResultFile(result, path);
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ": cannot write: ", 0), 0u) << e.what();
  }
}

}  // namespace
}  // namespace groundcal
