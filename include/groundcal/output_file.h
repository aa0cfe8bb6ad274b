// Writing output so that a failed or killed run loses nothing: a file is replaced only when its
// new contents are complete and on disk, and a folder of outputs (groundcal compare) is put in
// place only when every file of it is written. POSIX (rename, fsync, flock); the library's
// writers (WriteDatasetFile, WriteResultFile) go through WriteFileAtomically.
//
// Temporary names: a file PATH is written as `.NAME.tmp-PID-XXXXXX` beside it (NAME its file
// name, PID the writer's process id); a folder as `.NAME.tmp-PID-XXXXXX/` beside it when it does
// not exist yet, or as `.groundcal.tmp-PID-XXXXXX/` inside it when it does. A run killed
// (SIGKILL, power loss) before its rename can leave such a hidden temporary behind, never a
// partial destination; the next write to the same destination removes the temporaries of writers
// that are no longer running (the PID is not a live process and no one holds the lock on it).
// A program that calls RemoveTemporariesOnSignals (the command line does) removes its
// temporaries itself when SIGTERM, SIGINT or SIGHUP ends it.
#pragma once

#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

namespace groundcal {

// Replaces the file at `path` with `text`, atomically: a temporary file in the same directory is
// written, flushed and fsync'ed, given the permissions of the file it replaces (a new file gets
// the usual 0666 & ~umask), renamed over `path`, and the directory is fsync'ed. At every moment
// `path` holds either its previous contents (or does not exist) or `text` whole. When `path` is
// a symbolic link, the file it points to is replaced and the link stays. A file we may not
// write (read-only) is not replaced. A destination that is not a regular file (/dev/null,
// /dev/stdout, a FIFO) is written as it is, without a temporary. On failure the temporary file
// is removed, `path` is untouched, and Error says "PATH: cannot write: REASON".
void WriteFileAtomically(const std::string& path, const std::string& text);
// The same for a text too long to hold: `write` writes it to the stream it is given (a file
// being written, through a 64 kB buffer). When `write` throws, the file is not replaced and the
// exception passes on; a failing write to the disk throws Error as above.
void WriteFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write);

// Installs handlers of SIGTERM, SIGINT and SIGHUP that remove the temporary files and folders
// being written (the hidden `.NAME.tmp-PID-XXXXXX` above; at most 64 at a time, which is far
// more than any writer holds) and then end the process by the same signal, as it would have
// ended without them (a signal the program was started to ignore stays ignored). For a program (the
// command line), not a library's host: Python keeps its own SIGINT. SIGKILL cannot be caught; its
// temporaries wait for the next write.
void RemoveTemporariesOnSignals();

// A folder of output files that appears whole or not at all:
//
//   OutputFolder out("road-comparison");
//   out.Write("closed_form.json", text);   // into a hidden temporary folder
//   out.Write("comparison.md", markdown);
//   out.Commit();                          // now the files are in road-comparison/
//
// Until Commit() nothing of the destination changes. Destroyed without Commit() (an exception, a
// failed method), the temporary folder is removed and the destination is as it was.
//
// Commit(), when the destination does not exist: the temporary folder, made beside it, is renamed
// into place, so the folder appears with all its files at once (its missing parent folders are
// created by the constructor, and stay). When the destination exists (`--out .` included): it
// may hold the user's other files, which are never touched: the temporary folder is made inside
// it and each written file is renamed over its counterpart, one by one. Each file is then
// replaced atomically, but the set is not: a failure or a kill during Commit() can leave some of
// the files new and the others old (each one complete). A file of the folder that is a symbolic
// link is replaced by the new file (the link, not the file it points to).
class OutputFolder {
 public:
  // Makes the temporary folder (and the destination's missing parents); throws Error naming
  // `path` when the destination is not a folder or the temporary folder cannot be made.
  explicit OutputFolder(const std::string& path);
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  // The destination, as given.
  const std::string& path() const { return path_; }
  // Where the file `name` will be after Commit(): PATH/NAME.
  std::string PathOf(const std::string& name) const;

  // Writes `name` (a file name, without '/') into the temporary folder, flushed and fsync'ed.
  // Throws Error "PATH/NAME: cannot write: REASON"; the destination stays untouched.
  void Write(const std::string& name, const std::string& text);
  // Puts the written files in place (see above). Throws Error when a rename fails.
  void Commit();

 private:
  std::string path_;         // the destination, as given
  std::string target_;       // the destination with its symbolic links resolved
  std::string staging_;      // the temporary folder
  bool in_place_ = false;    // the destination existed: staging_ is inside it
  int lock_fd_ = -1;         // the temporary folder, flock'ed while this object lives
  int temporary_slot_ = -1;  // its entry for RemoveTemporariesOnSignals
  std::vector<std::string> names_;
  bool committed_ = false;
};

}  // namespace groundcal
