#!/usr/bin/python3
"""The systemd units of deploy/run install-units (deploy/units.py), for the sim, the hardware and
the discovery-server deployments: `systemd-analyze verify` accepts them, and their content matches the deploy file
(one service per process with the deploy file's arguments, the target binding every service,
nothing restarting on its own, the clock owner started last so that it stops first).

    tests/deploy/units_test.py BIN_DIR
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CLIENTS = ["recorder", "trajectory_planner", "gpc_controller", "drive_allocator"]


def parse(path):
    keys = {}
    for line in open(path, encoding="utf-8"):
        line = line.strip()
        if line and not line.startswith(("#", "[")) and "=" in line:
            k, v = line.split("=", 1)
            keys.setdefault(k, []).append(v)
    return keys


def check(deploy_file, bin_dir, failures):
    d = json.loads(subprocess.run([os.path.join(bin_dir, "gpc_offline"), "--deploy", deploy_file,
                                   "--print-deploy"], check=True, stdout=subprocess.PIPE, text=True).stdout)
    prefix = tempfile.mkdtemp(prefix="pgpc_units_")
    try:
        results = os.path.join(prefix, "results")
        subprocess.run([sys.executable, os.path.join(ROOT, "deploy", "units.py"), deploy_file,
                        "--prefix", prefix, "--bin", bin_dir, "--results", results, "--cpu-affinity", "1"],
                       check=True, stdout=subprocess.DEVNULL)
        name = d["name"]
        units = sorted(os.listdir(prefix))
        server = d["discovery"]["mode"] == "server" and not d["discovery"]["external"]
        processes = CLIENTS + [d["plant_component"]] + ([d["stand_in_component"]] if d["stand_in_component"] else []) \
            + (["discovery_server"] if server else [])
        expected = sorted([f"pgpc-{name}-{p.replace('_', '-')}.service" for p in processes] + [f"pgpc-{name}.target"])

        def fail(text):
            failures.append(f"{os.path.basename(deploy_file)}: {text}")
        if units != expected:
            fail(f"units {units}, expected {expected}")
            return
        r = subprocess.run(["systemd-analyze", "verify"] + [os.path.join(prefix, u) for u in units],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=prefix)
        if r.returncode != 0:
            fail("systemd-analyze verify: " + r.stdout.strip())
        target = parse(os.path.join(prefix, f"pgpc-{name}.target"))
        bound = set(" ".join(target.get("BindsTo", [])).split())
        for p in processes:
            unit = f"pgpc-{name}-{p.replace('_', '-')}.service"
            u = parse(os.path.join(prefix, unit))
            if unit not in bound:
                fail(f"the target does not bind {unit}")
            if u.get("PartOf") != [f"pgpc-{name}.target"]:
                fail(f"{unit}: PartOf {u.get('PartOf')}")
            if u.get("Restart") != ["no"]:
                fail(f"{unit}: Restart {u.get('Restart')} (a restart is an operator's act)")
            argv = u.get("ExecStart", [""])[0].split()
            if p == "discovery_server":
                address, _, port = d["discovery"]["server"].rpartition(":")
                want = ["/usr/bin/fastdds", "discovery", "-i", "0", "-l", address, "-p", port]
                if argv != want:
                    fail(f"{unit}: runs {argv}, expected {want}")
                continue
            if argv[0] != os.path.join(bin_dir, p):
                fail(f"{unit}: runs {argv[0]}")
            if server and f"pgpc-{name}-discovery-server.service" not in " ".join(u.get("After", [])).split():
                fail(f"{unit}: does not start after the discovery server")
            if p == d.get("stand_in_component"):
                want = ["--deploy", deploy_file, "--config", d["stand_in_config"], "--out", results]
            else:
                want = ["--deploy", deploy_file, "--domain", str(d["domain_id"]), "--out", results]
            if argv[1:] != want:
                fail(f"{unit}: arguments {argv[1:]}, expected {want}")
            realtime = p in ("plant_simulator", "hardware_bridge", "gpc_controller", "drive_allocator")
            if realtime and (u.get("CPUSchedulingPolicy") != ["fifo"] or u.get("CPUAffinity") != ["1"]
                             or not u.get("LimitMEMLOCK")):
                fail(f"{unit}: realtime settings missing: {u}")
        # The clock owner starts after every other process, so it stops first.
        plant = parse(os.path.join(prefix, f"pgpc-{name}-{d['plant_component'].replace('_', '-')}.service"))
        after = set(" ".join(plant.get("After", [])).split())
        others = {f"pgpc-{name}-{p.replace('_', '-')}.service" for p in processes if p != d["plant_component"]}
        if after != others:
            fail(f"the clock owner starts after {sorted(after)}, expected {sorted(others)}")
    finally:
        shutil.rmtree(prefix, ignore_errors=True)


def main():
    bin_dir = os.path.abspath(sys.argv[1])
    if shutil.which("systemd-analyze") is None:
        print("units_test: systemd-analyze not found (apt-get install systemd)", file=sys.stderr)
        return 1
    failures = []
    deploys = ("deploy/sim.yaml", "deploy/hardware.yaml", "deploy/hosts_server.yaml")
    for deploy in deploys:
        check(os.path.join(ROOT, deploy), bin_dir, failures)
    for f in failures:
        print("units_test: FAILED: " + f, file=sys.stderr)
    print(f"units_test: {len(deploys) - len({f.split(':')[0] for f in failures})} of {len(deploys)} "
          "deployments' units verified")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
