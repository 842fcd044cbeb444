"""MPC service shell: the planner's commands (and the aircraft cue) in, plans out.

Plans 0 and 1 start from rest where the planner starts (the head at the first reference,
app/chain.py `start_mpc`). Where the run's first cue is known before the run (a scripted flight, a
stick file, a recording, a pilot's trim), they are made before the run (`prime_mpc`) and
published as soon as the planner's and the recorder's liveliness tokens are seen (they are
subscribed), before the service says it is ready: the launcher's `start`, which
waits for every service's token, comes after them, so in real time they are there for the first
tick however late this process wakes to the start; for a
deterministic source the run's own messages of tick 1 are then not taken again, only compared
(`preview_mismatches`). A stream's are made once its first cue has come (a live prediction's
own washout makes the first reference of it; the constant preview takes the washout's first).
Then it observes every command in
tick order and, at each update tick (every `planner.mpc.update_ticks`), publishes the next plan
(docs/planner.md#mpc). Whatever queued up during a solve is taken first, so a `stop` behind a
backlog (an mpc that was stalled) ends it at once, its final stats counting the commands it has.
The launcher's `stop` names the plant's last tick; commands up to it that are still on their way
(from a planner in another process, whose commands can come after the launcher's stop) are taken
for up to `STOP_DRAIN_S` more, only counted, so the final stats say whether the mpc followed the
run to its end.
Headless lockstep: every update tick is solved, so two runs publish the same plans. Real time:
only the newest update is solved (older ones are `skipped_updates`); the planner never waits for
it.

The preview (app/mpc/preview.py) takes the cues and its own inputs (the flown preview: the
controls on `pilot/controls`; the constant one: the washout's references; the live predictions
run a washout of their own, so the MPC takes nothing from the washout and a stalled MPC holds up
no more than the flight and the planner), and a command is observed only once the preview has
what it plans from at its tick (`Preview.has`: e.g. the cue and the controls of that tick), so
what it plans with does not depend on how the messages happened to arrive; the oracle only
compares the cues with its flown-ahead ones (`preview_mismatches`).
"""

from __future__ import annotations

import collections
import time
from collections.abc import Generator

import numpy as np

from app import messages as m
from app.bus.clock import RunClock
from app.bus.service import Inputs, ServiceShell
from app.chain import make_mpc, prime_mpc, start_mpc
from app.mpc.core import Mpc
from app.mpc.plan import Plan
from app.mpc.preview import cue_channels
from app.scenario import Scenario

STOP_DRAIN_S = 0.5
"""After the stop, how long the commands up to the stop's tick may take to arrive (s)."""
PLAN_READERS = frozenset({"planner", "recorder"})
"""The services that take the plans: the primed ones wait for their liveliness tokens."""
READERS_POLL_S = 0.01
"""How often the primed plans look for their readers' tokens before the start, s."""


def make_core(scenario: Scenario, clock: RunClock) -> Mpc:
    return make_mpc(scenario, clock.dt)


def run(shell: ServiceShell, mpc: Mpc, scenario: Scenario, clock: RunClock) -> Inputs:
    shell.subscribe(m.Command)
    shell.subscribe(m.Cue)
    for cls in mpc.preview.inputs:
        shell.subscribe(cls)
    shell.subscribe(m.Control)
    primed = prime_mpc(scenario, mpc)
    inbox = _Inbox(mpc, primed.cue if primed and primed.taken else None)
    shell.extra_stats = lambda: statistics(mpc, inbox)
    # plans 0 and 1 from where the planner starts, the run's first reference: made before the
    # run (primed) and published once their readers are subscribed, before this service says it
    # is ready, so the launcher's start comes after them; else once the first cue (or the
    # constant's the first reference) has come
    if primed:
        while not inbox.started and not PLAN_READERS <= shell.seen:
            inbox.take((yield READERS_POLL_S))
            if inbox.stopped:
                return
        for plan in primed.plans:
            shell.publish(_message(plan, mpc))
    shell.ready()
    while not inbox.started or (primed is None and mpc.preview.first is None):
        inbox.take((yield None))
        if inbox.stopped:
            return
    if primed is None:
        for plan in start_mpc(mpc, mpc.preview.first):
            shell.publish(_message(plan, mpc))
    while not inbox.stopped:
        inbox.take((yield None))
        while not inbox.stopped and (msg := (yield 0.0)) is not None:
            inbox.take(msg)  # what queued up during the last solve, first
        for _ in inbox.observe(clock.steps, every_update=not clock.realtime):
            if not inbox.stopped:  # after the stop (a backlog, say) the commands only count
                shell.publish(_message(mpc.update(), mpc))
        shell.last_tick = mpc.observed_tick
        shell.maybe_publish_stats(shell.last_tick, clock.t_s(shell.last_tick))
    deadline = time.monotonic() + STOP_DRAIN_S
    while mpc.observed_tick < inbox.stop_tick and (left := deadline - time.monotonic()) > 0:
        if (msg := (yield left)) is None:
            break
        inbox.take(msg)
        for _ in inbox.observe(clock.steps, every_update=False):
            pass  # after the stop the commands only count
    shell.last_tick = mpc.observed_tick
    shell.maybe_publish_stats(shell.last_tick, clock.t_s(shell.last_tick), force=True)


