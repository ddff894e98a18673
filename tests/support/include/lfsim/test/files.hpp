// Scratch directories and whole-file reads and writes for tests.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>

namespace lfsim::test {

// A fresh, uniquely named directory under the system temporary directory, removed with
// everything in it when the object goes.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& prefix = "lfsim-test");
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// The file's bytes; empty when it cannot be read.
std::string read_text(const std::filesystem::path& p);

// Replaces the file's contents with `text`.
void write_text(const std::filesystem::path& p, const std::string& text);

// Every regular file under `dir` (relative path -> bytes), for byte-for-byte comparison.
std::map<std::string, std::string> tree(const std::filesystem::path& dir);

}  // namespace lfsim::test
