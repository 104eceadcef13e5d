#!/usr/bin/python3
"""Writes systemd units that run one deployment on a robot PC (issue 16):

    deploy/run install-units DEPLOY_FILE [--prefix DIR] [--bin DIR] [--results DIR]
                             [--cpu-affinity LIST] [--user USER]

One service per process (pgpc-<name>-<component>.service) and a target that binds them
(pgpc-<name>.target): `systemctl start pgpc-<name>.target` starts the run; any service that
stops (its end, a fault, a crash) stops the target, and the target stops every other service
(target BindsTo= each service, each service PartOf= the target). Nothing restarts on its own
(Restart=no): restarting a robot that may move is an operator's act.

Stop order: systemd stops units in the reverse of their start order, so the clock owner (the
plant simulator, or the hardware bridge, which disables the drives when it stops) starts last
(After= every other process) and therefore stops first; the drive emulator standing in for a
robot starts before the bridge and stops after it. The bridge's own rule stays what protects a
robot: it disables the drives before it waits for anything.

Realtime settings, for the clock owner and the controller: CPUSchedulingPolicy=fifo with a
priority, LimitMEMLOCK (the processes lock what they need, not everything), and CPUAffinity when
--cpu-affinity is given. Results go to --results (default /var/lib/pgpc/<name>): the recorder's
log.csv and summary.json, and each process's stats file.

With dds.discovery.mode: server (and not external: true) a service runs the Fast DDS Discovery
Server (`fastdds discovery -i 0 -l IP -p PORT`), started before every process and stopped after
them. With DDS Security on, the deployment's security files are made or renewed here
(deploy/security/make_security on security.dir), as the launcher does before each run; run
install-units again to renew them before they expire.

The deploy file is read by the C++ loader (gpc_offline --print-deploy): the units name the
same resolved files every process reads.
"""

import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLIENTS = ["recorder", "trajectory_planner", "gpc_controller", "drive_allocator"]
REALTIME = {"plant_simulator": 80, "hardware_bridge": 80, "gpc_controller": 70, "drive_allocator": 70}


def resolved_deploy(deploy_file, bin_dir):
    tool = os.path.join(bin_dir, "gpc_offline")
    r = subprocess.run([tool, "--deploy", deploy_file, "--print-deploy"], stdout=subprocess.PIPE,
                       stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        raise SystemExit("install-units: bad deploy file: " +
                         (r.stderr.strip().replace("[gpc_offline] ", "") or f"exit {r.returncode}"))
    return json.loads(r.stdout)


def unit_name(name, component):
    return f"pgpc-{name}-{component.replace('_', '-')}.service"


def service(d, component, argv, results, cpus, user, after, target):
    lines = ["[Unit]",
             f"Description=pgpc {d['name']}: {component} ({d['timing']}, Ts = {d['Ts']:g} s)",
             f"PartOf={target}",
             "StartLimitIntervalSec=0"]
    if after:
        lines.append("After=" + " ".join(after))
        lines.append("Requires=" + " ".join(after))
    lines += ["", "[Service]", "Type=exec",
              "ExecStart=" + " ".join(argv),
              "WorkingDirectory=/",
              "Restart=no",
              # SIGTERM first: every process stops cleanly on it (drives disabled, files closed).
              "KillSignal=SIGTERM", "TimeoutStopSec=10", "SendSIGKILL=yes",
              "StandardOutput=journal", "StandardError=journal"]
    if user:
        lines.append(f"User={user}")
    if component in REALTIME:
        lines += ["CPUSchedulingPolicy=fifo", f"CPUSchedulingPriority={REALTIME[component]}",
                  "LimitRTPRIO=99", "LimitMEMLOCK=256M"]
        if cpus:
            lines.append(f"CPUAffinity={cpus}")
    lines += ["", "[Install]", f"WantedBy={target}", ""]
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(prog="deploy/run install-units", description=__doc__.split("\n")[0])
    ap.add_argument("deploy_file")
    ap.add_argument("--prefix", default="/etc/systemd/system", help="where the unit files go")
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "bin"))
    ap.add_argument("--results", help="results folder (default /var/lib/pgpc/<name>)")
    ap.add_argument("--cpu-affinity", help="CPU list for the realtime processes, e.g. 1")
    ap.add_argument("--user", help="the user the processes run as (default root)")
    args = ap.parse_args()

    deploy_file = os.path.abspath(args.deploy_file)
    bin_dir = os.path.abspath(args.bin)
    d = resolved_deploy(deploy_file, bin_dir)
    name = d["name"]
    results = os.path.abspath(args.results or f"/var/lib/pgpc/{name}")
    target = f"pgpc-{name}.target"
    common = ["--deploy", deploy_file, "--domain", str(d["domain_id"]), "--out", results]
    units = {}
    first = []  # what every process starts after (and stops before)
    discovery = d["discovery"]
    if discovery["mode"] == "server" and not discovery["external"]:
        address, _, port = discovery["server"].rpartition(":")
        server = unit_name(name, "discovery_server")
        units[server] = service(d, "discovery_server",
                                ["/usr/bin/fastdds", "discovery", "-i", "0", "-l", address, "-p", port],
                                results, None, args.user, [], target)
        first.append(server)
    if d["security"]["enabled"]:
        r = subprocess.run([os.path.join(ROOT, "deploy", "security", "make_security"),
                            d["security"]["dir"]], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           text=True)
        if r.returncode != 0:
            raise SystemExit(f"install-units: deploy/security/make_security {d['security']['dir']} "
                             f"failed:\n{r.stdout}")
    clients = [unit_name(name, c) for c in CLIENTS]
    for c in CLIENTS:
        units[unit_name(name, c)] = service(d, c, [os.path.join(bin_dir, c)] + common, results,
                                            args.cpu_affinity, args.user, first, target)
    plant_after = first + list(clients)
    if d.get("stand_in_component"):
        s = d["stand_in_component"]
        units[unit_name(name, s)] = service(
            d, s, [os.path.join(bin_dir, s), "--deploy", deploy_file, "--config", d["stand_in_config"],
                   "--out", results], results, args.cpu_affinity, args.user, first, target)
        plant_after.append(unit_name(name, s))
    plant = d["plant_component"]
    units[unit_name(name, plant)] = service(d, plant, [os.path.join(bin_dir, plant)] + common,
                                            results, args.cpu_affinity, args.user, plant_after, target)
    services = list(units)
    units[target] = "\n".join([
        "[Unit]",
        f"Description=pgpc deployment {name} ({deploy_file})",
        # Any service that stops stops the target, and with it (PartOf) every other one.
        "BindsTo=" + " ".join(services),
        "After=" + " ".join(services),
        "", "[Install]", "WantedBy=multi-user.target", ""])

    os.makedirs(args.prefix, exist_ok=True)
    for unit, text in units.items():
        path = os.path.join(args.prefix, unit)
        with open(path + ".part", "w", encoding="utf-8") as f:
            f.write(f"# Written by deploy/run install-units from {deploy_file}; edit the deploy file and\n"
                    f"# run it again instead of editing this file.\n" + text)
        os.replace(path + ".part", path)
    print(f"install-units: {len(units)} units in {args.prefix}: " + ", ".join(units))
    print(f"install-units: results in {results} (create it: mkdir -p {results}); "
          f"start with: systemctl daemon-reload && systemctl start {target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
