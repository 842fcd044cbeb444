"""The four cores one after the other, tick by tick, with no bus: flight → washout → planner →
plant, each built and fed as its service does (app/chain.py), each output made into its message
as its shell does.
Per tick, µs (median): each core, the message building, the chain; and the speed factor the
chain alone would allow, ΔT / chain (a ceiling for one interpreter: the headless run adds the
bus and the recorder). Overhead scenario.

    .venv/bin/python benchmarks/core_chain.py [--ticks 5000] [--quick]

--quick: 100 ticks.
"""

from __future__ import annotations

import time

import numpy as np
from _common import REPO, figure, header, parser

from app import messages as m
from app.chain import planner_step, plant_step, start_planner, start_plant, washout_step
from app.runtime import run_clock, scenario_services, service_module
from app.scenario import load


def main() -> None:
    p = parser(__doc__)
    p.add_argument("--ticks", type=int, default=5000)
    args = p.parse_args()
    scenario = load(REPO / "scenarios" / "overhead.toml")
    clock = run_clock(scenario, realtime=False)
    ticks = 100 if args.quick else min(args.ticks, clock.steps)
    header(f"core chain: {ticks} ticks of the overhead flight, no bus")
    flight, washout, planner, plant = (
        service_module(name).make_core(scenario, clock) for name in scenario_services(scenario)
    )
    spent = np.zeros((ticks, 5))  # flight, washout, planner, plant, messages; s
    now = time.perf_counter
    for k in range(1, ticks + 1):
        t_s, row = k * clock.dt, spent[k - 1]
        t0 = now()
        out = flight.step()
        t1 = now()
        cue = m.from_core(m.Cue, out, k, t_s)
        t2 = now()
        out = washout_step(washout, cue)
        t3 = now()
        ref = m.from_core(m.Reference, out, k, t_s)
        t4 = now()
        if k == 1:  # the start of a run, as the shells do
            start_planner(planner, ref)
        out = planner_step(planner, ref)
        t5 = now()
        cmd = m.from_core(m.Command, out, k, t_s)
        t6 = now()
        if k == 1:
            start_plant(plant, cmd, clock.dt)
        out = plant_step(plant, cmd)
        t7 = now()
        m.from_core(m.PlantState, out, k, t_s)
        t8 = now()
        row[:] = (t1 - t0, t3 - t2, t5 - t4, t7 - t6, (t2 - t1) + (t4 - t3) + (t6 - t5) + (t8 - t7))
    us = spent * 1e6
    for i, name in enumerate(("flight", "washout", "planner", "plant", "messages")):
        figure(f"chain {name} median", float(np.median(us[:, i])), "µs")
    chain = us.sum(axis=1)
    figure("chain tick median", float(np.median(chain)), "µs")
    figure("chain speed factor ceiling", clock.dt * 1e6 / float(np.mean(chain)), "×")


if __name__ == "__main__":
    main()
