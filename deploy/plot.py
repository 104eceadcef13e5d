#!/usr/bin/python3
"""deploy/plot.py: figures of one run of the pgpc stack, for a person to look at.

  deploy/plot.py RUN_DIR [--out DIR] [--format png,svg] [--check]
  deploy/run plot RUN_DIR ...            (the same, installing python3-matplotlib if missing)

Reads RUN_DIR/log.csv (required), RUN_DIR/summary.json (the settings for the titles), and,
when present, RUN_DIR/run.json, RUN_DIR/latency.csv and the components' RUN_DIR/*.json stats
(latency); the robot description (torque limits) and the controller config (antibacklash
signs and tau_min) are found under config/ by the robot and controller names in summary.json
(or through run.json's deploy file). Writes into DIR (default RUN_DIR/plots):

  path            reference and actual path in the plane (x, y in mm)
  tracking_error  |p_true - p_ref| over time (auto unit), max and RMS; orientation error (3 DOF)
  torques         drive torques with torque limits and the antibacklash margin; |delta tau|
  generalized_forces  FM: forces [N] and moment [N m]
  sqrt_j          sqrt(J) of the criterion (9) over time, log scale
  latency         loop latency and deadline misses (DDS runs: run.json / latency.csv only)
  kinematics      reference position, velocity, acceleration (finite differences of ref_*)
  index.md        the figures with one-line captions

Output is deterministic: no dates or versions in the files, fixed SVG ids (svg.hashsalt).
--check additionally re-reads every written file, checks that every axis label names a unit,
prints the files written, and returns 0 only when all of that holds.

Exit codes: 0 ok; 1 bad input (missing file or column, empty log) or a failed check; 2 bad
command line.
"""

import argparse
import csv
import glob
import json
import math
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FORMATS = ("png", "svg")
DPI = 100
WIDTH_IN = 11.0


class PlotError(Exception):
    """Bad input: reported as one clear line, exit code 1."""


class Skip(Exception):
    """A figure that cannot be drawn from this run (the reason goes into index.md)."""


def say(text):
    sys.stderr.write(f"plot: {text}\n")
    sys.stderr.flush()


# --- imports that may be missing ------------------------------------------------------------

def import_libraries():
    global np, plt, matplotlib, yaml
    try:
        import numpy as np  # noqa: F401  (python3-numpy comes with python3-matplotlib)
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt  # noqa: F401
    except ImportError as e:
        # `python3` on PATH may be another interpreter (pyenv) without Debian's matplotlib:
        # run again under Debian's, once.
        debian = "/usr/bin/python3"
        if (os.path.exists(debian) and not os.environ.get("PGPC_PLOT_REEXEC")
                and os.path.realpath(sys.executable) != os.path.realpath(debian)):
            os.environ["PGPC_PLOT_REEXEC"] = "1"
            sys.stdout.flush()
            os.execv(debian, [debian, os.path.abspath(__file__)] + sys.argv[1:])
        raise PlotError(f"{e.name or 'matplotlib'} is not installed for {sys.executable}: "
                        "apt-get install python3-matplotlib (or use deploy/run plot)")
    try:
        import yaml  # noqa: F401
    except ImportError:
        yaml = None
    matplotlib.rcParams.update({
        "svg.hashsalt": "pgpc-plot",       # fixed ids in the SVG: identical files on reruns
        "svg.fonttype": "path",
        "font.family": "DejaVu Sans",
        "font.size": 11,
        "axes.titlesize": 11,
        "axes.labelsize": 11,
        "xtick.labelsize": 10,
        "ytick.labelsize": 10,
        "legend.fontsize": 10,
        "figure.titlesize": 11,
        "axes.grid": True,
        "grid.alpha": 0.35,
        "lines.linewidth": 1.4,
        "axes.formatter.useoffset": False,
        "axes.formatter.limits": (-4, 5),
        "path.simplify": False,
    })


# --- formatting -----------------------------------------------------------------------------

SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def sci(v):
    """1e-12 -> '10⁻¹²', 5e-08 -> '5·10⁻⁸', 0.01 -> '0.01', 0 -> '0'."""
    if v is None:
        return "?"
    if not isinstance(v, (int, float)) or isinstance(v, bool):
        return str(v)
    if v == 0:
        return "0"
    if 1e-3 <= abs(v) < 1e4:
        return f"{v:g}"
    mant, exp = f"{v:.3e}".split("e")
    mant = mant.rstrip("0").rstrip(".")
    exp = str(int(exp)).translate(SUPERSCRIPT)
    return f"10{exp}" if mant == "1" else f"{mant}·10{exp}"


LENGTH_UNITS = [("m", 1.0), ("mm", 1e3), ("µm", 1e6), ("nm", 1e9), ("pm", 1e12)]
ANGLE_UNITS = [("rad", 1.0), ("mrad", 1e3), ("µrad", 1e6), ("nrad", 1e9), ("prad", 1e12)]


def auto_unit(max_abs, units):
    """The unit in which max_abs reads between 1 and 1000 (the coarsest one that does)."""
    if not (max_abs > 0 and math.isfinite(max_abs)):
        return units[1]
    for name, scale in units:
        if max_abs * scale >= 1.0:
            return name, scale
    return units[-1]


def us(v):
    """A duration in µs without an exponent: 903, 1956, 12.5."""
    return f"{v:.0f}" if abs(v) >= 100 else f"{v:.3g}"


def fmt(v, digits=3):
    if v is None or not math.isfinite(v):
        return "n/a"
    return f"{v:.{digits}g}"


# --- reading the run ------------------------------------------------------------------------

def read_json(path, required=False):
    if not os.path.exists(path):
        if required:
            raise PlotError(f"{path}: not found")
        return None
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        if required:
            raise PlotError(f"{path}: cannot read as JSON: {e}")
        say(f"warning: {path}: ignored, not readable as JSON: {e}")
        return None


def read_yaml(path):
    if yaml is None:
        say("warning: python3-yaml is missing: no torque limits or antibacklash margins")
        return None
    try:
        with open(path, encoding="utf-8") as f:
            doc = yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as e:
        say(f"warning: {path}: ignored, not readable as YAML: {e}")
        return None
    return doc if isinstance(doc, dict) else None


def indexed(header, prefix):
    """How many consecutive columns prefix0, prefix1, ... the header has."""
    n = 0
    while f"{prefix}{n}" in header:
        n += 1
    return n


