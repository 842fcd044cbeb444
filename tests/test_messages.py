"""Message schema: round trips, and every kind of bad payload is refused with a reason."""

from __future__ import annotations

import math
import random
from types import SimpleNamespace

import msgspec
import pytest

from app import messages as m
from app.mpc.plan import Plan

Z3 = (0.0, 0.0, 0.0)
Z7 = (0.0,) * 7
ID = (1.0, 0.0, 0.0, 0.0)


def cue(**changes: object) -> m.Cue:
    fields = dict(
        tick=3,
        t_s=0.012,
        stamp_ns=1,
        f_A=(0.0, 0.0, 9.81),
        omega_A=Z3,
        omega_dot_A=Z3,
        q_LA=ID,
        euler_rad=Z3,
        euler_rate_rad_s=Z3,
        altitude_m=3048.0,
        airspeed_mps=180.0,
        load_factor=1.0,
        phase="level",
    )
    fields.update(changes)
    return m.Cue(**fields)


def samples() -> list[m.Header]:
    return [
        cue(),
        m.Reference(
            tick=1,
            t_s=0.004,
            stamp_ns=2,
            p_WH=(1.0, 2.0, 3.0),
            q_WH=ID,
            v_WH=Z3,
            omega_WH=Z3,
            f_H=(0.0, 0.0, 9.81),
        ),
        m.Command(
            tick=1,
            t_s=0.004,
            stamp_ns=3,
            q=Z7,
            qd=Z7,
            qdd=Z7,
            tau=Z7,
            status=m.PlannerStatus.BRAKING,
            solve_time_us=80.0,
            active_constraints=("torque[2]",),
        ),
        m.PlantState(
            tick=1,
            t_s=0.004,
            stamp_ns=4,
            q=Z7,
            qd=Z7,
            tau=Z7,
            p_WH=Z3,
            q_WH=ID,
            f_H=(0.0, 0.0, 9.81),
            omega_H=Z3,
        ),
        m.Control(tick=0, t_s=0.0, stamp_ns=5, action=m.ControlAction.EMERGENCY_STOP),
        m.ServiceStats(
            tick=10,
            t_s=0.04,
            stamp_ns=6,
            service="planner",
            received=10,
            dropped=1,
            invalid=2,
            deadline_misses=0,
            latency_us_median=8.0,
            latency_us_p99=40.0,
            counters={"infeasible_steps": 0.0},
        ),
        plan(),
    ]


def plan(**changes: object) -> m.MpcPlan:
    fields = dict(
        tick=24,
        t_s=0.096,
        stamp_ns=7,
        index=2,
        node_tick=24,
        step_ticks=(12, 48),
        q0=Z7,
        qd0=(0.1,) * 7,
        qdd=((0.5,) * 7, (-0.5,) * 7),
        status=m.PlanStatus.SOLVED,
        solve_time_ms=9.0,
        iterations=12,
    )
    fields.update(changes)
    return m.MpcPlan(**fields)


@pytest.mark.parametrize("msg", samples(), ids=lambda s: type(s).__name__)
def test_round_trip_bus_and_json(msg: m.Header) -> None:
    cls = type(msg)
    assert m.decode(cls, m.encode(msg)) == msg
    assert msgspec.json.decode(m.to_json(msg), type=cls) == msg
    schema = m.json_schema(cls)
    assert cls.__name__ in schema["$defs"]


def _number_fields(msg: m.Header) -> list[tuple[str, object]]:
    """`msg`'s float fields and float-tuple fields, with their values."""
    return [
        (name, value)
        for name in msg.__struct_fields__
        if isinstance(value := getattr(msg, name), float)
        or (isinstance(value, tuple) and value and isinstance(value[0], float))
    ]


@pytest.mark.parametrize("bad", [math.nan, -math.inf, 1e9])
@pytest.mark.parametrize("msg", samples(), ids=lambda s: type(s).__name__)
def test_every_number_of_every_message_is_checked(msg: m.Header, bad: float) -> None:
    """Each float field, and the first element of each float tuple, set to NaN, -inf or an
    implausible 1e9 is refused on the bus and in a recording, naming the field."""
    cls = type(msg)
    fields = _number_fields(msg)
    assert fields, cls
    for name, value in fields:
        wrong = bad if isinstance(value, float) else (bad, *value[1:])
        body = {**msgspec.structs.asdict(msg), name: wrong}
        with pytest.raises(m.InvalidMessage, match=rf"{cls.__name__}\.{name} = .*must be finite"):
            m.decode(cls, msgspec.msgpack.encode(body))
        if math.isfinite(bad):  # JSON has no NaN or inf
            with pytest.raises(m.InvalidMessage, match=rf"{cls.__name__}\.{name} = "):
                m.decode_json(cls, msgspec.json.encode(body))


def test_every_topic_has_one_struct() -> None:
    assert set(m.BY_TOPIC) == {
        "aircraft/cue",
        "washout/reference",
        "planner/command",
        "plant/state",
        "plant/hold",
        "control",
        "stats",
        "mpc/plan",
        "pilot/controls",
    }
    assert m.key("default", m.Cue.topic) == "rms/default/aircraft/cue"


