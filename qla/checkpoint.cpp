#include "qla/checkpoint.hpp"

#include <cstring>
#include <fstream>
#include <sstream>

#include "circuit/error.hpp"

namespace qlasim::qla {
namespace {

constexpr std::string_view kMagic = "qlasim-learn-checkpoint\n";
constexpr std::size_t kHeader = kMagic.size() + 4 * sizeof(std::uint64_t);

std::uint64_t word_at(std::string_view s, std::size_t pos) {
  std::uint64_t v = 0;
  std::memcpy(&v, s.data() + pos, sizeof v);
  return v;
}

void put_word(std::string& s, std::uint64_t v) {
  char b[sizeof v];
  std::memcpy(b, &v, sizeof v);
  s.append(b, sizeof v);
}

}  // namespace

std::uint64_t fnv1a64(std::string_view bytes) noexcept {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : bytes) h = (h ^ c) * 0x100000001b3ULL;
  return h;
}

void StateWriter::u64(std::uint64_t v) { put_word(buf_, v); }

void StateWriter::f64(double v) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);
  u64(bits);
}

void StateWriter::str(std::string_view s) {
  u64(s.size());
  buf_.append(s);
}

void StateReader::fail(const std::string& what) const {
  throw InvalidArgument("checkpoint '" + source_ + "': " + what + "; refusing to load it");
}

std::uint64_t StateReader::u64() {
  if (data_.size() - pos_ < sizeof(std::uint64_t)) fail("payload ends early (at byte " + std::to_string(pos_) + ")");
  const std::uint64_t v = word_at(data_, pos_);
  pos_ += sizeof v;
  return v;
}

double StateReader::f64() {
  const std::uint64_t bits = u64();
  double v = 0;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

std::string StateReader::str() {
  const std::uint64_t n = u64();
  if (n > data_.size() - pos_) fail("a string of " + std::to_string(n) + " bytes runs past the end of the payload");
  std::string s(data_.substr(pos_, static_cast<std::size_t>(n)));
  pos_ += static_cast<std::size_t>(n);
  return s;
}

void StateReader::expect(std::uint64_t expected, const char* what) {
  const std::uint64_t got = u64();
  if (got != expected)
    fail(std::string(what) + " is " + std::to_string(got) + ", this run needs " + std::to_string(expected));
}

std::string seal_checkpoint(std::string_view payload, std::uint64_t version) {
  std::string head(kMagic);
  put_word(head, version);
  put_word(head, payload.size());
  put_word(head, fnv1a64(payload));
  put_word(head, fnv1a64(std::string_view(head).substr(kMagic.size())));
  head.append(payload);
  return head;
}

std::string unseal_checkpoint(std::string_view file, const std::string& source) {
  auto refuse = [&](const std::string& what) -> void {
    throw InvalidArgument("checkpoint '" + source + "': " + what + "; refusing to load it");
  };
  if (file.size() < kHeader || file.substr(0, kMagic.size()) != kMagic) refuse("not a qlasim learn checkpoint (bad magic)");
  const std::uint64_t version = word_at(file, kMagic.size());
  const std::uint64_t length = word_at(file, kMagic.size() + 8);
  const std::uint64_t sum = word_at(file, kMagic.size() + 16);
  const std::uint64_t head_sum = word_at(file, kMagic.size() + 24);
  if (head_sum != fnv1a64(file.substr(kMagic.size(), 24))) refuse("header checksum mismatch (damaged file)");
  if (version != kCheckpointVersion)
    refuse("format version " + std::to_string(version) + ", this qlasim reads version " +
           std::to_string(kCheckpointVersion));
  if (length != file.size() - kHeader)
    refuse("payload is " + std::to_string(file.size() - kHeader) + " bytes, the header says " + std::to_string(length) +
           " (truncated or damaged file)");
  const std::string_view payload = file.substr(kHeader);
  if (fnv1a64(payload) != sum) refuse("payload checksum mismatch (damaged file)");
  return std::string(payload);
}

std::string read_file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidArgument("cannot read '" + path + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace qlasim::qla