class Log:
    """log.csv as numpy columns: t, ref, true, est, fm (K x n), tau (K x m), sqrt_j, statuses."""

    def __init__(self, path):
        if not os.path.exists(path):
            raise PlotError(f"{path}: not found (RUN_DIR must hold a run's log.csv)")
        try:
            with open(path, newline="", encoding="utf-8") as f:
                rows = list(csv.reader(f))
        except (OSError, UnicodeDecodeError, csv.Error) as e:
            raise PlotError(f"{path}: cannot read: {e}")
        if not rows or not any(cell.strip() for cell in rows[0]):
            raise PlotError(f"{path}: empty file (no header, no samples)")
        header = [h.strip() for h in rows[0]]
        col = {name: i for i, name in enumerate(header)}
        n = indexed(col, "ref_")
        m = indexed(col, "tau_")
        missing = [c for c in ("k", "t") if c not in col]
        if n == 0:
            missing.append("ref_0")
        for prefix in ("true_", "fm_"):
            missing += [f"{prefix}{i}" for i in range(n) if f"{prefix}{i}" not in col]
        if m == 0:
            missing.append("tau_0")
        if "sqrt_j" not in col:
            missing.append("sqrt_j")
        if missing:
            raise PlotError(f"{path}: missing column(s): {', '.join(missing)} "
                            f"(header: {','.join(header)})")
        if n not in (2, 3):
            raise PlotError(f"{path}: {n} pose entries ref_0..ref_{n - 1}: expected 2 (x, y) "
                            "or 3 (x, y, phi)")
        body = [r for r in rows[1:] if any(cell.strip() for cell in r)]
        if body and len(body[-1]) < len(header) and all(len(r) == len(header) for r in body[:-1]):
            say(f"warning: {path}: last line is incomplete (an interrupted run?): dropped")
            body = body[:-1]
        if not body:
            raise PlotError(f"{path}: no samples (only the header): nothing to plot")
        if len(body) < 2:
            raise PlotError(f"{path}: only one sample: nothing to plot over time")
        for i, r in enumerate(body):
            if len(r) != len(header):
                raise PlotError(f"{path}: data row {i + 1} has {len(r)} fields, the header "
                                f"{len(header)}")

        def numbers(name):
            c = col[name]
            out = np.empty(len(body))
            for i, r in enumerate(body):
                cell = r[c].strip()
                if cell == "" or cell.lower() in ("nan", "-nan", "null"):
                    out[i] = np.nan
                    continue
                try:
                    out[i] = float(cell)
                except ValueError:
                    raise PlotError(f"{path}: data row {i + 1}, column {name}: not a number: "
                                    f"{cell!r}")
            return out

        def matrix(prefix, count):
            return np.column_stack([numbers(f"{prefix}{i}") for i in range(count)])

        self.path = path
        self.n, self.m = n, m
        self.k = numbers("k")
        self.t = numbers("t")
        if not np.all(np.isfinite(self.t)):
            raise PlotError(f"{path}: column t has empty or non-finite values")
        if np.any(np.diff(self.t) <= 0):
            raise PlotError(f"{path}: column t is not strictly increasing")
        self.ref = matrix("ref_", n)
        self.true = matrix("true_", n)
        self.est = matrix("est_", n) if indexed(col, "est_") >= n else None
        self.fm = matrix("fm_", n)
        self.tau = matrix("tau_", m)
        self.sqrt_j = numbers("sqrt_j")
        self.controller_status = ([r[col["controller_status"]].strip() for r in body]
                                  if "controller_status" in col else None)
        self.allocation_status = ([r[col["allocation_status"]].strip() for r in body]
                                  if "allocation_status" in col else None)
        if not np.any(np.isfinite(self.ref[:, :2])):
            raise PlotError(f"{path}: the reference ref_0, ref_1 has no values")

    def bad_samples(self, which):
        """Indices of samples whose controller / allocation status is not ok."""
        if which == "controller":
            st, good = self.controller_status, ("ok", "pseudo_inverse", "")
        else:
            st, good = self.allocation_status, ("ok", "")
        if st is None:
            return np.array([], dtype=int)
        return np.array([i for i, s in enumerate(st) if s not in good], dtype=int)

    def bad_label(self, which):
        """'controller status not ok: solver_failed, bad_input' for the samples bad_samples."""
        st = self.controller_status if which == "controller" else self.allocation_status
        names = sorted({st[i] for i in self.bad_samples(which)}) if st else []
        shown = ", ".join(names[:3]) + (", ..." if len(names) > 3 else "")
        return f"{which} status not ok: {shown}" if names else f"{which} status not ok"


def find_config(kind, name, hint=None):
    """config/<kind>/<name>.yaml, or the file there whose `name:` is name; hint first."""
    if hint and os.path.isfile(hint):
        return hint
    if not name:
        return None
    directory = os.path.join(ROOT, "config", kind)
    direct = os.path.join(directory, f"{name}.yaml")
    if os.path.isfile(direct):
        return direct
    for path in sorted(glob.glob(os.path.join(directory, "*.yaml"))):
        doc = read_yaml(path)
        if doc and doc.get("name") == name:
            return path
    return None


def deploy_hints(run):
    """Robot and controller paths from run.json's deploy file (when that file still exists)."""
    if not run or not isinstance(run.get("deploy_file"), str) or yaml is None:
        return None, None
    path = run["deploy_file"]
    doc = read_yaml(path) if os.path.isfile(path) else None
    if not doc:
        return None, None
    base = os.path.dirname(path)

    def rel(p):
        return os.path.normpath(os.path.join(base, p)) if isinstance(p, str) else None

    procs = doc.get("processes") or {}
    alloc = procs.get("drive_allocator") or procs.get("gpc_controller") or {}
    return rel(doc.get("robot")), rel(alloc.get("config") if isinstance(alloc, dict) else None)


