"""Every message on the bus, defined once (the topics of docs/conventions.md#topics).

Each topic's payload is a `msgspec.Struct`, encoded as msgpack on the bus and as JSON (with a JSON
Schema from the same struct) in recordings. Decoding checks the shape (fixed-length tuples), the
types, finiteness and bounded magnitudes (`Num`: in msgspec's decoder, as it decodes), and
unit-norm quaternions; `TickGuard` checks that ticks go forward, `StampGuard` that each sender's
control and stats stamps do. Anything that fails raises `InvalidMessage` and is dropped by the
caller.

Frames and units (docs/conventions.md#frames-units-signs): SI; W world (z up), H head (FLU),
A aircraft head (FLU), L local level (x north, y west, z up). Quaternions `[w, x, y, z]`,
Hamilton, `q_XY` maps Y coordinates into X. Specific force `f = a - g` (accelerometer sign;
`(0, 0, +9.81)` at rest upright).
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable
from enum import StrEnum
from typing import Annotated, Any, ClassVar, TypeVar

import msgspec

from app.errors import InvalidMessage

N_JOINTS = 7
QUAT_NORM_TOLERANCE = 1e-3
"""|1 - |q|| above this is a non-unit quaternion."""
MAX_ABS_VALUE = 1e6
"""Any number beyond this is physically implausible for every field here (m, m/s², rad/s, N·m)."""

Num = Annotated[float, msgspec.Meta(ge=-MAX_ABS_VALUE, le=MAX_ABS_VALUE)]
"""A float the decoders check in C as they decode: NaN fails both bounds, ±inf one of them."""
Tick = Annotated[int, msgspec.Meta(ge=0)]
Vec3 = tuple[Num, Num, Num]
Quat = tuple[Num, Num, Num, Num]
Joints = tuple[Num, Num, Num, Num, Num, Num, Num]
Channels = tuple[Num, Num, Num, Num, Num, Num]
"""The six channels of a cue: specific force (3), then angular velocity (3)."""


class Header(msgspec.Struct, frozen=True, kw_only=True):
    """Fields every message carries (docs/conventions.md#time)."""

    tick: Tick
    """k-th base period ΔT since the run started."""
    t_s: Num
    """Simulation time, s (tick · ΔT)."""
    stamp_ns: int
    """Wall clock at publish, ns (time.time_ns), for latency figures only."""


class Cue(Header, frozen=True, kw_only=True):
    """`rms/<run>/aircraft/cue`, from flight: what the aircraft's pilot feels."""

    topic: ClassVar[str] = "aircraft/cue"
    f_A: Vec3
    """Specific force at the pilot eye point in A, m/s²."""
    omega_A: Vec3
    """Angular velocity of A relative to inertial space, in A, rad/s."""
    omega_dot_A: Vec3
    """Angular acceleration, in A, rad/s²."""
    q_LA: Quat
    """Attitude: rotation from local level L to A, [w, x, y, z]."""
    euler_rad: Vec3
    """Aerospace ZYX Euler angles (roll φ, pitch θ, yaw ψ) of A in L, rad."""
    euler_rate_rad_s: Vec3
    """Their time derivatives (φ̇, θ̇, ψ̇), rad/s."""
    altitude_m: Num
    airspeed_mps: Num
    load_factor: Num
    """n_z in g, positive pulling the pilot into the seat."""
    phase: str
    """Name of the maneuver segment being flown ("<figure>: <segment>" within a figure)."""
    position_L: Vec3 = (0.0, 0.0, 0.0)
    """Aircraft position (centre of gravity) in L relative to where it was at t = 0, m (north,
    west, up); recordings made before it was added read as zeros."""
    alpha_rad: Num = 0.0
    """Angle of attack, rad; with `beta_rad` and the true airspeed the body velocity the MPC's
    flown preview starts its copy of the aircraft from (app/flight/ahead.py). 0 where the source
    has no aircraft (synthetic, a stream) and in recordings made before it was added."""
    beta_rad: Num = 0.0
    """Sideslip angle, rad (as `alpha_rad`)."""
    fuel_kg: Num = 0.0
    """Fuel on board, kg: the aircraft's mass for the flown preview (a minute of reheat burns 1 %
    of a T-38's, 1 % of its load factor); 0: not known (as `alpha_rad`)."""


class Reference(Header, frozen=True, kw_only=True):
    """`rms/<run>/washout/reference`, from washout: the head reference pose of the cell."""

    topic: ClassVar[str] = "washout/reference"
    p_WH: Vec3
    """Head position in W, m."""
    q_WH: Quat
    """Head orientation, H into W."""
    v_WH: Vec3
    """Head velocity in W, m/s."""
    omega_WH: Vec3
    """Head angular velocity, in W axes, rad/s."""
    f_H: Vec3
    """Specific force the cell is meant to produce at the head, in H, m/s²."""
    negative_g_compensated: bool = False
    """The washout's negative-G compensation (eqs. 53–54) scaled the tilt input on this tick."""
    f_A: Vec3 | None = None
    """The aircraft's specific force the reference was made from (the cue's `f_A`), m/s²: what the
    per-tick planner answers a fresh cue with (docs/planner.md#mpc, the per-tick answer; None in
    recordings from before it)."""
    omega_A: Vec3 | None = None
    """… and its angular velocity (the cue's `omega_A`), rad/s."""


class PlannerStatus(StrEnum):
    TRACKING = "tracking"
    BRAKING = "braking"
    SAFE_STOP = "safe_stop"


class Command(Header, frozen=True, kw_only=True):
    """`rms/<run>/planner/command`, from planner: the next point of the joint trajectory."""

    topic: ClassVar[str] = "planner/command"
    q: Joints
    """Joint positions: q[0] linear axis (m), q[1..6] A1–A6 (rad)."""
    qd: Joints
    """Joint speeds, m/s and rad/s."""
    qdd: Joints
    """Joint accelerations, m/s² and rad/s²."""
    tau: Joints
    """Expected joint torques (N, N·m) from inverse dynamics of (q, qd, qdd)."""
    status: PlannerStatus
    solve_time_us: Num
    active_constraints: tuple[str, ...]
    """Names of the active constraint rows, e.g. "torque[2]", "stop[0]"."""
    hold_epoch: Tick = 0
    """The plant hold this command's trajectory continues from: the `hold_epoch` of the last
    `PlantHold` the planner rejoined (0: none). The plant drops commands of an older hold as
    stale (docs/runtime.md#the-plants-hold-and-the-rejoin)."""


class PlantStatus(StrEnum):
    FOLLOWING = "following"
    """Following the planner's commands."""
    BRAKING = "braking"
    """Holding: braking to standstill within the acceleration limit, commands not followed."""
    HOLDING = "holding"
    """Holding: at rest, waiting for the planner to rejoin (`PlantHold`)."""


class PlantState(Header, frozen=True, kw_only=True):
    """`rms/<run>/plant/state`, from plant: what the robot did and what the pilot feels."""

    topic: ClassVar[str] = "plant/state"
    q: Joints
    qd: Joints
    tau: Joints
    """Applied joint torques (after saturation), N and N·m."""
    tau_demand: Joints = (0.0,) * 7
    """Per joint, the largest |torque| its controller asked for in the tick's substeps, before
    the motor saturates at ±τ_max, N and N·m: above τ_max the motor saturated that tick."""
    p_WH: Vec3
    q_WH: Quat
    f_H: Vec3
    """Head accelerometer: specific force in H, m/s²."""
    omega_H: Vec3
    """Head gyro: angular velocity of H in H, rad/s."""
    refused_commands: int = 0
    """Commands the plant's own guard refused so far (outside the limits)."""
    status: PlantStatus = PlantStatus.FOLLOWING
    hold_epoch: Tick = 0
    """Holds the plant has entered so far (its command timeout, a refused command, a vanished
    planner)."""


class PlantHold(Header, frozen=True, kw_only=True):
    """`rms/<run>/plant/hold`, from plant, once per hold when it has come to rest: where the
    planner rejoins. The planner restarts from rest at `q_track` and marks its commands with
    `hold_epoch`."""

    topic: ClassVar[str] = "plant/hold"
    hold_epoch: Tick
    """The hold (the plant's `hold_epoch`)."""
    reason: str
    """Why the plant held: "command_timeout", "refused_command" or "planner_vanished"."""
    q_track: Joints
    """The joint controllers' reference, at rest, where the plant holds: m, then rad."""


class PlanStatus(StrEnum):
    SOLVED = "solved"
    """A new plan."""
    PREVIOUS = "previous"
    """The solve failed: the previous plan again (its node 0 earlier than this plan's tick)."""
    EMPTY = "empty"
    """The solve failed and no plan reaches far enough: the planner brakes."""


class MpcPlan(Header, frozen=True, kw_only=True):
    """`rms/<run>/mpc/plan`, from mpc: the joint trajectory the planner follows over the ticks
    `(tick, tick + U]`, U = `planner.mpc.update_ticks`; `tick = index · U` (docs/planner.md#mpc).

    Node 0 at `node_tick` has the state `(q0, qd0)`; step m, `step_ticks[m]` ticks long, has the
    constant acceleration `qdd[m]`; the nodes follow by integration (app/mpc/plan.py)."""

    topic: ClassVar[str] = "mpc/plan"
    index: Tick
    node_tick: Tick
    step_ticks: Annotated[
        tuple[Annotated[int, msgspec.Meta(ge=1, le=1000)], ...], msgspec.Meta(max_length=1000)
    ]
    q0: Joints
    """Joint positions at node 0, m | rad."""
    qd0: Joints
    """Joint speeds at node 0."""
    qdd: Annotated[tuple[Joints, ...], msgspec.Meta(max_length=1000)]
    """One joint acceleration per step (none: the empty plan), m/s² | rad/s²."""
    status: PlanStatus
    solve_time_ms: Num
    """Wall time of the update that made it, ms."""
    iterations: Tick
    """PIQP iterations of its solve."""
    cue_ahead: Annotated[tuple[Channels, ...], msgspec.Meta(max_length=1000)] = ()
    """The aircraft cue (f_A, ω_A) the plan was made for at each tick from `node_tick + 1` on,
    as far as `cue_answer` reaches (none: no per-tick answer, docs/planner.md#mpc)."""
    cue_answer: Annotated[tuple[Channels, ...], msgspec.Meta(max_length=7000)] = ()
    """∂qdd/∂d of the first M steps, M · 7 rows (step by step, joint by joint) of 6: each
    acceleration per offset of the aircraft cue (app/mpc/cue_sensitivity.py)."""


Axis = Annotated[float, msgspec.Meta(ge=-1.0, le=1.0)]
"""A stick or pedal deflection, −1 … +1: NaN, ±inf and anything beyond fail the decoder."""
Lever = Annotated[float, msgspec.Meta(ge=0.0, le=1.0)]
"""A lever's travel, 0 … 1."""


class PilotControls(Header, frozen=True, kw_only=True):
    """`rms/<run>/pilot/controls`: the pilot's stick, pedals and throttle, in the pilot's sense
    (app/pilot/controls.py, docs/flight.md#the-pilots-controls). From the pilot's input (the page,
    a gamepad, anything with the run's key: `tick` counts its own messages) or, flying a stick
    file or the maneuver autopilot, from the flight: the controls it flew the step to `tick` with
    (`tick` the flight's, after that tick's cue)."""

    topic: ClassVar[str] = "pilot/controls"
    pitch: Axis
    """+1 stick fully back (nose up), −1 fully forward."""
    roll: Axis
    """+1 stick fully right (roll right)."""
    yaw: Axis
    """+1 full right pedal (nose right)."""
    throttle: Lever
    """0 idle … 1 full."""
    source: str
    """Who sent it: 'browser', 'gamepad', 'file', 'autopilot', or what a bus sender calls
    itself."""


class ControlAction(StrEnum):
    START = "start"
    PAUSE = "pause"
    RESUME = "resume"
    STOP = "stop"
    EMERGENCY_STOP = "emergency_stop"


class Control(Header, frozen=True, kw_only=True):
    """`rms/<run>/control`, from the CLI or the viewer. `tick`: 0, except in the launcher's
    `stop`, where it is the last tick the plant handled: a service whose inputs may still be on
    their way from another process (the mpc's commands) takes them up to that tick first."""

    topic: ClassVar[str] = "control"
    action: ControlAction
    source: str = "cli"


class ServiceStats(Header, frozen=True, kw_only=True):
    """`rms/<run>/stats`, from each service about once a second and at its end: its counters.

    Run metrics are computed from the recording (docs/conventions.md#decisions), so what only a
    service knows (drops, deadline misses, hop latency) travels on the bus and into the recording
    too. `tick` is the last tick the service handled.
    """

    topic: ClassVar[str] = "stats"
    service: str
    received: int
    """Valid input messages handled."""
    dropped: int
    """Input ticks that went missing: gaps in a topic's tick sequence, nothing else."""
    invalid: int
    """Genuine samples refused: malformed, non-finite, out of bounds, out of order (a replay),
    or with an implausible tick."""
    implausible: int = 0
    """Of `invalid`: ticks further ahead than the run's pacing allows (app/bus/clock.py)."""
    foreign: int = 0
    """Samples refused as not from this run's own services: their tag was missing or wrong
    (app/bus/auth.py). Never decoded, never in `dropped` or `invalid`."""
    deadline_misses: int
    """Ticks whose handling took longer than the base period (real-time mode)."""
    latency_us_median: Num
    """Bus hop latency of its inputs (receive wall clock − publish stamp), µs."""
    latency_us_p99: Num
    counters: dict[str, float] = {}
    """Service-specific counters, e.g. the planner's infeasible_steps."""


MESSAGE_TYPES: tuple[type[Header], ...] = (
    Cue,
    Reference,
    Command,
    PlantState,
    PlantHold,
    Control,
    ServiceStats,
    MpcPlan,
    PilotControls,
)
PIPELINE_TYPES: tuple[type[Header], ...] = (Cue, Reference, Command, PlantState)
"""One message per tick, ticks going forward: what TickGuard checks and drops are counted on."""
BY_TOPIC: dict[str, type[Header]] = {cls.topic: cls for cls in MESSAGE_TYPES}

T = TypeVar("T", bound=Header)
_QUATERNION_FIELDS = {"q_LA", "q_WH"}
_encoder = msgspec.msgpack.Encoder()
_decoders = {cls: msgspec.msgpack.Decoder(cls) for cls in MESSAGE_TYPES}
_json_decoders = {cls: msgspec.json.Decoder(cls) for cls in MESSAGE_TYPES}
_json_encoder = msgspec.json.Encoder()


def key(run: str, topic: str) -> str:
    """Zenoh key expression of `topic` in run `run`: `rms/<run>/<topic>`."""
    return f"rms/{run}/{topic}"


def _check_quaternions(msg: T) -> T:
    for name in _QUATERNIONS[type(msg)]:
        value = getattr(msg, name)
        norm = math.sqrt(sum(c * c for c in value))
        if abs(norm - 1.0) > QUAT_NORM_TOLERANCE:
            raise InvalidMessage(
                f"{type(msg).__name__}.{name} = {value}: norm {norm:.6f}, must be unit"
            )
    return msg


_QUATERNIONS = {
    cls: tuple(n for n in cls.__struct_fields__ if n in _QUATERNION_FIELDS) for cls in MESSAGE_TYPES
}
_OUT_OF_BOUNDS = re.compile(r"^Expected `(float|int)` [<>]=.* - at `\$\.(\w+)")


def _refusal(
    cls: type[Header], payload: bytes, untyped: Callable[[bytes], object], err: Exception
) -> InvalidMessage:
    """What is wrong with `payload`, naming the field and its value when a bound failed."""
    bound = _OUT_OF_BOUNDS.match(str(err))
    if bound is None:
        return InvalidMessage(f"{cls.__name__}: {err}")
    kind, name = bound.groups()
    value = untyped(payload)[name]  # type: ignore[index]
    value = tuple(value) if isinstance(value, list) else value
    rule = "must be >= 0" if kind == "int" else f"must be finite and |x| <= {MAX_ABS_VALUE:g}"
    return InvalidMessage(f"{cls.__name__}.{name} = {value}: {rule}")


_BODY_FIELDS = {
    cls: tuple(n for n in cls.__struct_fields__ if n not in Header.__struct_fields__)
    for cls in MESSAGE_TYPES
}


def from_core(cls: type[T], output: object, tick: int, t_s: float, **fields: object) -> T:
    """A message of `cls` stamped now, its body taken from the same-named attributes of a core's
    `output` (NumPy arrays become lists, NumPy scalars floats, lists of strings tuples); `fields`
    give the rest or override."""
    body: dict[str, object] = {}
    for name in _BODY_FIELDS[cls]:
        if name in fields:
            continue
        value = getattr(output, name, _MISSING)
        if value is _MISSING:
            continue
        if hasattr(value, "tolist"):  # ndarray or NumPy scalar
            value = value.tolist()
        body[name] = tuple(value) if isinstance(value, list) and value and isinstance(
            value[0], str) else value  # fmt: skip
    return cls(tick=tick, t_s=t_s, stamp_ns=time.time_ns(), **body, **fields)


_MISSING = object()


def encode(msg: Header) -> bytes:
    """msgpack bytes of a message, for the bus."""
    return _encoder.encode(msg)


def decode(cls: type[T], payload: bytes | bytearray | memoryview) -> T:
    """Decode and check bus bytes (msgpack) into `cls`, or raise InvalidMessage naming what is
    wrong."""
    return _decode(cls, _decoders[cls], msgspec.msgpack.decode, payload)


def decode_json(cls: type[T], data: bytes) -> T:
    """Decode and check a recorded message (JSON) into `cls`, like `decode`."""
    return _decode(cls, _json_decoders[cls], msgspec.json.decode, data)


def _decode(cls: type[T], decoder: Any, untyped: Callable[[bytes], object], payload: Any) -> T:
    try:
        msg = decoder.decode(payload)
    except msgspec.ValidationError as err:
        raise _refusal(cls, bytes(payload), untyped, err) from None
    except msgspec.DecodeError as err:
        raise InvalidMessage(f"{cls.__name__}: {err}") from None
    if isinstance(msg, MpcPlan):
        _check_plan(msg)
    return _check_quaternions(msg)


def _check_plan(plan: MpcPlan) -> None:
    why = plan_disagreement(plan.step_ticks, len(plan.qdd), len(plan.cue_answer),
                            len(plan.cue_ahead))  # fmt: skip
    if why is not None:
        raise InvalidMessage(f"MpcPlan: {why}")


def plan_disagreement(
    step_ticks: tuple[int, ...] | list[int], accelerations: int, answer_rows: int, cue_ticks: int
) -> str | None:
    """Why a plan's parts disagree, or None: one acceleration per step; an answer of whole steps
    (7 rows each), no more than it has; the cue of each tick the answered steps hold
    (app/mpc/plan.py). The one rule for a plan on the bus (`decode`) and in the planner."""
    steps = len(step_ticks)
    answered = answer_rows // N_JOINTS
    held = sum(step_ticks[:answered])
    if accelerations != steps:
        return f"{accelerations} accelerations for {steps} steps"
    if answer_rows % N_JOINTS or answered > steps:
        return f"{answer_rows} answer rows, not 7 per step of at most {steps}"
    if cue_ticks != held:
        return f"the cue of {cue_ticks} ticks for the {held} the answered steps hold"
    return None


def to_json(msg: Header) -> bytes:
    """JSON bytes of a message, for recordings."""
    return _json_encoder.encode(msg)


def json_schema(cls: type[Header]) -> dict:
    """JSON Schema of a message struct, for MCAP channels."""
    return msgspec.json.schema(cls)


class TickGuard:
    """Drops messages whose tick does not go forward (docs/conventions.md#safety-rules)."""

    def __init__(self) -> None:
        self.last_tick = -1

    def check(self, msg: Header) -> Header:
        if msg.tick <= self.last_tick:
            raise InvalidMessage(
                f"{type(msg).__name__}.tick = {msg.tick}: not after the last tick {self.last_tick}"
            )
        self.last_tick = msg.tick
        return msg


class StampGuard:
    """Drops the messages outside the tick sequence (control, stats, the plant's holds, the
    pilot's controls) whose publish stamp does not go forward for their sender (`Control.source`,
    `ServiceStats.service`, `PilotControls.source`; a hold's is the plant): a genuine message
    replayed later, such as an old `resume` after the operator's `pause`, old counters over the
    final ones, or an old hold."""

    def __init__(self) -> None:
        self.last_ns: dict[str, int] = {}

    def check(self, msg: Header) -> Header:
        if isinstance(msg, Control):
            sender = msg.source
        elif isinstance(msg, PilotControls):
            sender = f"pilot {msg.source}"
        elif isinstance(msg, ServiceStats):
            sender = msg.service
        else:
            sender = type(msg).__name__
        last = self.last_ns.get(sender, -1)
        if msg.stamp_ns <= last:
            raise InvalidMessage(
                f"{type(msg).__name__} from {sender}: stamp_ns = {msg.stamp_ns} not after the "
                f"last one {last} (a replay)"
            )
        self.last_ns[sender] = msg.stamp_ns
        return msg
