// WriteFileAtomically and OutputFolder (groundcal/output_file.h) on POSIX calls: open with
// O_EXCL under a random hidden name, write, fsync, rename, fsync the directory.
#include "groundcal/output_file.h"

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <ostream>
#include <random>
#include <streambuf>
#include <string>
#include <system_error>

#include "groundcal/error.h"

namespace groundcal {
namespace {

// The error of writing `path`, with errno's reason.
Error CannotWrite(const std::string& path, const std::string& what, int error) {
  return Error(path + ": cannot write: " + what + (what.empty() ? "" : ": ") +
               std::strerror(error));
}

// A file descriptor, closed when it goes.
class Fd {
 public:
  explicit Fd(int fd = -1) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }
  // Closes it, returning close()'s result (NFS reports write errors there).
  int Close() {
    const int r = ::close(fd_);
    fd_ = -1;
    return r;
  }

 private:
  int fd_;
};

// "a/b/" -> "a/b"; "/" stays.
std::string WithoutTrailingSlashes(std::string path) {
  while (path.size() > 1 && path.back() == '/') path.pop_back();
  return path;
}

std::string Parent(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

std::string FileName(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

std::string Join(const std::string& dir, const std::string& name) {
  return dir == "/" ? "/" + name : dir + "/" + name;
}

// `path` with the symbolic links of its last component followed (to a file that may not exist
// yet): what an open() for writing would create or truncate.
std::string FollowLinks(const std::string& given) {
  std::string path = WithoutTrailingSlashes(given);
  for (int depth = 0;; ++depth) {
    struct stat st {};
    if (::lstat(path.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return path;
    if (depth == 40) throw CannotWrite(given, "", ELOOP);
    std::string target(static_cast<std::size_t>(st.st_size > 0 ? st.st_size : 255) + 1, '\0');
    const ssize_t n = ::readlink(path.c_str(), target.data(), target.size());
    if (n < 0) throw CannotWrite(given, "cannot read the link", errno);
    target.resize(static_cast<std::size_t>(n));
    path = WithoutTrailingSlashes(target.front() == '/' ? target : Join(Parent(path), target));
  }
}

// The temporaries being written, where a signal handler can read them (RemoveTemporariesOnSignals):
// a fixed table of paths, each slot free, being filled, or in use.
constexpr int kTemporarySlots = 64;
constexpr std::size_t kTemporaryPathBytes = 4096;
enum SlotState : int { kFree = 0, kFilling = 1, kInUse = 2 };
struct TemporarySlot {
  std::atomic<int> state{kFree};
  bool folder = false;
  char path[kTemporaryPathBytes] = {};
};
static_assert(std::atomic<int>::is_always_lock_free, "read in a signal handler");
TemporarySlot g_temporaries[kTemporarySlots];

// Enters a temporary in the table; returns its slot, or -1 when the table is full or the path too
// long (the temporary then waits for the next write, as after SIGKILL).
int EnterTemporary(const std::string& path, bool folder) {
  if (path.size() >= kTemporaryPathBytes) return -1;
  for (int k = 0; k < kTemporarySlots; ++k) {
    int expected = kFree;
    if (g_temporaries[k].state.compare_exchange_strong(expected, kFilling)) {
      g_temporaries[k].folder = folder;
      std::memcpy(g_temporaries[k].path, path.c_str(), path.size() + 1);
      g_temporaries[k].state.store(kInUse, std::memory_order_release);
      return k;
    }
  }
  return -1;
}

// Once the temporary is gone (renamed into place or removed).
void LeaveTemporary(int slot) {
  if (slot >= 0) g_temporaries[slot].state.store(kFree, std::memory_order_release);
}

// A temporary file in the table while this lives.
class RegisteredTemporary {
 public:
  explicit RegisteredTemporary(const std::string& path) : slot_(EnterTemporary(path, false)) {}
  ~RegisteredTemporary() { LeaveTemporary(slot_); }
  RegisteredTemporary(const RegisteredTemporary&) = delete;
  RegisteredTemporary& operator=(const RegisteredTemporary&) = delete;

 private:
  int slot_;
};

// Async-signal-safe: removes the files of the folder `path` (a temporary folder holds files
// only), then the folder.
void RemoveFolderInHandler(const char* path) {
  for (int pass = 0; pass < 3; ++pass) {
    const int fd = ::open(path, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
    if (fd < 0) return;
#ifdef SYS_getdents64
    alignas(8) char buffer[8192];
    for (;;) {
      const long n = ::syscall(SYS_getdents64, fd, buffer, sizeof buffer);
      if (n <= 0) break;
      for (long at = 0; at < n;) {
        // struct linux_dirent64: inode (8 bytes), offset (8), record length (2), type (1), name.
        unsigned short length = 0;
        std::memcpy(&length, buffer + at + 16, sizeof length);
        const char* name = buffer + at + 19;
        if (std::strcmp(name, ".") != 0 && std::strcmp(name, "..") != 0) ::unlinkat(fd, name, 0);
        at += length;
      }
    }
#endif
    ::close(fd);
    if (::rmdir(path) == 0 || errno != ENOTEMPTY) return;  // a file written meanwhile: again
  }
}

void RemoveTemporariesAndExit(int signal_number) {
  const int saved = errno;
  for (TemporarySlot& slot : g_temporaries) {
    if (slot.state.load(std::memory_order_acquire) != kInUse) continue;
    if (slot.folder) {
      RemoveFolderInHandler(slot.path);
    } else {
      ::unlink(slot.path);
    }
  }
  errno = saved;
  // The handler was reset on entry (SA_RESETHAND): the signal ends the process once it returns.
  ::raise(signal_number);
}

// ".NAME.tmp-PID-" followed by six random characters.
std::string TemporaryName(const std::string& prefix) {
  static const char kChars[] = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
  thread_local std::mt19937_64 random(std::random_device{}());
  std::string name = prefix + std::to_string(::getpid()) + "-";
  for (int i = 0; i < 6; ++i) name += kChars[random() % (sizeof(kChars) - 1)];
  return name;
}

std::string TemporaryPrefix(const std::string& name) { return "." + name + ".tmp-"; }
constexpr const char* kInPlacePrefix = ".groundcal.tmp-";

// Removes the temporaries `dir/PREFIX<pid>-XXXXXX` (files or folders) of writers that are gone:
// no live process has that pid, and no one holds the lock on it. Best effort, never throws.
void RemoveStaleTemporaries(const std::string& dir, const std::string& prefix) {
  DIR* d = ::opendir(dir.c_str());
  if (d == nullptr) return;
  std::vector<std::string> stale;
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    if (name.compare(0, prefix.size(), prefix) != 0) continue;
    char* end = nullptr;
    const long pid = std::strtol(name.c_str() + prefix.size(), &end, 10);
    if (pid <= 0 || *end != '-') continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive
    stale.push_back(name);
  }
  ::closedir(d);
  for (const std::string& name : stale) {
    const std::string path = Join(dir, name);
    const Fd fd(::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC | O_NONBLOCK));
    if (fd.get() < 0 || ::flock(fd.get(), LOCK_EX | LOCK_NB) != 0) continue;  // in use
    std::error_code ignored;
    std::filesystem::remove_all(path, ignored);
  }
}

// Makes a new file `dir/PREFIX<pid>-XXXXXX`, mode 0666 & ~umask, locked; returns its fd and
// sets *path.
int CreateTemporaryFile(const std::string& dir, const std::string& prefix, std::string* path) {
  for (int attempt = 0;; ++attempt) {
    *path = Join(dir, TemporaryName(prefix));
    const int fd = ::open(path->c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) {
      ::flock(fd, LOCK_EX | LOCK_NB);
      return fd;
    }
    if (errno != EEXIST || attempt == 100) return -1;
  }
}

void WriteAll(int fd, const std::string& text) {
  const char* p = text.data();
  std::size_t left = text.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw std::system_error(errno, std::generic_category());
    p += n;
    left -= static_cast<std::size_t>(n);
  }
}

// Writes a file's contents to a file descriptor; throws std::system_error when a write fails.
using Filler = std::function<void(int fd)>;

// A stream buffer over a file descriptor, for writers that produce their text piece by piece.
class FdStreamBuf : public std::streambuf {
 public:
  explicit FdStreamBuf(int fd) : fd_(fd) { setp(buffer_, buffer_ + sizeof(buffer_)); }
  // Writes what is buffered; throws std::system_error.
  void Drain() {
    const std::string pending(pbase(), static_cast<std::size_t>(pptr() - pbase()));
    setp(buffer_, buffer_ + sizeof(buffer_));
    WriteAll(fd_, pending);
  }

 protected:
  int_type overflow(int_type c) override {
    Drain();
    if (!traits_type::eq_int_type(c, traits_type::eof())) sputc(traits_type::to_char_type(c));
    return traits_type::not_eof(c);
  }
  int sync() override {
    Drain();
    return 0;
  }

 private:
  int fd_;
  char buffer_[1 << 16];
};

// The Filler of a writer of a stream: its text goes through FdStreamBuf, whose errors
// (std::system_error) pass through the stream to the caller.
Filler StreamFiller(const std::function<void(std::ostream&)>& write) {
  return [&write](int fd) {
    FdStreamBuf buffer(fd);
    std::ostream out(&buffer);
    out.exceptions(std::ios::badbit);
    write(out);
    out.flush();
    buffer.Drain();
  };
}

// Writes the contents into the new file `fd`, giving it the mode and owner of `replaced` when that
// exists, then fsyncs and closes it. Throws Error for `shown`.
void FillTemporary(Fd* fd, const std::string& replaced, const std::string& shown,
                   const Filler& fill) {
  struct stat st {};
  if (::stat(replaced.c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
    // As an in-place rewrite would: the replaced file's permissions (and owner, where allowed).
    if (::fchown(fd->get(), st.st_uid, st.st_gid) != 0) {
      // Not the owner: the new file is ours, as any new file would be.
    }
    ::fchmod(fd->get(), st.st_mode & 07777);
  }
  try {
    fill(fd->get());
  } catch (const std::system_error& e) {
    throw CannotWrite(shown, "", e.code().value());
  }
  if (::fsync(fd->get()) != 0) throw CannotWrite(shown, "fsync", errno);
  if (fd->Close() != 0) throw CannotWrite(shown, "close", errno);
}

// fsync of a folder, so that a rename in it survives a power loss. Folders that cannot be
// synced (EINVAL: the file system does not support it) are taken as they are.
void SyncFolder(const std::string& dir, const std::string& shown) {
  const Fd fd(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (fd.get() < 0) return;
  if (::fsync(fd.get()) != 0 && errno != EINVAL && errno != EROFS) {
    throw CannotWrite(shown, "written, but syncing the folder " + dir + " failed", errno);
  }
}

bool IsFolder(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

// Writes to a destination that is not a file (/dev/null, /dev/stdout, a FIFO) as it is: there is
// nothing to replace, and renaming over a device would replace the device.
void WriteInPlace(const std::string& path, const Filler& fill) {
  Fd fd(::open(path.c_str(), O_WRONLY | O_CLOEXEC));
  if (fd.get() < 0) throw CannotWrite(path, "", errno);
  try {
    fill(fd.get());
  } catch (const std::system_error& e) {
    throw CannotWrite(path, "", e.code().value());
  }
  if (fd.Close() != 0) throw CannotWrite(path, "close", errno);
}

}  // namespace

namespace {

// WriteFileAtomically with the contents written by `fill`.
void ReplaceFile(const std::string& path, const Filler& fill) {
  if (path.empty()) throw Error("cannot write: the path is empty");
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode)) {
    WriteInPlace(path, fill);
    return;
  }
  const std::string target = FollowLinks(path);
  if (IsFolder(target)) throw CannotWrite(path, "", EISDIR);
  // A file the user made read-only is not replaced, as an in-place write would not be.
  if (::access(target.c_str(), F_OK) == 0 && ::access(target.c_str(), W_OK) != 0) {
    throw CannotWrite(path, "", errno);
  }
  const std::string dir = Parent(target);
  const std::string prefix = TemporaryPrefix(FileName(target));
  RemoveStaleTemporaries(dir, prefix);
  std::string temp;
  Fd fd(CreateTemporaryFile(dir, prefix, &temp));
  if (fd.get() < 0) throw CannotWrite(path, "cannot create a file in " + dir, errno);
  const RegisteredTemporary registered(temp);
  try {
    FillTemporary(&fd, target, path, fill);
    if (::rename(temp.c_str(), target.c_str()) != 0) {
      throw CannotWrite(path, "cannot rename " + temp + " over it", errno);
    }
  } catch (...) {
    ::unlink(temp.c_str());
    throw;
  }
  SyncFolder(dir, path);
}

}  // namespace

void RemoveTemporariesOnSignals() {
  struct sigaction action {};
  action.sa_handler = &RemoveTemporariesAndExit;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESETHAND;
  for (const int s : {SIGTERM, SIGINT, SIGHUP}) {
    // A signal the program was started to ignore (nohup, a shell's background job) stays so.
    struct sigaction old {};
    if (::sigaction(s, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
    ::sigaction(s, &action, nullptr);
  }
}

void WriteFileAtomically(const std::string& path, const std::string& text) {
  ReplaceFile(path, [&text](int fd) { WriteAll(fd, text); });
}

void WriteFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write) {
  ReplaceFile(path, StreamFiller(write));
}

OutputFolder::OutputFolder(const std::string& path) : path_(path) {
  if (path.empty()) throw Error("cannot write: the folder's path is empty");
  target_ = FollowLinks(path);
  struct stat st {};
  std::string staging_dir;
  std::string prefix;
  if (::stat(target_.c_str(), &st) == 0) {
    if (!S_ISDIR(st.st_mode)) throw CannotWrite(path, "", ENOTDIR);
    in_place_ = true;
    staging_dir = target_;
    prefix = kInPlacePrefix;
  } else {
    staging_dir = Parent(target_);
    prefix = TemporaryPrefix(FileName(target_));
    std::error_code error;
    std::filesystem::create_directories(staging_dir, error);
    if (error)
      throw Error(path + ": cannot write: cannot create " + staging_dir + ": " + error.message());
  }
  RemoveStaleTemporaries(staging_dir, prefix);
  if (in_place_) RemoveStaleTemporaries(Parent(target_), TemporaryPrefix(FileName(target_)));
  for (int attempt = 0;; ++attempt) {
    staging_ = Join(staging_dir, TemporaryName(prefix));
    if (::mkdir(staging_.c_str(), 0777) == 0) break;
    if (errno != EEXIST || attempt == 100) {
      throw CannotWrite(path, "cannot create a folder in " + staging_dir, errno);
    }
  }
  temporary_slot_ = EnterTemporary(staging_, /*folder=*/true);
  lock_fd_ = ::open(staging_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (lock_fd_ >= 0) ::flock(lock_fd_, LOCK_EX | LOCK_NB);
}

OutputFolder::~OutputFolder() {
  if (!committed_) {
    std::error_code ignored;
    std::filesystem::remove_all(staging_, ignored);
  }
  LeaveTemporary(temporary_slot_);
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

std::string OutputFolder::PathOf(const std::string& name) const {
  return Join(WithoutTrailingSlashes(path_), name);
}

void OutputFolder::Write(const std::string& name, const std::string& text) {
  const std::string shown = PathOf(name);
  if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos) {
    throw Error(shown + ": cannot write: '" + name + "' is not a file name");
  }
  if (committed_) throw Error(shown + ": cannot write: the folder is already committed");
  for (const std::string& n : names_) {
    if (n == name) throw Error(shown + ": cannot write: written twice");
  }
  const std::string final_path = Join(target_, name);
  if (in_place_ && IsFolder(final_path)) throw CannotWrite(shown, "", EISDIR);
  if (in_place_ && ::access(final_path.c_str(), F_OK) == 0 &&
      ::access(final_path.c_str(), W_OK) != 0) {
    throw CannotWrite(shown, "", errno);  // read-only: kept, as an in-place write would
  }
  const std::string temp = Join(staging_, name);
  Fd fd(::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666));
  if (fd.get() < 0) throw CannotWrite(shown, "cannot create " + temp, errno);
  names_.push_back(name);  // the destructor removes the whole staging folder anyway
  FillTemporary(&fd, in_place_ ? final_path : std::string(), shown,
                [&text](int out) { WriteAll(out, text); });
}

void OutputFolder::Commit() {
  if (committed_) return;
  bool one_by_one = in_place_;
  if (!in_place_) {
    if (lock_fd_ >= 0 && ::fsync(lock_fd_) != 0 && errno != EINVAL) {
      throw CannotWrite(path_, "fsync " + staging_, errno);
    }
    if (::rename(staging_.c_str(), target_.c_str()) == 0) {
      committed_ = true;
      LeaveTemporary(temporary_slot_);
      temporary_slot_ = -1;
      SyncFolder(Parent(target_), path_);
      return;
    }
    // The destination appeared since the constructor: put the files in it one by one.
    if (errno != EEXIST && errno != ENOTEMPTY) {
      throw CannotWrite(path_, "cannot rename " + staging_ + " to it", errno);
    }
    if (!IsFolder(target_)) throw CannotWrite(path_, "", ENOTDIR);
    one_by_one = true;
  }
  if (one_by_one) {
    for (std::size_t i = 0; i < names_.size(); ++i) {
      const std::string from = Join(staging_, names_[i]);
      const std::string to = Join(target_, names_[i]);
      if (::rename(from.c_str(), to.c_str()) != 0) {
        const int error = errno;
        throw CannotWrite(PathOf(names_[i]),
                          "cannot rename " + from + " over it (" + std::to_string(i) + " of " +
                              std::to_string(names_.size()) +
                              " files are new, the others as they were)",
                          error);
      }
    }
    committed_ = true;
    ::rmdir(staging_.c_str());
    LeaveTemporary(temporary_slot_);
    temporary_slot_ = -1;
    SyncFolder(target_, path_);
  }
}

}  // namespace groundcal