class Run:
    def __init__(self, run_dir):
        if not os.path.isdir(run_dir):
            raise PlotError(f"{run_dir}: not a directory")
        self.dir = run_dir
        self.name = os.path.basename(os.path.normpath(os.path.abspath(run_dir)))
        self.log = Log(os.path.join(run_dir, "log.csv"))
        self.summary = read_json(os.path.join(run_dir, "summary.json")) or {}
        if not self.summary:
            say(f"warning: {run_dir}/summary.json missing or unreadable: titles lack settings")
        self.run = read_json(os.path.join(run_dir, "run.json"))
        if not self.summary and self.run and isinstance(self.run.get("summary"), dict):
            self.summary = self.run["summary"]
        robot_hint, controller_hint = deploy_hints(self.run)
        self.robot_file = find_config("robots", self.summary.get("robot"), robot_hint)
        self.controller_file = find_config("controllers", self.summary.get("controller"),
                                           controller_hint)
        self.torque_limits = self._torque_limits()
        self.antibacklash = self._antibacklash()

    def get(self, key, default="?"):
        v = self.summary.get(key)
        return default if v is None else v

    def _torque_limits(self):
        if not self.robot_file:
            name = self.summary.get("robot")
            say("warning: " + (f"no robot description {name!r} under config/robots" if name
                               else "no robot name (summary.json)") + ": no torque limit lines")
            return None
        doc = read_yaml(self.robot_file)
        if not doc or not isinstance(doc.get("arms"), list):
            return None
        defaults = doc.get("arm_defaults") or {}
        limits = []
        for arm in doc["arms"]:
            arm = arm if isinstance(arm, dict) else {}
            v = arm.get("torque_limit", defaults.get("torque_limit"))
            limits.append(float(v) if isinstance(v, (int, float)) else None)
        if len(limits) != self.log.m or any(v is None for v in limits):
            say(f"warning: {self.robot_file}: {len(limits)} arms with torque limits, the log "
                f"{self.log.m} drives: no torque limit lines")
            return None
        return limits

    def _antibacklash(self):
        """(signs, tau_min) when the run used the antibacklash condition, else None."""
        on = self.summary.get("antibacklash")
        doc = read_yaml(self.controller_file) if self.controller_file else None
        alloc = (doc or {}).get("allocation") or {}
        if on is None:
            on = bool(alloc.get("antibacklash", False))
        if not on:
            return None
        signs, tau_min = alloc.get("signs"), alloc.get("tau_min")
        if (not isinstance(signs, list) or len(signs) != self.log.m
                or not isinstance(tau_min, (int, float))):
            say(f"warning: antibacklash is on but {self.controller_file or 'no controller config'}"
                " gives no signs/tau_min for every drive: no margin lines")
            return None
        return [1 if s > 0 else -1 for s in signs], float(tau_min)

    def title(self, what):
        s = self.summary
        line1 = f"{what} — run {self.name}"
        line2 = (f"robot {self.get('robot')} · controller {self.get('controller')} · design "
                 f"{self.get('design')} · solver {self.get('solver')} · trajectory "
                 f"{self.get('trajectory')}")
        ab = s.get("antibacklash")
        line3 = (f"N = {self.get('horizon')} · λ = {sci(s.get('lambda'))} · smoothing "
                 f"{sci(s.get('smoothing'))} · Ts = {sci(s.get('Ts'))} s · plant "
                 f"{self.get('plant')} · timing {self.get('timing')} · antibacklash "
                 f"{'?' if ab is None else ('on' if ab else 'off')}")
        return f"{line1}\n{line2}\n{line3}"

    def settings_line(self):
        return self.title("x").split("\n", 1)[1].replace("\n", " · ")


# --- figures --------------------------------------------------------------------------------

COLORS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
          "tab:pink", "tab:gray", "tab:olive", "tab:cyan"]


def new_figure(run, what, rows=1, cols=1, height=6.5, **kw):
    fig, axes = plt.subplots(rows, cols, figsize=(WIDTH_IN, height), squeeze=False,
                             layout="constrained", **kw)
    fig.suptitle(run.title(what))
    return fig, axes


def mark_bad(ax, t, idx, label, color="red"):
    """A rug of ticks at the bottom of ax for the samples idx."""
    if len(idx) == 0:
        return
    ax.plot(t[idx], np.zeros(len(idx)), "|", color=color, markersize=14, mew=1.5,
            transform=ax.get_xaxis_transform(), clip_on=False,
            label=f"{label} ({len(idx)} samples)")


def planar_error(log):
    return np.hypot(log.true[:, 0] - log.ref[:, 0], log.true[:, 1] - log.ref[:, 1])


def orientation_error(log):
    d = log.true[:, 2] - log.ref[:, 2]
    return (d + np.pi) % (2 * np.pi) - np.pi


def fig_path(run):
    log = run.log
    fig, axes = new_figure(run, "Path in the plane", height=8.0)
    ax = axes[0, 0]
    mm = 1e3
    ax.plot(log.ref[:, 0] * mm, log.ref[:, 1] * mm, "--", color="black", lw=2.2,
            label="reference (planned)", zorder=2)
    err = planar_error(log)
    has_true = np.any(np.isfinite(log.true[:, 0]))
    if has_true:
        e_max = np.nanmax(err)
        unit, scale = auto_unit(e_max, LENGTH_UNITS)
        ax.plot(log.true[:, 0] * mm, log.true[:, 1] * mm, "-", color="tab:blue", lw=1.4,
                label=f"actual (plant); max deviation {fmt(e_max * scale)} {unit}", zorder=3)
    first = np.flatnonzero(np.isfinite(log.ref[:, 0]))
    i0, i1 = first[0], first[-1]
    ax.plot(log.ref[i0, 0] * mm, log.ref[i0, 1] * mm, "o", color="tab:green", ms=11,
            mfc="none", mew=2.5, label=f"start (t = {log.t[i0]:g} s)", zorder=4)
    ax.plot(log.ref[i1, 0] * mm, log.ref[i1, 1] * mm, "s", color="tab:red", ms=9,
            mfc="none", mew=2.5, label=f"end (t = {log.t[i1]:g} s)", zorder=4)
    if log.n == 3 and np.any(np.isfinite(log.ref[:, 2])):
        # Orientation of the platform along the path: arrows at about 15 instants.
        span = np.nanmax(np.ptp(log.ref[:, :2], axis=0)) * mm
        idx = np.unique(np.linspace(i0, i1, 16).astype(int))
        phi = log.ref[idx, 2]
        ax.quiver(log.ref[idx, 0] * mm, log.ref[idx, 1] * mm, np.cos(phi), np.sin(phi),
                  angles="xy", scale_units="xy", scale=1.0 / (0.08 * max(span, 1e-9)),
                  width=0.003, color="tab:gray", zorder=1,
                  label="platform orientation φ_ref (x axis of the platform)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    cap = ("Reference (dashed) and actual path of the platform in the plane, x and y in mm, "
           "equal axes; start ○, end □")
    if log.n == 3:
        cap += "; grey arrows: the planned orientation φ"
    return fig, cap + "."


