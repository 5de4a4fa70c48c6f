"""``liftoff_warning_node``: the ROS 2 adapter around the pure ``LiftoffMonitor``.

Thin by design: it declares and validates parameters, converts messages
(:mod:`liftoff_warning.conversions`), takes time from header stamps and the node clock
(``use_sim_time`` works) and publishes what the pure monitor computes.

Topics (relative names, remap with ``-r speed:=/vehicle/twist`` etc.)
    ``speed`` (geometry_msgs/TwistStamped, in), ``yaw_rate`` and ``roll`` (sensor_msgs/Imu,
    in; remapped to the same topic they share one subscription), ``road_bank``
    (geometry_msgs/QuaternionStamped, in, only with ``bank_source:=topic``: the road's REP
    103 roll), ``axle_load`` (geometry_msgs/WrenchStamped, in, optional, only with
    ``calibration`` advise or apply: the rear axle group's load ``wrench.force.z`` in N,
    the calibration's weight), ``liftoff/margin``
    (LiftoffMargin, every evaluation), ``liftoff/warning`` (LiftoffWarning, latched, on level
    changes and every ``heartbeat_period_s``), ``/diagnostics`` (DiagnosticArray).

Run with ``liftoff_warning_node --ros-args -p trailer:=thesis-unloaded`` (or
``python -m liftoff_warning.node ...``).  A bad start-up parameter exits with code 2 and a
one-line message; SIGINT and SIGTERM end it cleanly with code 0.
"""

from __future__ import annotations

import argparse
import difflib
import math
import signal
import sys
from collections.abc import Sequence
from dataclasses import dataclass, fields
from types import FrameType
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import QuaternionStamped, TwistStamped, WrenchStamped
from liftoff_msgs.msg import LiftoffCalibration, LiftoffMargin, LiftoffWarning
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.duration import Duration
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)
from rclpy.qos_overriding_options import QoSOverridingOptions
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args
from sensor_msgs.msg import Imu

from liftoff_model import DEFAULT_PRESET, PRESETS, ConfigError
from liftoff_model.banked import BankedTable
from liftoff_model.errors import LiftoffError, report
from liftoff_warning import conversions as conv
from liftoff_warning import outputs, samples
from liftoff_warning.calibration import CalibrationError, CalibrationEstimate, CalibrationParams
from liftoff_warning.calibration.store import default_store_path
from liftoff_warning.monitor import (
    PARAM_CHOICES,
    PARAM_RANGES,
    Evaluation,
    Level,
    LiftoffMonitor,
    MonitorParams,
)
from liftoff_warning.reasons import Reason
from liftoff_warning.service import (
    CalibrationMode,
    CalibrationService,
    CheckClock,
    InputHealthTracker,
    LoadedTable,
    banks_for,
    load_liftoff_table,
)

NODE_NAME = "liftoff_warning_node"
EXECUTORS = ("events", "single_threaded")
DEFAULT_EXECUTOR = "events"
#: Inputs between two checks for a heartbeat the timer missed (see LiftoffWarningNode).
OVERDUE_CHECK_EVERY = 64
#: A heartbeat is overdue this many periods after the previous one.
OVERDUE_PERIODS = 2.0
MONITOR_FIELDS = tuple(f.name for f in fields(MonitorParams))

#: Outputs: every margin reliably (a consumer may log them), the warning latched.
MARGIN_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
WARNING_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
DIAGNOSTICS_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
#: Inputs: sensor data (best effort, volatile), keep last 200; override with qos_overrides.*.
INPUT_QOS = QoSProfile(
    history=qos_profile_sensor_data.history,
    depth=200,  # sensor-data QoS (best effort, volatile) with room for 1 kHz bursts
    reliability=qos_profile_sensor_data.reliability,
    durability=qos_profile_sensor_data.durability,
)

SHUTDOWN_REASON = "liftoff_warning_node shutting down"
FLUSH_TIMEOUT = Duration(seconds=0.5)


class StartupError(LiftoffError):
    """A start-up problem reported as one line and exit code 2."""


