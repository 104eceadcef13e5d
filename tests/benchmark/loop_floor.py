#!/usr/bin/env python3
"""tests/benchmark/loop_floor.py: the sample loop over DDS beside its transport's floor.

  tests/benchmark/loop_floor.py [--bin DIR] [--out FILE] [--rounds R] [--repeat-trajectory T]
                                [--lockstep-repeat L] [--spin-us US] [--allocator-spin-us US]
                                [--no-lockstep] [--keep DIR]

In one invocation, interleaved in rounds (the order rotates from round to round, so that a
machine that gets busier or quieter does not favour one mode):
  - dds_security_on / dds_security_off: the real loop, deploy/launch on deploy/sim.yaml (planar_4rrr,
    the default controller and trajectory, the ideal plant), realtime at Ts = 1 ms, DDS Security
    on and off; the plant's loop latency ("state k published" -> "command k received") and
    deadline misses from plant_simulator.json;
  - udp: the same three-process chain over raw loopback UDP (build/bin/udp_chain: owner ->
    controller stand-in -> allocator stand-in -> owner), the same samples at the same Ts, the
    same message sizes and the plant's rules for deadlines, the stand-ins spinning for the
    measured cost of the real controller step and allocation (below);
  - lockstep_security_on / lockstep_security_off: lockstep at Ts = 0.01 s, x real time counted
    from the first sample to the last (the plant's loop_wall_s; start-up apart); the same with
    `_fifo`: `lockstep: {priority: 40}`, every process of the run at SCHED_FIFO 40.
R rounds (default 3); each realtime run has the samples of the default trajectory at 1 ms,
--repeat-trajectory times (default 1: 5,701 samples).

The spin: nothing is added to the real loop. Its controller and allocator do their real work;
the UDP stand-ins spin for as long as that work takes, measured first by core_bench
(ControllerStep with the default controller config, AllocationStep/0, medians of the CPU
time), unless --spin-us / --allocator-spin-us say otherwise. loop.json says which.

Writes results/bench/loop.json (or --out) atomically: the machine (nproc, CPU model, kernel,
load average at start and end), every run of every round (p50, p90, p99, p99.9, max of the loop
latency, deadline misses and per 10,000 samples, the owner's wake-up lateness, CPU per sample
of every process), the medians over rounds, the ratios DDS / UDP per security mode
(`ratios.security_on.p50_dds_over_udp`, ...) and the lockstep speeds; prints a Markdown table for tests/benchmark/README.md. Not a test:
nothing is asserted (the targets of issue 15 are reported, not judged); the exit code is non-zero
only when a run did not produce its figures. Needs python3, python3-yaml and the built programs.
DDS domains 170-173.
"""

import argparse
import json
import os
import platform
import random
import resource
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import time

import yaml

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import loop_latency  # noqa: E402  (its CPU sampler of the component processes)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PERCENTILES = ["p50_us", "p90_us", "p99_us", "p99_9_us", "max_us"]
REALTIME_MODES = ["dds_security_on", "dds_security_off", "udp"]
LOCKSTEP_MODES = ["lockstep_security_on", "lockstep_security_off",
                  "lockstep_security_on_fifo", "lockstep_security_off_fifo"]
# The lockstep modes' `lockstep: {priority}` (deploy_config.hpp): 0 normal scheduling, else
# every process of the run at SCHED_FIFO (where permitted: loop.json records what was applied).
LOCKSTEP_FIFO_PRIORITY = 40
DOMAINS = {"dds_security_on": 170, "dds_security_off": 171,
           "lockstep_security_on": 172, "lockstep_security_off": 173,
           "lockstep_security_on_fifo": 174, "lockstep_security_off_fifo": 175}
