#include "child_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace pgpc::it {

namespace {

using namespace std::chrono_literals;

ExitStatus decode(int wstatus) {
  ExitStatus s;
  if (WIFEXITED(wstatus)) {
    s.exited = true;
    s.code = WEXITSTATUS(wstatus);
  } else if (WIFSIGNALED(wstatus)) {
    s.signal = WTERMSIG(wstatus);
  }
  return s;
}

struct ProcInfo {
  pid_t ppid = 0;
  char state = '?';
};

// pid -> (ppid, state) of every process in /proc, read from /proc/<pid>/stat.
std::map<pid_t, ProcInfo> process_table() {
  std::map<pid_t, ProcInfo> table;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/proc", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
    const std::string stat = read_text_file(entry.path().string() + "/stat");
    // pid (comm) state ppid ...; comm may hold spaces and parentheses: parse after the last ')'.
    const auto close = stat.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(stat.substr(close + 1));
    ProcInfo info;
    rest >> info.state >> info.ppid;
    if (rest) table[static_cast<pid_t>(std::stol(name))] = info;
  }
  return table;
}

}  // namespace

std::string ExitStatus::describe() const {
  if (exited) return "exit code " + std::to_string(code);
  return std::string("signal ") + std::to_string(signal) + " (" + strsignal(signal) + ")";
}

ChildProcess::ChildProcess(const std::vector<std::string>& argv, const std::string& stdout_path,
                           const std::string& stderr_path) {
  if (argv.empty()) throw std::invalid_argument("ChildProcess: empty argv");
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawnattr_t attr;
  posix_spawn_file_actions_init(&actions);
  posix_spawnattr_init(&attr);
  const int flags = O_WRONLY | O_CREAT | O_APPEND;
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, stdout_path.c_str(), flags, 0644);
  if (stderr_path == stdout_path) {
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  } else {
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, stderr_path.c_str(), flags, 0644);
  }
  // Own process group; no blocked or ignored signals inherited from the test process.
  sigset_t empty, defaults;
  sigemptyset(&empty);
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGTERM);
  sigaddset(&defaults, SIGPIPE);
  posix_spawnattr_setpgroup(&attr, 0);
  posix_spawnattr_setsigmask(&attr, &empty);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  posix_spawnattr_setflags(
      &attr,
      static_cast<short>(POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF));
  const int rc = posix_spawnp(&pid_, args[0], &actions, &attr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) {
    pid_ = -1;
    throw std::runtime_error("cannot start " + argv[0] + ": " + std::strerror(rc));
  }
}

ChildProcess::~ChildProcess() { kill_and_reap(); }

std::optional<ExitStatus> ChildProcess::wait_for(std::chrono::milliseconds timeout) {
  if (status_) return status_;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    int wstatus = 0;
    const pid_t r = waitpid(pid_, &wstatus, WNOHANG);
    if (r == pid_) {
      status_ = decode(wstatus);
      return status_;
    }
    if (r < 0 && errno != EINTR) {
      status_ = ExitStatus{};  // not our child any more: nothing to wait for
      return status_;
    }
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(10ms);
  }
}

void ChildProcess::signal_group(int sig) noexcept {
  if (pid_ > 0 && !status_) ::kill(-pid_, sig);
}

void ChildProcess::kill_and_reap() noexcept {
  if (pid_ <= 0 || status_) return;
  ::kill(-pid_, SIGKILL);
  ::kill(pid_, SIGKILL);  // in case it left its group
  int wstatus = 0;
  while (waitpid(pid_, &wstatus, 0) < 0 && errno == EINTR) {
  }
  status_ = decode(wstatus);
}

void become_subreaper() {
  static const bool done = [] {
    prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0);
    return true;
  }();
  (void)done;
}

std::vector<pid_t> descendants_of(pid_t root) {
  const auto table = process_table();
  std::map<pid_t, std::vector<pid_t>> children;
  for (const auto& [pid, info] : table) children[info.ppid].push_back(pid);
  std::vector<pid_t> result, todo{root};
  while (!todo.empty()) {
    const pid_t parent = todo.back();
    todo.pop_back();
    for (const pid_t child : children[parent]) {
      todo.push_back(child);
      const char state = table.at(child).state;
      if (state != 'Z' && state != 'X') result.push_back(child);
    }
  }
  return result;
}

std::string process_command_line(pid_t pid) {
  std::string cmdline = read_text_file("/proc/" + std::to_string(pid) + "/cmdline");
  for (char& c : cmdline) {
    if (c == '\0') c = ' ';
  }
  while (!cmdline.empty() && cmdline.back() == ' ') cmdline.pop_back();
  return cmdline;
}

std::string process_name(pid_t pid) {
  const std::string cmdline = read_text_file("/proc/" + std::to_string(pid) + "/cmdline");
  const std::string argv0 = cmdline.substr(0, cmdline.find('\0'));
  return std::filesystem::path(argv0).filename().string();
}

std::vector<pid_t> processes_with_token(const std::string& token) {
  std::vector<pid_t> result;
  const pid_t self = getpid();
  for (const auto& [pid, info] : process_table()) {
    if (pid == self || info.state == 'Z' || info.state == 'X') continue;
    if (process_command_line(pid).find(token) != std::string::npos) result.push_back(pid);
  }
  return result;
}

ProcessSweeper::ProcessSweeper(std::string token) : token_(std::move(token)) { become_subreaper(); }

ProcessSweeper::~ProcessSweeper() { sweep(); }

std::vector<pid_t> ProcessSweeper::leftover_pids() const {
  std::vector<pid_t> pids = processes_with_token(token_);
  for (const pid_t pid : descendants_of(getpid())) {
    bool known = false;
    for (const pid_t p : pids) known = known || p == pid;
    if (!known) pids.push_back(pid);
  }
  return pids;
}

std::vector<std::string> ProcessSweeper::leftovers() const {
  std::vector<std::string> lines;
  for (const pid_t pid : leftover_pids()) {
    lines.push_back(std::to_string(pid) + " " + process_command_line(pid));
  }
  return lines;
}

void ProcessSweeper::sweep() const noexcept {
  try {
    const pid_t self = getpid();
    const auto deadline = std::chrono::steady_clock::now() + 2s;
    std::vector<pid_t> pids = leftover_pids();
    while (!pids.empty() && std::chrono::steady_clock::now() < deadline) {
      for (const pid_t pid : pids) ::kill(pid, SIGKILL);
      std::this_thread::sleep_for(20ms);
      // Re-parented orphans are our children now: reap them (their parents are gone).
      for (const auto& [pid, info] : process_table()) {
        if (info.ppid == self && (info.state == 'Z' || info.state == 'X')) {
          waitpid(pid, nullptr, WNOHANG);
        }
      }
      pids = leftover_pids();
    }
  } catch (...) {
    // Best effort: a test must not die in its clean-up.
  }
}

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace pgpc::it
