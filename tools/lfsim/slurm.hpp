// Running a sharded command as a Slurm job array (docs/scaling.md): `--slurm` on a command
// writes DIR/slurm/array.sbatch (task i runs shard i/K) and DIR/slurm/merge.sbatch (the
// command's merge step), submits the array and then the merge with
// --dependency=afterok:<array id>, and prints both job ids; with --dry-run it only writes
// the scripts and prints the sbatch command lines. The merge steps report missing shards
// through report_missing_shards().
//
// Wiring a command: add_slurm_options() beside its flags, and in its run function
//   if (slurm.enabled) {
//     SlurmJob job = slurm_job("lfsim-NAME", out_dir, slurm);
//     job.merge_argv.insert(job.merge_argv.end(), {"NAME-merge", job.dir.string()});
//     return submit_slurm(job);
//   }
#pragma once

#include "lfsim/core/shard.hpp"

#include <CLI/CLI.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace lfsim::cli {

// The whole command line lfsim was started with (main records it), for the array tasks.
void set_command_line(int argc, const char* const* argv);

struct SlurmOptions {
  bool enabled = false;                   // --slurm
  std::uint64_t array_size = 0;           // --array-size K: tasks (= shards); 0 = not given (kDefaultArraySize)
  std::vector<std::string> sbatch_args;   // --sbatch ARG (repeatable): one sbatch option each, e.g. --partition=cpu
  bool dry_run = false;                   // --dry-run: write the scripts, print the commands, submit nothing
};
inline constexpr std::uint64_t kDefaultArraySize = 4;
inline constexpr std::uint64_t kMaxArraySize = core::kMaxShards;  // tasks: one shard each

// Adds --slurm, --array-size, --sbatch and --dry-run to `app`.
void add_slurm_options(CLI::App* app, SlurmOptions& options);

// Throws UsageError for the flags' bad combinations and values: --array-size, --sbatch or
// --dry-run without --slurm, --array-size outside 1 .. kMaxArraySize, --slurm with
// --shard (the array chooses the shards), an --sbatch text that is not one sbatch option
// or sets what the scripts set themselves (--array, --output, --dependency, ...).
// `shard_given`: whether the command's --shard was given.
void validate_slurm_options(const SlurmOptions& options, bool shard_given);

struct SlurmJob {
  std::string name;                   // job name, e.g. lfsim-dataset
  std::filesystem::path dir;          // the output directory on shared storage; scripts in DIR/slurm
  std::uint64_t array_size = 0;       // K >= 1
  std::vector<std::string> task_argv;   // one task's argv; kShardArgument stands for "i/K"
  std::vector<std::string> merge_argv;  // the merge step's argv: this binary, then what the caller adds
  std::vector<std::string> sbatch_args;
  bool dry_run = false;
};
// In SlurmJob::task_argv: replaced by "${SLURM_ARRAY_TASK_ID}/K" in the array script.
inline constexpr const char* kShardArgument = "\x01shard";

// The job for the command being run: its own command line (the binary as /proc/self/exe,
// the --slurm flags removed, `--shard i/K` added) and, as merge_argv, the binary alone.
// Throws UsageError when `dir` or the working directory cannot be named in an sbatch
// directive.
SlurmJob slurm_job(const std::string& name, const std::filesystem::path& dir, const SlurmOptions& options);

// Writes the scripts and submits them (or prints the commands: dry_run). Returns the
// exit code; sbatch missing or failing throws WorkFailed with its message.
int submit_slurm(const SlurmJob& job);

// The shell word for `s` (single-quoted unless it is plain).
std::string shell_quote(const std::string& s);

// A merge step's verdict on shards that did not come back: prints, on stderr, one line per
// shard "lfsim COMMAND: shard K/N: WHAT (log: PATH)" (the newest DIR/slurm/logs/*_K.out,
// or where none is) and the one command that resubmits only those shards and the merge
// again. `missing`: (shard index, what is missing), ascending. Returns kExitFailed.
int report_missing_shards(const std::string& command, const std::filesystem::path& dir, std::uint64_t count,
                          const std::vector<std::pair<std::uint64_t, std::string>>& missing);

}  // namespace lfsim::cli
