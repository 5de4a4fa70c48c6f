"""``liftoff-demo``: the README's main job (orchestration only; the work is the library's)."""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Sequence
from pathlib import Path

from liftoff_model import DEFAULT_PRESET
from liftoff_warning.bagio import list_topics
from liftoff_warning.replay import (
    ReplayError,
    replay_live,
    replay_offline,
    resolve_topic_map,
)
from liftoff_warning.replay.cli import fail as _fail
from liftoff_warning.replay.cli import main as replay_main

DEMO_BAG = "ramp-too-fast-loaded-left.mcap"


def _repo_root() -> Path:
    here = Path(__file__).resolve().parents[2]
    return here if (here / "bags").is_dir() else Path.cwd()


def main(argv: Sequence[str] | None = None) -> int:
    """``liftoff-demo``: the README's main job.

    Replays the bundled drive ``bags/ramp-too-fast-loaded-left.mcap`` (or, if absent, the
    first bag in ``bags/``, saying so) on the default trailer twice: live, through a
    ``liftoff_warning_node`` process started here (``use_sim_time``, played at 4x), and
    offline through the same core; prints the node's summary, checks that both agree level
    for level, and writes ``out/demo-live.mcap``, ``out/demo.mcap`` and ``out/demo.png``.
    ``liftoff-demo --offline`` skips the live part.
    """
    import subprocess
    import tempfile

    args = list(argv or [])
    offline_only = "--offline" in args
    # A demo process and its node: DDS stays on this machine, on a domain of its own.
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 150))
    root = _repo_root()
    bags = root / "bags"
    bag = bags / DEMO_BAG
    if not bag.is_file():
        found = sorted(bags.glob("*.mcap")) if bags.is_dir() else []
        if not found:
            return _fail(
                f"no drive to replay: {bag} not found and {bags}/ has no .mcap (make bags)"
            )
        print(f"liftoff-demo: {DEMO_BAG} not found; replaying {found[0].name} instead")
        bag = found[0]
    out = root / "out"
    out.mkdir(exist_ok=True)
    rc = replay_main([str(bag), "-o", str(out / "demo.mcap"), "--plot", str(out / "demo.png")])
    if offline_only or rc:
        return rc
    print("\nliftoff-demo: the same drive live through liftoff_warning_node (4x, sim time)")
    from liftoff_model import build_table, load_trailer

    tmap = resolve_topic_map(list_topics(bag), None)
    env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
    with tempfile.TemporaryFile() as err:
        node = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "liftoff_warning.node",
                "--ros-args",
                "-p",
                "use_sim_time:=true",
                *tmap.node_remaps(),
            ],
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=err,
        )
        try:
            live = replay_live(bag, tmap, out / "demo-live.mcap", rate=4.0, wait_s=30.0)
        except ReplayError as exc:
            return _fail(str(exc))
        finally:
            node.send_signal(signal.SIGINT)
            try:
                node.wait(timeout=10)
            except subprocess.TimeoutExpired:
                node.kill()
    print(live.text())
    offline = replay_offline(bag, build_table(load_trailer(DEFAULT_PRESET)))
    same = (
        live.series is not None
        and offline.series is not None
        and live.series.levels_by_stamp() == offline.series.levels_by_stamp()
    )
    print(
        f"liftoff-demo: node vs offline replay: {live.evaluations} vs {offline.evaluations}"
        f" evaluations, levels {'identical at every stamp' if same else 'DIFFER'}; "
        f"outputs in {out}/ (demo.png, demo.mcap, demo-live.mcap)"
    )
    return 0 if live.ok and same else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
