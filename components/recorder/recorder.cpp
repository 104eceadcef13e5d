// recorder: listens to the whole loop and writes the run's log, as gpc_offline does.
//
// Ports:
//   in   pgpc/reference          ReferenceWindow   pose = w(k)          -> reference
//   in   pgpc/drive_state        DriveState        true_pose            -> true pose
//   in   pgpc/generalized_force  GeneralizedForce  estimate, sqrt_j, controller status
//   in   pgpc/drive_command      DriveCommand      fm, torque, allocation status
//   in   pgpc/status             ComponentStatus   every component's state (for the launcher)
//   out  pgpc/status             ComponentStatus
//   out  --out DIR/log.csv, DIR/summary.json       (RunLog, run_info(setup): byte-identical to
//                                                  gpc_offline's for a lockstep run)
//   out  --out DIR/run.mcap                        every message of the five topics as taken,
//                                                  CDR in MCAP (mcap_recording.hpp), for
//                                                  Foxglove / Lichtblick and the mcap tools
//
// Durability: log.csv is streamed, a row as soon as it settles (all four parts in, or the plant
// a second past it), flushed every 20 ms in whole lines, so a recorder killed at any moment
// leaves a readable log.csv up to its last flush; summary.json is written at the end only, by
// temp file and rename (whole or absent, never partial). run.mcap is written as run.mcap.part
// by its own thread through a bounded queue (a full queue drops messages from the file, counted
// in the stats as mcap_dropped; log.csv never waits for it) and renamed when the run ends
// cleanly.
//   out  stdout, one line per event, for deploy/launch:
//          PROGRESS <k> <K> <max_error_m>        every 50 samples and at the end
//          STATUS <name> <STATE> <samples> <dropped> <deadline_misses> [fault text]
//          DONE <rows>                           files written
//
// It writes the files when the clock owner (plant or bridge) reports STOPPED and what is still
// in flight has arrived (at most 1 s more), or on SIGINT/SIGTERM with what it has.
//
//   recorder --deploy FILE [--domain N] --out DIR

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <thread>
#include <type_traits>

#include "dds/clock.hpp"
#include "dds/node.hpp"
#include "dds/status_readers.hpp"
#include "mcap_recording.hpp"
#include "run/run_info.hpp"
#include "run/run_setup.hpp"
#include "sample_table.hpp"