# -- parameters -----------------------------------------------------------------------
def _monitor_descriptor(name: str, default: float | str) -> ParameterDescriptor:
    if name in PARAM_CHOICES:  # a word; set at start-up (a table over bank, a subscription)
        allowed, meaning = PARAM_CHOICES[name]
        return ParameterDescriptor(
            description=meaning,
            read_only=True,
            additional_constraints=f"one of {', '.join(allowed)}; see "
            "liftoff_warning.monitor.MonitorParams",
        )
    lo, hi, meaning = PARAM_RANGES[name]
    d = ParameterDescriptor(
        description=meaning,
        additional_constraints=f"range [{lo:g}, {hi:g}]; see liftoff_warning.monitor.MonitorParams",
    )
    if isinstance(default, int):
        d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
    else:
        d.floating_point_range = [
            FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)
        ]
    return d


def _range(lo: float, hi: float) -> list[FloatingPointRange]:
    return [FloatingPointRange(from_value=lo, to_value=hi, step=0.0)]


NODE_PARAMETERS: dict[str, tuple[Any, ParameterDescriptor]] = {
    "trailer": (
        DEFAULT_PRESET,
        ParameterDescriptor(
            description="the trailer: a preset name, a trailer TOML file or a JSON table file "
            "(liftoff-table --format json -o FILE); changeable at run time",
            additional_constraints=f"presets: {', '.join(PRESETS)}",
        ),
    ),
    "trailer_overrides": (
        Parameter.Type.STRING_ARRAY,
        ParameterDescriptor(
            description="NAME=VALUE overrides of trailer fields, as liftoff-table --set "
            "(e.g. ['T=62in', 'W_C=60000lbf']); not with a JSON table file"
        ),
    ),
    "heartbeat_period_s": (
        1.0,
        ParameterDescriptor(
            description="period of the liftoff/warning heartbeat, which also checks for "
            "silent inputs (s, node clock)",
            floating_point_range=_range(0.05, 60.0),
        ),
    ),
    "diagnostics_period_s": (
        1.0,
        ParameterDescriptor(
            description="period of /diagnostics (s, node clock)",
            floating_point_range=_range(0.1, 60.0),
        ),
    ),
    "frame_id": (
        "base_link",
        ParameterDescriptor(description="header.frame_id of the outputs (vehicle base frame)"),
    ),
    "calibration": (
        "off",
        ParameterDescriptor(
            description="online calibration from the roll response: 'off'; 'advise' "
            "(publish liftoff/calibration, flag a mismatch in /diagnostics and the warning "
            "reason); 'apply' (also use the estimated trailer's table: a lower liftoff speed "
            "once confident, a higher one at <= 2.5 %% half-width)",
            read_only=True,
            additional_constraints="one of off, advise, apply",
        ),
    ),
    "trailer_id": (
        "",
        ParameterDescriptor(
            description="key of this trailer in the calibration store (default: the "
            "trailer's name); a new id starts learning afresh",
            read_only=True,
        ),
    ),
    "calibration_store": (
        "",
        ParameterDescriptor(
            description="JSON file of the learned segments per trailer_id (default: "
            "$XDG_STATE_HOME/liftoff_warning/calibration.json)",
            read_only=True,
        ),
    ),
    "roll_bias": (
        0.0,
        ParameterDescriptor(
            description="roll-sensor bias set at commissioning, subtracted from the roll "
            "before calibration (rad, REP 103)",
            read_only=True,
            floating_point_range=_range(-0.2, 0.2),
        ),
    ),
    "executor": (
        DEFAULT_EXECUTOR,
        ParameterDescriptor(
            description="rclpy executor: 'events' (rclpy.experimental.EventsExecutor: about "
            "half the CPU per message, 3 kHz of inputs without loss) or 'single_threaded'",
            read_only=True,
            additional_constraints=f"one of {', '.join(EXECUTORS)}",
        ),
    ),
}


def _param_error(name: str, exc: ParameterException) -> str:
    """One line for a start-up parameter rclpy refused (type or range)."""
    text = str(exc)
    if text.endswith(f": {name}"):
        text = text[: -len(name) - 2]
    if "Reason: " in text:
        text = text.split("Reason: ", 1)[1]
    if "of type 'INTEGER', expecting type 'DOUBLE'" in text:
        text += " (write the value with a decimal point, e.g. 2.0)"
    return f"parameter {name}: {text}"


# -- the node -------------------------------------------------------------------------
@dataclass
class _Pending:
    """A validated parameter change, applied by the post-set callback."""

    params: list[Parameter]
    monitor: MonitorParams | None
    table: LoadedTable | None


