#!/usr/bin/env python3
"""tests/benchmark/udp_chain_test.py BIN_DIR: udp_chain's three processes run 200 samples at
Ts = 10 ms (realtime) and write valid JSON. Checks exit codes and the figures' shape and counts
(every sample either answered or missed), never a time (STYLE.md: timing is measured, not
asserted). ctest: UdpChain.RunsThreeProcessesAndWritesValidJson."""

import json
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import loop_floor  # noqa: E402

SAMPLES = 200


def main():
    bin_dir = sys.argv[1] if len(sys.argv) > 1 else os.path.join(loop_floor.ROOT, "build", "bin")
    failures = []
    with tempfile.TemporaryDirectory(prefix="pgpc_udp_chain_test.") as tmp:
        result = loop_floor.run_udp(bin_dir, tmp, SAMPLES, 0.01, spin_us=5.0,
                                    allocator_spin_us=1.0, timeout_s=10.0)
        if result["exit_codes"] != {"owner": 0, "controller": 0, "allocator": 0}:
            failures.append(f"exit codes {result['exit_codes']}")
        docs = {}
        for role in ("owner", "controller", "allocator"):
            path = os.path.join(tmp, f"{role}.json")
            try:
                with open(path, encoding="utf-8") as f:
                    docs[role] = json.load(f)
            except (OSError, ValueError) as e:
                failures.append(f"{role}.json: {e}")
        owner = docs.get("owner", {})
        if owner:
            if owner.get("samples") != SAMPLES:
                failures.append(f"owner.json samples {owner.get('samples')}, not {SAMPLES}")
            if (owner.get("commands", 0) + owner.get("deadline_misses", 0)) != SAMPLES:
                failures.append(f"commands {owner.get('commands')} + deadline_misses "
                                f"{owner.get('deadline_misses')} != {SAMPLES}")
            lat = owner.get("loop_latency") or {}
            for key in loop_floor.PERCENTILES:
                if not isinstance(lat.get(key), (int, float)):
                    failures.append(f"owner.json loop_latency.{key} missing")
            if owner.get("invalid_datagrams") != 0:
                failures.append(f"invalid datagrams {owner.get('invalid_datagrams')}")
        for role in ("controller", "allocator"):
            doc = docs.get(role, {})
            if doc and doc.get("handled", 0) > SAMPLES:
                failures.append(f"{role} handled {doc.get('handled')} > {SAMPLES}")
    if failures:
        print("udp_chain_test: " + "; ".join(failures), file=sys.stderr)
        for role in ("owner", "controller", "allocator"):
            if f"{role}_log" in result:
                print(f"--- {role}.log\n{result[role + '_log']}", file=sys.stderr)
        return 1
    print(f"udp_chain_test: {SAMPLES} samples, exit 0, valid JSON")
    return 0


if __name__ == "__main__":
    sys.exit(main())