TS_REALTIME = 0.001
TS_LOCKSTEP = 0.01
# The default controller (config/controllers/default.yaml: two-step, square root, N = 10,
# tracking criterion) and allocation (min_norm) in core_bench's names.
CONTROLLER_BENCH = "ControllerStep/solver:1/direct:0/N:10/tracking:1"
ALLOCATOR_BENCH = "AllocationStep/0"
# CDR sizes of the sample-bound topics for planar_4rrr (4 arms, 3 DOF), 4-byte encapsulation
# included: DriveState (sample, stamp, q1[4], dq1[4], valid, true_pose[3]), GeneralizedForce
# two-step (sample, stamps, design, u[3], pose[3], velocity[3], sqrt_j, status), DriveCommand
# (sample, stamps, torque[4], fm[3], status, lost_sign). udp_chain's defaults.
MESSAGE_BYTES = {"drive_state": 132, "generalized_force": 136, "drive_command": 108}


def log(text):
    print(f"loop_floor: {text}", file=sys.stderr, flush=True)


def machine(prefix):
    model = ""
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=False).stdout
        for line in out.splitlines():
            if line.startswith("Model name:"):
                model = line.split(":", 1)[1].strip()
    except OSError:
        pass
    return {"nproc": os.cpu_count(), "cpu": model, "kernel": platform.release(),
            f"load_average_at_{prefix}": [round(x, 2) for x in os.getloadavg()]}


def resolve(base_file, path):
    return path if os.path.isabs(path) else os.path.normpath(
        os.path.join(os.path.dirname(base_file), path))


def write_trajectory(tmp, times):
    """config/trajectories/default.yaml flown `times` times (it starts and ends at rest at home);
    returns (path, its duration [s])."""
    src = os.path.join(ROOT, "config", "trajectories", "default.yaml")
    with open(src, encoding="utf-8") as f:
        doc = yaml.safe_load(f)
    doc["name"] = f"default_x{times}"
    doc["segments"] = doc["segments"] * times
    path = os.path.join(tmp, f"default_x{times}.yaml")
    with open(path, "w", encoding="utf-8") as f:
        yaml.safe_dump(doc, f, sort_keys=False)
    return path, sum(float(s["duration"]) for s in doc["segments"])


def write_deploy(tmp, name, Ts, timing, security, trajectory, lockstep_priority=0):
    """deploy/sim.yaml with Ts, timing, security and the trajectory set; absolute paths (paths in
    a deploy file are relative to its own folder)."""
    src = os.path.join(ROOT, "deploy", "sim.yaml")
    with open(src, encoding="utf-8") as f:
        doc = yaml.safe_load(f)
    doc["name"] = name
    doc["Ts"] = Ts
    doc["timing"] = timing
    doc["robot"] = resolve(src, doc["robot"])
    doc["dds"]["qos_profiles"] = resolve(src, doc["dds"]["qos_profiles"])
    if security:
        doc["security"] = {"dir": resolve(src, doc["security"]["dir"])}
    else:
        doc["security"] = {"enabled": False}
    for entry in doc["processes"].values():
        entry["config"] = resolve(src, entry["config"])
    doc["processes"]["trajectory_planner"]["config"] = trajectory
    if lockstep_priority:
        doc["lockstep"] = {"priority": lockstep_priority}
    path = os.path.join(tmp, f"{name}.yaml")
    with open(path, "w", encoding="utf-8") as f:
        yaml.safe_dump(doc, f, sort_keys=False)
    return path


def read_json(path):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def write_atomically(path, text):
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    part = f"{path}.part"
    with open(part, "w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(part, path)


def work_cost(bin_dir):
    """Medians [us] of the CPU time of the controller step and the allocation (core_bench). CPU
    time, not real time: on a shared machine the real time counts the other programs' turns
    (88 us against 19.5 us of CPU for the controller step at load 8), which the spin, busy on the
    clock, would then count a second time."""
    bench = os.path.join(bin_dir, "core_bench")
    argv = [bench, f"--benchmark_filter=^({CONTROLLER_BENCH}|{ALLOCATOR_BENCH})$",
            "--benchmark_repetitions=5", "--benchmark_report_aggregates_only=true",
            "--benchmark_min_time=0.2", "--benchmark_format=json"]
    out = subprocess.run(argv, capture_output=True, text=True, timeout=300, check=True).stdout
    medians = {}
    for b in json.loads(out)["benchmarks"]:
        if b.get("aggregate_name") == "median":
            scale = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}[b["time_unit"]]
            medians[b["run_name"]] = b["cpu_time"] * scale
    return medians[CONTROLLER_BENCH], medians[ALLOCATOR_BENCH], " ".join(argv)


