"""Run every benchmark in one go: ``python -m benchmarks`` (``make bench``).

Each benchmark measures ours against a baseline in the same run and prints the ratio; the
machines are shared and noisy, so quote ratios, not absolute times.  Benchmarks that start
DDS set ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and their own ROS_DOMAIN_ID themselves.
"""

from __future__ import annotations

import os
import subprocess
import sys

BENCHMARKS = ["bench_model", "bench_bagio", "bench_replay", "bench_node", "bench_fleet"]


def main() -> int:
    """Run each benchmark module in its own interpreter; return non-zero if any failed."""
    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 50))
    failed = []
    only = sys.argv[1:] or BENCHMARKS
    for name in only:
        print(f"=== {name} ===", flush=True)
        rc = subprocess.call([sys.executable, "-m", f"benchmarks.{name}"], env=env)
        if rc:
            failed.append(name)
        print(flush=True)
    if failed:
        print(f"failed: {', '.join(failed)}")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
