#pragma once
// Child processes for the process-level integration tests: spawn, wait, signal, and make sure
// nothing a test started outlives it.
//
//   ChildProcess launcher({"python3", launch, deploy, "--out", out}, dir + "/launcher.out",
//                         dir + "/launcher.err");
//   const auto status = launcher.wait_for(60s);   // std::nullopt: still running
//
// Every child gets its own process group (posix_spawn with POSIX_SPAWN_SETPGROUP), so the
// destructor can SIGKILL the child and everything it started in its group, then reap it.
// The deploy launcher starts each component in a process group of its own: those are caught by
// ProcessSweeper (every process whose command line holds the test's unique temp dir) and by the
// test process being a child subreaper (orphans are re-parented to it, so
// descendants_of(getpid()) still sees them).

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace pgpc::it {

/// How a child ended.
struct ExitStatus {
  bool exited = false;  ///< true: exit code; false: killed by a signal
  int code = 0;         ///< exit code (exited)
  int signal = 0;       ///< terminating signal (!exited)

  bool ok() const noexcept { return exited && code == 0; }
  std::string describe() const;
};

class ChildProcess {
 public:
  /// Starts argv[0] (searched in PATH) with `argv`; stdin from /dev/null, stdout and stderr
  /// appended to the given files (the same path for both is fine). Throws std::runtime_error if
  /// the spawn fails.
  ChildProcess(const std::vector<std::string>& argv, const std::string& stdout_path,
               const std::string& stderr_path);
  /// SIGKILLs the child's process group (if not reaped yet) and reaps the child.
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const noexcept { return pid_; }
  /// Waits up to `timeout` for the child to end; std::nullopt if it is still running.
  std::optional<ExitStatus> wait_for(std::chrono::milliseconds timeout);
  /// The exit status once reaped.
  const std::optional<ExitStatus>& status() const noexcept { return status_; }
  /// Sends `sig` to the child's process group (nothing once reaped).
  void signal_group(int sig) noexcept;
  /// SIGKILL to the group and reap.
  void kill_and_reap() noexcept;

 private:
  pid_t pid_ = -1;
  std::optional<ExitStatus> status_;
};

/// Makes the calling process a child subreaper (prctl PR_SET_CHILD_SUBREAPER), once.
void become_subreaper();

/// Live (not zombie) processes descending from `root` (root excluded), from /proc.
std::vector<pid_t> descendants_of(pid_t root);

/// Live processes other than the caller whose command line contains `token`.
std::vector<pid_t> processes_with_token(const std::string& token);

/// argv[0]'s file name of process `pid` ("" if gone).
std::string process_name(pid_t pid);
/// The whole command line, arguments separated by spaces ("" if gone).
std::string process_command_line(pid_t pid);

/// Kills, by pid, whatever a test left behind: on destruction (and on sweep()) every live
/// process whose command line contains `token` (the test's unique temp dir) and every live
/// descendant of this process. Constructing one makes this process a subreaper.
class ProcessSweeper {
 public:
  explicit ProcessSweeper(std::string token);
  ~ProcessSweeper();
  ProcessSweeper(const ProcessSweeper&) = delete;
  ProcessSweeper& operator=(const ProcessSweeper&) = delete;

  /// The processes that are still there (by token or as descendants), as "pid name" lines.
  std::vector<std::string> leftovers() const;
  /// SIGKILLs the leftovers and waits (up to 2 s) until they are gone.
  void sweep() const noexcept;

 private:
  std::vector<pid_t> leftover_pids() const;
  std::string token_;
};

/// Reads a whole file ("" if it cannot be opened).
std::string read_text_file(const std::string& path);

}  // namespace pgpc::it
