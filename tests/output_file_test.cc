// WriteFileAtomically and OutputFolder (groundcal/output_file.h): the destination holds its old
// contents or the new ones whole, never a part; a failure (here: a file-size limit that makes the
// write fail half-way, as a full disk would) leaves the old file and no temporary; symbolic links
// are followed; new files get 0666 & ~umask and replaced files keep their mode; a folder appears
// whole at Commit(), and an existing folder keeps the user's other files.
#include "groundcal/output_file.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "groundcal/error.h"

namespace groundcal {
namespace {

namespace fs = std::filesystem;

std::string Read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void Put(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// The names in a folder, hidden ones included.
std::set<std::string> Names(const fs::path& dir) {
  std::set<std::string> names;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    names.insert(e.path().filename().string());
  }
  return names;
}

unsigned Mode(const fs::path& path) {
  struct stat st {};
  EXPECT_EQ(::stat(path.c_str(), &st), 0) << path;
  return st.st_mode & 0777;
}

// A fresh scratch folder per test, removed after it.
class OutputFileTest : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("groundcal_output_file_test_" + std::to_string(::getpid()) + "_" +
            testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ignored;
    fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add, ignored);
    fs::remove_all(dir_, ignored);
  }
  fs::path dir_;
};

// Writes past `limit` bytes fail (EFBIG, SIGXFSZ ignored) while this lives, as on a full disk.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t limit) {
    ::getrlimit(RLIMIT_FSIZE, &old_);
    old_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    rlimit r = old_;
    r.rlim_cur = limit;
    ::setrlimit(RLIMIT_FSIZE, &r);
  }
  ~FileSizeLimit() {
    ::setrlimit(RLIMIT_FSIZE, &old_);
    std::signal(SIGXFSZ, old_handler_);
  }

 private:
  rlimit old_{};
  void (*old_handler_)(int) = nullptr;
};

std::string Big() { return std::string(5000, 'n') + "\n"; }

TEST_F(OutputFileTest, WritesANewFileWithTheUsualPermissions) {
  const mode_t old_umask = ::umask(027);
  WriteFileAtomically((dir_ / "r.json").string(), "new\n");
  ::umask(old_umask);
  EXPECT_EQ(Read(dir_ / "r.json"), "new\n");
  EXPECT_EQ(Mode(dir_ / "r.json"), 0640u) << "0666 & ~umask, not a temporary file's 0600";
  EXPECT_EQ(Names(dir_), std::set<std::string>{"r.json"}) << "no temporary left";
}

TEST_F(OutputFileTest, ReplacesAFileKeepingItsMode) {
  Put(dir_ / "r.json", "old contents, longer than the new\n");
  fs::permissions(dir_ / "r.json", fs::perms(0604));
  WriteFileAtomically((dir_ / "r.json").string(), "new\n");
  EXPECT_EQ(Read(dir_ / "r.json"), "new\n");
  EXPECT_EQ(Mode(dir_ / "r.json"), 0604u);
  EXPECT_EQ(Names(dir_), std::set<std::string>{"r.json"});
}

TEST_F(OutputFileTest, AFailedWriteLeavesTheOldFileAndNoTemporary) {
  Put(dir_ / "r.json", "old\n");
  try {
    const FileSizeLimit limit(100);
    WriteFileAtomically((dir_ / "r.json").string(), Big());
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find((dir_ / "r.json").string() + ": cannot write: "), std::string::npos)
        << what;
    EXPECT_NE(what.find("File too large"), std::string::npos) << what;
  }
  EXPECT_EQ(Read(dir_ / "r.json"), "old\n") << "the previous result is kept whole";
  EXPECT_EQ(Names(dir_), std::set<std::string>{"r.json"});
}

TEST_F(OutputFileTest, AFailedWriteOfANewFileLeavesNothing) {
  try {
    const FileSizeLimit limit(100);
    WriteFileAtomically((dir_ / "r.json").string(), Big());
    ADD_FAILURE() << "no error";
  } catch (const Error&) {
  }
  EXPECT_TRUE(Names(dir_).empty()) << "no partial file";
}

TEST_F(OutputFileTest, NamesThePathAndTheReason) {
  const std::string missing = (dir_ / "no-such-folder" / "r.json").string();
  try {
    WriteFileAtomically(missing, "x");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(missing + ": cannot write: ", 0), 0u) << e.what();
    EXPECT_NE(std::string(e.what()).find("No such file or directory"), std::string::npos)
        << e.what();
  }
  fs::create_directory(dir_ / "sub");
  Put(dir_ / "sub" / "keep", "k");
  EXPECT_THROW(WriteFileAtomically((dir_ / "sub").string(), "x"), Error);
  EXPECT_EQ(Read(dir_ / "sub" / "keep"), "k") << "a folder is not replaced by a file";
  EXPECT_EQ(Names(dir_), std::set<std::string>{"sub"});
}