namespace pgpc {
namespace {

using ull = unsigned long long;

constexpr std::uint64_t kProgressEvery = 50;
constexpr auto kDrainGrace = std::chrono::seconds(1);
// run.mcap's queue: messages the writer thread may lag behind (a few seconds of the five
// topics at 1 kHz; each slot holds the largest type's CDR, about 3.2 kB).
constexpr std::size_t kMcapQueueSlots = 4096;
// How often a collector whose reader takes in its callback looks for the end of the run.
constexpr auto kCallbackPoll = std::chrono::milliseconds(10);

/// stdout lines for the launcher: whole lines, flushed, from any thread.
void say(const char* format, ...) PGPC_PRINTF_FORMAT(1, 2);
void say(const char* format, ...) {
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  std::va_list args;
  va_start(args, format);
  std::vprintf(format, args);
  va_end(args);
  std::fputc('\n', stdout);
  std::fflush(stdout);
}

/// Takes every sample of one topic into the table (when there is one) and into run.mcap (when
/// it is recorded) until `done` (one thread per Reader). A loop topic's dds::Reader is taken in
/// Fast DDS's receive thread (dds::Reader::set_on_data) as each sample arrives, not by this
/// thread after a WaitSet wake-up, in both timing modes: four fewer thread wake-ups per sample on
/// a machine the loop shares (on 2 vCPUs the hand-offs made the recorder the busiest process of a
/// 1 ms run). The status readers keep their thread.
template <typename T, typename R = dds::Reader<T>>
void collect(R& reader, SampleTable* table, McapRecording* mcap, const std::atomic<bool>& done) {
  T sample = dds::make_sample<T>();
  const auto take_all = [&] {
    while (reader.take(sample) == dds::TakeResult::kSample) {
      const std::int64_t received = dds::monotonic_ns();
      if constexpr (!std::is_same_v<T, ComponentStatus>) {
        if (table != nullptr) table->put(sample);
      }
      if (mcap != nullptr) mcap->record(sample, received);
    }
  };
  if constexpr (std::is_same_v<R, dds::Reader<T>>) {
    reader.set_on_data(take_all);
    while (!done.load()) std::this_thread::sleep_for(kCallbackPoll);
    reader.set_on_data({});
  } else {
    while (!done.load()) {
      if (reader.wait(node::kPoll) == dds::WaitResult::kStopped) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
      take_all();
    }
  }
  take_all();
}

/// run.mcap.part opened, or nothing (logged) if it cannot be: log.csv is the run's record.
std::unique_ptr<McapRecording> open_mcap(const std::string& out_dir, const node::Node& node,
                                         const RunSetup& setup) {
  try {
    McapRecording::Metadata run;
    run["deploy_file"] = node.deploy().source;
    run["deploy_name"] = node.deploy().name;
    run["domain"] = std::to_string(node.domain());
    run["timing"] = to_string(setup.deploy.timing);
    run["Ts_s"] = std::to_string(setup.deploy.Ts);
    run["samples_planned"] = std::to_string(setup.trajectory->sample_count());
    return std::make_unique<McapRecording>(out_dir, kMcapQueueSlots, run);
  } catch (const std::exception& e) {
    dds::log_warn("run.mcap is not recorded: %s", e.what());
    return nullptr;
  }
}

int run_recorder(node::Node& node) {
  const std::string& out_dir = node.command_line().out_dir;
  if (out_dir.empty()) {
    dds::log_error("--out DIR is required (where log.csv and summary.json go)");
    return node::kExitUsage;
  }
  const RunSetup setup = make_run_setup(node.deploy());
  std::filesystem::create_directories(out_dir);
  const auto K = static_cast<std::uint64_t>(setup.trajectory->sample_count());
  SampleTable table(setup.model->dof(), setup.model->arm_count(), K);

  node.set_stop_with_clock(false);  // drain what is in flight, then stop
  // The first FAULT any component reported (a watchdog, a lost link): the run faulted even
  // where every row it left looks fine.
  std::mutex fault_mutex;
  std::string first_component_fault;
  node.on_status_change([&](const node::StatusView& s) {
    if (s.state == STATE_FAULT) {
      std::lock_guard<std::mutex> lock(fault_mutex);
      if (first_component_fault.empty()) first_component_fault = s.name + ": " + s.fault;
    }
    say("STATUS %s %s %llu %llu %llu%s%s", s.name.c_str(), dds::to_string(s.state),
        static_cast<ull>(s.samples), static_cast<ull>(s.dropped),
        static_cast<ull>(s.deadline_misses), s.fault.empty() ? "" : " ", s.fault.c_str());
  });
  node.start_dds();
  const char* profile = dds::recorder_reader_profile(node.deploy().timing);
  dds::Reader<ReferenceWindow> references(node.participant(), profile);
  dds::Reader<DriveState> states(node.participant(), profile);
  dds::Reader<GeneralizedForce> forces(node.participant(), profile);
  dds::Reader<DriveCommand> commands(node.participant(), profile);
  // pgpc/status for run.mcap (the node's own watcher keeps only the latest per component): every
  // component's, each through the partition of its name (status_readers.hpp), the recorder's too.
  dds::StatusReaders statuses(
      node.participant(),
      std::vector<std::string>(node::kComponents.begin(), node::kComponents.end()));
  const std::unique_ptr<McapRecording> mcap = open_mcap(out_dir, node, setup);
  node.wait_for_peers(references, 1);
  node.wait_for_peers(states, 1);
  node.wait_for_peers(forces, 1);
  node.wait_for_peers(commands, 1);
  node.ready();

  std::atomic<bool> done{false};
  std::thread threads[] = {
      std::thread([&] { collect<ReferenceWindow>(references, &table, mcap.get(), done); }),
      std::thread([&] { collect<DriveState>(states, &table, mcap.get(), done); }),
      std::thread([&] { collect<GeneralizedForce>(forces, &table, mcap.get(), done); }),
      std::thread([&] { collect<DriveCommand>(commands, &table, mcap.get(), done); }),
      std::thread([&] {
        collect<ComponentStatus, dds::StatusReaders>(statuses, nullptr, mcap.get(), done);
      })};

  // log.csv as it grows (the rows also stay in `log`, for the summary at the end).
  RunLog log;
  log.reserve(static_cast<std::size_t>(K));
  CsvStream csv;
  csv.open(out_dir + "/log.csv", setup.model->dof(), setup.model->arm_count());
  std::uint64_t incomplete = 0;
  const auto lag = static_cast<std::uint64_t>(std::ceil(1.0 / setup.deploy.Ts));
  const auto stream = [&](std::uint64_t upto) {
    const std::size_t before = log.rows().size();
    table.take_rows(upto, setup.deploy.Ts, log, incomplete);
    for (std::size_t r = before; r < log.rows().size(); ++r) csv.add(log.rows()[r]);
    csv.flush();
  };

  std::uint64_t reported = 0;  // PROGRESS printed up to here
  std::uint64_t counted = 0;   // samples counted on pgpc/status
  std::chrono::steady_clock::time_point drain_until{};
  while (!dds::stop_requested()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    stream(table.settled(lag));
    const SampleTable::Progress p = table.progress();
    if (p.samples > 0) node.running();
    while (counted < p.samples) node.status().count_sample(counted++);
    if (p.samples >= reported + kProgressEvery) {
      reported = p.samples - p.samples % kProgressEvery;
      say("PROGRESS %llu %llu %.9g", static_cast<ull>(p.samples), static_cast<ull>(K),
          p.max_error_m);
    }
    if (!node.clock_stopped()) continue;
    if (drain_until == std::chrono::steady_clock::time_point{}) {
      drain_until = std::chrono::steady_clock::now() + kDrainGrace;
    }
    // Every row up to the clock owner's count (its STOPPED can overtake the last best-effort
    // states), or the grace runs out.
    if (table.complete(std::max(table.heard(), node.clock_samples())) ||
        std::chrono::steady_clock::now() >= drain_until) {
      break;
    }
  }
  done.store(true);
  for (std::thread& t : threads) t.join();

  const std::uint64_t streamed_before_end = table.written();
  // Every sample the clock owner ran (its STOPPED says how many), or up to the newest state
  // heard, is a row; a state lost on the way (realtime) leaves its row marked missing, the last
  // ones too. (Up to the first gap only, a run at Ts = 1 ms lost its last second of rows: those
  // the lag had not yet let through. Up to the newest state heard, a run whose last best-effort
  // states were lost recorded fewer rows than the plant ran, and the launcher failed it.)
  const std::uint64_t count =
      std::min(K, std::max({table.heard(), table.written(), node.clock_samples()}));
  stream(count);
  csv.close();
  RunSummary summary = log.summarize(setup.deploy.supervision.limit_hit_share);
  {
    std::lock_guard<std::mutex> lock(fault_mutex);
    if (!summary.faulted && !first_component_fault.empty()) {
      summary.faulted = true;
      summary.first_fault = first_component_fault;
      RunLog::judge(summary);
    }
  }
  RunLog::write_summary_json(out_dir + "/summary.json", run_info(setup), summary);
  if (mcap != nullptr) {
    if (!mcap->finish()) dds::log_warn("run.mcap not completed: %s", mcap->error().c_str());
    node.stat("mcap_messages", static_cast<double>(mcap->written()));
    node.stat("mcap_dropped", static_cast<double>(mcap->dropped()));
    node.stat("mcap_chunks", static_cast<double>(mcap->chunks()));
    node.stat("mcap_written", mcap->error().empty() ? 1.0 : 0.0);
  }
  if (incomplete > 0) {
    dds::log_warn("%llu of %llu rows lack a part (marked \"missing\")",
                  static_cast<ull>(incomplete), static_cast<ull>(count));
  }
  node.stat("rows", static_cast<double>(count));
  node.stat("rows_streamed_before_the_end", static_cast<double>(streamed_before_end));
  node.stat("incomplete_rows", static_cast<double>(incomplete));
  node.stat("ignored_messages", static_cast<double>(table.ignored()));
  say("PROGRESS %llu %llu %.9g", static_cast<ull>(count), static_cast<ull>(K),
      summary.max_tracking_error_m);
  say("DONE %llu", static_cast<ull>(count));
  return node::kExitOk;
}

}  // namespace
}  // namespace pgpc

int main(int argc, char** argv) {
  return pgpc::node::run({"recorder",
                          "Records the loop: writes OUT/log.csv and OUT/summary.json "
                          "as gpc_offline does.",
                          /*has_config=*/false, /*realtime_priority=*/false},
                         argc, argv, pgpc::run_recorder);
}
