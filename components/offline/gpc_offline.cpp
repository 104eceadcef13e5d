// gpc_offline: the closed loop in one process (planner, GPC controller, drive allocator,
// plant), in lockstep, without DDS. The reference the distributed system must reproduce.
//
//   gpc_offline --deploy deploy/sim.yaml --out results/offline [--quiet]
//
// Writes OUT/log.csv (one row per sample), OUT/summary.json and OUT/timing.json.
// Exit codes: 0 the run passed; 1 it did not: it faulted (a lost path: the following-error
// supervision; or a sample without usable control) or its allocations were at the torque limits
// in more than limit_hit_share of the samples (summary.json "passed", "verdict");
// 2 bad command line; 3 bad config.

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "config/atomic_file.hpp"
#include "config/json_text.hpp"
#include "offline_loop.hpp"
#include "run/percentiles.hpp"
#include "run/stats_json.hpp"

namespace {

constexpr const char* kUsage =
    "usage: gpc_offline --deploy FILE --out DIR [--quiet] [--compare-laws]\n"
    "       gpc_offline --deploy FILE --print-deploy\n"
    "  Runs planner, controller, allocator and plant in one process, in lockstep, no DDS.\n"
    "  --deploy FILE  deployment file (e.g. deploy/sim.yaml): robot, trajectory, controller,\n"
    "                 plant and Ts; its DDS settings are ignored here\n"
    "  --out DIR      results folder: log.csv, summary.json, offline.json (the error between\n"
    "                 the samples, at the plant's sub-steps), timing.json\n"
    "  --quiet        no progress lines\n"
    "  --compare-laws also solve every sample with every law (classical (11), square root\n"
    "                 (13-16) structured and dense) and write law_comparison.json: |du|/|u|,\n"
    "                 cond, time per law\n"
    "  --print-deploy reads the deployment and every file it names, strictly, as the\n"
    "                 processes do, and prints the resolved deployment as JSON (what\n"
    "                 deploy/launch needs: it asks here instead of reading YAML itself);\n"
    "                 exit 3 with the file, key and reason when anything is wrong\n";

/// The resolved deployment, one JSON object (deploy/launch reads it).
std::string deploy_json(const pgpc::RunSetup& setup) {
  using pgpc::json_number;
  using pgpc::json_string;
  const pgpc::DeployConfig& d = setup.deploy;
  const auto path = [](const std::string& p) {
    return p.empty() ? std::string("null")
                     : json_string(std::filesystem::absolute(p).lexically_normal().string());
  };
  std::string peers;
  for (const std::string& peer : d.discovery_peers) {
    peers += (peers.empty() ? "" : ", ") + json_string(peer);
  }
  std::ostringstream out;
  out << "{\n  \"name\": " << json_string(d.name) << ",\n  \"source\": " << path(d.source)
      << ",\n  \"Ts\": " << json_number(d.Ts)
      << ",\n  \"timing\": " << json_string(pgpc::to_string(d.timing))
      << ",\n  \"command_timeout\": " << json_number(d.command_timeout)
      << ",\n  \"domain_id\": " << d.domain_id << ",\n  \"transport\": " << json_string(d.transport)
      << ",\n  \"discovery\": {\"mode\": " << json_string(d.discovery) << ", \"server\": "
      << (d.discovery_server.empty() ? std::string("null") : json_string(d.discovery_server))
      << ", \"external\": " << (d.discovery_server_external ? "true" : "false") << ", \"peers\": ["
      << peers << "]}"
      << ",\n  \"security\": {\"enabled\": " << (d.security.enabled ? "true" : "false")
      << ", \"dir\": " << path(d.security.dir) << "}"
      << ",\n  \"qos_profiles\": " << path(d.qos_profiles) << ",\n  \"robot\": " << path(d.robot)
      << ",\n  \"trajectory\": " << path(d.trajectory)
      << ",\n  \"controller\": " << path(d.controller)
      << ",\n  \"allocator\": " << path(d.allocator)
      << ",\n  \"plant_component\": " << json_string(pgpc::to_string(d.plant_component))
      << ",\n  \"plant\": " << path(d.plant) << ",\n  \"plant_robot\": " << path(d.plant_robot)
      << ",\n  \"stand_in_component\": "
      << (d.stand_in_component.empty() ? std::string("null") : json_string(d.stand_in_component))
      << ",\n  \"stand_in_config\": " << path(d.stand_in_config)
      << ",\n  \"samples\": " << setup.trajectory->sample_count()
      << ",\n  \"following_error\": " << (d.supervision.following_error ? "true" : "false")
      << ",\n  \"frozen_encoder\": " << (d.supervision.frozen_encoder ? "true" : "false")
      << ",\n  \"limit_hit_share\": " << json_number(d.supervision.limit_hit_share) << "\n}\n";
  return out.str();
}

using pgpc::percentile;

void write_timing(const std::string& path, const pgpc::LoopResult& r) {
  pgpc::StatsJson timing;
  timing.add("controller_step", pgpc::percentiles(r.controller_step_us));
  timing.add("allocator_step", pgpc::percentiles(r.allocator_step_us));
  timing.add("plant_step", pgpc::percentiles(r.plant_step_us));
  timing.write(path);
}

/// What only the single-process loop can measure (it has the plant and the trajectory): kept
/// out of summary.json, which the DDS run must match byte for byte.
void write_offline_json(const std::string& path, const pgpc::LoopResult& r) {
  std::ostringstream out;
  out << "{\n  \"max_intersample_error_m\": " << pgpc::json_number(r.max_intersample_error_m)
      << ",\n  \"max_intersample_orientation_error_rad\": "
      << pgpc::json_number(r.max_intersample_orientation_error_rad)
      << ",\n  \"max_sampled_error_m\": " << pgpc::json_number(r.summary.max_tracking_error_m)
      << "\n}\n";
  pgpc::write_file_atomically(path, out.str());
}

void write_law_comparison(const std::string& path, const pgpc::LoopResult::LawComparison& c) {
  std::ostringstream out;
  out << "{\n  \"samples\": " << c.relative_difference.size()
      << ",\n  \"max_relative_difference\": " << percentile(c.relative_difference, 1.0)
      << ",\n  \"median_relative_difference\": " << percentile(c.relative_difference, 0.5)
      << ",\n  \"max_condition\": " << percentile(c.condition, 1.0)
      << ",\n  \"median_condition\": " << percentile(c.condition, 0.5)
      << ",\n  \"classical_p50_us\": " << percentile(c.classical_us, 0.5)
      << ",\n  \"square_root_p50_us\": " << percentile(c.square_root_us, 0.5)
      << ",\n  \"max_dense_relative_difference\": " << percentile(c.dense_difference, 1.0)
      << ",\n  \"square_root_dense_p50_us\": " << percentile(c.square_root_dense_us, 0.5)
      << "\n}\n";
  std::printf(
      "  laws: max |u_classical - u_root|/|u_root| = %.3g (median %.3g), max cond(H) = %.3g;\n"
      "        max |u_root,dense - u_root|/|u_root| = %.3g;\n"
      "        classical %.1f us, square root %.1f us (dense QR %.1f us) per solve (p50)\n",
      percentile(c.relative_difference, 1.0), percentile(c.relative_difference, 0.5),
      percentile(c.condition, 1.0), percentile(c.dense_difference, 1.0),
      percentile(c.classical_us, 0.5), percentile(c.square_root_us, 0.5),
      percentile(c.square_root_dense_us, 0.5));
  pgpc::write_file_atomically(path, out.str());
}

/// "never" or "in 127 of 571 samples (22.2 %); sign infeasible in 3".
std::string limit_text(const pgpc::RunSummary& s) {
  char text[160];
  if (s.limit_hit_samples == 0) {
    std::snprintf(text, sizeof text, "never");
  } else {
    std::snprintf(text, sizeof text, "in %lld of %lld samples (%.1f %%)", s.limit_hit_samples,
                  s.samples,
                  100.0 * static_cast<double>(s.limit_hit_samples) /
                      static_cast<double>(std::max(s.samples, 1LL)));
  }
  std::string out = text;
  if (s.sign_infeasible_samples > 0) {
    out += "; antibacklash infeasible in " + std::to_string(s.sign_infeasible_samples);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::string deploy, out_dir;
  bool quiet = false, compare = false, print_deploy = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--deploy" && i + 1 < argc) {
      deploy = argv[++i];
    } else if (a == "--out" && i + 1 < argc) {
      out_dir = argv[++i];
    } else if (a == "--quiet") {
      quiet = true;
    } else if (a == "--compare-laws") {
      compare = true;
    } else if (a == "--print-deploy") {
      print_deploy = true;
    } else {
      std::fprintf(stderr, "[gpc_offline] unknown or incomplete argument '%s'\n%s", a.c_str(),
                   kUsage);
      return 2;
    }
  }
  if (print_deploy && !deploy.empty()) {
    try {
      std::fputs(deploy_json(pgpc::load_run_setup(deploy)).c_str(), stdout);
      return 0;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "[gpc_offline] %s\n", e.what());
      return 3;
    }
  }
  if (deploy.empty() || out_dir.empty()) {
    std::fprintf(stderr, "[gpc_offline] --deploy and --out are required\n%s", kUsage);
    return 2;
  }
  try {
    const pgpc::RunSetup setup = pgpc::load_run_setup(deploy);
    if (!setup.deploy.supervision.following_error) {
      std::fprintf(stderr,
                   "[gpc_offline] WARNING: %s: following_error.enabled: false: a lost path will "
                   "not fault the run\n",
                   setup.deploy.source.c_str());
    }
    std::filesystem::create_directories(out_dir);
    pgpc::OfflineLoop loop(setup, compare);
    const pgpc::LoopResult r = loop.run([&](long long k, long long K, double err) {
      if (!quiet)
        std::fprintf(stderr, "\r[gpc_offline] sample %lld of %lld, max error %.3g um   ", k, K,
                     err * 1e6);
    });
    if (!quiet) std::fputc('\n', stderr);
    if (!r.fault.empty()) std::fprintf(stderr, "[gpc_offline] FAULT: %s\n", r.fault.c_str());
    r.log.write_csv(out_dir + "/log.csv");
    pgpc::RunLog::write_summary_json(out_dir + "/summary.json", r.info, r.summary);
    write_timing(out_dir + "/timing.json", r);
    write_offline_json(out_dir + "/offline.json", r);
    if (compare) write_law_comparison(out_dir + "/law_comparison.json", r.laws);
    const auto& s = r.summary;
    std::printf(
        "gpc_offline: %s on %s, trajectory %s, plant %s\n"
        "  design %s, solver %s, criterion %s, observer %s, N = %d, lambda = %g, smoothing = %g,\n"
        "  Ts = %g s, antibacklash %s\n"
        "  samples                 %lld\n"
        "  max tracking error      %.4g um   (rms %.4g um; between samples %.4g um)\n"
        "  max orientation error   %.4g mrad\n"
        "  max estimate error      %.4g um\n"
        "  max |torque|            %.4g N m\n"
        "  max |torque increment|  %.4g N m\n"
        "  torque sign changes     %lld\n"
        "  controller faults       %lld, allocations not ok %lld\n"
        "  torque limits hit       %s\n"
        "  controller step         p50 %.1f us, max %.1f us\n"
        "  verdict                 %s\n"
        "  results in %s\n",
        r.info.controller.c_str(), r.info.robot.c_str(), r.info.trajectory.c_str(),
        r.info.plant.c_str(), r.info.design.c_str(), r.info.solver.c_str(),
        r.info.criterion.c_str(), r.info.observer ? "on" : "off", r.info.horizon, r.info.lambda,
        r.info.smoothing, r.info.Ts, r.info.antibacklash ? "on" : "off", s.samples,
        s.max_tracking_error_m * 1e6, s.rms_tracking_error_m * 1e6, r.max_intersample_error_m * 1e6,
        s.max_orientation_error_rad * 1e3, s.max_estimate_error_m * 1e6, s.max_abs_torque_Nm,
        s.max_abs_torque_increment_Nm, s.torque_sign_changes, s.controller_faults,
        s.allocation_not_ok, limit_text(s).c_str(), percentile(r.controller_step_us, 0.5),
        percentile(r.controller_step_us, 1.0), s.passed ? "passed" : s.verdict.c_str(),
        out_dir.c_str());
    return s.passed ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "[gpc_offline] %s\n", e.what());
    return 3;
  }
}
