"""Gross false cues: the cell pushes the pilot the wrong way (docs/fidelity.md).

A gross false cue is an interval longer than `MIN_DURATION_S` in which the delivered specific
force at the head f_H points more than `MAX_ANGLE_DEG` away from the aircraft's f_A while both
exceed `MIN_FORCE_MPS2`: e.g. the pilot hangs in the straps while the aircraft's pilot is pressed
into the seat. Both forces are in their head frame (H and A, FLU), so the angle is that between
the two vectors as the pilots feel them.

One exception, the paper's own trade (section V-E, Fig. 7): ticks at which the aircraft's f_z is
negative and the washout's negative-G compensation acted (`Reference.negative_g_compensated`)
do not count: there the cell shows a push by reduced seat-ward force instead of turning over.
"""

from __future__ import annotations

import numpy as np

MIN_FORCE_MPS2 = 3.0
"""Both specific forces must exceed this, m/s²."""
MAX_ANGLE_DEG = 90.0
"""Angle between the forces above which a tick is grossly false, deg."""
MIN_DURATION_S = 0.3
"""An interval counts if it lasts longer than this, s."""


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) index ranges of the runs of True in a boolean array."""
    edges = np.diff(np.concatenate([[0], np.asarray(mask, np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist()
    return list(zip(starts, ends, strict=True))


def angles_deg(
    f_a: np.ndarray, f_b: np.ndarray, norm_a: np.ndarray, norm_b: np.ndarray
) -> np.ndarray:
    """Angle (deg) between two (n, 3) forces of row norms `norm_a`, `norm_b` (n,), row by row
    (the callers have the norms for their magnitude rules); 90° where either vanishes (it has no
    direction)."""
    cos = np.einsum("ij,ij->i", f_a, f_b) / np.maximum(norm_a * norm_b, 1e-12)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def gross_false_cue_intervals(
    f_aircraft: np.ndarray,
    f_delivered: np.ndarray,
    dt: float,
    exempt: np.ndarray | None = None,
) -> list[tuple[int, int]]:
    """[start, end) index ranges of gross false cues of forces (n, 3) in m/s² sampled every `dt`
    s; `exempt` (n,) marks ticks that never count (the negative-G trade)."""
    a, d = np.asarray(f_aircraft, float), np.asarray(f_delivered, float)
    na, nd = np.linalg.norm(a, axis=1), np.linalg.norm(d, axis=1)
    strong = (na > MIN_FORCE_MPS2) & (nd > MIN_FORCE_MPS2)
    false = strong & (angles_deg(a, d, na, nd) > MAX_ANGLE_DEG)
    if exempt is not None:
        false &= ~np.asarray(exempt, bool)
    return [(s, e) for s, e in runs(false) if (e - s) * dt > MIN_DURATION_S + 1e-9]


def summary(intervals: list[tuple[int, int]], dt: float) -> dict:
    """{count, total_s, longest_s} of index intervals sampled every `dt` s."""
    lengths = [(e - s) * dt for s, e in intervals]
    return {
        "count": len(lengths),
        "total_s": float(sum(lengths)),
        "longest_s": float(max(lengths, default=0.0)),
    }
