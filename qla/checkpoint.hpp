#pragma once
// Checkpoint files of `qlasim learn` (docs/qla.md, "Checkpoints"): a byte writer and reader for the
// learner's state, the sealed file format and durable atomic writes.
//
// File layout: the line "qlasim-learn-checkpoint\n", then four little-endian-as-stored (host order)
// 64-bit words: format version, payload length, FNV-1a 64 of the payload, FNV-1a 64 of the first
// three words; then the payload. A file whose magic, version, length or checksums do not match is
// refused (InvalidArgument naming the file and the fault), never loaded.
#include <cstdint>
#include <string>
#include <string_view>

namespace qlasim::qla {

// 2: qla readings (reading, iteration table, frozen flags); 3: the noise model by its contents
inline constexpr std::uint64_t kCheckpointVersion = 3;

std::uint64_t fnv1a64(std::string_view bytes) noexcept;

// Appends values to a payload; doubles are stored as their exact bit patterns.
class StateWriter {
 public:
  void u64(std::uint64_t v);
  void i64(std::int64_t v) { u64(static_cast<std::uint64_t>(v)); }
  void f64(double v);
  void str(std::string_view s);
  const std::string& bytes() const noexcept { return buf_; }

 private:
  std::string buf_;
};

// Reads a payload back; every read past the end or of a bad value throws InvalidArgument naming `source`.
class StateReader {
 public:
  StateReader(std::string_view bytes, std::string source) : data_(bytes), source_(std::move(source)) {}
  std::uint64_t u64();
  std::int64_t i64() { return static_cast<std::int64_t>(u64()); }
  double f64();
  std::string str();
  // A count that must be `expected` (sizes of tables); throws naming `what` otherwise.
  void expect(std::uint64_t expected, const char* what);
  bool at_end() const noexcept { return pos_ == data_.size(); }
  [[noreturn]] void fail(const std::string& what) const;
  const std::string& source() const noexcept { return source_; }

 private:
  std::string_view data_;
  std::size_t pos_ = 0;
  std::string source_;
};

// The sealed file content for `payload`.
std::string seal_checkpoint(std::string_view payload, std::uint64_t version = kCheckpointVersion);
// The payload of a sealed file; throws InvalidArgument naming `source` if anything does not match.
std::string unseal_checkpoint(std::string_view file, const std::string& source);

// Checkpoints are written with qlasim::write_file_atomic (circuit/io.hpp): a temporary file in the
// same folder, fsync, rename, fsync of the folder; a crash at any moment leaves the old file or the new one.
// The whole file, or throws InvalidArgument.
std::string read_file_bytes(const std::string& path);

}  // namespace qlasim::qla
