"""WashoutConfig: paper defaults, bounds, and the scenario keys of docs/conventions.md."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from app import scenario as sc
from app.config import Config
from app.washout.config import WashoutConfig

SCENARIO = """\
name = "t"
duration_s = 1
[[segments]]
name = "level"
kind = "level"
duration_s = 1
"""


def test_defaults_are_the_papers() -> None:
    config = WashoutConfig()
    assert isinstance(config, Config)
    assert (config.omega_hp_rad_s, config.k_acc) == (1.5, 1.0)
    assert config.negative_g_compensation is True
    assert 0.0 < config.negative_g_eta < 1.0
    assert config.tilt_method == "quaternion"
    assert 0.0 < config.max_false_tilt_deg < 90.0, "a deliberate false tilt is never gross"


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("k_acc", 0.0),
        ("k_acc", -1.0),
        ("omega_hp_rad_s", 0.0),
        ("negative_g_eta", 0.0),
        ("negative_g_eta", 1.0),
        ("max_excursion_m", 0.0),
        ("tilt_rate_limit_rad_s", -0.1),
        ("rate_limit_rad_s", 0.0),
        ("tilt_method", "matrix"),
    ],
)
def test_invalid_value_is_an_error_naming_the_field(field: str, value: object) -> None:
    with pytest.raises(ValidationError) as err:
        WashoutConfig(**{field: value})
    assert err.value.errors()[0]["loc"] == (field,)


def test_every_field_is_documented() -> None:
    for name, info in WashoutConfig.model_fields.items():
        assert info.description, f"WashoutConfig.{name} has no docstring"


def test_command_line_override_switches_compensation_off(tmp_path) -> None:
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO)
    assert sc.load(path).washout.negative_g_compensation is True
    scenario = sc.load(
        path, ["washout.negative_g_compensation=false", "washout.negative_g_eta=0.3"]
    )
    assert scenario.washout.negative_g_compensation is False
    assert scenario.washout.negative_g_eta == 0.3
