"""Parameter validation of wetgran.md.Simulation: clear ValueError messages that name
the parameter and its valid range."""
from __future__ import annotations

import pytest

from wetgran.md import Simulation

pytestmark = pytest.mark.kernels   # no simulation is started: fast without JIT too


@pytest.mark.parametrize("kw, pattern", [
    (dict(phi=0.95), r"phi must be in \(0, 0.89\], got 0.95"),
    (dict(phi=0.0), r"phi must be in \(0, 0.89\]"),
    (dict(phi=float("nan")), r"phi must be in"),
    (dict(n=1), r"n must be an integer >= 2, got 1"),
    (dict(n=10.5), r"n must be an integer"),
    (dict(s_crit=0.3), r"s_crit must be in \(0, 0.2\], got 0.3"),
    (dict(s_crit=0.0), r"s_crit must be in \(0, 0.2\]"),
    (dict(n_steps=0), r"n_steps must be an integer >= 1, got 0"),
    (dict(temperature=0.0), r"temperature must be in \(0, inf\), got 0.0"),
    (dict(temperature=-1), r"temperature must be in"),
    (dict(delta=0.2), r"delta must be in \[0, 0.2\), got 0.2"),
    (dict(delta=-0.01), r"delta must be in \[0, 0.2\)"),
    (dict(thermostat_rate=0.0), r"thermostat_rate must be in \(0, inf\)"),
    (dict(aspect=10.0), r"aspect must be in \[1/6, 6\]"),
    (dict(seed=-1), r"seed must be an integer >= 0"),
    (dict(n=5, phi=0.8), r"n too small for phi=0.8.*need n >= \d+"),
    (dict(phi="abc"), r"phi must be a number"),
])
def test_bad_parameters_raise_clear_value_errors(kw, pattern):
    with pytest.raises(ValueError, match=pattern):
        Simulation(**kw)


def test_free_cooling_needs_no_thermostat_rate():
    sim = Simulation(n=16, phi=0.2, free_cooling=True, thermostat_rate=0.0)
    assert sim.n == 16


def test_run_needs_events_or_time():
    sim = Simulation(n=16, phi=0.2)
    with pytest.raises(ValueError, match="events or time"):
        sim.run()
    with pytest.raises(ValueError, match="events must be an integer >= 0"):
        sim.run(events=-3)
