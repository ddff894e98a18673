#include "lfsim/sim/dataset/tar.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <system_error>

namespace lfsim::sim::dataset {
namespace {

// ustar header layout (POSIX.1-1988, pax "ustar Interchange Format"): offset, length.
constexpr std::size_t kName = 0, kNameLen = 100;
constexpr std::size_t kMode = 100, kUid = 108, kGid = 116;  // 8 bytes each
constexpr std::size_t kSize = 124, kMtime = 136;            // 12 bytes each
constexpr std::size_t kChksum = 148;                        // 8 bytes
constexpr std::size_t kTypeflag = 156;
constexpr std::size_t kMagic = 257, kVersion = 263;

// Writes `value` as `len - 1` zero-padded octal digits and a NUL.
void put_octal(std::uint8_t* field, std::size_t len, std::uint64_t value) {
  for (std::size_t i = len - 1; i-- > 0;) {
    field[i] = static_cast<std::uint8_t>('0' + (value & 7u));
    value >>= 3;
  }
  field[len - 1] = 0;
}

bool parse_octal(const std::uint8_t* field, std::size_t len, std::uint64_t& value) {
  value = 0;
  std::size_t i = 0;
  while (i < len && field[i] == ' ') ++i;
  bool any = false;
  for (; i < len && field[i] >= '0' && field[i] <= '7'; ++i) {
    value = (value << 3) | static_cast<std::uint64_t>(field[i] - '0');
    any = true;
  }
  for (; i < len; ++i)
    if (field[i] != 0 && field[i] != ' ') return false;
  return any;
}

// The checksum is the sum of all header bytes, the checksum field counted as spaces.
std::uint64_t header_sum(const std::uint8_t* h) {
  std::uint64_t sum = 0;
  for (std::size_t i = 0; i < kTarBlock; ++i)
    sum += (i >= kChksum && i < kChksum + 8) ? static_cast<std::uint64_t>(' ') : h[i];
  return sum;
}

}  // namespace

std::vector<std::uint8_t> tar_header(const std::string& name, std::uint64_t size) {
  if (name.empty() || name.size() > kNameLen)
    throw std::invalid_argument("tar: member name '" + name + "' must be 1..100 bytes");
  if (size > kMaxTarMemberBytes)
    throw std::invalid_argument("tar: member '" + name + "' is 8 GiB or larger");
  std::vector<std::uint8_t> h(kTarBlock, 0);
  std::memcpy(h.data() + kName, name.data(), name.size());
  put_octal(h.data() + kMode, 8, 0644);
  put_octal(h.data() + kUid, 8, 0);
  put_octal(h.data() + kGid, 8, 0);
  put_octal(h.data() + kSize, 12, size);
  put_octal(h.data() + kMtime, 12, kTarMtime);
  h[kTypeflag] = '0';
  std::memcpy(h.data() + kMagic, "ustar", 6);  // with its NUL
  std::memcpy(h.data() + kVersion, "00", 2);
  // Checksum: six octal digits, NUL, space (the form POSIX tar writes).
  const std::uint64_t sum = header_sum(h.data());
  put_octal(h.data() + kChksum, 7, sum);
  h[kChksum + 7] = ' ';
  return h;
}

std::uint64_t tar_member_bytes(std::uint64_t size) {
  return kTarBlock + (size + kTarBlock - 1) / kTarBlock * kTarBlock;
}

TarWriter::TarWriter(const std::filesystem::path& path) : path_(path) {
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_)
    throw std::system_error(errno, std::generic_category(), "cannot create " + path.string());
  std::setvbuf(file_, nullptr, _IOFBF, 1 << 20);
}

TarWriter::~TarWriter() {
  if (file_) std::fclose(file_);
}

void TarWriter::write(const void* data, std::size_t size) {
  if (size != 0 && std::fwrite(data, 1, size, file_) != size)
    throw std::system_error(errno, std::generic_category(), "cannot write " + path_.string());
  bytes_ += size;
}

void TarWriter::add(const std::string& name, const std::uint8_t* data, std::size_t size) {
  static const std::uint8_t zeros[kTarBlock] = {};
  const auto header = tar_header(name, size);
  write(header.data(), header.size());
  write(data, size);
  const std::size_t pad = (kTarBlock - size % kTarBlock) % kTarBlock;
  write(zeros, pad);
}

void TarWriter::finish(bool fsync_file) {
  static const std::uint8_t zeros[kTarBlock] = {};
  write(zeros, kTarBlock);
  write(zeros, kTarBlock);
  while (bytes_ % kTarRecord != 0) write(zeros, kTarBlock);
  if (std::fflush(file_) != 0)
    throw std::system_error(errno, std::generic_category(), "cannot write " + path_.string());
  if (fsync_file && ::fsync(fileno(file_)) != 0)
    throw std::system_error(errno, std::generic_category(), "cannot fsync " + path_.string());
  const int rc = std::fclose(file_);
  file_ = nullptr;
  if (rc != 0) throw std::system_error(errno, std::generic_category(), "cannot close " + path_.string());
}

std::vector<TarMember> read_tar_index(const std::filesystem::path& path,
                                      std::vector<std::string>& problems) {
  std::vector<TarMember> members;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    problems.push_back("cannot open");
    return members;
  }
  in.seekg(0, std::ios::end);
  const auto file_size = static_cast<std::uint64_t>(in.tellg());
  in.seekg(0);
  if (file_size % kTarBlock != 0) problems.push_back("size is not a multiple of 512 bytes");
  std::uint64_t pos = 0;
  std::uint8_t h[kTarBlock];
  bool ended = false;
  while (pos + kTarBlock <= file_size) {
    in.seekg(static_cast<std::streamoff>(pos));
    in.read(reinterpret_cast<char*>(h), kTarBlock);
    if (!in) {
      problems.push_back("read error at byte " + std::to_string(pos));
      return members;
    }
    bool zero = true;
    for (auto b : h) zero = zero && b == 0;
    if (zero) {
      ended = true;
      break;
    }
    const std::string where = "header at byte " + std::to_string(pos);
    std::uint64_t stored = 0, size = 0;
    if (!parse_octal(h + kChksum, 8, stored) || stored != header_sum(h)) {
      problems.push_back(where + ": bad checksum");
      return members;
    }
    if (std::memcmp(h + kMagic, "ustar", 5) != 0) problems.push_back(where + ": not a ustar header");
    if (!parse_octal(h + kSize, 12, size)) {
      problems.push_back(where + ": bad size field");
      return members;
    }
    TarMember m;
    m.name.assign(reinterpret_cast<const char*>(h + kName), strnlen(reinterpret_cast<const char*>(h + kName), kNameLen));
    m.offset = pos + kTarBlock;
    m.size = size;
    m.type = static_cast<char>(h[kTypeflag] == 0 ? '0' : h[kTypeflag]);
    if (m.offset + size > file_size) {
      problems.push_back("member " + m.name + ": data runs past the end of the file (truncated)");
      return members;
    }
    members.push_back(m);
    pos = m.offset + (size + kTarBlock - 1) / kTarBlock * kTarBlock;
  }
  if (!ended) problems.push_back("no end-of-archive marker (truncated)");
  return members;
}

std::vector<std::uint8_t> read_tar_member(const std::filesystem::path& path, const TarMember& member) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  in.seekg(static_cast<std::streamoff>(member.offset));
  std::vector<std::uint8_t> data(member.size);
  in.read(reinterpret_cast<char*>(data.data()), static_cast<std::streamsize>(member.size));
  if (!in) throw std::runtime_error("cannot read member " + member.name + " of " + path.string());
  return data;
}

}  // namespace lfsim::sim::dataset