TEST_F(OutputFileTest, AReadOnlyFolderIsAnErrorAndNothingChanges) {
  if (::geteuid() == 0) GTEST_SKIP() << "root writes into read-only folders";
  Put(dir_ / "r.json", "old\n");
  fs::permissions(dir_, fs::perms(0555));
  EXPECT_THROW(WriteFileAtomically((dir_ / "r.json").string(), "new\n"), Error);
  fs::permissions(dir_, fs::perms(0755));
  EXPECT_EQ(Read(dir_ / "r.json"), "old\n");
}

TEST_F(OutputFileTest, AReadOnlyFileIsNotReplaced) {
  if (::geteuid() == 0) GTEST_SKIP() << "root writes into read-only files";
  Put(dir_ / "r.json", "old\n");
  fs::permissions(dir_ / "r.json", fs::perms(0444));
  EXPECT_THROW(WriteFileAtomically((dir_ / "r.json").string(), "new\n"), Error);
  EXPECT_EQ(Read(dir_ / "r.json"), "old\n");
}

TEST_F(OutputFileTest, ADeviceOrAFifoIsWrittenAsItIs) {
  WriteFileAtomically("/dev/null", "discarded\n");
  struct stat st {};
  ASSERT_EQ(::stat("/dev/null", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode)) << "/dev/null is still the device";
  const fs::path fifo = dir_ / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const pid_t reader = ::fork();
  if (reader == 0) {  // copies the FIFO into a file
    {
      std::ifstream in(fifo);
      std::ofstream out(dir_ / "read");
      out << in.rdbuf();
    }
    ::_exit(0);
  }
  WriteFileAtomically(fifo.string(), "through the fifo\n");
  int status = 0;
  ::waitpid(reader, &status, 0);
  EXPECT_EQ(Read(dir_ / "read"), "through the fifo\n");
  EXPECT_EQ(Names(dir_), (std::set<std::string>{"fifo", "read"})) << "no temporary";
}

TEST_F(OutputFileTest, WritesThroughASymbolicLink) {
  fs::create_directory(dir_ / "real");
  Put(dir_ / "real" / "r.json", "old\n");
  fs::create_symlink("real/r.json", dir_ / "link.json");
  WriteFileAtomically((dir_ / "link.json").string(), "new\n");
  EXPECT_TRUE(fs::is_symlink(dir_ / "link.json")) << "the link stays";
  EXPECT_EQ(Read(dir_ / "real" / "r.json"), "new\n") << "the file it points to is replaced";
  EXPECT_EQ(Names(dir_ / "real"), std::set<std::string>{"r.json"});
  // A link to a file that does not exist yet: the file is made where the link points.
  fs::create_symlink("real/new.json", dir_ / "dangling.json");
  WriteFileAtomically((dir_ / "dangling.json").string(), "made\n");
  EXPECT_TRUE(fs::is_symlink(dir_ / "dangling.json"));
  EXPECT_EQ(Read(dir_ / "real" / "new.json"), "made\n");
}

// The pid of a process that has ended.
pid_t DeadPid() {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  int status = 0;
  ::waitpid(child, &status, 0);
  return child;
}

TEST_F(OutputFileTest, RemovesTheTemporariesOfWritersThatDied) {
  const std::string dead = ".r.json.tmp-" + std::to_string(DeadPid()) + "-abcdef";
  const std::string alive = ".r.json.tmp-" + std::to_string(::getpid()) + "-abcdef";
  const std::string other = ".other.json.tmp-" + std::to_string(DeadPid()) + "-abcdef";
  for (const std::string& name : {dead, alive, other}) Put(dir_ / name, "partial");
  WriteFileAtomically((dir_ / "r.json").string(), "new\n");
  EXPECT_EQ(Names(dir_), (std::set<std::string>{"r.json", alive, other}))
      << "a dead writer's temporary of this file is removed, a live one's and other files' "
         "stay";
}

