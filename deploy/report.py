#!/usr/bin/python3
"""Reproduce the paper's figures end to end over DDS and write results/report/REPORT.md.

    deploy/run report            (builds first)
    deploy/report.py [--bin build/bin] [--out results/report] [--domain 60] [--no-plots]

Runs, each as the four DDS processes plus the recorder, started by deploy/launch:
  fig3a  lockstep, ideal plant, lambda = 1e-12              (paper: max error 1 um)
  fig3b  lockstep, ideal plant, + antibacklash              (paper: every drive keeps its sign)
  fig4   lockstep, ideal plant, smoothing, lambda = 5e-8    (paper: max error 2.02 mm)
  fig5   realtime, with_drives plant, lambda = 1e-10, slow  (paper: higher errors than simulated)
  fig5_ideal  the same settings on the ideal plant in lockstep (the simulated counterpart)
plus comparisons made with gpc_offline: the classical vs square-root law on the Fig. 3a run
(max difference of u, time per solve), the direct vs two-step design, the tracking criterion
(the default) against the paper's (9) on the default path with a 3 s dwell (sampled and
intersample error, ringing at rest), and the disturbance observer on and off (model error,
drives plant).
Exit code 0 when every run completed and the paper's relations hold; 1 otherwise.
"""

import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# name, deploy file, title, what the paper reports
RUNS = [
    ("fig3a", "deploy/paper/fig3a.yaml", "Fig. 3a: four actuators unlimited", "max error 1 um"),
    ("fig3b", "deploy/paper/fig3b.yaml", "Fig. 3b: antibacklash", "max error 1 um, no sign change"),
    ("fig4", "deploy/paper/fig4.yaml", "Fig. 4: smoothing", "max error 2.02 mm"),
    ("fig5", "deploy/paper/fig5.yaml", "Fig. 5/6: real-time run with drives and gears",
     "errors higher than in simulation"),
    ("fig5_ideal", "deploy/paper/fig5_ideal.yaml", "Fig. 5 settings on the ideal plant",
     "(the simulated counterpart of Fig. 6)"),
]


def run(cmd, **kw):
    print("report: " + " ".join(cmd), file=sys.stderr, flush=True)
    return subprocess.run(cmd, cwd=ROOT, **kw)


def load(path):
    with open(path) as f:
        return json.load(f)


def fmt_len(m):
    if m is None:
        return "-"
    if m >= 1e-3:
        return "%.3g mm" % (m * 1e3)
    if m >= 1e-6:
        return "%.3g um" % (m * 1e6)
    return "%.3g nm" % (m * 1e9)


def rest_measure(run_dir, Ts=0.01):
    """From 0.3 s after the reference comes to rest: the largest torque change per sample over
    the drive's peak |tau|, and the sign changes beyond the deadband (1e-4 of the peak)."""
    import csv
    with open(os.path.join(run_dir, "log.csv")) as f:
        rows = list(csv.DictReader(f))
    tau = [k for k in rows[0] if k.startswith("tau_")]
    ref = [k for k in rows[0] if k.startswith("ref_")]
    rest = 0
    for i in range(1, len(rows)):
        if any(rows[i][k] != rows[i - 1][k] for k in ref):
            rest = i
    start = rest + int(round(0.3 / Ts))
    peak = {k: max(abs(float(r[k])) for r in rows) or 1.0 for k in tau}
    step, changes = 0.0, 0
    for i in range(start + 1, len(rows)):
        for k in tau:
            a, b = float(rows[i - 1][k]), float(rows[i][k])
            step = max(step, abs(b - a) / peak[k])
            band = 1e-4 * peak[k]
            if abs(a) > band and abs(b) > band and (a > 0) != (b > 0):
                changes += 1
    return step, changes


