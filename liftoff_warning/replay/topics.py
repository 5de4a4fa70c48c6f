"""Which bag topic feeds which monitor input: the topic map and its auto-detection."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import yaml
from mcap.reader import make_reader

from liftoff_warning.bagio import BagError, TopicInfo, list_topics

from ._common import (
    AXLE_TYPE,
    BANK_TYPE,
    IMU_TYPE,
    ROLE_KEYS,
    SPEED_TYPE,
    TRUTH_TYPE,
    ReplayError,
    listing,
    norm_type,
)


@dataclass(frozen=True)
class TopicMap:
    """Which bag topic feeds which monitor input (and where the drive truth is).

    Attributes
    ----------
    speed : str
        ``geometry_msgs/msg/TwistStamped`` topic (``twist.linear.x``).
    yaw_rate, roll : str
        ``sensor_msgs/msg/Imu`` topics (``angular_velocity.z``, orientation roll); the same
        topic for both feeds ``monitor.on_imu``, as the node's shared IMU subscription.
    truth : str or None
        ``liftoff_msgs/msg/DriveTruth`` topic, if any.
    road_bank : str or None
        ``geometry_msgs/msg/QuaternionStamped`` topic of the road's orientation (REP 103
        roll), the node's ``road_bank`` input with ``bank_source`` topic; ``None``: not an
        input (the node subscribes to it only with that source).
    axle_load : str or None
        ``geometry_msgs/msg/WrenchStamped`` topic of the rear axle group's load
        (``wrench.force.z``, N), the calibration's optional weight input (``calibration``
        advise or apply); ``None``: not an input.
    """

    speed: str
    yaw_rate: str
    roll: str
    truth: str | None = None
    road_bank: str | None = None
    axle_load: str | None = None

    @property
    def shared_imu(self) -> bool:
        """Yaw rate and roll come from one topic."""
        return self.yaw_rate == self.roll

    @property
    def input_topics(self) -> tuple[str, ...]:
        """The distinct input topics, speed first."""
        topics = [self.speed, self.yaw_rate, self.roll]
        topics += [t for t in (self.road_bank, self.axle_load) if t]
        return tuple(dict.fromkeys(topics))

    def reader_roles(self) -> dict[str, str]:
        """Role -> topic for :func:`~liftoff_warning.bagio.iter_inputs`."""
        if self.shared_imu:
            out = {"speed": self.speed, "imu": self.yaw_rate}
        else:
            out = {"speed": self.speed, "yaw_rate": self.yaw_rate, "roll": self.roll}
        if self.road_bank:
            out["road_bank"] = self.road_bank
        if self.axle_load:
            out["axle_load"] = self.axle_load
        return out

    def roles_of(self, topic: str) -> str:
        """Human description of what ``topic`` feeds."""
        roles = ("speed", "yaw_rate", "roll", "road_bank", "axle_load")
        names = [n for n in roles if getattr(self, n) == topic]
        return " + ".join(names)

    def node_remaps(self) -> list[str]:
        """``-r`` arguments that make the node subscribe to these topics."""
        out: list[str] = []
        for n in ("speed", "yaw_rate", "roll", "road_bank", "axle_load"):
            if getattr(self, n):
                out += ["-r", f"{n}:={getattr(self, n)}"]
        return out


def parse_topic_map(text: str | None) -> dict[str, str]:
    """Parse ``speed=/a,yaw_rate=/b,roll=/b[,truth=/t][,road_bank=/r][,axle_load=/w]``
    (``imu=/b`` sets both IMU roles).

    ``truth=none`` (or ``truth=``) disables the truth topic.

    Raises
    ------
    ReplayError
        For an unknown role or a malformed item.
    """
    out: dict[str, str] = {}
    if not text:
        return out
    for item in text.split(","):
        item = item.strip()
        if not item:
            continue
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or key not in ROLE_KEYS:
            raise ReplayError(
                f"--topic-map item {item!r}: expected ROLE=TOPIC with ROLE one of "
                f"{', '.join(ROLE_KEYS)}"
            )
        if key not in ("truth", "road_bank", "axle_load") and not value:
            raise ReplayError(f"--topic-map item {item!r}: empty topic")
        if key == "imu":
            out["yaw_rate"] = out["roll"] = value
        else:
            out[key] = value
    return out


def resolve_topic_map(
    infos: Sequence[TopicInfo],
    given: Mapping[str, str] | None = None,
    *,
    road_bank: bool = False,
    axle_load: bool = False,
) -> TopicMap:
    """Complete a (possibly empty) role -> topic mapping from the bag's topics.

    For each role not given, in this order:

    1. by name: a topic whose last name component is the role (``speed``; ``yaw_rate``,
       else ``imu``, for the yaw rate; ``roll``, else ``imu``, for the roll) and whose type
       fits takes the role (so a bag recorded from the node's own input names needs no
       map); two such topics for one role are an error listing them;
    2. by type: the single topic of the role's type left over (not taken by another role)
       takes it; with none left, yaw rate and roll share one topic (also when only one of
       them is given);
    3. the truth is the single DriveTruth topic, or none;
    4. with ``road_bank`` (the monitor's ``bank_source`` is topic) the road bank: the
       given topic, else the QuaternionStamped topic named ``road_bank``, else the single
       topic of that type; none is an error.  Without ``road_bank`` a given road bank topic
       is an error (the node would not subscribe to it);
    5. with ``axle_load`` (calibration advise or apply) the axle load: the given topic,
       else the WrenchStamped topic named ``axle_load``, else none (optional; ``none``
       disables it).  Without ``axle_load`` a given axle-load topic is an error.

    Raises
    ------
    ReplayError
        Missing or ambiguous topics, or a mapped topic of the wrong type; the message lists
        the candidates or the bag's topics.
    """
    given = dict(given or {})
    by_topic = {t.topic: t for t in infos}
    by_type: dict[str, list[str]] = {}
    for t in infos:
        by_type.setdefault(norm_type(t.type_name), []).append(t.topic)
    hint = "set --topic-map speed=TOPIC,yaw_rate=TOPIC,roll=TOPIC"

    def checked(role: str, topic: str, type_name: str) -> str:
        info = by_topic.get(topic)
        if info is None:
            raise ReplayError(f"topic {topic!r} ({role}) not in bag; it has: {listing(infos)}")
        if norm_type(info.type_name) != type_name:
            raise ReplayError(
                f"topic {topic!r} ({role}) has type {info.type_name or '?'}, "
                f"{role} needs {type_name}"
            )
        return topic

    def named(names: tuple[str, ...], type_name: str, role: str) -> str | None:
        for name in names:
            cands = [
                t for t in by_type.get(type_name, []) if t.rstrip("/").rsplit("/", 1)[-1] == name
            ]
            if len(cands) > 1:
                raise ReplayError(
                    f"{len(cands)} {type_name} topics are named {name!r} and could be {role} "
                    f"({', '.join(cands)}): {hint}"
                )
            if cands:
                return cands[0]
        return None

    roles: dict[str, str | None] = {}
    if "truth" in given and given["truth"].lower() in ("", "none"):
        roles["truth"] = None
    for role, type_name in (("speed", SPEED_TYPE), ("yaw_rate", IMU_TYPE), ("roll", IMU_TYPE)):
        if role in given:
            roles[role] = checked(role, given[role], type_name)
    if "truth" in given and "truth" not in roles:
        roles["truth"] = checked("truth", given["truth"], TRUTH_TYPE)
    # given: only one of yaw rate and roll -> the other shares its topic
    if ("yaw_rate" in given) != ("roll" in given):
        one = roles.get("yaw_rate") or roles.get("roll")
        roles.setdefault("yaw_rate", one)
        roles.setdefault("roll", one)
    # 1. by name
    names = {"speed": ("speed",), "yaw_rate": ("yaw_rate", "imu"), "roll": ("roll", "imu")}
    for role, type_name in (("speed", SPEED_TYPE), ("yaw_rate", IMU_TYPE), ("roll", IMU_TYPE)):
        if role not in roles:
            found = named(names[role], type_name, role)
            if found is not None:
                roles[role] = found
    # 2. by type, among the topics not taken
    other = {"yaw_rate": "roll", "roll": "yaw_rate"}
    for role, type_name, optional in (
        ("speed", SPEED_TYPE, False),
        ("yaw_rate", IMU_TYPE, False),
        ("roll", IMU_TYPE, False),
        ("truth", TRUTH_TYPE, True),
    ):
        if role in roles:
            continue
        taken = {t for t in roles.values() if t}
        cands = [t for t in by_type.get(type_name, []) if t not in taken]
        if len(cands) == 1:
            roles[role] = cands[0]
            continue
        if not cands:
            if role in other and roles.get(other[role]):
                roles[role] = roles[other[role]]  # one IMU topic for both
                continue
            if optional:
                roles[role] = None
                continue
            raise ReplayError(f"no {type_name} topic for {role} in bag; it has: {listing(infos)}")
        raise ReplayError(
            f"{len(cands)} {type_name} topics could be {role} ({', '.join(cands)}): {hint}"
            + ("" if role != "truth" else " or truth=none")
        )
    speed, yaw, roll = roles["speed"], roles["yaw_rate"], roles["roll"]
    assert speed is not None and yaw is not None and roll is not None
    bank_given = given.get("road_bank", "")
    if bank_given.lower() in ("", "none"):
        bank_given = ""
    bank: str | None = None
    if bank_given and not road_bank:
        raise ReplayError(
            f"--topic-map road_bank={bank_given}: the road bank is an input only with "
            "--param bank_source=topic"
        )
    if road_bank:
        if bank_given:
            bank = checked("road_bank", bank_given, BANK_TYPE)
        else:
            bank = named(("road_bank",), BANK_TYPE, "road_bank")
            if bank is None:
                cands = by_type.get(BANK_TYPE, [])
                if len(cands) != 1:
                    what = f"{len(cands)} topics ({', '.join(cands)})" if cands else "no topic"
                    raise ReplayError(
                        f"bank_source=topic needs a {BANK_TYPE} road bank topic; the bag has "
                        f"{what} of that type: set --topic-map road_bank=TOPIC; bag topics: "
                        f"{listing(infos)}"
                    )
                bank = cands[0]
    axle_given = given.get("axle_load", "")
    axle: str | None = None
    if axle_given and axle_given.lower() != "none":
        if not axle_load:
            raise ReplayError(
                f"--topic-map axle_load={axle_given}: the axle load is an input only with "
                "--param calibration=advise or apply"
            )
        axle = checked("axle_load", axle_given, AXLE_TYPE)
    elif axle_load and not axle_given:
        axle = named(("axle_load",), AXLE_TYPE, "axle_load")
    return TopicMap(speed, yaw, roll, roles.get("truth"), bank, axle)


def bag_topics(path: str) -> tuple[list[TopicInfo], BagError | None]:
    """Topics of the bag (from the summary, or a scan); a fault returns the partial list."""
    try:
        return list_topics(path), None
    except BagError as exc:
        partial = exc.partial if isinstance(exc.partial, list) else []
        return partial, exc
    except OSError as exc:
        raise ReplayError(f"{path}: {exc.strerror or exc}") from None


def topic_map_for(
    path: str,
    topic_map: TopicMap | Mapping[str, str] | str | None,
    *,
    road_bank: bool | None = False,
    axle_load: bool | None = False,
) -> tuple[list[TopicInfo], TopicMap]:
    """The bag's topics and the resolved map; ``road_bank``: whether the road bank is an
    input (``bank_source`` topic), ``axle_load``: whether the axle load is (calibration on);
    ``None``: if and only if the map names one (``--live``, where the node's parameters
    decide)."""
    infos, err = bag_topics(path)
    if isinstance(topic_map, TopicMap):
        if road_bank is not None and bool(topic_map.road_bank) != road_bank:
            raise ReplayError(
                "bank_source topic needs a road_bank topic in the topic map"
                if road_bank
                else f"topic map road_bank={topic_map.road_bank}: the road bank is an input "
                "only with bank_source topic"
            )
        return infos, topic_map
    given = parse_topic_map(topic_map) if isinstance(topic_map, str) else topic_map
    if road_bank is None:
        road_bank = bool(given and given.get("road_bank", "").lower() not in ("", "none"))
    if axle_load is None:  # --live: only a named one (the node's calibration decides)
        axle_load = bool(given and given.get("axle_load", "").lower() not in ("", "none"))
    try:
        return infos, resolve_topic_map(infos, given, road_bank=road_bank, axle_load=axle_load)
    except ReplayError:
        if err is not None:  # the fault explains it better than the topic list
            raise ReplayError(str(err)) from None
        raise


def bag_custom_data(path: str | os.PathLike[str]) -> dict[str, str]:
    """The rosbag2 ``custom_data`` of a bag (e.g. the synthesiser's ``trailer``), or ``{}``.

    Read from the ``rosbag2`` metadata record through the summary; a bag without one, or
    one that cannot be read, gives ``{}``.
    """
    try:
        with open(path, "rb") as f:
            for rec in make_reader(f).iter_metadata():
                if rec.name == "rosbag2":
                    text = rec.metadata.get("serialized_metadata", "")
                    break
            else:
                return {}
        doc = yaml.safe_load(text)
    except Exception:  # any damage: no custom data (the replay reports the fault itself)
        return {}
    info = doc.get("rosbag2_bagfile_information", doc) if isinstance(doc, dict) else {}
    custom = info.get("custom_data") if isinstance(info, dict) else None
    if not isinstance(custom, dict):
        return {}
    return {str(k): str(v) for k, v in custom.items()}
