"""The resampler: exact on straight lines, never a step (also across late samples), and what
was read stays read."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from app.flight.resample import Resampler


def read(r: Resampler, times: np.ndarray) -> np.ndarray:
    return np.array([r.at(t)[0] for t in times])


def test_nothing_before_the_first_sample_then_its_value() -> None:
    r = Resampler()
    assert r.at(0.0) is None and r.newest_s is None
    r.push(1.0, np.array([5.0]))
    assert r.at(0.5)[0] == 5.0 and not r.held


def test_a_line_sampled_irregularly_reads_back_exactly() -> None:
    r = Resampler()
    rng = np.random.default_rng(1)
    t_samples = np.cumsum(rng.uniform(0.01, 0.03, 40))
    for t in t_samples:
        assert r.push(t, np.array([3.0 * t - 1.0, -t]))
    ticks = np.arange(t_samples[0], t_samples[-1], 0.004)
    got = np.array([r.at(t) for t in ticks])
    np.testing.assert_allclose(got[:, 0], 3.0 * ticks - 1.0, atol=1e-12)
    np.testing.assert_allclose(got[:, 1], -ticks, atol=1e-12)
    assert not r.held


def test_an_underrun_holds_then_ramps_to_the_late_sample() -> None:
    r = Resampler()
    r.push(0.0, np.array([0.0]))
    r.push(0.1, np.array([1.0]))
    assert r.at(0.05)[0] == 0.5
    assert r.at(0.2)[0] == 1.0 and r.held  # nothing newer than 0.1 s: hold
    assert r.newest_s == 0.2  # the hold is now a sample
    assert not r.push(0.15, np.array([9.0]))  # too late for its own time: refused
    assert r.push(0.3, np.array([3.0]))
    # from the hold at 0.2 s, not from the sample at 0.1 s: no step
    np.testing.assert_allclose(read(r, np.array([0.2, 0.25, 0.3])), [1.0, 2.0, 3.0])


@given(
    gaps=st.lists(st.floats(0.001, 0.2), min_size=2, max_size=30),
    values=st.lists(st.floats(-100.0, 100.0), min_size=30, max_size=30),
    lag=st.floats(0.0, 0.1),
)
def test_output_never_steps(gaps: list[float], values: list[float], lag: float) -> None:
    """Samples arrive at their time (pushed when the reading clock gets there) and are read
    `lag` later at 4 ms ticks: between two ticks the output moves by at most the steepest
    segment of the line through the samples and holds it went through, times the tick."""
    r = Resampler()
    times = np.cumsum(gaps)
    pending = list(zip(times, values, strict=False))
    out, vertices = [], []
    for t in np.arange(times[0], times[-1] + 0.2, 0.004):
        while pending and pending[0][0] <= t:
            ts, x = pending.pop(0)
            if r.push(ts, np.array([x])):
                vertices.append((ts, x))
        y = r.at(t - lag)
        if y is not None:
            if r.held:
                vertices.append((t - lag, y[0]))
            out.append(y[0])
    vertices.sort()
    steepest = max(
        (abs(b[1] - a[1]) / (b[0] - a[0]) for a, b in itertools.pairwise(vertices) if b[0] > a[0]),
        default=0.0,
    )
    assert np.all(np.abs(np.diff(out)) <= steepest * 0.004 * (1 + 1e-9) + 1e-9)
