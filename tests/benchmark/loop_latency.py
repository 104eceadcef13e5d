#!/usr/bin/env python3
"""tests/benchmark/loop_latency.py: what the distributed closed loop costs on this machine.

  tests/benchmark/loop_latency.py [--bin DIR] [--out FILE] [--keep DIR]

Runs deploy/launch (five processes over loopback DDS) on temp deploy files derived from
deploy/sim.yaml (Fig. 3a, planar_4rrr, ideal plant):
  - realtime, Ts = 10 ms, the default trajectory (571 samples);
  - realtime, Ts = 1 ms, the default trajectory flown twice (11,401 samples, so that deadline
    misses per 10,000 samples are counted over more than 10,000 samples);
  - lockstep, Ts = 10 ms, the default trajectory: how fast the loop runs when nothing waits
    for the clock;
each --repeat times (default 3), one round after the other.
and reports, per run: loop latency p50/p99/max ("state k published" -> "command k received",
the plant's figures from run.json), deadline misses per 10,000 samples, the CPU time of every
process (utime + stime from /proc/<pid>/stat, sampled every 50 ms while it runs), and for the
lockstep run samples per second and the ratio to real time at Ts = 10 ms.

Writes results/bench/loop_latency.json (or --out) and prints a Markdown table for
tests/benchmark/README.md, naming the machine (nproc, lscpu model name, kernel, load average).
Not a test: nothing is asserted. Needs python3 and python3-yaml, and the built executables.
"""

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import threading
import time

import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
NAMES = ["recorder", "trajectory_planner", "gpc_controller", "drive_allocator", "plant_simulator"]
CLOCK_TICKS = os.sysconf("SC_CLK_TCK")
# Domain ids of the benchmark runs: outside the tests' 100-149, so both may run at once.
DOMAINS = {"realtime_10ms": 160, "realtime_1ms": 161, "lockstep_10ms": 162}


def machine():
    model = ""
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=False).stdout
        for line in out.splitlines():
            if line.startswith("Model name:"):
                model = line.split(":", 1)[1].strip()
    except OSError:
        pass
    return {
        "nproc": os.cpu_count(),
        "cpu": model,
        "kernel": platform.release(),
        "load_average_at_start": [round(x, 2) for x in os.getloadavg()],
    }


def resolve(base_file, path):
    return path if os.path.isabs(path) else os.path.normpath(
        os.path.join(os.path.dirname(base_file), path))


def write_deploy(tmp, name, Ts, timing, trajectory_file=None):
    """deploy/sim.yaml with Ts, timing and (optionally) the trajectory changed; absolute paths
    (paths in a deploy file are relative to its own folder)."""
    src = os.path.join(ROOT, "deploy", "sim.yaml")
    with open(src, encoding="utf-8") as f:
        doc = yaml.safe_load(f)
    doc["name"] = name
    doc["Ts"] = Ts
    doc["timing"] = timing
    doc["robot"] = resolve(src, doc["robot"])
    doc["dds"]["qos_profiles"] = resolve(src, doc["dds"]["qos_profiles"])
    for entry in doc["processes"].values():
        entry["config"] = resolve(src, entry["config"])
    if trajectory_file:
        doc["processes"]["trajectory_planner"]["config"] = trajectory_file
    path = os.path.join(tmp, f"{name}.yaml")
    with open(path, "w", encoding="utf-8") as f:
        yaml.safe_dump(doc, f, sort_keys=False)
    return path


def write_repeated_trajectory(tmp, times):
    """The default trajectory flown `times` times (it starts and ends at rest at home)."""
    src = os.path.join(ROOT, "config", "trajectories", "default.yaml")
    with open(src, encoding="utf-8") as f:
        doc = yaml.safe_load(f)
    doc["name"] = f"default_x{times}"
    doc["segments"] = doc["segments"] * times
    path = os.path.join(tmp, f"default_x{times}.yaml")
    with open(path, "w", encoding="utf-8") as f:
        yaml.safe_dump(doc, f, sort_keys=False)
    return path


def cpu_seconds(pid):
    """utime + stime of a live process [s], None if it is gone."""
    try:
        with open(f"/proc/{pid}/stat", encoding="utf-8") as f:
            stat = f.read()
    except OSError:
        return None
    fields = stat[stat.rfind(")") + 2:].split()
    return (int(fields[11]) + int(fields[12])) / CLOCK_TICKS  # fields 14, 15 of stat(5)


def find_components(token):
    """name -> pid of the component processes whose command line holds `token`."""
    found = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/cmdline", "rb") as f:
                argv = f.read().split(b"\0")
        except OSError:
            continue
        name = os.path.basename(argv[0].decode(errors="replace"))
        if name in NAMES and token.encode() in b" ".join(argv):
            found[name] = int(entry)
    return found


