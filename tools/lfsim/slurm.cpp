#include "slurm.hpp"

#include "command.hpp"
#include "lfsim/io/atomic_file.hpp"

#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <iostream>
#include <system_error>

extern char** environ;

namespace lfsim::cli {
namespace {

namespace fs = std::filesystem;

std::vector<std::string>& recorded_command_line() {
  static std::vector<std::string> line;
  return line;
}

// What an sbatch directive line (#SBATCH --opt="VALUE") cannot carry: Slurm's directive
// reader ends a quoted value at `"` and treats `\` specially; a line ends at a newline.
std::string directive_problem(const std::string& s) {
  for (const char c : s) {
    if (c == '"') return "holds a double quote";
    if (c == '\\') return "holds a backslash";
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) return "holds a control character";
  }
  return "";
}

// sbatch options the scripts set themselves: an --sbatch text may not set them again.
bool reserved_sbatch_option(const std::string& arg) {
  const std::string name = arg.substr(0, arg.find('='));
  for (const char* r : {"--array", "--output", "--error", "--dependency", "--parsable", "--wrap", "--chdir",
                        "--job-name", "--test-only"})
    if (name == r) return true;
  return arg.size() >= 2 && arg[0] == '-' && arg[1] != '-' && std::strchr("aoedDJW", arg[1]) != nullptr;
}

// "1,3-5,9" for Slurm's --array.
std::string array_ranges(const std::vector<std::uint64_t>& ids) {
  std::string out;
  for (std::size_t i = 0; i < ids.size();) {
    std::size_t j = i;
    while (j + 1 < ids.size() && ids[j + 1] == ids[j] + 1) ++j;
    if (!out.empty()) out += ',';
    out += std::to_string(ids[i]);
    if (j > i) out += (j == i + 1 ? "," : "-") + std::to_string(ids[j]);
    i = j + 1;
  }
  return out;
}

std::string join_quoted(const std::vector<std::string>& argv) {
  std::string out;
  for (const std::string& a : argv) out += (out.empty() ? "" : " ") + shell_quote(a);
  return out;
}

fs::path slurm_dir(const fs::path& dir) { return dir / "slurm"; }

// Runs `argv` (no shell: posix_spawnp with the argument vector) and returns its exit status
// with its standard output; its standard error is kept for the message when it fails.
struct Ran {
  int status = -1;
  std::string out, err;
};
Ran run_program(const std::vector<std::string>& argv) {
  int out_pipe[2], err_pipe[2];
  if (::pipe(out_pipe) != 0) throw WorkFailed(std::string("pipe: ") + std::strerror(errno));
  if (::pipe(err_pipe) != 0) {
    ::close(out_pipe[0]);
    ::close(out_pipe[1]);
    throw WorkFailed(std::string("pipe: ") + std::strerror(errno));
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, out_pipe[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, err_pipe[1], STDERR_FILENO);
  for (int fd : {out_pipe[0], out_pipe[1], err_pipe[0], err_pipe[1]}) posix_spawn_file_actions_addclose(&actions, fd);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = ::posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(out_pipe[1]);
  ::close(err_pipe[1]);
  Ran r;
  if (rc != 0) {
    ::close(out_pipe[0]);
    ::close(err_pipe[0]);
    if (rc == ENOENT)
      throw WorkFailed(argv[0] + ": not found on PATH (Slurm's client commands are needed; docs/scaling.md)");
    throw WorkFailed(argv[0] + ": cannot start: " + std::strerror(rc));
  }
  pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}};
  std::string* sinks[2] = {&r.out, &r.err};
  for (int open = 2; open > 0;) {
    if (::poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (int k = 0; k < 2; ++k) {
      if (fds[k].fd < 0 || !(fds[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      char buf[4096];
      const ssize_t n = ::read(fds[k].fd, buf, sizeof buf);
      if (n > 0) {
        sinks[k]->append(buf, static_cast<std::size_t>(n));
      } else if (n == 0 || errno != EINTR) {
        ::close(fds[k].fd);
        fds[k].fd = -1;
        --open;
      }
    }
  }
  for (const pollfd& f : fds)
    if (f.fd >= 0) ::close(f.fd);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

std::string first_line(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  const std::size_t nl = s.rfind('\n');  // the last line: sbatch's error comes last
  return nl == std::string::npos ? s : s.substr(nl + 1);
}

// Submits `script` with `extra` options; returns the job id sbatch --parsable printed.
std::string sbatch(const std::vector<std::string>& extra, const fs::path& script) {
  std::vector<std::string> argv{"sbatch", "--parsable"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  argv.push_back(script.string());
  const Ran r = run_program(argv);
  if (r.status != 0)
    throw WorkFailed("sbatch " + script.string() + " failed (exit " + std::to_string(r.status) +
                     "): " + (r.err.empty() ? std::string("no message") : first_line(r.err)));
  std::string id = r.out.substr(0, r.out.find_first_of(";\n"));
  if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    throw WorkFailed("sbatch " + script.string() + ": no job id in its output '" + first_line(r.out) + "'");
  return id;
}

std::string script_header(const SlurmJob& job, const std::string& name, const std::string& log,
                          const std::string& cwd) {
  std::string s = "#!/bin/bash\n";
  s += "#SBATCH --job-name=\"" + name + "\"\n";
  s += "#SBATCH --output=\"" + (slurm_dir(job.dir) / "logs" / log).string() + "\"\n";
  s += "#SBATCH --chdir=\"" + cwd + "\"\n";
  for (const std::string& a : job.sbatch_args) s += "#SBATCH " + a + "\n";
  return s;
}

}  // namespace

void set_command_line(int argc, const char* const* argv) {
  recorded_command_line().assign(argv, argv + argc);
}

void add_slurm_options(CLI::App* app, SlurmOptions& o) {
  app->add_flag("--slurm", o.enabled,
                "Run as a Slurm job array on shared storage (--out) and merge afterwards (docs/scaling.md)");
  app->add_option("--array-size", o.array_size,
                  "--slurm: array tasks = shards, 1..10000 (default 4; task i makes shard i/K)")
      ->check(CLI::Range(std::uint64_t{1}, kMaxArraySize));
  app->add_option("--sbatch", o.sbatch_args,
                  "--slurm: one extra sbatch option for both jobs, as --sbatch=--partition=cpu (repeatable)")
      ->allow_extra_args(false);
  app->add_flag("--dry-run", o.dry_run, "--slurm: write the sbatch scripts and print the commands; submit nothing");
}

void validate_slurm_options(const SlurmOptions& o, bool shard_given) {
  if (!o.enabled) {
    if (o.array_size) throw UsageError("--array-size: only with --slurm");
    if (!o.sbatch_args.empty()) throw UsageError("--sbatch: only with --slurm");
    if (o.dry_run) throw UsageError("--dry-run: only with --slurm");
    return;
  }
  if (shard_given) throw UsageError("--slurm with --shard: the array chooses the shards (--array-size K)");
  if (o.array_size > kMaxArraySize)
    throw UsageError("--array-size " + std::to_string(o.array_size) + ": 1 .. " + std::to_string(kMaxArraySize) +
                     " tasks expected");
  for (const std::string& a : o.sbatch_args) {
    const std::string shown = "--sbatch '" + a.substr(0, 60) + "'";
    if (a.size() < 2 || a[0] != '-')
      throw UsageError(shown + ": one sbatch option expected, such as --sbatch=--partition=cpu");
    if (a.find_first_of(" \t") != std::string::npos)
      throw UsageError(shown + ": one sbatch option without spaces expected (--sbatch=--time=10 --sbatch=--mem=2G)");
    if (const std::string p = directive_problem(a); !p.empty()) throw UsageError(shown + ": " + p);
    if (reserved_sbatch_option(a))
      throw UsageError(shown + ": set by the scripts themselves (array, output, dependency, chdir, job name)");
  }
}

SlurmJob slurm_job(const std::string& name, const fs::path& dir, const SlurmOptions& o) {
  SlurmJob job;
  job.name = name;
  job.dir = fs::absolute(dir).lexically_normal();
  if (job.dir.filename().empty()) job.dir = job.dir.parent_path();
  for (const std::string& p : {job.dir.string(), fs::current_path().string()})
    if (const std::string problem = directive_problem(p); !problem.empty() || p.find('%') != std::string::npos)
      throw UsageError("--slurm: " + p + ": " + (problem.empty() ? "holds a %" : problem) +
                       ", which an sbatch directive cannot carry; choose another directory");
  job.array_size = o.array_size ? o.array_size : kDefaultArraySize;
  job.sbatch_args = o.sbatch_args;
  job.dry_run = o.dry_run;
  // The binary that runs now, so that the tasks run exactly this lfsim.
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw WorkFailed(std::string("/proc/self/exe: ") + ec.message());
  const std::vector<std::string>& line = recorded_command_line();
  job.task_argv.push_back(self.string());
  for (std::size_t i = 1; i < line.size(); ++i) {
    const std::string& a = line[i];
    if (a == "--slurm" || a == "--dry-run") continue;
    if (a == "--array-size" || a == "--sbatch") {
      ++i;  // and its value
      continue;
    }
    if (a.rfind("--array-size=", 0) == 0 || a.rfind("--sbatch=", 0) == 0) continue;
    job.task_argv.push_back(a);
  }
  job.task_argv.push_back("--shard");
  job.task_argv.push_back(kShardArgument);
  job.merge_argv.push_back(self.string());
  return job;
}

std::string shell_quote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-./=:,+@") ==
                        std::string::npos)
    return s;
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

int submit_slurm(const SlurmJob& job) {
  const fs::path sdir = slurm_dir(job.dir);
  std::error_code ec;
  fs::create_directories(sdir / "logs", ec);
  if (ec) throw WorkFailed((sdir / "logs").string() + ": " + ec.message());
  const std::string cwd = fs::current_path().string();
  const std::string k = std::to_string(job.array_size);

  std::string array = script_header(job, job.name, "%A_%a.out", cwd);
  array += "#SBATCH --array=0-" + std::to_string(job.array_size - 1) + "\n";
  array += "# Task i makes shard i/" + k + "; the merge job (merge.sbatch) puts them together.\n";
  array += "# Resubmit some tasks: sbatch --array=1,3 " + shell_quote((sdir / "array.sbatch").string()) + "\n";
  array += "set -euo pipefail\nexec";
  for (const std::string& a : job.task_argv)
    array += " " + (a == kShardArgument ? "\"${SLURM_ARRAY_TASK_ID}/" + k + "\"" : shell_quote(a));
  array += "\n";
  std::string merge = script_header(job, job.name + "-merge", "merge_%j.out", cwd);
  merge += "# Puts the " + k + " shards together; exit 1 names the missing ones and how to resubmit them.\n";
  merge += "set -euo pipefail\nexec " + join_quoted(job.merge_argv) + "\n";

  const fs::path array_path = sdir / "array.sbatch", merge_path = sdir / "merge.sbatch";
  try {
    io::write_file_atomic(array_path, array);
    io::write_file_atomic(merge_path, merge);
  } catch (const std::system_error& e) {
    throw WorkFailed(e.what());
  }
  if (job.dry_run) {
    std::cout << "sbatch --parsable " << shell_quote(array_path.string()) << '\n'
              << "sbatch --parsable --dependency=afterok:ARRAY_JOB_ID " << shell_quote(merge_path.string()) << '\n';
    return kExitOk;
  }
  const std::string array_id = sbatch({}, array_path);
  std::cout << "array job " << array_id << " (" << k << " tasks): " << array_path.string() << '\n' << std::flush;
  const std::string merge_id = sbatch({"--dependency=afterok:" + array_id}, merge_path);
  std::cout << "merge job " << merge_id << " (after array job " << array_id << " succeeds): " << merge_path.string()
            << '\n'
            << "logs: " << (sdir / "logs").string() << '\n';
  return kExitOk;
}

int report_missing_shards(const std::string& command, const fs::path& out, std::uint64_t count,
                          const std::vector<std::pair<std::uint64_t, std::string>>& missing) {
  const fs::path dir = fs::absolute(out).lexically_normal();
  const fs::path logs = slurm_dir(dir) / "logs";
  std::vector<std::uint64_t> ids;
  for (const auto& [k, what] : missing) {
    // The newest log of task k (a resubmitted task logs under the new array id).
    const std::string suffix = "_" + std::to_string(k) + ".out";
    fs::path newest;
    fs::file_time_type newest_time{};
    std::error_code ec;
    for (fs::directory_iterator it(logs, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string f = it->path().filename().string();
      if (f.size() <= suffix.size() || !f.ends_with(suffix) ||
          f.find_first_not_of("0123456789") != f.size() - suffix.size())
        continue;
      const auto t = fs::last_write_time(it->path(), ec);
      if (!ec && (newest.empty() || t > newest_time)) {
        newest = it->path();
        newest_time = t;
      }
    }
    std::cerr << "lfsim " << command << ": shard " << k << "/" << count << ": " << what << " (log: "
              << (newest.empty() ? "none in " + logs.string() + "/" : newest.string()) << ")\n";
    ids.push_back(k);
  }
  const fs::path array = slurm_dir(dir) / "array.sbatch", merge = slurm_dir(dir) / "merge.sbatch";
  std::cerr << "lfsim " << command << ": " << missing.size() << " of " << count << " shards missing; ";
  if (fs::exists(array) && fs::exists(merge))
    std::cerr << "resubmit only them, then the merge: sbatch --dependency=afterok:$(sbatch --parsable --array="
              << array_ranges(ids) << " " << shell_quote(array.string()) << ") " << shell_quote(merge.string())
              << '\n';
  else
    std::cerr << "rerun the command with --shard K/" << count << " for each of them, then this merge again\n";
  return kExitFailed;
}

}  // namespace lfsim::cli