def latency_of(stats):
    lat = (stats or {}).get("loop_latency") or {}
    return {k: lat.get(k) for k in PERCENTILES} if lat else None


def run_dds(bin_dir, deploy, out_dir, domain, timeout_s):
    """deploy/launch on one deploy file; the plant's figures."""
    argv = [sys.executable, os.path.join(ROOT, "deploy", "launch"), deploy, "--bin", bin_dir,
            "--out", out_dir, "--domain", str(domain), "--timeout", str(timeout_s),
            "--no-progress", "--no-plots"]
    started = time.monotonic()
    marks = {}
    lines = []
    sampler = loop_latency.CpuSampler(out_dir)  # utime + stime of each component, every 50 ms
    sampler.start()
    at_ready = {}
    with subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True) as proc:
        for line in proc.stdout:
            lines.append(line.rstrip("\n"))
            if "processes READY" in line and "ready_s" not in marks:
                marks["ready_s"] = time.monotonic() - started
                at_ready = dict(sampler.cpu)  # start-up's CPU, taken off below
        code = proc.wait()
    sampler.stop.set()
    sampler.join()
    plant = read_json(os.path.join(out_dir, "plant_simulator.json")) or {}
    run = read_json(os.path.join(out_dir, "run.json")) or {}
    samples = plant.get("samples")
    misses = plant.get("deadline_misses", run.get("deadline_misses"))
    result = {
        "launcher_exit_code": code,
        "completed": run.get("completed"),
        "failure": run.get("failure"),
        "samples": samples,
        "commands": plant.get("commands"),
        "loop_latency_us": latency_of(plant),
        "deadline_misses": misses,
        "deadline_misses_per_10k": (None if misses is None or not samples
                                    else round(misses * 1e4 / samples, 2)),
        "stale_commands": plant.get("stale_commands"),
        "watchdog_tripped": bool(plant.get("watchdog_tripped", 0)),
        "wake_late_us": plant.get("wake_late"),
        "overruns": plant.get("simulator_overruns"),
        "loop_wall_s": plant.get("loop_wall_s"),
        "samples_per_s": plant.get("samples_per_s"),
        # The SCHED_FIFO priority the plant ran at (0: normal scheduling, or refused).
        "fifo_priority": ((plant.get("lockstep") or plant.get("realtime") or {})
                          .get("fifo_priority")),
        "start_up_s": round(marks["ready_s"], 3) if "ready_s" in marks else None,
        "start_attempts": run.get("start_attempts"),
        # CPU per sample and process from "all READY" to its exit (the last reading, every
        # 50 ms, less the reading at READY): the loop's, without the start-up's handshakes.
        "cpu_us_per_sample": {
            name: round(1e6 * (sampler.cpu[name] - at_ready.get(name, 0.0)) / samples, 1)
            for name in loop_latency.NAMES if name in sampler.cpu and samples} or None,
    }
    if not result["loop_latency_us"]:
        result["launcher_tail"] = lines[-15:]
    return result


def free_base_port():
    """A base port P with P, P + 1, P + 2 free for UDP on 127.0.0.1 right now."""
    for _ in range(200):
        base = random.randrange(20000, 30000)
        sockets = []
        try:
            for port in (base, base + 1, base + 2):
                s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                sockets.append(s)
                s.bind(("127.0.0.1", port))
            return base
        except OSError:
            continue
        finally:
            for s in sockets:
                s.close()
    raise RuntimeError("no three free UDP ports in 20000-30000")