class CpuSampler(threading.Thread):
    """Samples utime + stime of the run's processes until stopped; keeps the last reading."""

    def __init__(self, token):
        super().__init__(daemon=True)
        self.token = token
        self.stop = threading.Event()
        self.pids = {}
        self.cpu = {}
        self.first_seen = {}
        self.last_seen = {}

    def run(self):
        while not self.stop.is_set():
            now = time.monotonic()
            for name, pid in find_components(self.token).items():
                self.pids.setdefault(name, pid)
            for name, pid in self.pids.items():
                value = cpu_seconds(pid)
                if value is not None:
                    self.cpu[name] = value
                    self.first_seen.setdefault(name, now)
                    self.last_seen[name] = now
            self.stop.wait(0.05)


def run_launcher(bin_dir, deploy, out_dir, domain):
    """Runs deploy/launch; returns (exit code, run.json, timestamps of its milestones)."""
    argv = [sys.executable, os.path.join(ROOT, "deploy", "launch"), deploy, "--bin", bin_dir,
            "--out", out_dir, "--domain", str(domain), "--timeout", "300"]
    sampler = CpuSampler(out_dir)
    sampler.start()
    start = time.monotonic()
    marks = {}
    with subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True) as proc:
        log = []
        for line in proc.stdout:
            now = time.monotonic() - start
            log.append(line.rstrip("\n"))
            if "processes READY" in line:
                marks["ready_s"] = now
            elif line.startswith("[launch] done:") or line.startswith("[launch] FAILED"):
                marks.setdefault("done_s", now)
        code = proc.wait()
    marks["exit_s"] = time.monotonic() - start
    sampler.stop.set()
    sampler.join()
    with open(os.path.join(out_dir, "launcher.log"), "w", encoding="utf-8") as f:
        f.write("\n".join(log) + "\n")
    try:
        with open(os.path.join(out_dir, "run.json"), encoding="utf-8") as f:
            run = json.load(f)
    except (OSError, ValueError):
        run = {}
    return code, run, marks, sampler, log


def measure(label, bin_dir, deploy, out_dir, domain, Ts):
    print(f"loop_latency: {label} ...", file=sys.stderr, flush=True)
    code, run, marks, sampler, log = run_launcher(bin_dir, deploy, out_dir, domain)
    summary = run.get("summary") or {}
    try:
        with open(os.path.join(out_dir, "plant_simulator.json"), encoding="utf-8") as f:
            plant = json.load(f)
    except (OSError, ValueError):
        plant = {}
    # The plant owns the sample clock: its count is the number of samples run; the recorder's
    # rows (summary.samples) may be fewer in real time if parts of a sample went missing.
    samples = plant.get("samples") or summary.get("samples") or 0
    latency = run.get("loop_latency") or {}
    misses = run.get("deadline_misses")
    loop_s = marks.get("done_s", marks["exit_s"]) - marks.get("ready_s", 0.0)
    result = {
        "label": label,
        "timing": run.get("timing"),
        "Ts_s": Ts,
        "launcher_exit_code": code,
        "completed": run.get("completed"),
        "failure": run.get("failure"),
        "samples": samples,
        "log_rows": summary.get("samples"),
        "plant_commands_applied": plant.get("commands"),
        "watchdog_sample": plant.get("watchdog_sample") if plant.get("watchdog_tripped") else None,
        "plant_wake_late_us": plant.get("wake_late"),
        "loop_latency_us": latency,
        "deadline_misses": misses,
        "deadline_misses_per_10k": (None if misses is None or not samples
                                    else round(misses * 10000.0 / samples, 2)),
        "stale_commands": run.get("stale_commands"),
        "dropped": run.get("dropped"),
        "max_tracking_error_m": summary.get("max_tracking_error_m"),
        "wall_time_s": run.get("wall_time_s"),
        "ready_after_s": round(marks.get("ready_s", float("nan")), 3),
        "loop_wall_s": round(loop_s, 3),
        "cpu_s": {name: round(sampler.cpu.get(name, float("nan")), 3) for name in NAMES},
        # CPU per process as a share of one core over the loop (ready -> done).
        "cpu_percent_of_loop": {
            name: round(100.0 * sampler.cpu[name] / loop_s, 1) if name in sampler.cpu and
            loop_s > 0 else None for name in NAMES},
        "cpu_us_per_sample": {
            name: round(1e6 * sampler.cpu[name] / samples, 1) if name in sampler.cpu and
            samples else None for name in NAMES},
    }
    result["timing"] = result["timing"] or ("lockstep" if label.startswith("lockstep")
                                            else "realtime")
    if result["timing"] == "lockstep" and loop_s > 0 and samples:
        result["lockstep_samples_per_s"] = round(samples / loop_s, 1)
        result["lockstep_ratio_to_real_time"] = round(samples * Ts / loop_s, 2)
    if code != 0:
        result["launcher_tail"] = log[-15:]
    return result