def fig_tracking_error(run):
    log = run.log
    err = planar_error(log)
    if not np.any(np.isfinite(err)):
        raise Skip("the log has no actual pose (true_*): no tracking error")
    rows = 2 if log.n == 3 else 1
    fig, axes = new_figure(run, "Tracking error", rows=rows, height=6.5 if rows == 2 else 5.0,
                           sharex=True)
    ax = axes[0, 0]
    e_max = float(np.nanmax(err))
    e_rms = float(np.sqrt(np.nanmean(err ** 2)))
    unit, scale = auto_unit(e_max, LENGTH_UNITS)
    ax.plot(log.t, err * scale, color="tab:blue",
            label=f"|p_true − p_ref|: max {fmt(e_max * scale)} {unit}, "
                  f"RMS {fmt(e_rms * scale)} {unit}")
    ax.axhline(e_rms * scale, color="tab:blue", ls=":", lw=1.2, label="RMS")
    mark_bad(ax, log.t, log.bad_samples("controller"), log.bad_label("controller"))
    ax.set_ylabel(f"position error [{unit}]")
    ax.set_ylim(bottom=0)
    ax.set_title("position error in the plane (x, y)")
    ax.legend(loc="best", framealpha=0.9)
    cap = (f"Tracking error |p_true − p_ref| in the plane over time, in {unit}; max "
           f"{fmt(e_max * scale)} {unit}, RMS {fmt(e_rms * scale)} {unit}")
    if rows == 2:
        ax = axes[1, 0]
        oe = orientation_error(log)
        o_max = float(np.nanmax(np.abs(oe))) if np.any(np.isfinite(oe)) else float("nan")
        o_rms = float(np.sqrt(np.nanmean(oe ** 2))) if np.any(np.isfinite(oe)) else float("nan")
        ounit, oscale = auto_unit(o_max, ANGLE_UNITS)
        ax.plot(log.t, oe * oscale, color="tab:purple",
                label=f"φ_true − φ_ref: max |·| {fmt(o_max * oscale)} {ounit}, "
                      f"RMS {fmt(o_rms * oscale)} {ounit}")
        ax.axhline(0.0, color="black", lw=0.8)
        ax.set_ylabel(f"orientation error [{ounit}]")
        ax.set_title("orientation error of the platform (φ)")
        ax.legend(loc="best", framealpha=0.9)
        cap += f"; below, the orientation error φ_true − φ_ref in {ounit} (max {fmt(o_max * oscale)})"
    axes[-1, 0].set_xlabel("t [s]")
    return fig, cap + "."


# As summary.json counts them (components/run/run_log.hpp kSignChangeDeadband): a change
# counts only where both torques exceed this share of the drive's peak |tau|.
SIGN_CHANGE_DEADBAND = 1e-4


def sign_changes(u):
    u = np.asarray(u, dtype=float)
    finite = u[np.isfinite(u)]
    band = SIGN_CHANGE_DEADBAND * (float(np.max(np.abs(finite))) if finite.size else 0.0)
    s = np.where(np.abs(u) > band, np.sign(u), 0.0)
    return int(np.sum((s[1:] != 0) & (s[:-1] != 0) & (s[1:] != s[:-1])))


def fig_torques(run):
    log = run.log
    fig, axes = new_figure(run, "Drive torques", rows=2, height=8.5, sharex=True,
                           gridspec_kw={"height_ratios": [3, 2]})
    ax = axes[0, 0]
    ab = run.antibacklash
    data_max = float(np.nanmax(np.abs(log.tau))) if np.any(np.isfinite(log.tau)) else 0.0
    lo_view, hi_view = -data_max, data_max
    if ab:
        signs, tau_min = ab
        ax.axhspan(-tau_min, tau_min, color="gold", alpha=0.22, lw=0,
                   label=f"antibacklash band |τ| < τ_min = {fmt(tau_min)} N m")
        pos = [str(i + 1) for i, s in enumerate(signs) if s > 0]
        neg = [str(i + 1) for i, s in enumerate(signs) if s < 0]
        if pos:
            ax.axhline(tau_min, color="darkgoldenrod", ls=":", lw=1.8,
                       label=f"margin +τ_min: drive{'s' if len(pos) > 1 else ''} "
                             f"{', '.join(pos)} stay above")
        if neg:
            ax.axhline(-tau_min, color="darkgoldenrod", ls="-.", lw=1.8,
                       label=f"margin −τ_min: drive{'s' if len(neg) > 1 else ''} "
                             f"{', '.join(neg)} stay below")
        lo_view, hi_view = min(lo_view, -tau_min), max(hi_view, tau_min)
    for i in range(log.m):
        label = f"drive {i + 1}"
        if ab:
            label += f" (sign {'+' if ab[0][i] > 0 else '−'})"
        label += f": max |τ| {fmt(np.nanmax(np.abs(log.tau[:, i])))} N m, " \
                 f"{sign_changes(log.tau[:, i])} sign changes (deadband " \
                 f"{SIGN_CHANGE_DEADBAND:g} of peak)"
        ax.plot(log.t, log.tau[:, i], color=COLORS[i % len(COLORS)], label=label, zorder=3)
    limits = run.torque_limits
    off_scale = False
    if limits:
        lim_max = max(limits)
        off_scale = lim_max > 3.0 * max(data_max, 1e-12)
        note = " (off scale: torques are far below)" if off_scale else ""
        if len(set(limits)) == 1:
            for sgn in (1, -1):
                ax.axhline(sgn * limits[0], color="black", ls="--", lw=1.5,
                           label=f"torque limits ±{fmt(limits[0])} N m{note}" if sgn > 0 else None)
        else:
            for i, L in enumerate(limits):
                for sgn in (1, -1):
                    ax.axhline(sgn * L, color=COLORS[i % len(COLORS)], ls="--", lw=1.2,
                               label=f"limit drive {i + 1} ±{fmt(L)} N m{note}" if sgn > 0
                               else None)
        if not off_scale:
            lo_view, hi_view = min(lo_view, -lim_max), max(hi_view, lim_max)
    pad = 0.08 * max(hi_view - lo_view, 1e-12)
    ax.set_ylim(lo_view - pad, hi_view + pad)
    mark_bad(ax, log.t, log.bad_samples("allocation"), log.bad_label("allocation"))
    ax.set_ylabel("torque τ [N m]")
    ax.set_title("torque of each drive" + (" with the antibacklash condition" if ab else ""))
    # Drives in the first column, limits and margins in the second.
    handles, labels = ax.get_legend_handles_labels()
    first = [j for j, lab in enumerate(labels) if lab.startswith("drive ")]
    order = first + [j for j in range(len(labels)) if j not in first]
    ax.legend([handles[j] for j in order], [labels[j] for j in order], loc="upper center",
              bbox_to_anchor=(0.5, -0.03), ncol=2, borderaxespad=0.0, frameon=False)

    ax = axes[1, 0]
    du = np.abs(np.diff(log.tau, axis=0))
    for i in range(log.m):
        ax.plot(log.t[1:], du[:, i], color=COLORS[i % len(COLORS)], lw=1.0, alpha=0.85,
                label=f"drive {i + 1}: max {fmt(np.nanmax(du[:, i]))} N m")
    du_max = float(np.nanmax(du)) if np.any(np.isfinite(du)) else 0.0
    ax.set_ylim(0, 1.3 * du_max if du_max > 0 else 1.0)   # room for the legend
    ax.set_ylabel("|Δτ| per sample [N m]")
    ax.set_xlabel("t [s]")
    ax.set_title(f"torque increments |τ(k) − τ(k−1)| (smoothing {sci(run.summary.get('smoothing'))})")
    ax.legend(loc="upper right", ncol=min(log.m, 4), fontsize=9.5, framealpha=0.9)
    cap = "Torque of each drive over time (N m)"
    if limits:
        cap += (", torque limits dashed" + (" (off the plotted range)" if off_scale else ""))
    if ab:
        cap += (f", antibacklash band |τ| < τ_min = {fmt(ab[1])} N m with each drive's sign "
                "(as the paper's Fig. 3b)")
    cap += "; below, the torque increments |Δτ| per sample (smoothing, as Fig. 4)."
    return fig, cap