class _Inbox:
    """Commands, cues, references and the preview's inputs as they arrive, observed by the core
    in tick order."""

    def __init__(self, mpc: Mpc, primed_cue: np.ndarray | None) -> None:
        self.mpc = mpc
        self.primed_cue = primed_cue
        """Tick 1's cue, if the preview took tick 1 before the run (`prime_mpc`): the run's
        messages of tick 1 are then only compared, `primed_mismatches` counting a cue that
        differs."""
        self.primed_mismatches = 0
        self.commands: collections.deque[m.Command] = collections.deque()
        self.started = self.stopped = False
        self.stop_tick = 0
        """The plant's last tick, as the launcher's stop names it (m.Control)."""
        self.skipped = 0
        """Real time: update ticks passed over because a newer one had come before the solve."""

    def take(self, msg: m.Header | None) -> None:
        if isinstance(msg, m.Control):
            self.started |= msg.action is m.ControlAction.START
            if msg.action is m.ControlAction.STOP and not self.stopped:
                self.stopped, self.stop_tick = True, msg.tick
        elif isinstance(msg, m.Command):
            self.commands.append(msg)
        elif msg is not None and msg.tick == 1 and self.primed_cue is not None:
            if isinstance(msg, m.Cue):
                cue = cue_channels(msg.f_A, msg.omega_A)
                self.primed_mismatches += not np.array_equal(cue, self.primed_cue)
        elif isinstance(msg, m.Cue):
            self.mpc.preview.observe(msg.tick, msg)
        elif msg is not None:
            self.mpc.preview.take(msg)

    def observe(self, run_ticks: int, every_update: bool) -> Generator[None]:
        """Observe the commands that can be (once the preview has their tick's inputs); yield
        where an update is to be solved: at every update tick (`every_update`, lockstep), else
        once, after the newest command, if an update tick was among them."""
        mpc, pending = self.mpc, False
        while self.commands and mpc.preview.has(self.commands[0].tick):
            c = self.commands.popleft()
            mpc.observe(c.tick, np.array(c.q), np.array(c.qd), np.array(c.qdd))
            if mpc.is_update_tick(c.tick) and mpc.next_start() < run_ticks:
                if every_update:
                    yield
                else:
                    self.skipped += pending
                    pending = True
        if pending:
            yield


def statistics(mpc: Mpc, inbox: _Inbox) -> dict[str, float]:
    """The MPC's counters and solve times for its stats (metrics.json `mpc` block)."""
    times = np.array(mpc.solve_times_us) if mpc.solve_times_us else np.zeros(1)
    return {
        "solves": mpc.solves,
        "failures": mpc.failures,
        "empty_plans": mpc.empty_plans,
        "solve_time_us_p50": float(np.percentile(times, 50)),
        "solve_time_us_p99": float(np.percentile(times, 99)),
        "solve_time_us_max": float(times.max()),
        "iterations_max": float(max(mpc.iterations, default=0)),
        "skipped_updates": inbox.skipped,
        "preview_mismatches": getattr(mpc.preview, "mismatches", 0)
        + getattr(mpc.preview, "reference_mismatches", 0)
        + inbox.primed_mismatches,
        **_percentiles("prediction_time_us", mpc.preview.prediction_times_us),
    }


def _percentiles(name: str, values: list[float]) -> dict[str, float]:
    v = np.array(values) if values else np.zeros(1)
    return {f"{name}_p50": float(np.percentile(v, 50)), f"{name}_p99": float(np.percentile(v, 99)),
            f"{name}_max": float(v.max())}  # fmt: skip


def _message(plan: Plan, mpc: Mpc) -> m.MpcPlan:
    tick = plan.index * mpc.period
    status = (
        m.PlanStatus.EMPTY
        if not plan.n_steps
        else m.PlanStatus.SOLVED
        if plan.start_tick == tick
        else m.PlanStatus.PREVIOUS
    )
    return m.from_core(
        m.MpcPlan,
        plan,
        tick,
        tick * mpc.dt,
        node_tick=plan.start_tick,
        cue_answer=plan.cue_answer.reshape(-1, 6).tolist(),
        status=status,
        solve_time_ms=mpc.solve_times_us[-1] / 1e3 if mpc.solve_times_us else 0.0,
        iterations=mpc.iterations[-1] if mpc.iterations and status is m.PlanStatus.SOLVED else 0,
    )
