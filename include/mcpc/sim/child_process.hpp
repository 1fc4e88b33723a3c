#pragma once
// Child programs without a shell, and output file names that input cannot turn into paths.
//
// The tools start helpers (the plot script, ffmpeg) with names that come from input: a motion
// file's name, an output folder. Through a shell such text is code (a name `q'; rm -rf ~; '` runs
// the rm). Here a program is started with posix_spawnp and an argument vector, so every argument
// reaches the child as one string and nothing is interpreted.
#include <sys/types.h>
#include <cstddef>
#include <string>
#include <vector>

namespace mcpc::sim {

/// Runs argv[0] (looked up on PATH when it has no '/') with the arguments argv[1..], no shell,
/// and waits for it. The child's stdout and stderr go to /dev/null when `quiet`. Returns the
/// child's exit status (0-255), 128 + the signal number when a signal ended it, or -1 when it
/// could not be started (no such program, empty argv).
int run_command(const std::vector<std::string>& argv, bool quiet = true);

/// A child program whose standard input is a pipe from this process (e.g. ffmpeg reading raw
/// frames), started without a shell like run_command().
class CommandPipe {
 public:
  /// Starts argv. Throws std::runtime_error when it cannot be started (the message names
  /// argv[0]); std::invalid_argument for an empty argv.
  explicit CommandPipe(const std::vector<std::string>& argv, bool quiet = true);
  ~CommandPipe();  ///< close() when still open
  CommandPipe(const CommandPipe&) = delete;
  CommandPipe& operator=(const CommandPipe&) = delete;

  /// Writes n bytes to the child's stdin. False when the child stopped reading (EPIPE): the
  /// SIGPIPE that the write raises is blocked and consumed, so it never ends this process.
  bool write(const void* data, std::size_t n);
  bool is_open() const noexcept { return fd_ >= 0; }
  /// Closes the pipe and waits for the child: its status as in run_command(). Idempotent
  /// (later calls return the first status).
  int close();

 private:
  int fd_ = -1;
  pid_t pid_ = -1;
  int status_ = -1;
};

/// True when `stem` can name an output file inside a folder without leaving it or hiding: 1 to
/// 128 characters of [A-Za-z0-9_.-], not starting with '.'.
bool is_safe_file_stem(const std::string& stem);

/// A safe file stem (is_safe_file_stem) derived from `path`: its last component without the
/// extension, every character outside [A-Za-z0-9_.-] replaced by '_', leading dots by '_',
/// cut to 128 characters; "motion" when nothing is left.
std::string output_file_stem(const std::string& path);

}  // namespace mcpc::sim
