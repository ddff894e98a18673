// A minimal POSIX ustar (POSIX.1-1988) writer and reader for webdataset shards.
//
// Every member is a regular file with fixed metadata (mode 0644, uid/gid 0, empty user
// and group names, mtime kTarMtime), so an archive's bytes depend only on the member
// names and contents. The archive ends with two zero blocks and is padded to a whole
// 10240-byte record, as POSIX tar and Python's tarfile write it.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace lfsim::sim::dataset {

inline constexpr std::size_t kTarBlock = 512;
inline constexpr std::size_t kTarRecord = 20 * kTarBlock;
// The largest member ustar can describe: its size field holds 11 octal digits.
inline constexpr std::uint64_t kMaxTarMemberBytes = (std::uint64_t{1} << 33) - 1;
inline constexpr std::uint64_t kTarMtime = 0;  // s since 1970, fixed for determinism

// The 512-byte ustar header of a regular file. Throws std::invalid_argument for a name
// that does not fit the 100-byte name field (no prefix splitting) or a size >= 8 GiB.
std::vector<std::uint8_t> tar_header(const std::string& name, std::uint64_t size);

// Bytes a member of `size` bytes occupies in the archive: header plus padded data.
std::uint64_t tar_member_bytes(std::uint64_t size);

class TarWriter {
 public:
  // Creates (truncates) `path`.
  explicit TarWriter(const std::filesystem::path& path);
  ~TarWriter();
  TarWriter(const TarWriter&) = delete;
  TarWriter& operator=(const TarWriter&) = delete;

  void add(const std::string& name, const std::uint8_t* data, std::size_t size);
  void add(const std::string& name, const std::vector<std::uint8_t>& data) {
    add(name, data.data(), data.size());
  }
  // Writes the end-of-archive blocks and record padding, flushes, optionally fsyncs,
  // and closes. The archive is not valid before this.
  void finish(bool fsync_file);
  // Bytes written so far (headers, data and padding).
  std::uint64_t bytes() const { return bytes_; }

 private:
  void write(const void* data, std::size_t size);
  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
  std::uint64_t bytes_ = 0;
};

struct TarMember {
  std::string name;
  std::uint64_t offset = 0;  // of the data, from the start of the archive
  std::uint64_t size = 0;
  char type = '0';
};

// Lists the members of an archive, checking each header (checksum, ustar magic, octal
// fields, data within the file). Problems are appended to `problems` as text (without the
// file name); on a damaged header the listing stops there.
std::vector<TarMember> read_tar_index(const std::filesystem::path& path,
                                      std::vector<std::string>& problems);

// Reads `member`'s data from an archive.
std::vector<std::uint8_t> read_tar_member(const std::filesystem::path& path, const TarMember& member);

}  // namespace lfsim::sim::dataset