def fig_generalized_forces(run):
    log = run.log
    rows = 2 if log.n == 3 else 1
    fig, axes = new_figure(run, "Generalized forces FM", rows=rows,
                           height=6.5 if rows == 2 else 5.0, sharex=True)
    ax = axes[0, 0]
    ax.plot(log.t, log.fm[:, 0], color="tab:blue", label="F_x")
    ax.plot(log.t, log.fm[:, 1], color="tab:orange", label="F_y")
    ax.set_ylabel("force [N]")
    ax.set_title("forces on the platform (first subvector u(k) = FM of the GPC inputs)")
    ax.legend(loc="best", framealpha=0.9)
    if rows == 2:
        ax = axes[1, 0]
        ax.plot(log.t, log.fm[:, 2], color="tab:purple", label="M (about z)")
        ax.set_ylabel("moment [N m]")
        ax.set_title("moment on the platform")
        ax.legend(loc="best", framealpha=0.9)
    axes[-1, 0].set_xlabel("t [s]")
    design = run.summary.get("design")
    cap = "Generalized forces FM over time: F_x, F_y in N" + (", M in N m" if rows == 2 else "")
    if design == "direct":
        cap += " (direct design: FM as logged by the controller)"
    return fig, cap + "."


def fig_sqrt_j(run):
    log = run.log
    v = log.sqrt_j
    good = np.isfinite(v) & (v > 0)
    if not np.any(good):
        raise Skip("sqrt_j has no positive finite values: nothing for a log scale")
    fig, axes = new_figure(run, "Square root of the criterion J", height=5.0)
    ax = axes[0, 0]
    y = np.where(good, v, np.nan)
    ax.semilogy(log.t, y, color="tab:blue",
                label=f"√J: max {fmt(np.nanmax(y))} m, median {fmt(np.nanmedian(y))} m")
    n_bad = int(np.sum(~good))
    if n_bad:
        ax.plot([], [], " ", label=f"{n_bad} samples without a positive value (not drawn)")
    mark_bad(ax, log.t, log.bad_samples("controller"), log.bad_label("controller"))
    ax.set_ylabel("√J of (9) [m]")
    ax.set_xlabel("t [s]")
    ax.set_title("J = |x̂ − w|² + λ|u|² + μ|Δu|² over the horizon (pose in m and rad)")
    ax.legend(loc="best", framealpha=0.9)
    return fig, ("√J of the criterion (9) over time, log scale (|c_z| of (16) for the square-root "
                 "solver; pose errors in m and rad, so it reads as metres).")


# -- latency

PCT_KEY = re.compile(r"^(p\d+([._]\d+)?|max|min|mean|median|avg)(_us)?$")  # p99_9_us: p99.9


def percentile_dicts(obj, path=""):
    """Every dict in obj that looks like {p50_us: .., p99_us: .., max_us: ..}, with its key path."""
    found = []
    if isinstance(obj, dict):
        vals = {k: v for k, v in obj.items() if isinstance(k, str) and PCT_KEY.match(k)
                and isinstance(v, (int, float)) and not isinstance(v, bool)}
        if len(vals) >= 2:
            found.append((path, {k[:-3].replace("_", ".") if k.endswith("_us") else k: float(v)
                                 for k, v in vals.items()}))
        for k, v in obj.items():
            if k == "summary":
                continue
            found += percentile_dicts(v, f"{path}.{k}" if path else str(k))
    return found


def counters(obj, words, path=""):
    """Entries whose key contains one of words (numbers, flags; dicts of numbers as one entry)."""
    out = []
    if isinstance(obj, dict):
        for k, v in obj.items():
            if k == "summary":
                continue
            p = f"{path}.{k}" if path else str(k)
            hit = any(w in str(k).lower() for w in words)
            if isinstance(v, dict):
                nums = {str(a): b for a, b in v.items()
                        if isinstance(b, (int, float)) and not isinstance(b, bool)}
                if hit and nums:
                    out.append((p, nums))
                else:
                    out += counters(v, words, p)
            elif isinstance(v, bool):
                if hit:
                    out.append((p, "yes" if v else "no"))
            elif isinstance(v, (int, float)) and hit:
                out.append((p, v))
    return out


def describe_counter(path, value):
    name = path.replace("_", " ")
    if isinstance(value, dict):
        nonzero = [f"{k} {fmt(float(v))}" for k, v in sorted(value.items()) if v]
        if not nonzero:
            return f"{name}: 0"
        rest = " (others 0)" if len(nonzero) < len(value) else ""
        return f"{name}: {', '.join(nonzero)}{rest}"
    if isinstance(value, float):
        value = fmt(value) if not value.is_integer() else int(value)
    return f"{name}: {value}"


