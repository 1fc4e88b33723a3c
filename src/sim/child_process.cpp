#include "mcpc/sim/child_process.hpp"

#include <fcntl.h>
#include <pthread.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <cerrno>
#include <csignal>
#include <stdexcept>

extern char** environ;

namespace mcpc::sim {

namespace {

// posix_spawnp of argv with stdin from `stdin_fd` (-1: inherited) and, when quiet, stdout and
// stderr to /dev/null. Returns the pid, or -1 with errno set.
pid_t spawn(const std::vector<std::string>& argv, int stdin_fd, bool quiet) {
  if (argv.empty() || argv[0].empty()) {
    errno = EINVAL;
    return -1;
  }
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const std::string& a : argv)
    args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  if (posix_spawn_file_actions_init(&actions) != 0) return -1;
  int rc = 0;
  if (stdin_fd >= 0) rc = posix_spawn_file_actions_adddup2(&actions, stdin_fd, STDIN_FILENO);
  if (rc == 0 && quiet) {
    rc = posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    if (rc == 0) rc = posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  }
  pid_t pid = -1;
  if (rc == 0) rc = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    errno = rc;
    return -1;
  }
  return pid;
}

int wait_for(pid_t pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

bool stem_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '-' || c == '.';
}

constexpr std::size_t kMaxStem = 128;

}  // namespace

int run_command(const std::vector<std::string>& argv, bool quiet) {
  const pid_t pid = spawn(argv, -1, quiet);
  if (pid < 0) return -1;
  return wait_for(pid);
}

CommandPipe::CommandPipe(const std::vector<std::string>& argv, bool quiet) {
  if (argv.empty() || argv[0].empty()) throw std::invalid_argument("CommandPipe: empty command");
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    throw std::runtime_error("CommandPipe: cannot create a pipe for " + argv[0]);
  }
  // The read end becomes the child's stdin (dup2 clears its close-on-exec); the write end stays
  // close-on-exec, so the child does not hold its own stdin open.
  pid_ = spawn(argv, fds[0], quiet);
  const int spawn_errno = errno;
  ::close(fds[0]);
  if (pid_ < 0) {
    ::close(fds[1]);
    errno = spawn_errno;
    throw std::runtime_error("CommandPipe: cannot start " + argv[0]);
  }
  fd_ = fds[1];
}

CommandPipe::~CommandPipe() { close(); }

bool CommandPipe::write(const void* data, std::size_t n) {
  if (fd_ < 0) return false;
  // Block SIGPIPE in this thread for the write; a SIGPIPE it raised stays pending and is taken
  // here (unless one was pending before, which belongs to someone else).
  sigset_t pipe_set, old_set, pending;
  sigemptyset(&pipe_set);
  sigaddset(&pipe_set, SIGPIPE);
  sigpending(&pending);
  const bool was_pending = sigismember(&pending, SIGPIPE) == 1;
  pthread_sigmask(SIG_BLOCK, &pipe_set, &old_set);
  const char* p = static_cast<const char*>(data);
  bool ok = true;
  while (n > 0) {
    const ssize_t w = ::write(fd_, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      ok = false;
      break;
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  if (!ok && !was_pending) {
    sigpending(&pending);
    if (sigismember(&pending, SIGPIPE) == 1) {
      const timespec zero{0, 0};
      sigtimedwait(&pipe_set, nullptr, &zero);
    }
  }
  pthread_sigmask(SIG_SETMASK, &old_set, nullptr);
  return ok;
}

int CommandPipe::close() {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  if (pid_ >= 0) {
    status_ = wait_for(pid_);
    pid_ = -1;
  }
  return status_;
}

bool is_safe_file_stem(const std::string& stem) {
  if (stem.empty() || stem.size() > kMaxStem || stem[0] == '.') return false;
  for (char c : stem) {
    if (!stem_char(c)) return false;
  }
  return true;
}

std::string output_file_stem(const std::string& path) {
  std::string name = path;
  while (!name.empty() && name.back() == '/')
    name.pop_back();
  const std::size_t slash = name.find_last_of('/');
  if (slash != std::string::npos) name = name.substr(slash + 1);
  const std::size_t dot = name.find_last_of('.');
  if (dot != std::string::npos && dot > 0) name = name.substr(0, dot);
  for (char& c : name) {
    if (!stem_char(c)) c = '_';
  }
  for (char& c : name) {
    if (c != '.') break;
    c = '_';
  }
  if (name.size() > kMaxStem) name.resize(kMaxStem);
  return name.empty() ? "motion" : name;
}

}  // namespace mcpc::sim