def markdown(info, results):
    rows = []
    rows.append(f"Machine: {info['nproc']} CPUs, {info['cpu'] or 'unknown CPU'}, Linux "
                f"{info['kernel']}; load average at start {info['load_average_at_start']}.")
    rows.append("")
    rows.append("| run | samples | latency p50 / p99 / max [us] | deadline misses (per 10k) | "
                "CPU [% of one core]: recorder / planner / controller / allocator / plant | "
                "plant woke late, max [ms] | max error [um] | outcome |")
    rows.append("| --- | ---: | --- | --- | --- | ---: | ---: | --- |")
    for r in results:
        lat = r["loop_latency_us"] or {}
        latency = (f"{lat.get('p50_us', float('nan')):.0f} / {lat.get('p99_us', float('nan')):.0f}"
                   f" / {lat.get('max_us', float('nan')):.0f}") if lat else "-"
        misses = "-" if r["deadline_misses"] is None else \
            f"{r['deadline_misses']} ({r['deadline_misses_per_10k']})"
        if r["timing"] == "lockstep":
            misses = "n/a (lockstep)"
        cpu = " / ".join("-" if r["cpu_percent_of_loop"][n] is None else
                         f"{r['cpu_percent_of_loop'][n]:.0f}" for n in NAMES)
        err = r["max_tracking_error_m"]
        if r["launcher_exit_code"] == 0:
            outcome = "completed"
        elif r["watchdog_sample"] is not None:
            outcome = f"watchdog tripped at sample {r['watchdog_sample']}"
        else:
            outcome = f"failed: {(r['failure'] or {}).get('process')}"
        late = (r.get("plant_wake_late_us") or {}).get("max_us")
        late = "-" if late is None else f"{late * 1e-3:.1f}"
        rows.append(f"| {r['label']} | {r['samples']} | {latency} | {misses} | {cpu} | {late} | "
                    f"{'-' if err is None else f'{err * 1e6:.4f}'} | {outcome} |")
    realtime = [r for r in results if r["timing"] == "realtime"]
    if realtime:
        trips = [r["label"] for r in realtime if r["watchdog_sample"] is not None]
        rows.append("")
        rows.append(f"Realtime runs whose watchdog tripped: {len(trips)} of {len(realtime)}"
                    + (f" ({', '.join(trips)}): zero torque from that sample on, so their max "
                       f"error is the drifting platform's, not the controller's." if trips else "."))
    for r in results:
        if "lockstep_samples_per_s" in r:
            rows.append("")
            rows.append(f"Lockstep ({r['label']}): {r['samples']} samples in {r['loop_wall_s']} s "
                        f"of loop (after {r['ready_after_s']} s of start-up): "
                        f"{r['lockstep_samples_per_s']:.0f} samples/s, "
                        f"{r['lockstep_ratio_to_real_time']:.1f} x real time at Ts = "
                        f"{r['Ts_s'] * 1e3:g} ms.")
    return "\n".join(rows)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    default_bin = os.path.join(os.environ.get("PGPC_BUILD_DIR", os.path.join(ROOT, "build")),
                               "bin")
    parser.add_argument("--bin", default=default_bin, help="component executables (build/bin)")
    parser.add_argument("--out", default=os.path.join(ROOT, "results", "bench",
                                                      "loop_latency.json"))
    parser.add_argument("--keep", help="keep the run folders here (default: a temp dir, removed)")
    parser.add_argument("--only", action="append", choices=sorted(DOMAINS),
                        help="run only this one (repeatable)")
    parser.add_argument("--repeat", type=int, default=3,
                        help="rounds of the runs (default 3: this kind of machine is noisy)")
    args = parser.parse_args()
    for name in NAMES:
        if not os.access(os.path.join(args.bin, name), os.X_OK):
            sys.exit(f"loop_latency: no {name} in {args.bin} (build first, or pass --bin)")

    info = machine()
    tmp = args.keep or tempfile.mkdtemp(prefix="pgpc_loop_latency.")
    os.makedirs(tmp, exist_ok=True)
    try:
        long_trajectory = write_repeated_trajectory(tmp, 2)
        plan = [
            ("realtime_10ms", write_deploy(tmp, "rt10", 0.01, "realtime"), 0.01),
            ("realtime_1ms", write_deploy(tmp, "rt1", 0.001, "realtime", long_trajectory), 0.001),
            ("lockstep_10ms", write_deploy(tmp, "ls10", 0.01, "lockstep"), 0.01),
        ]
        results = []
        for round_ in range(1, args.repeat + 1):
            for label, deploy, Ts in plan:
                if args.only and label not in args.only:
                    continue
                name = label if args.repeat == 1 else f"{label} #{round_}"
                out_dir = os.path.join(tmp, f"{label}-{round_}")
                results.append(measure(name, args.bin, deploy, out_dir, DOMAINS[label], Ts))
        info["load_average_at_end"] = [round(x, 2) for x in os.getloadavg()]
    finally:
        if not args.keep:
            shutil.rmtree(tmp, ignore_errors=True)

    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w", encoding="utf-8") as f:
        json.dump({"machine": info, "runs": results}, f, indent=2)
        f.write("\n")
    print(markdown(info, results))
    print(f"\n(written to {args.out})", file=sys.stderr)
    return 0 if all(r["launcher_exit_code"] == 0 for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
