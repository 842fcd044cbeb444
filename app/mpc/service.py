"""MPC service shell: the planner's commands (and the aircraft cue) in, plans out.

At `start` it publishes plans 0 and 1, from rest where the planner starts (the head at the first
reference, app/chain.py `start_mpc`: the oracle's own first reference, made before the run; with
`preview = "constant"` once the run's first reference has come); then it observes every
command in tick order and, at each update tick (every `planner.mpc.update_ticks`), publishes
the next plan (docs/planner.md#mpc). Whatever queued up during a solve is taken first, so a
`stop` behind a backlog (an mpc that was stalled) ends it at once, its final stats counting the
commands it has. Headless lockstep: every update tick is solved, so two runs publish the same
plans. Real time: only the newest update is solved (older ones are `skipped_updates`); the
planner never waits for it.

With `preview = "constant"` the newest cue and washout reference are the preview, so a command
is observed only once the cue and the reference of its tick have come; with "oracle" the cues
are only compared with the flown-ahead ones (`preview_mismatches`).
"""

from __future__ import annotations

import collections
from collections.abc import Generator

import numpy as np

from app import messages as m
from app.bus.clock import RunClock
from app.bus.service import Inputs, ServiceShell
from app.chain import make_mpc, start_mpc
from app.mpc.core import Mpc
from app.mpc.plan import Plan
from app.mpc.preview import cue_channels
from app.scenario import Scenario


def make_core(scenario: Scenario, clock: RunClock) -> Mpc:
    return make_mpc(scenario, clock.dt)


def run(shell: ServiceShell, mpc: Mpc, scenario: Scenario, clock: RunClock) -> Inputs:
    constant = scenario.planner.mpc.preview == "constant"
    shell.subscribe(m.Command)
    shell.subscribe(m.Cue)
    if constant:
        shell.subscribe(m.Reference)
    shell.subscribe(m.Control)
    # plans 0 and 1 from where the planner starts: the oracle knows the first reference before
    # the run; a live run's is the first that comes
    first = None if constant else start_mpc(mpc, mpc.preview.first)  # type: ignore[attr-defined]
    shell.ready()
    inbox = _Inbox(mpc, constant)
    shell.extra_stats = lambda: statistics(mpc) | {"skipped_updates": inbox.skipped}
    while not inbox.started or (first is None and inbox.first_reference is None):
        inbox.take((yield None))
        if inbox.stopped:
            return
    if first is None:
        first = start_mpc(mpc, inbox.first_reference)
    for plan in first:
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
    shell.maybe_publish_stats(shell.last_tick, clock.t_s(shell.last_tick), force=True)


class _Inbox:
    """Commands and cues as they arrive, observed by the core in tick order."""

    def __init__(self, mpc: Mpc, constant: bool) -> None:
        self.mpc = mpc
        self.constant = constant
        self.commands: collections.deque[m.Command] = collections.deque()
        self.cue_tick = self.reference_tick = 0
        self.started = self.stopped = False
        self.first_reference: m.Reference | None = None
        self.skipped = 0
        """Real time: update ticks passed over because a newer one had come before the solve."""

    def take(self, msg: m.Header | None) -> None:
        if isinstance(msg, m.Control):
            self.started |= msg.action is m.ControlAction.START
            self.stopped |= msg.action is m.ControlAction.STOP
        elif isinstance(msg, m.Cue):
            self.mpc.preview.observe(msg.tick, cue_channels(msg.f_A, msg.omega_A))
            self.cue_tick = msg.tick
        elif isinstance(msg, m.Reference):
            self.first_reference = self.first_reference or msg
            self.mpc.preview.observe_reference(msg.tick, msg.q_WH)
            self.reference_tick = msg.tick
        elif isinstance(msg, m.Command):
            self.commands.append(msg)

    def observe(self, steps: int, every_update: bool) -> Generator[None]:
        """Observe the commands that can be (with a constant preview: once their tick's cue and
        reference have come); yield where an update is to be solved: at every update tick
        (`every_update`, lockstep), else once, after the newest command, if an update tick was
        among them."""
        mpc, pending = self.mpc, False
        seen = min(self.cue_tick, self.reference_tick)
        while self.commands and (not self.constant or self.commands[0].tick <= seen):
            c = self.commands.popleft()
            mpc.observe(c.tick, np.array(c.q), np.array(c.qd), np.array(c.qdd))
            if mpc.is_update_tick(c.tick) and mpc.next_start() < steps:
                if every_update:
                    yield
                else:
                    self.skipped += pending
                    pending = True
        if pending:
            yield


def statistics(mpc: Mpc) -> dict[str, float]:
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
        "preview_mismatches": getattr(mpc.preview, "mismatches", 0),
    }


def _message(plan: Plan, mpc: Mpc) -> m.MpcPlan:
    tick = plan.index * mpc.period
    status = (
        m.PlanStatus.EMPTY
        if not plan.steps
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
        status=status,
        solve_time_ms=mpc.solve_times_us[-1] / 1e3 if mpc.solve_times_us else 0.0,
        iterations=mpc.iterations[-1] if mpc.iterations and status is m.PlanStatus.SOLVED else 0,
    )