@pytest.mark.parametrize(
    ("payload", "reason"),
    [
        (m.encode(cue(f_A=(math.nan, 0.0, 9.81))), "Cue.f_A = (nan, 0.0, 9.81): must be finite"),
        (m.encode(cue(f_A=(math.inf, 0.0, 9.81))), "must be finite"),
        (m.encode(cue(altitude_m=1e9)), "Cue.altitude_m = 1000000000.0: must be finite and |x|"),
        (m.encode(cue(q_LA=(0.9, 0.0, 0.0, 0.0))), "Cue.q_LA = (0.9, 0.0, 0.0, 0.0): norm 0.9"),
        (m.encode(cue(tick=-1)), "Cue.tick = -1: must be >= 0"),
        (msgspec.msgpack.encode({"tick": "x"}), "Cue: Expected `int`, got `str`"),
        (
            msgspec.msgpack.encode({**msgspec.structs.asdict(cue()), "f_A": [0.0, 9.81]}),
            "Expected `array` of length 3, got 2",
        ),
        (random.Random(7).randbytes(64) + b"\xc1", "Cue: "),
        (b"", "Cue: Input data was truncated"),
    ],
)
def test_bad_payload_is_refused(payload: bytes, reason: str) -> None:
    with pytest.raises(m.InvalidMessage) as err:
        m.decode(m.Cue, payload)
    assert reason in str(err.value)


def test_tick_guard_refuses_ticks_going_back() -> None:
    guard = m.TickGuard()
    guard.check(cue(tick=1))
    guard.check(cue(tick=3))
    with pytest.raises(m.InvalidMessage, match="Cue.tick = 3: not after the last tick 3"):
        guard.check(cue(tick=3))
    with pytest.raises(m.InvalidMessage, match="not after"):
        guard.check(cue(tick=2))


@pytest.mark.parametrize("bad", [math.nan, math.inf, 1e9])
def test_every_acceleration_of_a_plan_is_checked(bad: float) -> None:
    body = msgspec.structs.asdict(plan())
    body["qdd"] = ((0.5,) * 7, (0.5,) * 6 + (bad,))
    with pytest.raises(m.InvalidMessage, match="MpcPlan"):
        m.decode(m.MpcPlan, msgspec.msgpack.encode(body))


def test_a_plan_of_too_many_steps_or_a_short_row_is_refused() -> None:
    for qdd in (((0.0,) * 7,) * 1001, ((0.0,) * 6,)):
        body = {**msgspec.structs.asdict(plan()), "qdd": qdd}
        with pytest.raises(m.InvalidMessage, match="MpcPlan"):
            m.decode(m.MpcPlan, msgspec.msgpack.encode(body))


def test_a_plan_whose_parts_disagree_is_refused_and_one_whose_parts_agree_is_taken() -> None:
    answer = ((0.1,) * 6,) * 7  # one step answered (step 0, 12 ticks)
    good = plan(cue_answer=answer, cue_ahead=((0.0, 0.0, 9.8, 0.0, 0.0, 0.0),) * 12)
    assert m.decode(m.MpcPlan, m.encode(good)) == good
    for changes, says in [
        ({"qdd": ((0.5,) * 7,)}, "1 accelerations for 2 steps"),
        ({"cue_answer": answer[:6]}, "6 answer rows"),
        ({"cue_answer": answer * 3}, "21 answer rows"),
        ({"cue_ahead": good.cue_ahead[:11]}, "the cue of 11 ticks for the 12"),
    ]:
        body = {**msgspec.structs.asdict(good), **changes}
        with pytest.raises(m.InvalidMessage, match=says):
            m.decode(m.MpcPlan, msgspec.msgpack.encode(body))
        with pytest.raises(ValueError, match=says):  # the planner's plan, by the same rule
            Plan.of(SimpleNamespace(**body), 0.004)
    assert Plan.of(good, 0.004).cue_answer.shape == (1, 7, 6)


def _control(stamp_ns: int, source: str, action=m.ControlAction.PAUSE) -> m.Control:
    return m.Control(tick=0, t_s=0.0, stamp_ns=stamp_ns, action=action, source=source)


def test_stamp_guard_refuses_a_replay_per_sender_and_lets_other_senders_through() -> None:
    guard = m.StampGuard()
    resume = _control(200, "viewer", m.ControlAction.RESUME)
    guard.check(resume)
    guard.check(_control(300, "viewer"))  # the operator's pause
    with pytest.raises(m.InvalidMessage, match="Control from viewer: stamp_ns = 200 not after"):
        guard.check(resume)  # the old resume, replayed
    guard.check(_control(250, "launcher"))  # another sender's stamps go their own way
    stats = m.ServiceStats(tick=5, t_s=0.02, stamp_ns=100, service="plant", received=5,
                           dropped=0, invalid=0, deadline_misses=0, latency_us_median=1.0,
                           latency_us_p99=2.0)  # fmt: skip
    guard.check(stats)
    with pytest.raises(m.InvalidMessage, match="ServiceStats from plant"):
        guard.check(stats)


def test_a_cue_recorded_before_the_angles_of_attack_and_sideslip_reads_them_as_zero() -> None:
    cue = next(s for s in samples() if isinstance(s, m.Cue))
    old = {k: v for k, v in msgspec.structs.asdict(cue).items()
           if k not in ("alpha_rad", "beta_rad")}  # fmt: skip
    read = m.decode(m.Cue, msgspec.msgpack.encode(old))
    assert (read.alpha_rad, read.beta_rad) == (0.0, 0.0)
    assert msgspec.structs.replace(read, alpha_rad=cue.alpha_rad, beta_rad=cue.beta_rad) == cue
