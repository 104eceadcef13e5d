#include "run/realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace pgpc {

bool set_fifo_priority(int priority, std::string* why) {
  sched_param param{};
  param.sched_priority = priority;
  const int error = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &param);
  if (error == 0) return true;
  if (why) *why = std::strerror(error);
  return false;
}

bool lock_touched_memory(std::string* why) {
  rlimit limit{};
  const bool unlimited =
      ::getrlimit(RLIMIT_MEMLOCK, &limit) == 0 && limit.rlim_cur == RLIM_INFINITY;
  if (::geteuid() != 0 && !unlimited) {
    // With a finite limit, MCL_FUTURE would make later allocations fail once it is reached.
    if (why) *why = "needs root or an unlimited RLIMIT_MEMLOCK";
    return false;
  }
  if (::mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) == 0) return true;
  if (why) *why = std::strerror(errno);
  return false;
}

void pin_this_thread(const std::vector<int>& cpus) {
  // The kernel would pin to the CPUs of the list it allows and say nothing of the others.
  const std::string unavailable = cpus_unavailable(cpus);
  if (!unavailable.empty()) throw std::runtime_error(unavailable);
  cpu_set_t set;
  CPU_ZERO(&set);
  for (const int cpu : cpus) {
    if (cpu < 0 || cpu >= CPU_SETSIZE) {
      throw std::runtime_error("CPU " + std::to_string(cpu) + " is outside [0, " +
                               std::to_string(CPU_SETSIZE - 1) + "]");
    }
    CPU_SET(static_cast<std::size_t>(cpu), &set);
  }
  const int error = ::pthread_setaffinity_np(::pthread_self(), sizeof set, &set);
  if (error != 0) {
    const long online = ::sysconf(_SC_NPROCESSORS_ONLN);
    throw std::runtime_error("cannot pin the loop thread to CPUs " + cpu_list_json(cpus) + ": " +
                             std::strerror(error) + " (this host has " + std::to_string(online) +
                             " online CPU(s))");
  }
}

std::vector<int> this_thread_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::vector<int> cpus;
  if (::pthread_getaffinity_np(::pthread_self(), sizeof set, &set) != 0) return cpus;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
    if (CPU_ISSET(static_cast<std::size_t>(cpu), &set)) cpus.push_back(cpu);
  }
  return cpus;
}

std::string cpus_unavailable(const std::vector<int>& cpus) {
  const std::vector<int> allowed = this_thread_cpus();
  std::vector<int> missing;
  for (const int cpu : cpus) {
    if (std::find(allowed.begin(), allowed.end(), cpu) == allowed.end()) missing.push_back(cpu);
  }
  if (missing.empty()) return {};
  return "CPU(s) " + cpu_list_json(missing) + " not available to this process (it may run on " +
         cpu_list_json(allowed) + ")";
}

std::string cpu_list_json(const std::vector<int>& cpus) {
  std::string out = "[";
  for (std::size_t i = 0; i < cpus.size(); ++i) {
    if (i > 0) out += ", ";
    out += std::to_string(cpus[i]);
  }
  return out + "]";
}

MemoryFigures memory_figures() {
  MemoryFigures figures;
  std::ifstream status("/proc/self/status");
  std::string line;
  const auto value = [&](const char* key, long& out) {
    const std::size_t n = std::strlen(key);
    if (line.compare(0, n, key) == 0) out = std::strtol(line.c_str() + n, nullptr, 10);
  };
  while (std::getline(status, line)) {
    value("VmRSS:", figures.vm_rss_kb);
    value("VmLck:", figures.vm_lck_kb);
  }
  return figures;
}

}  // namespace pgpc