def offline_variant(binary, out, name, controller, plant, trajectory, extra_plant=""):
    """gpc_offline on a deployment of the laboratory robot written for it; its results dir."""
    d = os.path.join(out, "variants", name)
    os.makedirs(d, exist_ok=True)
    deploy = os.path.join(d, "deploy.yaml")
    with open(deploy, "w") as f:
        f.write("name: %s\nTs: 0.01\ntiming: lockstep\nrobot: %s\n"
                "dds: {domain_id: 0, qos_profiles: %s}\nprocesses:\n"
                "  trajectory_planner: {config: %s}\n  gpc_controller: {config: %s}\n"
                "  drive_allocator: {config: %s}\n"
                "  plant: {component: plant_simulator, config: %s%s}\n" % (
                    name, os.path.join(ROOT, "config/robots/planar_4rrr.yaml"),
                    os.path.join(ROOT, "deploy/qos/profiles.xml"), trajectory, controller, controller,
                    plant, extra_plant))
    run([os.path.join(binary, "gpc_offline"), "--deploy", deploy, "--out", os.path.join(d, "out"),
         "--quiet"], stdout=subprocess.DEVNULL)
    return os.path.join(d, "out")


def variant_controller(out, name, base, replace):
    """A controller file: the shipped `base` with the (old, new) text replacements applied."""
    with open(os.path.join(ROOT, "config/controllers", base)) as f:
        text = f.read()
    for old, new in replace:
        if old not in text:
            raise SystemExit("report: %s no longer contains %r" % (base, old))
        text = text.replace(old, new)
    path = os.path.join(out, "variants", name + ".yaml")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(text)
    return path


