#include "lfsim/test/cli.hpp"

#include "lfsim/test/files.hpp"

#include <sys/wait.h>

#include <array>
#include <cstdio>

namespace lfsim::test {

std::string quote(const std::string& s) {
  // Built with append: GCC 12 misreports operator+ chains starting from a one-character
  // literal under -Wrestrict.
  std::string q;
  q.append(1, '\'').append(s).append(1, '\'');
  return q;
}

CliResult run_program(const std::string& program, const std::string& args, Stderr stderr_to) {
  CliResult r;
  std::string cmd = quote(program);
  cmd.append(" ").append(args);
  std::optional<ScratchDir> err_dir;
  switch (stderr_to) {
    case Stderr::kMerged:
      cmd.append(" 2>&1");
      break;
    case Stderr::kDiscarded:
      cmd.append(" 2>/dev/null");
      break;
    case Stderr::kSeparate:
      err_dir.emplace("lfsim-cli-stderr");
      cmd.append(" 2>").append(quote((err_dir->path() / "stderr.txt").string()));
      break;
  }
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf{};
  std::size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) r.out.append(buf.data(), n);
  const int status = ::pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (err_dir) r.err = read_text(err_dir->path() / "stderr.txt");
  return r;
}

}  // namespace lfsim::test
