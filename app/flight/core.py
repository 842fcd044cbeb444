"""The flight core: a cue source per scenario, stepped once per base period ΔT.

`make_cue_source(scenario)` returns a `JSBSimCueSource` (JSBSim + maneuver autopilot + cue) or a
`SyntheticCueSource` (app/flight/synthetic.py); both give a `CueSample` at each new tick. No I/O
besides reading the aircraft file, no bus: the service shell (service.py) wraps it. A live stream
(cue_source 'fgnetfdm') is a `FGNetFDMFeed` instead: its socket, bound here, and the pure
`LiveCueSource` that gives the cue at any time (app/flight/live.py, live_service.py).
"""

from __future__ import annotations

from typing import Protocol

from app.errors import ConfigError, ScenarioError
from app.flight.autopilot import ManeuverAutopilot
from app.flight.config import load_aircraft
from app.flight.cue import CueSample, cue_from_state
from app.flight.live_service import FGNetFDMFeed
from app.flight.model import FlightModel
from app.flight.synthetic import SyntheticCueSource
from app.scenario import AIRCRAFT_DIR, Scenario


class CueSource(Protocol):
    def step(self) -> CueSample:
        """Advance one sample_time_s; return the cue at the new time."""
        ...


class JSBSimCueSource:
    """JSBSim flying the scenario's segments; the cue of each new tick.

    Raises:
        ScenarioError: the aircraft file is invalid or the aircraft does not trim.
    """

    def __init__(self, scenario: Scenario) -> None:
        aircraft = load_aircraft(scenario.aircraft.model, AIRCRAFT_DIR)
        ic = scenario.aircraft.initial
        try:
            self.model = FlightModel(
                aircraft.jsbsim_model,
                ic.altitude_ft,
                ic.airspeed_kt,
                ic.heading_deg,
                scenario.sample_time_s,
                tuple(aircraft.aileron_moments),
            )
        except ConfigError as err:
            raise ScenarioError(
                f"{scenario.name}: aircraft {scenario.aircraft.model!r} ({aircraft.jsbsim_model})"
                f" does not trim at {ic.altitude_ft:g} ft, {ic.airspeed_kt:g} kt, heading "
                f"{ic.heading_deg:g}°: {err}"
            ) from None
        self.autopilot = ManeuverAutopilot(
            list(scenario.segments),
            aircraft,
            self.model.trim_throttle,
            self.model.trim_airspeed_mps,
            scenario.sample_time_s,
            self.model.airframe,
        )

    def step(self) -> CueSample:
        """Autopilot on the current state, one JSBSim step, cue of the new state."""
        controls = self.autopilot.update(self.model.state)
        return cue_from_state(self.model.step(controls), self.autopilot.phase)


def make_cue_source(scenario: Scenario) -> CueSource | FGNetFDMFeed:
    """The scenario's cue source: JSBSim, synthetic or a live stream (`scenario.cue_source`).

    Raises:
        ScenarioError: the aircraft does not trim, or the live stream's address cannot be bound.
    """
    if scenario.cue_source == "fgnetfdm":
        listen = scenario.fgnetfdm.listen
        try:
            return FGNetFDMFeed(scenario.fgnetfdm)
        except OSError as err:
            raise ScenarioError(
                f"{scenario.name}: fgnetfdm.listen = {listen!r}: cannot receive on udp {listen}: "
                f"{err.strerror or err}"
            ) from None
    if scenario.cue_source == "synthetic":
        assert scenario.synthetic is not None  # the scenario schema requires it
        return SyntheticCueSource(scenario.synthetic, scenario.sample_time_s)
    return JSBSimCueSource(scenario)