TEST_F(OutputFileTest, AFolderRemovesTheTemporariesOfWritersThatDied) {
  const std::string beside = ".cmp.tmp-" + std::to_string(DeadPid()) + "-abcdef";
  const std::string inside = ".groundcal.tmp-" + std::to_string(DeadPid()) + "-abcdef";
  fs::create_directories(dir_ / beside);
  Put(dir_ / beside / "one.json", "partial");
  fs::create_directories(dir_ / "cmp" / inside);
  Put(dir_ / "cmp" / inside / "one.json", "partial");
  {
    OutputFolder folder((dir_ / "cmp").string());
    folder.Write("one.json", "1\n");
    folder.Commit();
  }
  EXPECT_EQ(Names(dir_), std::set<std::string>{"cmp"});
  EXPECT_EQ(Names(dir_ / "cmp"), std::set<std::string>{"one.json"});
}

TEST_F(OutputFileTest, AFolderAppearsWholeAtCommit) {
  const fs::path out = dir_ / "a" / "cmp";
  {
    OutputFolder folder(out.string());
    folder.Write("one.json", "1\n");
    folder.Write("two.md", "2\n");
    EXPECT_FALSE(fs::exists(out)) << "nothing in place before Commit()";
    EXPECT_EQ(folder.PathOf("one.json"), out.string() + "/one.json");
    folder.Commit();
  }
  EXPECT_EQ(Names(out), (std::set<std::string>{"one.json", "two.md"}));
  EXPECT_EQ(Read(out / "one.json"), "1\n");
  EXPECT_EQ(Read(out / "two.md"), "2\n");
  EXPECT_EQ(Names(dir_ / "a"), std::set<std::string>{"cmp"}) << "no temporary folder left";
}

TEST_F(OutputFileTest, AFolderNotCommittedLeavesNothing) {
  const fs::path out = dir_ / "cmp";
  {
    OutputFolder folder(out.string());
    folder.Write("one.json", "1\n");
  }
  EXPECT_TRUE(Names(dir_).empty());
}

TEST_F(OutputFileTest, AnExistingFolderKeepsTheUsersOtherFiles) {
  const fs::path out = dir_ / "cmp";
  fs::create_directory(out);
  Put(out / "notes.txt", "mine\n");
  Put(out / "one.json", "old 1\n");
  {
    OutputFolder folder(out.string());
    folder.Write("one.json", "1\n");
    folder.Write("two.md", "2\n");
    // Not committed: everything as it was.
  }
  EXPECT_EQ(Names(out), (std::set<std::string>{"notes.txt", "one.json"}));
  EXPECT_EQ(Read(out / "one.json"), "old 1\n");
  {
    OutputFolder folder(out.string() + "/");
    folder.Write("one.json", "1\n");
    folder.Write("two.md", "2\n");
    folder.Commit();
  }
  EXPECT_EQ(Names(out), (std::set<std::string>{"notes.txt", "one.json", "two.md"}));
  EXPECT_EQ(Read(out / "notes.txt"), "mine\n");
  EXPECT_EQ(Read(out / "one.json"), "1\n");
  EXPECT_EQ(Names(dir_), std::set<std::string>{"cmp"});
}

TEST_F(OutputFileTest, TheCurrentFolderAsDestination) {
  Put(dir_ / "keep.txt", "mine\n");
  const fs::path cwd = fs::current_path();
  fs::current_path(dir_);
  {
    OutputFolder folder(".");
    folder.Write("one.json", "1\n");
    folder.Commit();
  }
  fs::current_path(cwd);
  EXPECT_EQ(Names(dir_), (std::set<std::string>{"keep.txt", "one.json"}));
  EXPECT_EQ(Read(dir_ / "keep.txt"), "mine\n");
}

TEST_F(OutputFileTest, AFailedWriteIntoAFolderChangesNothing) {
  const fs::path out = dir_ / "cmp";
  fs::create_directory(out);
  Put(out / "one.json", "old 1\n");
  {
    OutputFolder folder(out.string());
    folder.Write("small.md", "2\n");
    const FileSizeLimit limit(100);
    EXPECT_THROW(folder.Write("one.json", Big()), Error);
  }
  EXPECT_EQ(Names(out), std::set<std::string>{"one.json"});
  EXPECT_EQ(Read(out / "one.json"), "old 1\n");
}

TEST_F(OutputFileTest, AFolderDestinationThatIsAFileIsAnError) {
  Put(dir_ / "cmp", "a file\n");
  EXPECT_THROW(OutputFolder((dir_ / "cmp").string()), Error);
  EXPECT_EQ(Read(dir_ / "cmp"), "a file\n");
  OutputFolder folder((dir_ / "ok").string());
  EXPECT_THROW(folder.Write("a/b", "x"), Error) << "a name, not a path";
  EXPECT_THROW(folder.Write("", "x"), Error);
}

}  // namespace
}  // namespace groundcal