def read_latency_csv(path):
    if not os.path.exists(path):
        return None
    try:
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        say(f"warning: {path}: ignored: {e}")
        return None
    if len(rows) < 2:
        say(f"warning: {path}: no samples: ignored")
        return None
    header = [h.strip() for h in rows[0]]
    lat_cols = [i for i, h in enumerate(header) if "latency" in h.lower()]
    if not lat_cols:
        say(f"warning: {path}: no latency column (expected k,latency_us): ignored")
        return None
    c = lat_cols[0]
    name = header[c].lower()
    scale = 1e-3 if name.endswith("_ns") else (1e3 if name.endswith("_ms") else 1.0)
    kc = header.index("k") if "k" in header else None
    ks, lat = [], []
    for r in rows[1:]:
        try:
            v = float(r[c]) * scale
            k = float(r[kc]) if kc is not None else float(len(ks))
        except (ValueError, IndexError):
            continue
        if math.isfinite(v):
            ks.append(k)
            lat.append(v)
    if not lat:
        say(f"warning: {path}: no numeric latency values: ignored")
        return None
    return np.array(ks), np.array(lat), header[c]


def latency_sources(run):
    """(percentile statistics [(label, {stat: us})], counters [(path, value)]) of the run."""
    stats = [(p, d) for p, d in percentile_dicts(run.run or {})]
    component_docs = []
    for path in sorted(glob.glob(os.path.join(run.dir, "*.json"))):
        base = os.path.basename(path)
        if base in ("run.json", "summary.json"):
            continue
        doc = read_json(path)
        if isinstance(doc, dict):
            component_docs.append((base[:-5], doc))
            stats += [(f"{base[:-5]}: {p}", d) for p, d in percentile_dicts(doc)]
    unique, seen = [], set()
    for label, d in stats:   # run.json repeats the plant's loop_latency: keep the first
        key = tuple(sorted(d.items()))
        if key not in seen:
            seen.add(key)
            unique.append((label, d))
    words = ("deadline", "stale", "watchdog_tripped", "dropped")
    misc = counters(run.run, words) if run.run else []
    if not any("deadline" in p for p, _ in misc):
        for name, doc in component_docs:
            misc += [(f"{name}: {p}", v) for p, v in counters(doc, ("deadline",))]
    return unique, misc


def fig_latency(run):
    per_sample = read_latency_csv(os.path.join(run.dir, "latency.csv"))
    if run.run is None and per_sample is None:
        raise Skip("no run.json and no latency.csv: not a DDS (realtime) run; the offline "
                   "step times are in timing.json")
    stats, misc = latency_sources(run)
    if per_sample is None and not stats:
        said = "; ".join(describe_counter(p, v) for p, v in misc)
        raise Skip("run.json has no latency statistics (p50/p99/max) and there is no "
                   "latency.csv" + (f"; run.json reports {said}" if said else ""))
    ts = run.summary.get("Ts") or (run.run or {}).get("Ts")
    deadline_us = float(ts) * 1e6 if isinstance(ts, (int, float)) and ts > 0 else None
    deadline_label = f"deadline Ts = {fmt(deadline_us / 1e3)} ms" if deadline_us else None

    rows = 2 if (per_sample is not None and stats) else 1
    fig = plt.figure(figsize=(WIDTH_IN, 9.0 if rows == 2 else 5.8), layout="constrained")
    fig.suptitle(run.title("Loop latency and deadlines"))
    gs = fig.add_gridspec(rows, 2, width_ratios=[3, 1.25])
    facts = []
    if run.run is not None:
        done = run.run.get("completed")
        if done is not None:
            fail = run.run.get("failure") or {}
            facts.append("run completed" if done else
                         f"run FAILED: {fail.get('process', '?')}: {fail.get('reason', '?')}")
        if isinstance(run.run.get("rows"), (int, float)):
            facts.append(f"samples recorded: {run.run['rows']}")
        if isinstance(run.run.get("wall_time_s"), (int, float)):
            facts.append(f"wall time: {fmt(run.run['wall_time_s'])} s")
    facts += [describe_counter(p, v) for p, v in misc]
    late = None
    ax_b = None
    legend_handles = []

    if per_sample is not None:
        ks, lat, colname = per_sample
        ax_t = fig.add_subplot(gs[0, 0])
        ax_h = fig.add_subplot(gs[0, 1], sharey=ax_t)
        late = int(np.sum(lat > deadline_us)) if deadline_us else None
        p50, p99 = np.percentile(lat, 50), np.percentile(lat, 99)
        ax_t.plot(ks, lat, ".", ms=3, color="tab:blue",
                  label=f"{colname}: p50 {us(p50)} µs, p99 {us(p99)} µs, max {us(lat.max())} µs")
        logy = lat.min() > 0 and lat.max() / lat.min() > 100
        if deadline_us:
            ax_t.axhline(deadline_us, color="tab:red", ls="--", lw=1.5,
                         label=f"{deadline_label}: {late} samples later")
            over = lat > deadline_us
            if np.any(over):
                ax_t.plot(ks[over], lat[over], "o", ms=7, mfc="none", mew=1.5, color="tab:red",
                          label="later than Ts")
        top = max(lat.max(), deadline_us or 0.0)
        if logy:
            ax_t.set_yscale("log")
            ax_t.set_ylim(lat.min() / 1.5, top * 6.0)      # room for the legend
        else:
            ax_t.set_ylim(0.0, top * 1.35)
        ax_t.set_xlabel("sample k [-]")
        ax_t.set_ylabel("latency [µs]")
        ax_t.set_title("per-sample latency (latency.csv)")
        ax_t.legend(loc="upper left", framealpha=0.9)
        bins = (np.geomspace(lat.min(), lat.max(), 50) if logy else 50)
        ax_h.hist(lat, bins=bins, orientation="horizontal", color="tab:blue", alpha=0.8)
        for q, value, ls in ((50, p50, "-"), (99, p99, "--")):
            ax_h.axhline(value, color="black", ls=ls, lw=1.2, label=f"p{q} {us(value)} µs")
        if deadline_us:
            ax_h.axhline(deadline_us, color="tab:red", ls="--", lw=1.5)
        ax_h.set_xscale("log")
        ax_h.set_xlabel("samples [count]")
        ax_h.set_ylabel("latency [µs]")
        ax_h.set_title("histogram")
        ax_h.legend(loc="upper right", framealpha=0.9)
        if late is not None:
            facts.append(f"samples later than Ts (latency.csv): {late}")
        if stats:
            ax_b = fig.add_subplot(gs[1, 0])
            ax_f = fig.add_subplot(gs[1, 1])
        else:
            ax_f = None
            ax_t.text(0.99, 0.98, "\n".join(facts), transform=ax_t.transAxes, ha="right",
                      va="top", fontsize=10, zorder=10,
                      bbox={"boxstyle": "round", "fc": "white", "ec": "0.6", "alpha": 0.9})
    else:
        ax_b = fig.add_subplot(gs[0, 0])
        ax_f = fig.add_subplot(gs[0, 1])

    if ax_b is not None:
        order = ("min", "p50", "median", "mean", "avg", "p90", "p95", "p99", "p99.9", "max")
        keys = [k for k in order if any(k in d for _, d in stats)]
        keys += sorted({k for _, d in stats for k in d} - set(keys))
        height = 0.8 / max(len(keys), 1)
        values = [d[k] for _, d in stats for k in keys if k in d and d[k] > 0]
        logx = bool(values) and max(values) / max(min(values), 1e-12) > 30
        for j, key in enumerate(keys):
            ys, xs = [], []
            for i, (_, d) in enumerate(stats):
                if key in d and d[key] > 0:
                    ys.append(i + (j - (len(keys) - 1) / 2) * height)
                    xs.append(d[key])
            bars = ax_b.barh(ys, xs, height=height * 0.92, color=COLORS[j % len(COLORS)],
                             label=f"{key} [µs]")
            legend_handles.append(bars)
            for y, x in zip(ys, xs):
                ax_b.text(x, y, f" {x:.0f}", va="center", ha="left", fontsize=10)
        ax_b.set_yticks(range(len(stats)))
        ax_b.set_yticklabels([label.replace("_", " ") for label, _ in stats])
        ax_b.pgpc_categorical = True
        ax_b.set_ylim(len(stats) - 0.5, -0.5)
        if logx:
            ax_b.set_xscale("log")
        top = max(values + ([deadline_us] if deadline_us else [])) if values else 1.0
        ax_b.set_xlim(right=top * (3.0 if logx else 1.15))
        if deadline_us:
            legend_handles.append(ax_b.axvline(deadline_us, color="tab:red", ls="--", lw=1.5,
                                               label=deadline_label))
        ax_b.set_xlabel("time [µs]" + (", log scale" if logx else ""))
        ax_b.set_title("latency and step-time statistics (run.json, components' *.json)")
    if ax_f is not None:
        ax_f.axis("off")
        ax_f.text(0.0, 1.0, "\n".join(facts) if facts else "no counters in run.json",
                  transform=ax_f.transAxes, ha="left", va="top", fontsize=10, wrap=True)
        if legend_handles:
            ax_f.legend(handles=legend_handles, loc="lower left", frameon=False,
                        title="statistic")

    misses = [v for p, v in misc if "deadline" in p and isinstance(v, (int, float))]
    parts = []
    if per_sample is not None:
        parts.append("loop latency per sample (latency.csv) with its histogram")
    if stats:
        parts.append("the latency and step-time statistics (p50, p99, max) of run.json and "
                     "the components' stats files")
    cap = " and ".join(parts)
    cap = cap[0].upper() + cap[1:]
    if deadline_us:
        cap += f", against the deadline Ts = {fmt(deadline_us / 1e3)} ms"
    if misses:
        cap += f"; deadline misses: {int(sum(misses))}"
    elif late is not None:
        cap += f"; {late} samples later than Ts"
    return fig, cap + "."


