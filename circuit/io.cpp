#include "circuit/io.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "circuit/error.hpp"

namespace qlasim {
namespace {

// Writes all of data to fd; 0 on success, else the errno of the failed write.
int write_all(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  return 0;
}

[[noreturn]] void fail(const std::string& path, int err) {
  throw IoError("cannot write '" + path + "': " + std::strerror(err));
}

// Writes to an existing non-regular file (a device, a FIFO) in place.
void write_in_place(const std::string& path, std::string_view content) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) fail(path, errno);
  int err = write_all(fd, content.data(), content.size());
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err != 0) fail(path, err);
}

}  // namespace

namespace {

// One file of write_files_atomic: written to `tmp`, or in place (`in_place`) for a device or FIFO.
struct Staged {
  std::string path;
  std::string_view content;
  std::filesystem::path target, dir;
  std::string tmp;  // empty until written
  bool in_place = false;
};

Staged prepare(const std::string& path, std::string_view content) {
  namespace fs = std::filesystem;
  Staged s{path, content, fs::path(path), {}, {}, false};
  std::error_code ec;
  const fs::file_status st = fs::status(s.target, ec);  // follows symbolic links
  if (fs::exists(st) && !fs::is_regular_file(st)) {
    if (fs::is_directory(st)) throw IoError("cannot write '" + path + "': it is a directory");
    s.in_place = true;
    return s;
  }
  if (fs::is_symlink(fs::symlink_status(s.target, ec))) {  // replace what the link points to, not the link
    const fs::path real = fs::canonical(s.target, ec);
    if (!ec) s.target = real;
  }
  s.dir = s.target.has_parent_path() ? s.target.parent_path() : fs::path(".");
  return s;
}

// Writes the temporary file of `s` (flushed, fsync'ed with `durable`, closed); throws IoError.
void write_temporary(Staged& s, bool durable) {
  std::error_code ec;
  std::filesystem::create_directories(s.dir, ec);
  if (ec) throw IoError("cannot write '" + s.path + "': cannot create folder '" + s.dir.string() + "': " + ec.message());
  // A name no other writer uses (threads and processes alike); O_EXCL refuses an existing file.
  static std::atomic<unsigned> counter{0};
  std::string tmp;
  int fd = -1;
  for (int attempt = 0; fd < 0; ++attempt) {
    tmp = s.target.string() + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter.fetch_add(1));
    fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0 && (errno != EEXIST || attempt > 100)) fail(s.path, errno);
  }
  int err = write_all(fd, s.content.data(), s.content.size());
  if (err == 0 && durable && ::fsync(fd) != 0) err = errno;
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err != 0) {
    ::unlink(tmp.c_str());
    fail(s.path, err);
  }
  s.tmp = std::move(tmp);
}

void sync_folder(const std::filesystem::path& dir) {
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {  // makes the rename itself durable; best effort (some file systems refuse)
    (void)::fsync(dfd);
    ::close(dfd);
  }
}

}  // namespace

void write_files_atomic(const std::vector<std::pair<std::string, std::string_view>>& files, bool durable) {
  std::vector<Staged> staged;
  staged.reserve(files.size());
  auto remove_temporaries = [&] {
    for (const Staged& s : staged)
      if (!s.tmp.empty()) ::unlink(s.tmp.c_str());
  };
  try {
    for (const auto& [path, content] : files) staged.push_back(prepare(path, content));  // refuses folders first
    for (Staged& s : staged)
      if (!s.in_place) write_temporary(s, durable);
    for (const Staged& s : staged)
      if (s.in_place) write_in_place(s.path, s.content);
  } catch (...) {
    remove_temporaries();
    throw;
  }
  for (std::size_t i = 0; i < staged.size(); ++i) {
    Staged& s = staged[i];
    if (s.in_place) continue;
    if (::rename(s.tmp.c_str(), s.target.c_str()) != 0) {
      const int err = errno;
      for (std::size_t j = i; j < staged.size(); ++j)
        if (!staged[j].tmp.empty()) ::unlink(staged[j].tmp.c_str());
      fail(s.path, err);
    }
    s.tmp.clear();
    if (durable) sync_folder(s.dir);
  }
}

void write_file_atomic(const std::string& path, std::string_view content, bool durable) {
  write_files_atomic({{path, content}}, durable);
}

std::string unreadable_kind(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) return "";
  if (fs::is_directory(st)) return "a directory";
  if (fs::is_block_file(st)) return "a block device";
  if (fs::is_socket(st)) return "a socket";
  return "";
}

void check_folder_writable(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw IoError("cannot write into folder '" + dir + "': " + ec.message());
  static std::atomic<unsigned> counter{0};
  const std::string probe = (std::filesystem::path(dir) / (".qlasim-probe-" + std::to_string(::getpid()) + "-" +
                                                           std::to_string(counter.fetch_add(1))))
                                .string();
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) throw IoError("cannot write into folder '" + dir + "': " + std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());
}

bool CheckedFdBuf::drain() {
  const std::size_t n = static_cast<std::size_t>(pptr() - pbase());
  setp(buf_, buf_ + sizeof buf_);
  if (error_ != 0) return false;  // output after a failure is dropped; the failure is reported
  error_ = write_all(fd_, buf_, n);
  return error_ == 0;
}

CheckedFdBuf::int_type CheckedFdBuf::overflow(int_type c) {
  if (!drain()) return traits_type::eof();
  if (!traits_type::eq_int_type(c, traits_type::eof())) {
    *pptr() = traits_type::to_char_type(c);
    pbump(1);
  }
  return traits_type::not_eof(c);
}

int CheckedFdBuf::sync() { return drain() ? 0 : -1; }

void CheckedFdBuf::finish(const std::string& name) {
  drain();
  if (error_ != 0) {
    const int err = error_;
    error_ = 0;  // reported once
    fail(name, err);
  }
}

}  // namespace qlasim
