#pragma once
// Realtime hygiene of a loop process (deploy file key `realtime`, config/deploy_config.hpp):
// SCHED_FIFO where permitted, the pages it touches locked, its threads pinned to a CPU list,
// and what it then holds in memory, for its stats file. Linux only.
//
// Memory: mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) locks each page when it is first
// touched, so the process holds in RAM what it uses (its resident set), not every mapping it
// reserves: a blanket MCL_CURRENT | MCL_FUTURE faulted in every thread's 8 MB stack and every
// malloc arena, about 430 MB per Fast DDS process. The kernel still counts the locked mappings'
// whole size against RLIMIT_MEMLOCK (VmLck in /proc/self/status), so the lock needs root or an
// unlimited limit either way; vm_rss_kb is what it costs.

#include <string>
#include <vector>

namespace pgpc {

/// SCHED_FIFO at `priority` for the calling thread and the threads it creates from now on.
/// False, with the reason in *why, where not permitted (needs root or CAP_SYS_NICE).
bool set_fifo_priority(int priority, std::string* why);

/// Locks the pages the process touches from now on, and those it holds. False, with the
/// reason in *why, where the RLIMIT_MEMLOCK does not allow it (root or unlimited: allowed).
bool lock_touched_memory(std::string* why);

/// Pins the calling thread to `cpus`; throws std::runtime_error naming the CPUs and the reason
/// when any of them is not available to it (cpus_unavailable: a CPU this host does not have, or
/// outside the process's cgroup) or the kernel refuses.
void pin_this_thread(const std::vector<int>& cpus);

/// Empty when the calling thread may run on every CPU of `cpus`; else why not, naming the CPUs
/// it may run on.
std::string cpus_unavailable(const std::vector<int>& cpus);

/// The CPUs the calling thread may run on, ascending.
std::vector<int> this_thread_cpus();

/// "[0, 2]".
std::string cpu_list_json(const std::vector<int>& cpus);

struct MemoryFigures {
  long vm_rss_kb = -1;  ///< resident set [kB]; -1 where /proc/self/status has no figure
  long vm_lck_kb = -1;  ///< locked mappings' size as the kernel counts it [kB]
};
MemoryFigures memory_figures();

}  // namespace pgpc