def fig_kinematics(run):
    log = run.log
    cols = 2 if log.n == 3 else 1
    fig, axes = new_figure(run, "Planned trajectory: position, velocity, acceleration", rows=3,
                           cols=cols, height=9.0, sharex=True)
    t = log.t
    vel = np.column_stack([np.gradient(log.ref[:, i], t) for i in range(log.n)])
    acc = np.column_stack([np.gradient(vel[:, i], t) for i in range(log.n)])
    mm = 1e3
    names = ("x", "y")
    for row, (data, unit, what) in enumerate(((log.ref, "mm", "position"),
                                              (vel, "mm/s", "velocity"),
                                              (acc, "mm/s²", "acceleration"))):
        ax = axes[row, 0]
        for i in range(2):
            ax.plot(t, data[:, i] * mm, color=COLORS[i], label=names[i])
        if row > 0:
            ax.plot(t, np.hypot(data[:, 0], data[:, 1]) * mm, color="black", ls=":", lw=1.3,
                    label="|·| in the plane")
        ax.set_ylabel(f"{what} [{unit}]")
        ax.legend(loc="best", ncol=3, fontsize=9.5, framealpha=0.85)
        if row == 0:
            ax.set_title("translation x, y")
    if cols == 2:
        phi_max = float(np.nanmax(np.abs(log.ref[:, 2]))) if np.any(np.isfinite(log.ref[:, 2])) \
            else 0.0
        unit, scale = ("mrad", 1e3) if phi_max < 1.0 else ("rad", 1.0)
        for row, (data, u, what) in enumerate(((log.ref, unit, "φ"),
                                               (vel, f"{unit}/s", "dφ/dt"),
                                               (acc, f"{unit}/s²", "d²φ/dt²"))):
            ax = axes[row, 1]
            ax.plot(t, data[:, 2] * scale, color="tab:purple", label=what)
            ax.set_ylabel(f"{what} [{u}]")
            ax.legend(loc="best", fontsize=9.5, framealpha=0.85)
            if row == 0:
                ax.set_title("orientation φ")
    for c in range(cols):
        axes[-1, c].set_xlabel("t [s]")
    fig.supxlabel("velocity and acceleration: finite differences of ref_* over t "
                  "(numpy.gradient, second-order central differences)", fontsize=10,
                  style="italic")
    return fig, ("The planned trajectory with its kinematic characteristics (as the paper's "
                 "Fig. 2): reference position, velocity and acceleration per coordinate over "
                 "time; velocity and acceleration are finite differences of ref_* over t "
                 "(numpy.gradient), not the planner's analytic values.")


FIGURES = [
    ("path", "Path in the plane", fig_path),
    ("tracking_error", "Tracking error", fig_tracking_error),
    ("torques", "Drive torques", fig_torques),
    ("generalized_forces", "Generalized forces FM", fig_generalized_forces),
    ("sqrt_j", "Square root of the criterion", fig_sqrt_j),
    ("latency", "Loop latency", fig_latency),
    ("kinematics", "Planned trajectory kinematics", fig_kinematics),
]