def stop(proc):
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def run_udp(bin_dir, out_dir, samples, Ts, spin_us, allocator_spin_us, timeout_s=10.0,
            sizes=MESSAGE_BYTES):
    """udp_chain as three processes; the owner's figures (its JSON) and every exit code."""
    os.makedirs(out_dir, exist_ok=True)
    exe = os.path.join(bin_dir, "udp_chain")
    for attempt in range(3):  # another program may take a port between the check and the bind
        base = free_base_port()
        common = ["--port", str(base), "--timeout-s", str(timeout_s),
                  "--state-bytes", str(sizes["drive_state"]),
                  "--force-bytes", str(sizes["generalized_force"]),
                  "--command-bytes", str(sizes["drive_command"])]
        roles = {
            "controller": ["--spin-us", f"{spin_us:g}"],
            "allocator": ["--allocator-spin-us", f"{allocator_spin_us:g}"],
            "owner": ["--samples", str(samples), "--period-us", f"{Ts * 1e6:g}"],
        }
        procs = {}
        logs = {}
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        try:
            for role in ("controller", "allocator", "owner"):
                logs[role] = open(os.path.join(out_dir, f"{role}.log"), "w", encoding="utf-8")
                procs[role] = subprocess.Popen(
                    [exe, "--role", role, "--out", os.path.join(out_dir, f"{role}.json")] +
                    common + roles[role], stdin=subprocess.DEVNULL, stdout=logs[role],
                    stderr=subprocess.STDOUT)
            codes = {}
            # The owner's loop is bounded by its samples (each wait at most Ts), start-up by
            # --timeout-s: well within this unless the machine stalls for long.
            deadline = time.monotonic() + samples * Ts * 3 + 2 * timeout_s + 10
            for role in ("owner", "controller", "allocator"):
                try:
                    codes[role] = procs[role].wait(timeout=max(1.0, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    stop(procs[role])
                    codes[role] = "timeout"
        finally:
            for proc in procs.values():
                stop(proc)
            for f in logs.values():
                f.close()
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if codes["owner"] != 2 and codes["controller"] != 2 and codes["allocator"] != 2:
            break
        log(f"udp_chain: a set-up failure (exit 2) at port {base}, attempt {attempt + 1}")
    owner = read_json(os.path.join(out_dir, "owner.json")) or {}
    misses = owner.get("deadline_misses")
    result = {
        "exit_codes": codes,
        "completed": all(c == 0 for c in codes.values()),
        "samples": owner.get("samples"),
        "commands": owner.get("commands"),
        "loop_latency_us": latency_of(owner),
        "deadline_misses": misses,
        "deadline_misses_per_10k": owner.get("deadline_misses_per_10k"),
        "late_commands": owner.get("late_commands"),
        "wake_late_us": owner.get("wake_late"),
        "overruns": owner.get("overruns"),
        "loop_wall_s": owner.get("loop_wall_s"),
        "sched": owner.get("sched"),
        "memory_locked": bool(owner.get("memory_locked")),
        "invalid_datagrams": owner.get("invalid_datagrams"),
        # The three processes together (the only children reaped in that window), start-up
        # included; the stand-ins' spin is in it.
        "cpu_us_per_sample_all_three": round(
            1e6 * (after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime) /
            samples, 1),
    }
    if not result["completed"]:
        for role in ("owner", "controller", "allocator"):
            try:
                with open(os.path.join(out_dir, f"{role}.log"), encoding="utf-8") as f:
                    result[f"{role}_log"] = f.read()[-2000:]
            except OSError:
                pass
    return result


def median(values):
    values = [v for v in values if v is not None]
    return round(statistics.median(values), 3) if values else None


def summarize(runs):
    """Medians over rounds of every figure of one mode, and misses over all its samples."""
    lat = {k: median([(r["loop_latency_us"] or {}).get(k) for r in runs]) for k in PERCENTILES}
    samples = sum(r["samples"] or 0 for r in runs)
    misses = sum(r["deadline_misses"] or 0 for r in runs)
    return {
        "runs": len(runs),
        "runs_with_figures": sum(1 for r in runs if r["loop_latency_us"]),
        "loop_latency_us": lat,
        "deadline_misses_per_10k": median([r["deadline_misses_per_10k"] for r in runs]),
        "deadline_misses_per_10k_all_rounds": round(misses * 1e4 / samples, 2) if samples else None,
        "samples_all_rounds": samples,
        "wake_late_p50_us": median([(r["wake_late_us"] or {}).get("p50_us") for r in runs]),
        "wake_late_p99_us": median([(r["wake_late_us"] or {}).get("p99_us") for r in runs]),
        "overruns": median([r["overruns"] for r in runs]),
        # CPU per sample, every process of the chain together (DDS: from all READY to the exit).
        "cpu_us_per_sample_all_processes": median([
            r.get("cpu_us_per_sample_all_three") if "cpu_us_per_sample_all_three" in r else
            (sum(r["cpu_us_per_sample"].values()) if r.get("cpu_us_per_sample") else None)
            for r in runs]),
    }


def ratio(a, b):
    return round(a / b, 3) if a is not None and b else None


def ratios(rounds, medians, work_us):
    out = {}
    udp = medians["udp"]["loop_latency_us"]
    for security in ("on", "off"):
        mode = f"dds_security_{security}"
        if mode not in medians:
            continue
        dds = medians[mode]["loop_latency_us"]
        per_round = [ratio((r["runs"].get(mode, {}).get("loop_latency_us") or {}).get("p50_us"),
                           (r["runs"].get("udp", {}).get("loop_latency_us") or {}).get("p50_us"))
                     for r in rounds]
        minus = (lambda v: None if v is None else v - work_us)
        out[f"security_{security}"] = {
            "p50_dds_over_udp": ratio(dds["p50_us"], udp["p50_us"]),
            "p90_dds_over_udp": ratio(dds["p90_us"], udp["p90_us"]),
            "p99_dds_over_udp": ratio(dds["p99_us"], udp["p99_us"]),
            "p99_9_dds_over_udp": ratio(dds["p99_9_us"], udp["p99_9_us"]),
            "max_dds_over_udp": ratio(dds["max_us"], udp["max_us"]),
            "p50_dds_over_udp_per_round": per_round,
            "p50_dds_over_udp_work_subtracted": ratio(minus(dds["p50_us"]),
                                                      minus(udp["p50_us"])),
            "deadline_misses_per_10k_dds": medians[mode]["deadline_misses_per_10k_all_rounds"],
            "deadline_misses_per_10k_udp": medians["udp"]["deadline_misses_per_10k_all_rounds"],
        }
    return out


def lockstep_figures(result, Ts):
    wall = result.get("loop_wall_s")
    samples = result.get("samples")
    if wall and samples:
        result["x_real_time"] = round(samples * Ts / wall, 2)
    return result


def fmt(value, spec):
    return "-" if value is None else format(value, spec)


def markdown(doc):
    m = doc["machine"]
    rows = [f"Machine: {m['nproc']} CPUs, {m['cpu'] or 'unknown CPU'}, Linux {m['kernel']}; load "
            f"average {m['load_average_at_start']} at the start, {m['load_average_at_end']} at "
            f"the end. {doc['config']['rounds']} rounds of {doc['config']['samples_per_run']} "
            f"samples at Ts = 1 ms; UDP stand-ins' spin {doc['work']['controller_spin_us']:.1f} us "
            f"(controller) + {doc['work']['allocator_spin_us']:.1f} us (allocator).", "",
            "| mode | DDS p50 / p99 [us] | UDP p50 / p99 [us] | p50 ratio DDS / UDP (per round) "
            "| p99 ratio | deadline misses per 10k, DDS / UDP |",
            "| --- | --- | --- | --- | ---: | --- |"]
    udp = doc["medians"]["udp"]["loop_latency_us"]
    for security in ("on", "off"):
        key = f"security_{security}"
        if key not in doc["ratios"]:
            continue
        dds = doc["medians"][f"dds_{key}"]["loop_latency_us"]
        r = doc["ratios"][key]
        per_round = ", ".join("-" if x is None else f"{x:.2f}" for x in
                              r["p50_dds_over_udp_per_round"])
        rows.append(f"| security {security} | {fmt(dds['p50_us'], '.0f')} / "
                    f"{fmt(dds['p99_us'], '.0f')} | {fmt(udp['p50_us'], '.0f')} / "
                    f"{fmt(udp['p99_us'], '.0f')} | {fmt(r['p50_dds_over_udp'], '.2f')} "
                    f"({per_round}) | {fmt(r['p99_dds_over_udp'], '.2f')} | "
                    f"{r['deadline_misses_per_10k_dds']} / {r['deadline_misses_per_10k_udp']} |")
    if doc.get("lockstep"):
        rows.append("")
        rows.append("| lockstep, Ts = 0.01 s | samples | x real time, median (per round) | "
                    "start-up [s] | SCHED_FIFO applied |")
        rows.append("| --- | ---: | --- | --- | --- |")
        for key, ls in doc["lockstep"].items():
            per_round = ", ".join("-" if x is None else f"{x:.1f}" for x in ls["x_real_time"])
            applied = sorted({p for p in ls.get("fifo_priority", []) if p is not None})
            rows.append(f"| {key} | {ls['samples']} | {ls['x_real_time_median']} ({per_round}) | "
                        f"{ls['start_up_s_median']} | {', '.join(map(str, applied)) or '-'} |")
    return "\n".join(rows)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    default_bin = os.path.join(os.environ.get("PGPC_BUILD_DIR", os.path.join(ROOT, "build")),
                               "bin")
    parser.add_argument("--bin", default=default_bin, help="the built programs (build/bin)")
    parser.add_argument("--out", default=os.path.join(ROOT, "results", "bench", "loop.json"),
                        help="the figures (default results/bench/loop.json)")
    parser.add_argument("--rounds", type=int, default=3, help="rounds (default 3)")
    parser.add_argument("--repeat-trajectory", type=int, default=1,
                        help="realtime runs fly the default trajectory this many times "
                             "(default 1: 5,701 samples at 1 ms)")
    parser.add_argument("--lockstep-repeat", type=int, default=3,
                        help="lockstep runs fly it this many times (default 3: 1,711 samples)")
    parser.add_argument("--no-lockstep", action="store_true", help="realtime runs only")
    parser.add_argument("--spin-us", type=float,
                        help="the controller stand-in's spin (default: core_bench's median of "
                             "the real controller step)")
    parser.add_argument("--allocator-spin-us", type=float,
                        help="the allocator stand-in's spin (default: core_bench's median of "
                             "the allocation)")
    parser.add_argument("--keep", help="keep the run folders here (default: a temp dir, removed)")
    args = parser.parse_args()
    if args.rounds < 1 or args.repeat_trajectory < 1 or args.lockstep_repeat < 1:
        parser.error("--rounds, --repeat-trajectory and --lockstep-repeat must be >= 1")
    needed = ["udp_chain", "recorder", "trajectory_planner", "gpc_controller", "drive_allocator",
              "plant_simulator"]
    if args.spin_us is None or args.allocator_spin_us is None:
        needed.append("core_bench")
    for name in needed:
        if not os.access(os.path.join(args.bin, name), os.X_OK):
            sys.exit(f"loop_floor: no {name} in {args.bin} (build first, or pass --bin)")

    doc = {"benchmark": "loop_floor (tests/benchmark/loop_floor.py, issue 15)",
           # deploy/run names its own command line; run directly, this script's.
           "command": os.environ.get("PGPC_INVOKED_AS") or
           " ".join([os.path.relpath(sys.argv[0], ROOT)] + sys.argv[1:]),
           "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
           "machine": machine("start")}
    controller_us, allocator_us, bench_cmd = (None, None, None)
    if args.spin_us is None or args.allocator_spin_us is None:
        log("the work the stand-ins spin for: core_bench ...")
        controller_us, allocator_us, bench_cmd = work_cost(args.bin)
    spin = args.spin_us if args.spin_us is not None else controller_us
    allocator_spin = args.allocator_spin_us if args.allocator_spin_us is not None else allocator_us
    doc["work"] = {
        "controller_spin_us": round(spin, 3),
        "allocator_spin_us": round(allocator_spin, 3),
        "source": ("--spin-us / --allocator-spin-us" if bench_cmd is None and
                   args.spin_us is not None and args.allocator_spin_us is not None else
                   f"core_bench medians of the CPU time: {CONTROLLER_BENCH} (the default "
                   f"controller) {controller_us and round(controller_us, 3)} us, "
                   f"{ALLOCATOR_BENCH} {allocator_us and round(allocator_us, 3)} us; "
                   f"`{bench_cmd}`; a value given on the command line replaces its figure"),
        "note": "No spin is added to the real loop: its controller and allocator do their real "
                "work. The UDP stand-ins spin (busy, CLOCK_MONOTONIC) for the measured cost of "
                "that work, from the datagram's arrival to the send. A step in the loop may "
                "cost more than in core_bench's warm loop (cold caches after 1 ms).",
    }

    tmp = args.keep or tempfile.mkdtemp(prefix="pgpc_loop_floor.")
    os.makedirs(tmp, exist_ok=True)
    failures = 0
    try:
        traj, duration = write_trajectory(tmp, args.repeat_trajectory)
        samples = int(round(duration / TS_REALTIME)) + 1
        deploys = {
            "dds_security_on": write_deploy(tmp, "floor_on", TS_REALTIME, "realtime", True, traj),
            "dds_security_off": write_deploy(tmp, "floor_off", TS_REALTIME, "realtime", False,
                                             traj),
        }
        if not args.no_lockstep:
            ls_traj, ls_duration = write_trajectory(tmp, args.lockstep_repeat)
            ls_samples = int(round(ls_duration / TS_LOCKSTEP)) + 1
            deploys["lockstep_security_on"] = write_deploy(tmp, "floor_ls_on", TS_LOCKSTEP,
                                                           "lockstep", True, ls_traj)
            deploys["lockstep_security_off"] = write_deploy(tmp, "floor_ls_off", TS_LOCKSTEP,
                                                            "lockstep", False, ls_traj)
            deploys["lockstep_security_on_fifo"] = write_deploy(
                tmp, "floor_ls_on_fifo", TS_LOCKSTEP, "lockstep", True, ls_traj,
                LOCKSTEP_FIFO_PRIORITY)
            deploys["lockstep_security_off_fifo"] = write_deploy(
                tmp, "floor_ls_off_fifo", TS_LOCKSTEP, "lockstep", False, ls_traj,
                LOCKSTEP_FIFO_PRIORITY)
        doc["config"] = {
            "Ts_s": TS_REALTIME, "rounds": args.rounds, "samples_per_run": samples,
            "trajectory": f"config/trajectories/default.yaml x {args.repeat_trajectory}",
            "deploy": "deploy/sim.yaml (planar_4rrr, config/controllers/default.yaml, ideal "
                      "plant, shm transport), Ts, timing, security and trajectory changed",
            "message_bytes": MESSAGE_BYTES,
            "domains": DOMAINS,
            "latency": "the clock owner's 'state k stamped' -> 'command k received' over the "
                       "commands that came by t_k + Ts; a command not there by then is a "
                       "deadline miss (components/loop/sample_clock_loop.cpp, both chains)",
            "lockstep": None if args.no_lockstep else {
                "Ts_s": TS_LOCKSTEP, "samples": ls_samples,
                "trajectory": f"config/trajectories/default.yaml x {args.lockstep_repeat}",
                "x_real_time": "samples x Ts / the plant's loop_wall_s, which runs from "
                               "begin_lockstep (sample 0 measured and published, after every "
                               "process is READY) to end_lockstep (the last command handled): "
                               "first sample to last, start-up apart (plant_simulator.json "
                               "samples_per_s is samples / the same loop_wall_s)"},
        }
        rounds = []
        for i in range(args.rounds):
            shift = i % len(REALTIME_MODES)
            order = REALTIME_MODES[shift:] + REALTIME_MODES[:shift]
            if not args.no_lockstep:
                ls_shift = i % len(LOCKSTEP_MODES)
                order += LOCKSTEP_MODES[ls_shift:] + LOCKSTEP_MODES[:ls_shift]
            entry = {"round": i + 1, "order": order, "load_average": None, "runs": {}}
            for mode in order:
                log(f"round {i + 1}/{args.rounds}: {mode} ...")
                out_dir = os.path.join(tmp, f"round{i + 1}-{mode}")
                if mode == "udp":
                    result = run_udp(args.bin, out_dir, samples, TS_REALTIME, spin, allocator_spin)
                elif mode in DOMAINS and mode.startswith("dds"):
                    result = run_dds(args.bin, deploys[mode], out_dir, DOMAINS[mode],
                                     timeout_s=max(120, int(samples * TS_REALTIME * 5)))
                else:
                    result = lockstep_figures(
                        run_dds(args.bin, deploys[mode], out_dir, DOMAINS[mode], timeout_s=300),
                        TS_LOCKSTEP)
                if not result["loop_latency_us"]:
                    failures += 1
                    log(f"{mode}: no figures (see loop.json)")
                entry["runs"][mode] = result
            entry["load_average"] = [round(x, 2) for x in os.getloadavg()]
            rounds.append(entry)
        doc["machine"].update(machine("end"))
        doc["rounds"] = rounds
        doc["medians"] = {mode: summarize([r["runs"][mode] for r in rounds])
                          for mode in REALTIME_MODES}
        doc["ratios"] = ratios(rounds, doc["medians"], spin + allocator_spin)
        doc["ratios"]["note"] = (
            "x_dds_over_udp: the median over rounds of the DDS loop's figure over the median of "
            "the UDP chain's, per security mode (the UDP chain has no security); per_round: "
            "each round's own ratio; work_subtracted: both p50 less the stand-ins' spin")
        if not args.no_lockstep:
            doc["lockstep"] = {}
            for mode in LOCKSTEP_MODES:
                runs = [r["runs"][mode] for r in rounds]
                doc["lockstep"][mode] = {
                    "samples": runs[0]["samples"],
                    "x_real_time": [r.get("x_real_time") for r in runs],
                    "x_real_time_median": median([r.get("x_real_time") for r in runs]),
                    "loop_wall_s": [r.get("loop_wall_s") for r in runs],
                    "start_up_s_median": median([r.get("start_up_s") for r in runs]),
                    "fifo_priority": [r.get("fifo_priority") for r in runs],
                }
        on = doc["ratios"].get("security_on", {})
        off = doc["ratios"].get("security_off", {})
        doc["targets_issue_15"] = {
            "note": "reported, not judged (a benchmark asserts nothing)",
            "p50_ratio_security_off": {"target_at_most": 2.0,
                                       "measured": off.get("p50_dds_over_udp")},
            "p50_ratio_security_on": {"target_at_most": 3.0,
                                      "measured": on.get("p50_dds_over_udp")},
            "deadline_misses_per_10k": {
                "target": "DDS no worse than UDP in the same run",
                "dds_security_on": on.get("deadline_misses_per_10k_dds"),
                "dds_security_off": off.get("deadline_misses_per_10k_dds"),
                "udp": off.get("deadline_misses_per_10k_udp")},
        }
        if doc.get("lockstep"):
            doc["targets_issue_15"]["lockstep_x_real_time"] = {
                "target_at_least": {"security_off": 25, "security_on": 15},
                "measured": {k: v["x_real_time_median"] for k, v in doc["lockstep"].items()}}
    finally:
        if not args.keep:
            shutil.rmtree(tmp, ignore_errors=True)

    write_atomically(args.out, json.dumps(doc, indent=2) + "\n")
    print(markdown(doc))
    log(f"written to {args.out}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
