#include "dds/shutdown.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include <fastdds/dds/core/condition/GuardCondition.hpp>

#include "dds/detail/stop_condition.hpp"

namespace pgpc::dds {
namespace {

static_assert(std::atomic<bool>::is_always_lock_free, "the stop flag is set in a signal handler");
static_assert(std::atomic<int>::is_always_lock_free, "the signal number is set in a handler");

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
int g_pipe[2] = {-1, -1};
std::once_flag g_watcher_once;

void wake_all() noexcept { detail::stop_condition().set_trigger_value(true); }

extern "C" void on_stop_signal(int signal_number) {
  const int saved_errno = errno;
  g_stop.store(true);
  g_signal.store(signal_number);
  const char byte = 1;
  [[maybe_unused]] const ssize_t written = ::write(g_pipe[1], &byte, 1);
  errno = saved_errno;
}

void watch_pipe() {
  for (;;) {
    char byte = 0;
    const ssize_t n = ::read(g_pipe[0], &byte, 1);
    if (n == 1) {
      wake_all();
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else {
      return;
    }
  }
}

void start_watcher() {
  if (::pipe2(g_pipe, O_CLOEXEC) != 0) {
    throw std::runtime_error(std::string("install_signal_handlers: pipe2 failed: ") +
                             std::strerror(errno));
  }
  // The handler must never block on a full pipe; one pending byte is enough to wake.
  ::fcntl(g_pipe[1], F_SETFL, ::fcntl(g_pipe[1], F_GETFL) | O_NONBLOCK);
  detail::stop_condition();  // create it before any signal can ask for it
  std::thread(watch_pipe).detach();
}

}  // namespace

namespace detail {

eprosima::fastdds::dds::GuardCondition& stop_condition() noexcept {
  static auto* condition = new eprosima::fastdds::dds::GuardCondition();
  return *condition;
}

}  // namespace detail

void install_signal_handlers() {
  std::call_once(g_watcher_once, start_watcher);
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  // A second signal takes the default action and ends the process. (SA_RESETHAND is
  // 0x80000000u in glibc: the cast is the value sa_flags, an int, is meant to hold.)
  action.sa_flags = static_cast<int>(SA_RESETHAND);
  for (const int signal_number : {SIGINT, SIGTERM}) {
    if (::sigaction(signal_number, &action, nullptr) != 0) {
      throw std::runtime_error(std::string("install_signal_handlers: sigaction failed: ") +
                               std::strerror(errno));
    }
  }
}

bool stop_requested() noexcept { return g_stop.load(); }

void request_stop() noexcept {
  g_stop.store(true);
  wake_all();
}

int stop_signal() noexcept { return g_signal.load(); }

void clear_stop_request() noexcept {
  g_stop.store(false);
  g_signal.store(0);
  detail::stop_condition().set_trigger_value(false);
}

}  // namespace pgpc::dds