def criteria_and_observer(binary, out):
    """The REPORT.md sections comparing the criteria and the observer; (lines, checks)."""
    os.makedirs(os.path.join(out, "variants"), exist_ok=True)
    with open(os.path.join(ROOT, "config/trajectories/default.yaml")) as f:
        traj = f.read().replace("name: default", "name: default_dwell") + "  - {type: dwell, duration: 3.0}\n"
    trajectory = os.path.join(out, "variants", "default_dwell.yaml")
    with open(trajectory, "w") as f:
        f.write(traj)
    ideal = os.path.join(ROOT, "config/plants/ideal.yaml")
    default = os.path.join(ROOT, "config/controllers/default.yaml")
    ab = [("  antibacklash: false", "  antibacklash: true\n  signs: [1, -1, 1, -1]\n  tau_min: 0.5")]
    paper = [("criterion: tracking ", "criterion: paper    "), ("  velocity_samples: 0.2", "#"),
             ("  observer: {enabled: true, gain: 1.0, force_trend: true}", "#")]
    direct = [("design: two_step ", "design: direct   ")]
    no_obs = [("observer: {enabled: true, gain: 1.0, force_trend: true}", "observer: {enabled: false}")]
    # The Kalman form: the encoders' velocity noise declared (disturbance_observer.hpp).
    kalman = [("observer: {enabled: true, gain: 1.0, force_trend: true}",
               "observer: {enabled: true, velocity_noise: 1.0e-3, disturbance_noise: 0.05}")]
    pairs = [("two-step", []), ("two-step, antibacklash", ab), ("direct", direct)]
    lines = ["", "## The tracking criterion (default) against the paper's (9)", "",
             "The laboratory robot, the default path with a 3 s dwell appended, ideal plant, "
             "lambda = 1e-12, N = 10, lockstep (`gpc_offline`). At rest: from 0.3 s after the "
             "reference stops; a sign change counts beyond 1e-4 of the drive's peak |tau|.", "",
             "| design | criterion | max error (samples) | max error (between samples) | ratio | "
             "largest torque change at rest / peak | sign changes at rest | peak torque increment |",
             "|---|---|---|---|---|---|---|---|"]
    checks = []
    for label, extra in pairs:
        res = {}
        for crit, rep in (("tracking", []), ("paper", paper)):
            name = "%s_%s" % (label.replace(", ", "_").replace("-", "_"), crit)
            ctrl = variant_controller(out, name, "default.yaml", extra + rep)
            d = offline_variant(binary, out, name, ctrl, ideal, trajectory)
            if not os.path.exists(os.path.join(d, "summary.json")):
                lines.append("| %s | %s | run failed | | | | | |" % (label, crit))
                continue
            s, o = load(os.path.join(d, "summary.json")), load(os.path.join(d, "offline.json"))
            step, changes = rest_measure(d)
            res[crit] = (s, o, step, changes)
            lines.append("| %s | %s | %s | %s | %.2f | %.2g | %d | %.3g N m |" % (
                label, crit, fmt_len(s["max_tracking_error_m"]), fmt_len(o["max_intersample_error_m"]),
                o["max_intersample_error_m"] / s["max_tracking_error_m"], step, changes,
                s["max_abs_torque_increment_Nm"]))
        if len(res) == 2:
            s, o, step, changes = res["tracking"]
            checks.append(("%s: the tracking criterion settles at rest (change <= 1e-4 of peak, no "
                           "sign change), between samples within 3x, within 2x of (9)'s error" % label,
                           step <= 1e-4 and changes == 0 and
                           o["max_intersample_error_m"] <= 3 * s["max_tracking_error_m"] and
                           s["max_tracking_error_m"] <= 2 * res["paper"][0]["max_tracking_error_m"]))
    lines += ["", "Why velocities: (9) weighs the pose only at the samples, and with lambda = 1e-12 "
              "its optimum swings the platform between them, so the torques alternate at 50 Hz for "
              "as long as the robot rests. An increment weight that stops it (mu >= 1e-10) costs "
              "about 7x the error; a terminal velocity weight settles more slowly. The planned "
              "velocities at every sample, weighted (0.2 Ts)^2, remove the freedom at no cost in "
              "error (config/controllers/default.yaml)."]

    lines += ["", "## Offset-free action: the disturbance observer on and off", "",
              "Default controller, default path with the dwell, lockstep.", "",
              "| plant | controller | observer | max error | max estimate error | limit hits | "
              "sign changes at rest | verdict |", "|---|---|---|---|---|---|---|---|"]
    with open(os.path.join(ROOT, "config/plants/with_drives.yaml")) as f:
        drives = f.read()
    import re
    no_backlash = re.sub(r"backlash: [0-9.e+-]+", "backlash: 0.0", drives)
    clean = re.sub(r"encoder:\n(  .*\n)+", "encoder:\n  counts_per_revolution: 0\n  angle_noise: 0.0\n"
                   "  velocity_noise: 0.0\n", no_backlash)
    plants = []
    for pname, text in (("drives_no_backlash", no_backlash), ("drives_no_backlash_clean", clean)):
        path = os.path.join(out, "variants", pname + ".yaml")
        with open(path, "w") as f:
            f.write(text)
        plants.append(path)
    drives_plant = os.path.join(ROOT, "config/plants/with_drives.yaml")
    cases = [("ideal", ideal, "", "default", []),
             ("ideal, links +20 %, payload 0.5 kg (plant only)", ideal,
              ", model_error: {link_mass_scale: 1.2, payload: {mass: 0.5}}", "default", []),
             ("with_drives, no backlash, no quantisation or noise", plants[1], "", "default", []),
             ("with_drives, no backlash", plants[0], "", "default", []),
             ("with_drives", drives_plant, "", "default + antibacklash", ab),
             ("with_drives", drives_plant, "", "default + antibacklash, Kalman form", ab + kalman)]
    for label, plant, extra_plant, ctrl_label, ctrl_rep in cases:
        for obs, rep in (("on", []), ("off", no_obs)) if ctrl_rep != ab + kalman else (("on", []),):
            name = "observer_%s_%s_%s" % (obs, re.sub(r"[^a-z0-9]+", "_", label), len(ctrl_rep))
            ctrl = variant_controller(out, name, "default.yaml", ctrl_rep + rep)
            d = offline_variant(binary, out, name, ctrl, plant, trajectory, extra_plant)
            if not os.path.exists(os.path.join(d, "summary.json")):
                lines.append("| %s | %s | %s | run failed | | | | |" % (label, ctrl_label, obs))
                continue
            s = load(os.path.join(d, "summary.json"))
            _, changes = rest_measure(d)
            lines.append("| %s | %s | %s | %s | %s | %d | %d | %s |" % (
                label, ctrl_label, obs, fmt_len(s["max_tracking_error_m"]),
                fmt_len(s["max_estimate_error_m"]), s["limit_hit_samples"], changes,
                "passed" if s["passed"] else s["verdict"]))
    lines += ["", "The encoders read the motor side, so the gears' twist (here about 9 um at the "
              "platform) is in the estimate error, and no estimate from them removes it; the "
              "encoder noise makes the lambda = 1e-12 law dither at rest (the sign changes of the "
              "last rows), with or without the observer. The model error is an inertia error, "
              "proportional to the acceleration, which a constant-force estimate follows a sample "
              "late; the default observer's force trend (a mass-error gain per coordinate, "
              "fitted to the changes of the force applied and folded into the prediction) removes "
              "most of the rest, from the first samples of the motion on. With the gear play the "
              "deadbeat observer lets the encoders' velocity noise carry the drives across the "
              "play (limits hit); the "
              "Kalman form, its gain from the velocity noise the controller declares "
              "(1e-3 rad/s) and a slow disturbance (0.05 rad/s^2 per sample), tracks near the "
              "estimate error (last row)."]
    return lines, checks


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "bin"))
    ap.add_argument("--out", default=os.path.join(ROOT, "results", "report"))
    ap.add_argument("--domain", type=int, default=60, help="first DDS domain id (one per run)")
    ap.add_argument("--no-plots", action="store_true")
    args = ap.parse_args()
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    launcher = os.path.join(ROOT, "deploy", "launch")

    summaries, runs_ok, failures, disturbed = {}, {}, [], []
    for i, (name, deploy, _, _) in enumerate(RUNS):
        rdir = os.path.join(out, name)
        # A realtime run can be disturbed by the machine (a host stall trips the command
        # watchdog); it is repeated up to three times and every failed attempt is reported.
        realtime = "timing: realtime" in open(os.path.join(ROOT, deploy)).read()
        for attempt in range(1, 4 if realtime else 2):
            r = run(["/usr/bin/python3", launcher, deploy, "--bin", args.bin,
                     "--out", rdir, "--domain", str(args.domain + i), "--no-progress",
                     "--no-plots"])
            if r.returncode == 0:
                break
            reason = ""
            try:
                reason = (load(os.path.join(rdir, "run.json")).get("failure") or {}).get("reason", "")
            except (OSError, ValueError):
                pass
            disturbed.append("%s attempt %d: launcher exited %d: %s" % (name, attempt, r.returncode, reason))
        runs_ok[name] = r.returncode == 0
        if r.returncode != 0:
            failures.append("%s: the launcher exited %d (see %s)" % (name, r.returncode, rdir))
            continue
        summaries[name] = load(os.path.join(rdir, "summary.json"))
        if os.path.exists(os.path.join(rdir, "run.json")):
            summaries[name]["_run"] = load(os.path.join(rdir, "run.json"))
        if not args.no_plots:
            run(["/usr/bin/python3", os.path.join(ROOT, "deploy", "plot.py"), rdir, "--format", "png,svg"],
                stdout=subprocess.DEVNULL)

    # Comparisons made offline (no DDS needed): both laws on the Fig. 3a run; direct design.
    laws_dir = os.path.join(out, "laws_fig3a")
    run([os.path.join(args.bin, "gpc_offline"), "--deploy", "deploy/paper/fig3a.yaml", "--out", laws_dir,
         "--quiet", "--compare-laws"], stdout=subprocess.DEVNULL)
    laws = load(os.path.join(laws_dir, "law_comparison.json")) if os.path.exists(
        os.path.join(laws_dir, "law_comparison.json")) else None
    direct_dir = os.path.join(out, "direct")
    run([os.path.join(args.bin, "gpc_offline"), "--deploy", "deploy/paper/direct.yaml", "--out",
         direct_dir, "--quiet", "--compare-laws"], stdout=subprocess.DEVNULL)
    direct = load(os.path.join(direct_dir, "summary.json")) if os.path.exists(
        os.path.join(direct_dir, "summary.json")) else None
    direct_laws = load(os.path.join(direct_dir, "law_comparison.json")) if os.path.exists(
        os.path.join(direct_dir, "law_comparison.json")) else None

    # The paper's relations.
    checks = []
    variant_lines, variant_checks = criteria_and_observer(args.bin, out)

    def check(text, ok):
        checks.append((text, bool(ok)))

    s = summaries
    if "fig3b" in s:
        check("antibacklash (Fig. 3b) has zero torque sign changes", s["fig3b"]["torque_sign_changes"] == 0)
    if "fig3a" in s and "fig4" in s:
        check("smoothing (Fig. 4) has a smaller max torque increment than Fig. 3a",
              s["fig4"]["max_abs_torque_increment_Nm"] < s["fig3a"]["max_abs_torque_increment_Nm"])
        check("smoothing (Fig. 4) has a larger max tracking error than Fig. 3a",
              s["fig4"]["max_tracking_error_m"] > s["fig3a"]["max_tracking_error_m"])
    if "fig5" in s and "fig5_ideal" in s:
        check("the with-drives run (Fig. 5/6) has a larger error than the ideal one",
              s["fig5"]["max_tracking_error_m"] > s["fig5_ideal"]["max_tracking_error_m"])
    # The paper's magnitudes, on the laboratory-scale robot: within a factor of about 3 of them.
    if "fig3a" in s:
        check("Fig. 3a's max error is within 0.3-3 um (the paper: 1 um)",
              0.3e-6 <= s["fig3a"]["max_tracking_error_m"] <= 3e-6)
    if "fig4" in s:
        check("Fig. 4's max error is within 0.67-6 mm (the paper: 2.02 mm)",
              0.67e-3 <= s["fig4"]["max_tracking_error_m"] <= 6e-3)
    for name in s:
        check("%s passed its supervision (no fault, torque limits hit in at most %.0f %% of the "
              "samples): %s" % (name, 100 * s[name].get("limit_hit_share", 0.05),
                                s[name].get("verdict", "?")), s[name].get("passed", False))
    for f in failures:
        check(f, False)
    for text, ok in variant_checks:
        check(text, ok)

    lines = ["# Reproducing the paper's figures", "",
             "Generated by `deploy/run report` (`deploy/report.py`). Every run is the four DDS processes "
             "(trajectory planner, GPC controller, drive allocator, plant simulator) plus the recorder, "
             "started by `deploy/launch`; lockstep unless marked realtime. Robot `planar_4rrr`, of the "
             "paper's laboratory scale (1.25 m base, 0.5 m links, kilogram masses, 12 N m drives; "
             "illustrative: the paper publishes none), default path +-0.25 m, Ts = 0.01 s, N = 10.", ""]
    paper_value = {"fig3a": 1e-6, "fig4": 2.02e-3}
    lines += ["## Summary", "",
              "| run | settings | max error | the paper | ratio | RMS error | max torque | "
              "max torque increment | sign changes per drive | the paper says |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for name, deploy, title, paper in RUNS:
        if name not in s:
            lines.append("| %s | %s | failed | | | | | | | %s |" % (name, title, paper))
            continue
        x = s[name]
        settings = "%s, lambda = %g, smoothing = %g, %s, %s plant%s" % (
            x["design"], x["lambda"], x["smoothing"], x["timing"], x["plant"],
            ", antibacklash" if x["antibacklash"] else "")
        pv = paper_value.get(name)
        lines.append("| %s | %s | %s | %s | %s | %s | %.3g N m | %.3g N m | %s | %s |" % (
            name, settings, fmt_len(x["max_tracking_error_m"]), fmt_len(pv) if pv else "",
            "%.2f" % (x["max_tracking_error_m"] / pv) if pv else "", fmt_len(x["rms_tracking_error_m"]),
            x["max_abs_torque_Nm"], x["max_abs_torque_increment_Nm"],
            " / ".join(str(v) for v in x["torque_sign_changes_per_drive"]), paper))
    lines += ["", "## The paper's relations", ""]
    for text, ok in checks:
        lines.append("- [%s] %s" % ("x" if ok else " ", text))
    if disturbed:
        lines += ["", "Runs repeated because an attempt failed (realtime runs on a shared machine):", ""]
        lines += ["- " + d for d in disturbed]

    lines += ["", "## Classical (11) vs square-root (13)-(16) law", ""]
    if laws:
        lines += ["On the Fig. 3a run (lambda = 1e-12), every sample's problem solved by both laws "
                  "(`gpc_offline --compare-laws`):", "",
                  "| design | max relative difference of u | median | max cond(G^T G + lambda I) | "
                  "classical per solve | square root per solve |", "|---|---|---|---|---|---|",
                  "| two-step | %.3g | %.3g | %.3g | %.1f us | %.1f us |" % (
                      laws["max_relative_difference"], laws["median_relative_difference"],
                      laws["max_condition"], laws["classical_p50_us"], laws["square_root_p50_us"])]
        if direct_laws:
            lines.append("| direct | %.3g | %.3g | %.3g | %.1f us | %.1f us |" % (
                direct_laws["max_relative_difference"], direct_laws["median_relative_difference"],
                direct_laws["max_condition"], direct_laws["classical_p50_us"],
                direct_laws["square_root_p50_us"]))
        lines += ["", "The normal equations of (11) square the condition number: with cond ~ 1e11 "
                  "the classical u keeps only about 16 - 11 = 5 to 8 correct digits, which is the "
                  "paper's argument for the square root. In this implementation the square-root "
                  "solve is slower than the Cholesky one (a dense Householder QR of the stacked "
                  "(2 N n) x (N n) system against a Cholesky of the (N n) x (N n) normal matrix); "
                  "the paper's claim of fewer operations rests on a structured implementation."]
    lines += ["", "## Direct (section 3) vs two-step (section 4) design", ""]
    if direct and "fig3a" in s:
        a = s["fig3a"]
        lines += ["| design | max error | RMS error | max torque | max torque increment | sign changes |",
                  "|---|---|---|---|---|---|",
                  "| two-step (FM, then (17)) | %s | %s | %.3g N m | %.3g N m | %d |" % (
                      fmt_len(a["max_tracking_error_m"]), fmt_len(a["rms_tracking_error_m"]),
                      a["max_abs_torque_Nm"], a["max_abs_torque_increment_Nm"], a["torque_sign_changes"]),
                  "| direct (drive torques) | %s | %s | %.3g N m | %.3g N m | %d |" % (
                      fmt_len(direct["max_tracking_error_m"]), fmt_len(direct["rms_tracking_error_m"]),
                      direct["max_abs_torque_Nm"], direct["max_abs_torque_increment_Nm"],
                      direct["torque_sign_changes"]),
                  "", "Both at lambda = 1e-12, N = 10, on the ideal plant (the direct run offline)."]
    lines += variant_lines

    lines += ["", "## Where the numbers differ from the paper, and why", "",
              "- Robot and trajectory: the paper publishes neither its robot's dimensions and masses "
              "nor its trajectory. Ours are illustrative, chosen of its laboratory model's scale "
              "(config/robots/planar_4rrr.yaml says how), and with them the paper's magnitudes come "
              "out: Fig. 3a near 1 um, Fig. 4 near 2 mm. On the first, small robot (0.2 m links, "
              "torques ~0.05 N m; planar_4rrr_small) the same lambda cost far less: 17.5 nm and "
              "8.9 um, because lambda |u|^2 weighs newtons.",
              "- Fig. 3: the ideal plant integrates the same physics the controller linearises, so "
              "the error comes from linearising over one sample and from lambda alone.",
              "- Fig. 5/6: on the with_drives plant (gear play and compliance, motor-side encoders, "
              "friction, quantisation, noise) the plain lambda = 1e-10 law limit-cycles in the gear "
              "play with bang-bang torques (its run fails the limit-hit supervision); the shipped "
              "fig5 tuning keeps the antibacklash preload and a small increment penalty "
              "(config/controllers/fig5.yaml says why, config/plants/with_drives.yaml what the "
              "plant's retuning for this robot took), which is the paper's own remedy for "
              "backlash. Its errors are larger than the ideal run's, as the paper reports."]
    lines += ["", "## Figures", ""]
    for name, deploy, title, paper in RUNS:
        idx = os.path.join(out, name, "plots", "index.md")
        if not os.path.exists(idx):
            continue
        lines += ["### %s (%s)" % (title, name), ""]
        for fig in ("path", "tracking_error", "torques", "generalized_forces", "sqrt_j", "latency",
                    "kinematics"):
            png = os.path.join(name, "plots", fig + ".png")
            if os.path.exists(os.path.join(out, png)):
                lines.append("![%s %s](%s)" % (name, fig, png))
        lines.append("")
    with open(os.path.join(out, "REPORT.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(out, "checks.json"), "w") as f:
        json.dump({"checks": [{"check": t, "ok": ok} for t, ok in checks],
                   "runs_ok": runs_ok, "repeated_attempts": disturbed}, f, indent=2)
    bad = [t for t, ok in checks if not ok]
    print("report: wrote %s/REPORT.md; %d of %d relations hold" % (out, len(checks) - len(bad), len(checks)))
    for t in bad:
        print("report: NOT HOLDING: " + t, file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
