"""Plant config: defaults are valid; a PD loop too fast for the integrator is refused."""

from __future__ import annotations

import pydantic
import pytest

from app.plant.config import PlantConfig


def test_defaults_are_valid() -> None:
    config = PlantConfig()
    assert config.timestep_s == 0.001 and config.bandwidth_hz > 0


def test_a_bandwidth_too_high_for_the_timestep_names_both() -> None:
    with pytest.raises(pydantic.ValidationError, match="bandwidth_hz = 40.0.*timestep_s"):
        PlantConfig(bandwidth_hz=40.0)
    PlantConfig(bandwidth_hz=40.0, timestep_s=0.0005)


@pytest.mark.parametrize(
    "field, value",
    [("damping_ratio", 0.0), ("hold_deceleration", 1.5), ("guard_tolerance", -1e-3)],
)
def test_out_of_range_values_are_refused(field: str, value: float) -> None:
    with pytest.raises(pydantic.ValidationError, match=field):
        PlantConfig(**{field: value})
