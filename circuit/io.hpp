#pragma once
// Checked output, shared by every command: files are written whole or not at all, and every write
// (files and standard output) is checked, a failure becoming IoError "cannot write 'NAME': REASON".
#include <streambuf>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace qlasim {

// Writes `content` to `path` so that `path` never holds a partial file: the bytes go to a new
// temporary file in the same folder, which is flushed (and with `durable`, fsync'ed), closed and
// renamed over `path` (with `durable`, the folder is fsync'ed too, so a crash leaves the old file
// or the new one). A path that exists and is not a regular file (a device such as /dev/null or
// /dev/full, a FIFO) is written in place, since it cannot be replaced. Missing parent folders are
// created. Throws IoError naming `path` and the system's reason; the temporary file is removed.
void write_file_atomic(const std::string& path, std::string_view content, bool durable = true);

// Creates `dir` if needed and checks that a file can be created in it (a probe file, removed at
// once); throws IoError "cannot write into folder 'DIR': REASON" otherwise. Lets a long run refuse
// an output folder it could not use before computing anything.
void check_folder_writable(const std::string& dir);

// Writes several files so that none is replaced unless all could be written: every content goes to
// its temporary file first (as write_file_atomic does), and only when all are written are they
// renamed over their paths, in order. A failure before the renames leaves every old file as it
// was and no temporary behind. Paths that are devices or FIFOs are written in place, after the
// temporaries and before any rename. Throws IoError naming the path that failed.
void write_files_atomic(const std::vector<std::pair<std::string, std::string_view>>& files, bool durable = true);

// What a path that cannot be read as a text file is, for messages: "a directory", "a block
// device", "a socket"; "" for anything else (a regular file, a FIFO such as a shell's process
// substitution or /dev/stdin on a pipe, a character device, a path that does not exist). Readers
// bound their reads by size, so a device that never ends is refused at the size limit.
std::string unreadable_kind(const std::string& path);

// A stream buffer over a file descriptor that remembers the first failed write. main() puts it
// under std::cout so that every command's standard output is checked.
class CheckedFdBuf : public std::streambuf {
 public:
  explicit CheckedFdBuf(int fd) : fd_(fd) { setp(buf_, buf_ + sizeof buf_); }
  // Flushes what is buffered; throws IoError naming `name` if this or any earlier write failed.
  void finish(const std::string& name);

 protected:
  int_type overflow(int_type c) override;
  int sync() override;

 private:
  bool drain();
  int fd_;
  int error_ = 0;  // errno of the first failed write
  char buf_[1 << 16];
};

}  // namespace qlasim