# --- output ---------------------------------------------------------------------------------

def save(fig, out_dir, stem, formats):
    written = []
    for ext in formats:
        path = os.path.join(out_dir, f"{stem}.{ext}")
        if ext == "png":
            meta = {"Software": None}
        elif ext == "svg":
            meta = {"Date": None, "Creator": None, "Format": None, "Type": None}
        else:
            meta = {}
        fig.savefig(path, dpi=DPI, metadata=meta)
        written.append(path)
    return written


def check_units(fig, stem):
    """Every y label names a unit in [..], and so does at least one x label."""
    problems = []
    xlabels = []
    for ax in fig.get_axes():
        if not ax.get_visible() or not ax.axison:
            continue
        yl = ax.get_ylabel()
        if not getattr(ax, "pgpc_categorical", False) and not re.search(r"\[.+\]", yl):
            problems.append(f"{stem}: y label {yl!r} has no unit")
        if ax.get_xlabel():
            xlabels.append(ax.get_xlabel())
    if not any(re.search(r"\[.+\]", x) for x in xlabels):
        problems.append(f"{stem}: no x label with a unit")
    return problems


def check_file(path):
    if not os.path.isfile(path) or os.path.getsize(path) == 0:
        return f"{path}: not written or empty"
    try:
        if path.endswith(".png"):
            import matplotlib.image as mpimg
            img = mpimg.imread(path)
            if img.shape[1] < 800 or img.shape[0] < 300:
                return f"{path}: only {img.shape[1]} x {img.shape[0]} pixels"
        elif path.endswith(".svg"):
            import xml.etree.ElementTree as ET
            ET.parse(path)
    except Exception as e:  # noqa: BLE001  (any decoding failure is a failed check)
        return f"{path}: cannot be read back: {e}"
    return None


def write_index(run, out_dir, done, skipped):
    s = run.summary
    lines = [f"# Figures of run `{run.name}`", ""]
    lines.append(f"Settings: {run.settings_line()}.")
    lines.append("")
    if s:
        facts = []
        if isinstance(s.get("max_tracking_error_m"), (int, float)):
            unit, scale = auto_unit(s["max_tracking_error_m"], LENGTH_UNITS)
            facts.append(f"max tracking error {fmt(s['max_tracking_error_m'] * scale)} {unit}")
            if isinstance(s.get("rms_tracking_error_m"), (int, float)):
                facts.append(f"RMS {fmt(s['rms_tracking_error_m'] * scale)} {unit}")
        if isinstance(s.get("max_abs_torque_Nm"), (int, float)):
            facts.append(f"max |torque| {fmt(s['max_abs_torque_Nm'])} N m")
        if isinstance(s.get("torque_sign_changes"), (int, float)):
            facts.append(f"{s['torque_sign_changes']} torque sign changes")
        if isinstance(s.get("samples"), (int, float)):
            facts.append(f"{s['samples']} samples")
        if facts:
            lines += [f"Summary: {', '.join(facts)}.", ""]
    for stem, title, caption, files in done:
        others = [os.path.basename(f) for f in files if not f.endswith(".png")]
        lines.append(f"## {title}")
        lines.append("")
        png = [os.path.basename(f) for f in files if f.endswith(".png")]
        if png:
            lines.append(f"![{title}]({png[0]})")
            lines.append("")
        extra = f" ({', '.join(f'[{o}]({o})' for o in others)})" if others else ""
        lines.append(f"{caption}{extra}")
        lines.append("")
    if skipped:
        lines.append("## Not drawn")
        lines.append("")
        for stem, reason in skipped:
            lines.append(f"- {stem}: {reason}")
        lines.append("")
    path = os.path.join(out_dir, "index.md")
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(lines))
    return path


def main(argv):
    parser = argparse.ArgumentParser(
        prog="deploy/plot.py", description="Figures of one pgpc run (results/<run>/).")
    parser.add_argument("run_dir", metavar="RUN_DIR", help="a run's directory (with log.csv)")
    parser.add_argument("--out", metavar="DIR", help="where to write (default RUN_DIR/plots)")
    parser.add_argument("--format", default="png,svg",
                        help="comma-separated list of png, svg (default png,svg)")
    parser.add_argument("--check", action="store_true",
                        help="re-read and check every written file; list them; 0 when all ok")
    args = parser.parse_args(argv)
    formats = [f.strip().lower() for f in args.format.split(",") if f.strip()]
    bad = [f for f in formats if f not in FORMATS]
    if not formats or bad:
        parser.error(f"--format: {', '.join(bad) or 'empty'}: choose from {', '.join(FORMATS)}")
    formats = [f for f in FORMATS if f in formats]  # fixed order, no duplicates

    import_libraries()
    run = Run(args.run_dir)
    out_dir = args.out or os.path.join(args.run_dir, "plots")
    try:
        os.makedirs(out_dir, exist_ok=True)
    except OSError as e:
        raise PlotError(f"{out_dir}: cannot create: {e.strerror}")

    done, skipped, written, problems = [], [], [], []
    for stem, title, make in FIGURES:
        try:
            fig, caption = make(run)
        except Skip as e:
            skipped.append((stem, str(e)))
            say(f"{stem}: not drawn: {e}")
            for ext in FORMATS:   # a stale figure from an earlier run would mislead
                old = os.path.join(out_dir, f"{stem}.{ext}")
                if os.path.exists(old):
                    os.remove(old)
            continue
        if args.check:
            problems += check_units(fig, stem)
        try:
            files = save(fig, out_dir, stem, formats)
        except OSError as e:
            raise PlotError(f"{out_dir}: cannot write {stem}: {e.strerror or e}")
        finally:
            plt.close(fig)
        done.append((stem, title, caption, files))
        written += files
    written.append(write_index(run, out_dir, done, skipped))

    if args.check:
        problems += [p for p in (check_file(f) for f in written if not f.endswith(".md")) if p]
        for f in written:
            print(f)
        for p in problems:
            say(f"check failed: {p}")
        if problems:
            return 1
        say(f"check ok: {len(written)} files in {out_dir}")
    else:
        say(f"{len(done)} figures ({', '.join(formats)}) and index.md in {out_dir}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except PlotError as e:
        say(f"error: {e}")
        sys.exit(1)
    except KeyboardInterrupt:
        sys.exit(130)
    except Exception as e:  # noqa: BLE001  (never a traceback for the user: say what broke)
        say(f"internal error: {type(e).__name__}: {e} (please report, with the run directory)")
        sys.exit(1)
