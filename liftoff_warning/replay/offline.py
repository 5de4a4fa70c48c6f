"""Offline replay: a bag through the same core as the node, deterministically, without ROS."""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping

from liftoff_model.banked import BankedTable
from liftoff_model.table import LiftoffTable
from liftoff_warning import samples
from liftoff_warning.bagio import BagError, BagWriter, iter_inputs, iter_raw
from liftoff_warning.monitor import Evaluation, LiftoffMonitor, MonitorParams
from liftoff_warning.service import CalibrationService, CheckClock

from ._common import CLOCK_TICK_NS, NS
from .result import Accumulator, ReplayResult
from .topics import TopicMap, topic_map_for
from .truth import truth_liftoff
from .writer import Outputs, RawCopier, open_output


class HeartbeatTimer:
    """The node's heartbeat in bag time: an rcl timer created at sim time 0.

    Bag time is what ``--live`` publishes on ``/clock``: each input's log time and, in
    between, every multiple of :data:`CLOCK_TICK_NS` (so that the clock runs through gaps
    in the inputs, as on the road).  The timer fires at the first clock value at or past
    its next call time, which then advances on the ``k * period`` grid past the clock
    (rcl's catch-up rule).  The check time is the service's :class:`CheckClock` rule, as
    in the node.
    """

    def __init__(self, period_s: float) -> None:
        self.period_ns = max(1, round(period_s * NS))
        self.next_ns = self.period_ns
        self.first_ns: int | None = None
        self.check_clock = CheckClock()

    def clock_at(self, log_ns: int) -> int:
        """Clock value at which the timer fires, given that the next input is at ``log_ns``."""
        first = log_ns if self.first_ns is None else self.first_ns
        tick = -(-self.next_ns // CLOCK_TICK_NS) * CLOCK_TICK_NS
        return max(first, min(tick, log_ns))

    def _step(self, clock_ns: int) -> None:
        nxt = self.next_ns + self.period_ns
        if nxt < clock_ns:
            nxt += (1 + (clock_ns - nxt - 1) // self.period_ns) * self.period_ns
        self.next_ns = nxt

    def fires(self, clock_ns: int) -> int:
        """How often the timer fires when the clock is set to ``clock_ns`` (advancing it)."""
        n = 0
        while clock_ns >= self.next_ns:
            self._step(clock_ns)
            n += 1
        return n

    def fire(self, monitor: LiftoffMonitor, clock_ns: int) -> Evaluation:
        """Run the heartbeat's ``monitor.check`` at ``clock_ns``."""
        self._step(clock_ns)
        return self.check_clock.heartbeat(monitor, clock_ns * 1e-9)


def replay_offline(
    path: str | os.PathLike[str],
    table: LiftoffTable | BankedTable,
    params: MonitorParams | None = None,
    topic_map: TopicMap | Mapping[str, str] | str | None = None,
    output: str | os.PathLike[str] | None = None,
    *,
    heartbeat_period_s: float = 1.0,
    frame_id: str = "base_link",
    trailer: str | None = None,
    keep_series: bool = True,
    progress: Callable[[int, int], None] | None = None,
    calibration: CalibrationService | None = None,
) -> ReplayResult:
    """Replay a bag through the liftoff monitor exactly as the node would process it.

    The bag's inputs are read with the bagio column reader, merged in log-time order and
    fed, one evaluation per input message, through :func:`liftoff_warning.samples.feed`
    (the node's own conversion) into a :class:`LiftoffMonitor`, with the node's heartbeat
    (``monitor.check`` every ``heartbeat_period_s`` of bag time, on the node timer's grid).
    Needs no ROS installation.

    Parameters
    ----------
    path
        rosbag2 ``.mcap`` file.
    table, params
        Liftoff table of the trailer and monitor parameters (default: the node's defaults);
        with ``bank_source`` other than zero a table over curvature x bank
        (:func:`liftoff_warning.service.load_liftoff_table` with ``banks_rad``), and with
        ``bank_source`` topic the bag's road bank topic is an input (see ``topic_map``).
    topic_map
        :class:`TopicMap`, a role -> topic mapping, a ``--topic-map`` string, or ``None``
        (auto-detect, see :func:`~liftoff_warning.replay.resolve_topic_map`).
    output
        Optional ``.mcap`` to write: inputs (+ truth) copied, margins and warnings.
    heartbeat_period_s, frame_id
        As the node parameters of the same name.
    trailer
        Label for the summary (default: the table's trailer name).
    keep_series
        Keep the per-evaluation series (for plots and comparisons; 88 B each).
    progress
        Called as ``progress(inputs_done, inputs_total)`` about once per chunk.
    calibration
        Online calibration (as the node's ``calibration`` parameter): every input
        evaluation goes through it, and in ``apply`` mode the table it decides on is
        swapped into the monitor at once, exactly as the node does.  Its final state is
        in the object after the call.

    Returns
    -------
    ReplayResult
        On a bag fault ``error`` is set and everything read before it is included (and
        written to ``output``).

    Raises
    ------
    ReplayError
        Topic map problems (listing the bag's topics), an unreadable bag with no topics,
        or an output that cannot be written.
    """
    path = os.fspath(path)
    monitor = LiftoffMonitor(table, params)
    # the road bank is an input exactly when the node subscribes to it
    infos, tmap = topic_map_for(
        path,
        topic_map,
        road_bank=monitor.params.bank_source == "topic",
        axle_load=calibration is not None and calibration.enabled,
    )
    roles = tmap.reader_roles()
    inputs = tmap.input_topics
    counts = dict.fromkeys(inputs, 0)
    total = sum(t.message_count for t in infos if t.topic in inputs)
    truth_abs, _n, truth_err = truth_liftoff(path, tmap.truth) if tmap.truth else (None, 0, "")
    acc = Accumulator(keep_series)
    writer: BagWriter | None = None
    copier: RawCopier | None = None
    outs: Outputs | None = None
    if output is not None:
        copy = list(inputs) + ([tmap.truth] if tmap.truth else [])
        writer = open_output(output, path, infos, copy)
        copier = RawCopier(iter_raw(path, copy), writer, frozenset(inputs))
        outs = Outputs(writer, frame_id)
    hb = HeartbeatTimer(heartbeat_period_s)
    feed = samples.feed
    axle_role = samples.AXLE_LOAD
    add = acc.add
    err: BagError | None = None
    started = False
    done = 0

    annotate = calibration.annotate if calibration is not None else None

    def heartbeat(clock_ns: int) -> None:
        ev = hb.fire(monitor, clock_ns)
        if ev.level_changed:
            add(ev, heartbeat=True)
            if outs is not None:
                outs.margin(ev, clock_ns)
        if outs is not None:
            outs.warning(annotate(ev) if annotate else ev, clock_ns)

    try:
        try:
            for batch in iter_inputs(path, roles):
                role_code = [samples.ROLE_CODES[r] for r in batch.roles]
                topic_of = [roles[r] for r in batch.roles]
                n_role = [0] * len(role_code)
                for lg, ri, st, v in zip(
                    batch.log_time_ns.tolist(),
                    batch.role_index.tolist(),
                    batch.stamp_ns.tolist(),
                    batch.values.tolist(),
                    strict=True,
                ):
                    if not started:
                        started = True
                        hb.first_ns = lg
                        # the node's latched start-up warning: UNAVAILABLE, clock at 0
                        ev0 = monitor.check(0.0)
                        if outs is not None:
                            outs.warning(ev0, lg)
                    if lg >= hb.next_ns:
                        while lg >= hb.next_ns:
                            heartbeat(hb.clock_at(lg))
                    ev = feed(monitor, role_code[ri], st, v)
                    n_role[ri] += 1
                    add(ev)
                    if outs is not None and copier is not None:
                        copier.next_input()
                        outs.margin(ev, lg)
                        if ev.level_changed:
                            outs.warning(annotate(ev) if annotate else ev, lg)
                    # after the outputs, as in the node's input callback
                    if calibration is not None and (
                        calibration.on_message(
                            ev, samples.axle_load(st, v) if role_code[ri] == axle_role else None
                        )
                        is not None
                    ):
                        new_table = calibration.take_table()
                        if new_table is not None:
                            monitor.set_table(new_table)
                for ri, n in enumerate(n_role):
                    counts[topic_of[ri]] += n
                done += len(batch)
                if progress is not None:
                    progress(done, total)
        except BagError as exc:
            err = exc
        if copier is not None and err is None:
            copier.drain()
        if calibration is not None:
            calibration.finish()
    finally:
        if writer is not None:
            writer.close()
    return acc.result(
        bag=path,
        mode="offline",
        trailer=trailer or table.trailer.name,
        topics=tmap,
        inputs=counts,
        rejected=monitor.stats.rejected_by_kind(),
        inputs_unanswered=None,
        clock_resets=monitor.stats.clock_resets,
        truth_topic=tmap.truth,
        truth_abs=truth_abs,
        output=os.fspath(output) if output is not None else None,
        margins_written=outs.margins if outs is not None else 0,
        warnings_written=outs.warnings if outs is not None else 0,
        inputs_written=copier.written if copier is not None else 0,
        error=str(err) if err is not None else (truth_err or None),
    )


__all__ = ["HeartbeatTimer", "replay_offline"]