class LiftoffWarningNode(Node):
    """Liftoff warning node: parameters, conversions and publishing around the monitor.

    Raises
    ------
    StartupError
        For a bad parameter or trailer at start-up (a one-line message).
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        try:
            self._configure()
        except StartupError:
            # Destroy the half-built node now, before main() shuts the context down, so no
            # node handle is left for the interpreter to finalise after the context is gone.
            self.destroy_node()
            raise

    def _configure(self) -> None:
        """Parameters, table, monitor, publishers and subscriptions (``__init__``'s body)."""
        self._declare_parameters()
        gp = self.get_parameter
        try:
            params = MonitorParams(**{n: gp(n).value for n in MONITOR_FIELDS})
            params.validate()
        except ValueError as exc:
            raise StartupError(str(exc)) from None
        bank_source = params.bank_source
        self._banks = banks_for(bank_source)
        try:
            self._loaded = load_liftoff_table(
                gp("trailer").value, tuple(gp("trailer_overrides").value), self._banks
            )
        except ConfigError as exc:
            raise StartupError(str(exc)) from None
        self._monitor = LiftoffMonitor(self._loaded.table, params)
        self._frame_id = str(gp("frame_id").value)
        self.executor_kind = str(gp("executor").value)
        if self.executor_kind not in EXECUTORS:
            raise StartupError(f"executor = {self.executor_kind!r}: one of {', '.join(EXECUTORS)}")
        self._pending: _Pending | None = None
        self._table_changes = 0
        try:
            self._calib = self._calibration_service()
        except (ConfigError, CalibrationError) as exc:
            raise StartupError(str(exc)) from None
        self._calibrate = self._calib.on_message if self._calib.enabled else None
        self._last_rejected = ""
        self._check_clock = CheckClock()
        self._closed = False

        qos_opts = QoSOverridingOptions.with_default_policies
        self._margin_pub = self.create_publisher(
            LiftoffMargin, "liftoff/margin", MARGIN_QOS, qos_overriding_options=qos_opts()
        )
        self._warning_pub = self.create_publisher(
            LiftoffWarning, "liftoff/warning", WARNING_QOS, qos_overriding_options=qos_opts()
        )
        self._diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", DIAGNOSTICS_QOS)
        self._calib_pub = (
            self.create_publisher(LiftoffCalibration, "liftoff/calibration", WARNING_QOS)
            if self._calib.enabled
            else None
        )

        self._topics = {n: self.resolve_topic_name(n) for n in ("speed", "yaw_rate", "roll")}
        self._bank_topic = self.resolve_topic_name("road_bank") if bank_source == "topic" else None
        if self._topics["speed"] in (self._topics["yaw_rate"], self._topics["roll"]):
            raise StartupError(
                f"speed and an IMU input are both remapped to "
                f"{self._topics['speed']} (TwistStamped vs Imu)"
            )
        self.shared_imu = self._topics["yaw_rate"] == self._topics["roll"]
        self._health = InputHealthTracker(self._topics)
        self._decode_errors = 0
        self._overdue_heartbeats = 0
        # Raw CDR in, raw CDR out: the same field decoding as the offline replay
        # (liftoff_warning.samples) and a fraction of the CPU of rclpy message objects.
        roles = [("speed", TwistStamped, samples.SPEED)]
        if self.shared_imu:
            roles.append(("yaw_rate", Imu, samples.IMU))
        else:
            roles += [("yaw_rate", Imu, samples.YAW_RATE), ("roll", Imu, samples.ROLL)]
        if self._bank_topic is not None:  # REP 103 road roll (bank_source topic)
            roles.append(("road_bank", QuaternionStamped, samples.ROAD_BANK))
        # the calibration's optional weight input: the rear axle group's load (EBS/bellows)
        self._axle_topic = self.resolve_topic_name("axle_load") if self._calib.enabled else None
        if self._axle_topic is not None:
            roles.append(("axle_load", WrenchStamped, samples.AXLE_LOAD))
        for topic, msg_type, role in roles:
            self.create_subscription(
                msg_type,
                topic,
                self._input_callback(role),
                INPUT_QOS,
                qos_overriding_options=qos_opts(),
                raw=True,
            )

        self._heartbeat_timer = self.create_timer(
            gp("heartbeat_period_s").value, self._on_heartbeat
        )
        # Under an input flood the executor's queue can hold the timer's events back for
        # seconds (rclpy's EventsExecutor queues every message event ahead of them): every
        # OVERDUE_CHECK_EVERY inputs the callback itself runs a heartbeat the timer missed.
        self._heartbeat_period_s = float(gp("heartbeat_period_s").value)
        self._last_heartbeat_s = self._now_s()
        self._inputs_since_check = 0
        self._diag_timer = self.create_timer(gp("diagnostics_period_s").value, self._on_diagnostics)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        self._warn_unknown_overrides()

        # The latched warning holds a value from the start (UNAVAILABLE: waiting for input).
        self._publish_warning(self._monitor.check(self._now_s()))
        if self._calib.enabled and self._calib.estimate is not None:  # restored from the store
            self._on_calibration(self._calib.estimate, self._now_s())
        inputs = (
            f"{self._topics['speed']}, {self._topics['yaw_rate']} (yaw rate + roll)"
            if self.shared_imu
            else ", ".join(self._topics.values())
        )
        if self._bank_topic is not None:
            inputs += f", {self._bank_topic} (road bank)"
        if self._axle_topic is not None:
            inputs += f", {self._axle_topic} (axle load, optional)"
        self.get_logger().info(
            f"trailer {self._loaded.table.trailer.name} ({self._loaded.description}), table "
            f"in {self._loaded.build_time_s * 1e3:.0f} ms; inputs {inputs}; executor "
            f"{self.executor_kind}"
        )

    # -- parameters -----------------------------------------------------------------------
    def _calibration_service(self) -> CalibrationService:
        """The calibration of the current trailer (a new trailer learns afresh)."""
        gp = self.get_parameter
        mode = CalibrationMode.parse(str(gp("calibration").value))
        store = str(gp("calibration_store").value) or str(default_store_path())
        return CalibrationService(
            self._loaded.table.trailer,
            mode,
            trailer_id=str(gp("trailer_id").value),
            store_path=store if mode is not CalibrationMode.OFF else None,
            params=CalibrationParams(roll_bias_rad=float(gp("roll_bias").value)),
            banks_rad=self._banks,
        )

    def _declare_parameters(self) -> None:
        defaults = MonitorParams()
        table: list[tuple[str, Any, ParameterDescriptor]] = [
            (n, d, desc) for n, (d, desc) in NODE_PARAMETERS.items()
        ]
        table += [
            (n, getattr(defaults, n), _monitor_descriptor(n, getattr(defaults, n)))
            for n in MONITOR_FIELDS
        ]
        for name, default, desc in table:
            try:
                p = self.declare_parameter(name, default, desc)
                if p.type_ == Parameter.Type.NOT_SET:  # array without an override: empty
                    self.set_parameters([Parameter(name, Parameter.Type.STRING_ARRAY, [])])
            except ParameterException as exc:
                raise StartupError(_param_error(name, exc)) from None

    def _warn_unknown_overrides(self) -> None:
        """Warn about -p NAME:=VALUE overrides that name no parameter of this node (typos).

        A warning, not an error: a shared parameter file may address every node.
        """
        overrides = getattr(self, "_parameter_overrides", {})  # rclpy has no public getter
        declared = self.list_parameters([], 0).names
        for name in sorted(n for n in overrides if not self.has_parameter(n)):
            close = difflib.get_close_matches(name, declared, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            self.get_logger().warning(f"ignoring unknown parameter {name!r}{hint}")

    def _validate_parameters(self, params: list[Parameter]) -> SetParametersResult:
        """On-set callback: validate the whole change (build the table); apply nothing."""
        self._pending = None
        changes = {p.name: p.value for p in params}
        monitor_changes = {k: v for k, v in changes.items() if k in MONITOR_FIELDS}
        new_params = None
        if monitor_changes:
            try:
                new_params = self._monitor.with_params(**monitor_changes)
            except (ValueError, TypeError) as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        table = None
        if "trailer" in changes or "trailer_overrides" in changes:
            source = str(changes.get("trailer", self._loaded.source))
            overrides = tuple(changes.get("trailer_overrides", self._loaded.overrides) or ())
            try:
                table = load_liftoff_table(source, overrides, self._banks)
            except ConfigError as exc:
                self._last_rejected = str(exc)
                return SetParametersResult(successful=False, reason=str(exc))
        self._pending = _Pending(params, new_params, table)
        return SetParametersResult(successful=True)

    def _apply_parameters(self, params: list[Parameter]) -> None:
        """Post-set callback: apply the change validated for this very parameter list."""
        pending, self._pending = self._pending, None
        if pending is not None and pending.params is params:
            if pending.monitor is not None:
                self._monitor.set_params(pending.monitor)
            if pending.table is not None:
                self._loaded = pending.table
                self._monitor.set_table(pending.table.table)
                self._table_changes += 1
                if self._calib.enabled:
                    try:
                        self._calib = self._calibration_service()
                    except CalibrationError as exc:
                        self.get_logger().error(f"calibration: {exc}")
                    self._calibrate = self._calib.on_message
                self.get_logger().info(
                    f"trailer {pending.table.table.trailer.name} "
                    f"({pending.table.description}): table in "
                    f"{pending.table.build_time_s * 1e3:.0f} ms, swapped in"
                )
        for p in params:
            if p.name == "frame_id":
                self._frame_id = str(p.value)
            elif p.name == "heartbeat_period_s":
                self._heartbeat_period_s = float(p.value)
                self._heartbeat_timer = self._replace_timer(
                    self._heartbeat_timer, p.value, self._on_heartbeat
                )
            elif p.name == "diagnostics_period_s":
                self._diag_timer = self._replace_timer(
                    self._diag_timer, p.value, self._on_diagnostics
                )

    def _replace_timer(self, timer: Any, period_s: float, callback: Any) -> Any:
        self.destroy_timer(timer)
        return self.create_timer(float(period_s), callback)

    # -- time -------------------------------------------------------------------------------
    def _now_s(self) -> float:
        """Node clock now (s): ROS time, i.e. /clock under use_sim_time."""
        return self.get_clock().now().nanoseconds * 1e-9

    # -- inputs -----------------------------------------------------------------------------
    def _input_callback(self, role: int) -> Any:
        """Callback for raw CDR of one input role: decode, feed, publish."""
        type_name = samples.ROLE_TYPES[role]
        decode, feed, monitor = samples.decode_cdr, samples.feed, self._monitor
        pub = self._margin_pub.publish
        axle_role = samples.AXLE_LOAD

        def callback(data: bytes) -> None:
            try:
                stamp_ns, values = decode(type_name, data)
            except samples.SampleDecodeError as exc:
                self._decode_errors += 1
                self.get_logger().warning(f"dropped a message: {exc}", throttle_duration_sec=5.0)
                return
            ev = feed(monitor, role, stamp_ns, values)
            pub(outputs.margin_cdr(ev, self._frame_id))
            if ev.level_changed:
                self._publish_warning(ev)
            self._inputs_since_check += 1
            if self._inputs_since_check >= OVERDUE_CHECK_EVERY:
                self._inputs_since_check = 0
                self._heartbeat_if_overdue()
            if self._calibrate is not None:
                est = self._calibrate(
                    ev, samples.axle_load(stamp_ns, values) if role == axle_role else None
                )
                if est is not None:
                    self._on_calibration(est, ev.stamp_s)

        return callback

    # -- calibration ------------------------------------------------------------------------
    def _on_calibration(self, est: CalibrationEstimate, stamp_s: float) -> None:
        """A new estimate: swap the table if the service decided to, publish it."""
        table = self._calib.take_table()
        if table is not None:
            self._monitor.set_table(table)
            self._table_changes += 1
            self.get_logger().info(f"calibration applied: {est.summary()}")
        assert self._calib_pub is not None
        self._calib_pub.publish(calibration_msg(est, self._calib, stamp_s, self._frame_id))

    # -- outputs ----------------------------------------------------------------------------
    def _publish_warning(self, ev: Evaluation) -> None:
        self._warning_pub.publish(outputs.warning_cdr(self._calib.annotate(ev), self._frame_id))

    def _heartbeat_if_overdue(self) -> None:
        """The heartbeat, if the timer has missed a whole period (a flooded executor)."""
        if self._now_s() - self._last_heartbeat_s >= OVERDUE_PERIODS * self._heartbeat_period_s:
            self._overdue_heartbeats += 1
            self.get_logger().warning(
                "heartbeat timer overdue (inputs faster than the executor handles them): "
                f"heartbeat run from the input callback ({self._overdue_heartbeats} so far)",
                throttle_duration_sec=10.0,
            )
            self._on_heartbeat()

    def _on_heartbeat(self) -> None:
        now = self._last_heartbeat_s = self._now_s()
        ev = self._check_clock.heartbeat(self._monitor, now)
        if ev.level_changed:
            self._margin_pub.publish(outputs.margin_cdr(ev, self._frame_id))
        self._publish_warning(ev)

    def _on_diagnostics(self) -> None:
        now = self._now_s()
        inputs = self._health.report(self._monitor, now)
        for h in inputs:
            if math.isfinite(h.clock_offset_s) and not (
                abs(h.clock_offset_s) <= self._monitor.params.stale_timeout_s
            ):
                self.get_logger().warning(
                    f"{h.name}: stamps {h.clock_offset_s:+.1f} s off the node clock while "
                    "messages arrive (use_sim_time / a /clock source / the sensor's clock?)",
                    throttle_duration_sec=10.0,
                )
        ev = self._monitor.last
        lookup = None
        if ev is not None and ev.valid and math.isfinite(ev.curvature_per_m):
            k = ev.curvature_per_m if ev.turn_direction else 0.0
            mt = self._monitor.table
            if isinstance(mt, BankedTable):  # at the superelevation the margins used
                lookup = mt.lookup(k, -(ev.turn_direction or 1) * ev.road_bank_rad)
            else:
                lookup = mt.lookup(k)
        tab = self._loaded
        solver = conv.SolverHealth(
            trailer_name=tab.table.trailer.name,
            source=tab.description,
            overrides=tab.overrides,
            build_time_s=tab.build_time_s,
            min_radius_m=tab.table.min_radius_m,
            table_changes=self._table_changes,
            last_rejected=self._last_rejected,
            lookup=lookup,
        )
        diag = conv.diagnostics(
            now, self.get_fully_qualified_name(), inputs, solver, ev, self._monitor.stats
        )
        if self._calib.enabled:
            diag.status.append(calibration_status(self._calib, self.get_fully_qualified_name()))
        self._diag_pub.publish(diag)

    # -- shutdown ---------------------------------------------------------------------------
    def close(self) -> None:
        """Publish a final UNAVAILABLE warning and wait (bounded) until it is delivered."""
        if self._closed:
            return
        self._closed = True
        last = self._monitor.last
        try:
            stamp = max(self._now_s(), last.stamp_s if last else 0.0)
        except Exception:  # the context may already be gone (external shutdown)
            stamp = last.stamp_s if last else 0.0
        final = Evaluation(
            stamp_s=stamp,
            valid=False,
            level=Level.UNAVAILABLE,
            reason=SHUTDOWN_REASON,
            reason_code=int(Reason.SHUTDOWN),
        )
        try:
            self._publish_warning(final)
            for pub in (self._warning_pub, self._margin_pub, self._diag_pub):
                pub.wait_for_all_acked(FLUSH_TIMEOUT)
        except Exception as exc:  # the context may already be gone (external shutdown)
            self.get_logger().debug(f"final flush skipped: {exc}")


def calibration_msg(
    est: CalibrationEstimate, svc: CalibrationService, stamp_s: float, frame_id: str
) -> LiftoffCalibration:
    """The ``liftoff_msgs/LiftoffCalibration`` of an estimate."""
    m = LiftoffCalibration()
    sec, nsec = outputs.stamp_parts(stamp_s)
    m.header.stamp.sec, m.header.stamp.nanosec = sec, nsec
    m.header.frame_id = frame_id
    m.trailer_id = svc.trailer_id
    m.mode = {CalibrationMode.OFF: 0, CalibrationMode.ADVISE: 1, CalibrationMode.APPLY: 2}[svc.mode]
    m.state = int(est.state)
    m.applied = svc.applied is not None
    m.curves_used = est.curves_used
    m.segments_used = est.segments_used
    m.segments_rejected = est.segments_rejected
    m.cg_height_m = est.cg_height_m
    m.cg_height_sigma_m = est.cg_height_sigma_m
    m.cg_lat_m = est.cg_lat_m
    m.cg_lat_sigma_m = est.cg_lat_sigma_m
    m.box_weight_n = est.box_weight_n
    m.weight_measured = est.weight_measured
    m.roll_rms_rad = est.roll_rms_rad if math.isfinite(est.roll_rms_rad) else 0.0
    m.radius_m = [f.radius_m for f in est.figures]
    m.direction = [f.direction for f in est.figures]
    m.liftoff_speed_mps = [f.speed_mps for f in est.figures]
    m.liftoff_speed_low_mps = [f.low_mps for f in est.figures]
    m.liftoff_speed_high_mps = [f.high_mps for f in est.figures]
    m.configured_liftoff_speed_mps = [f.configured_mps for f in est.figures]
    m.summary = "; ".join((est.summary(), *est.notes))
    return m


def calibration_status(svc: CalibrationService, node_name: str) -> DiagnosticStatus:
    """The ``/diagnostics`` entry of the calibration: WARN on a mismatch."""
    est = svc.estimate
    level, text = DiagnosticStatus.OK, "learning: no curve segment yet"
    values = [
        KeyValue(key="mode", value=svc.mode.value),
        KeyValue(key="trailer_id", value=svc.trailer_id),
    ]
    if est is not None:
        text = est.summary()
        note = svc.mismatch_note()
        if note:
            level, text = DiagnosticStatus.WARN, note
        values += [
            KeyValue(key="state", value=est.state.name.lower()),
            KeyValue(key="applied", value=str(svc.applied is not None).lower()),
            KeyValue(key="curves_used", value=str(est.curves_used)),
            KeyValue(key="max_half_width_ratio", value=f"{est.max_half_width_ratio:.4f}"),
        ]
    return DiagnosticStatus(
        level=level,
        name=f"{node_name}: calibration",
        message=text,
        hardware_id=node_name,
        values=values,
    )


# -- process ------------------------------------------------------------------------------
class _StopRequest:
    """SIGINT and SIGTERM both ask the spin loop to stop (handled the same way)."""

    def __init__(self) -> None:
        self.requested = False
        self.signal_name = ""

    def install(self) -> _StopRequest:
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._handler)
        return self

    def _handler(self, signum: int, frame: FrameType | None) -> None:
        self.requested = True
        self.signal_name = signal.Signals(signum).name


def _parse_cli(argv: Sequence[str]) -> argparse.Namespace:
    lines = [f"  {n}: {d.description}" for n, (_, d) in NODE_PARAMETERS.items()]
    lines += [
        f"  {n}: {PARAM_CHOICES[n][1]} [{', '.join(PARAM_CHOICES[n][0])}]"
        if n in PARAM_CHOICES
        else f"  {n}: {PARAM_RANGES[n][2]} [{PARAM_RANGES[n][0]:g}, {PARAM_RANGES[n][1]:g}]"
        for n in MONITOR_FIELDS
    ]
    parser = argparse.ArgumentParser(
        prog=NODE_NAME,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Trailer inner-wheel liftoff warning (ROS 2 node).",
        epilog="ROS arguments: --ros-args -p NAME:=VALUE -r FROM:=TO ...\nparameters:\n"
        + "\n".join(lines),
    )
    return parser.parse_args(list(argv))


def make_executor(kind: str) -> Any:
    """The executor named by the ``executor`` parameter."""
    if kind == "events":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor()
    return SingleThreadedExecutor()


def main(args: Sequence[str] | None = None) -> int:
    """Entry point of ``liftoff_warning_node``; returns the exit code (2: bad start-up).

    SIGINT and SIGTERM are handled here rather than by rclpy's handlers (which shut the
    context down at once): the spin loop stops, a final UNAVAILABLE warning is published and
    acknowledged, and only then is the context shut down.
    """
    argv = list(sys.argv if args is None else args)
    stop = _StopRequest().install()
    try:
        _parse_cli(remove_ros_args(argv)[1:])
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # rcl's argument parser: RCLError / ValueError
        text = str(exc).splitlines()[0].split(", at /")[0]
        return report(NODE_NAME, f"bad --ros-args: {text}")
    try:
        node = LiftoffWarningNode()
    except StartupError as exc:
        report(NODE_NAME, exc)
        rclpy.try_shutdown()
        return 2
    executor = make_executor(node.executor_kind)
    executor.add_node(node)
    try:
        # spin_once with a timeout: a signal is seen within 0.1 s even when idle.  (Also,
        # EventsExecutor.spin() of the rclpy 7.1.6 wheels busy-loops at 100 % CPU.)
        while not stop.requested and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if stop.signal_name:
            node.get_logger().info(f"{stop.signal_name}: shutting down")
        node.close()
        executor.remove_node(node)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
