"""wetgran.stats and wetgran.md.blocks: means, honest errors, drift, stationarity.

Reference values: exact formulas (the SEM, the AR(1) statistical inefficiency
g = (1 + rho)/(1 - rho)), exact identities of the engine (the bridge balance), and the same
window measured a second way (a reset per block against the recorder's differences).
"""
import math

import numpy as np
import pytest

from wetgran import stats
from wetgran.tolerances import STATIONARY_DRIFT_SIGMA


def ar1(rng, n, rho, size=None):
    """Stationary AR(1) series of unit variance (exact start from the stationary law)."""
    shape = (n,) if size is None else (size, n)
    e = rng.normal(size=shape) * math.sqrt(1 - rho * rho)
    x = np.empty(shape)
    x[..., 0] = rng.normal(size=shape[:-1]) if size is not None else rng.normal()
    for i in range(1, n):
        x[..., i] = rho * x[..., i - 1] + e[..., i]
    return x


def test_mean_sem_is_the_textbook_formula():
    v = np.array([1.0, 2.0, 4.0, 8.0])
    w = np.array([1.0, 1.0, 2.0, 0.5])
    m, e = stats.mean_sem(v, w)
    assert m == pytest.approx((1 + 2 + 8 + 4) / 4.5)
    assert e == pytest.approx(np.std(v, ddof=1) / 2)
    assert stats.mean_sem([np.nan, 3.0]) == (3.0, pytest.approx(float("nan"), nan_ok=True))
    assert all(math.isnan(x) for x in stats.mean_sem([]))


def test_statistical_inefficiency_of_white_noise_and_ar1():
    rng = np.random.default_rng(1)
    assert stats.statistical_inefficiency(rng.normal(size=5000)) == pytest.approx(1.0, abs=0.25)
    # AR(1): g = 1 + 2 sum_k rho^k = (1 + rho) / (1 - rho) = 9 for rho = 0.8
    g = stats.statistical_inefficiency(ar1(rng, 40000, 0.8))
    assert g == pytest.approx(9.0, rel=0.2)
    assert stats.statistical_inefficiency([1.0, 1.0, 1.0, 1.0]) == 1.0
    assert stats.statistical_inefficiency([1.0, 2.0]) == 1.0


def test_honest_error_covers_the_scatter_of_means_of_correlated_series():
    rng = np.random.default_rng(2)
    x = ar1(rng, 400, 0.8, size=300)
    means = x.mean(axis=1)
    errs = np.array([stats.honest_error(row) for row in x])
    naive = np.array([stats.sem(row) for row in x])
    true = np.std(means, ddof=1)
    assert np.median(naive) < 0.6 * true            # the plain SEM underestimates
    assert np.median(errs) == pytest.approx(true, rel=0.25)


def test_drift_recovers_a_linear_trend_and_its_change():
    t = np.arange(10.0) + 0.5
    d = stats.drift(t, 2.0 + 0.3 * t)
    assert d.slope == pytest.approx(0.3)
    assert d.change == pytest.approx(0.3 * 9)
    assert d.sigma > 1e6
    c = stats.drift(t, np.full(10, 4.0))
    assert (c.slope, c.sigma) == (0.0, 0.0)
    assert math.isnan(stats.drift([1.0, 2.0], [1.0, 2.0]).sigma)


def test_drift_threshold_false_alarms_and_detection_on_ten_blocks():
    """The verdict's threshold (tolerances.STATIONARY_DRIFT_SIGMA): on stationary, mildly
    correlated 10-block series it flags few; a trend of 6 block-scatters over the window
    (t ~ 5.5) is flagged almost always, one of 3 about half the time
    (the change's own error is sqrt(12) SEM whatever the number of blocks)."""
    rng = np.random.default_rng(3)
    t = np.arange(10.0) + 0.5
    x = ar1(rng, 10, 0.3, size=600)
    sig = np.array([stats.drift(t, row).sigma for row in x])
    false_alarm = np.mean(np.abs(sig) > STATIONARY_DRIFT_SIGMA)
    assert false_alarm < 0.06
    for scatters, lo, hi in ((6.0, 0.85, 1.0), (3.0, 0.25, 0.7)):
        y = rng.normal(size=(300, 10)) + scatters * t / 10
        hit = np.mean(np.abs([stats.drift(t, row).sigma for row in y]) > STATIONARY_DRIFT_SIGMA)
        assert lo < hit <= hi, (scatters, hit)


def test_drift_limit_is_student_t_at_the_reference_tail():
    """drift_limit: the reference limit at 10 blocks and above; below, the Student-t quantile
    (n - 2 degrees of freedom) of the tail that 3 has with 8 degrees of freedom.  Reference
    numbers from scipy.stats.t directly: t_4 at that tail is 3.93, t_1 is 37.3."""
    from scipy.stats import t as student_t
    tail = student_t.sf(STATIONARY_DRIFT_SIGMA, 8)
    assert stats.drift_limit(10) == stats.drift_limit(40) == STATIONARY_DRIFT_SIGMA
    for n in (3, 4, 6, 8, 9):
        assert student_t.sf(stats.drift_limit(n), n - 2) == pytest.approx(tail, rel=1e-9)
    assert stats.drift_limit(6) == pytest.approx(3.93, abs=0.01)
    assert stats.drift_limit(2) == math.inf


@pytest.mark.parametrize("n", [6, 8])
def test_short_windows_keep_the_false_alarm_rate(n):
    """A fixed limit of 3 flags white-noise windows of 6 blocks 4 % of the time per observable
    (t_4 tail) instead of 1.7 %; the calibrated limit keeps about 1.7 % (binomial 2-sigma band of
    2000 windows: under 3 %), with the slope error inflated by sqrt(g) making it smaller still."""
    rng = np.random.default_rng(11)
    t = np.arange(float(n)) + 0.5
    sig = np.abs([stats.drift(t, row).sigma for row in rng.normal(size=(2000, n))])
    assert np.mean(sig > stats.drift_limit(n)) < 0.03
    flagged = [stats.stationarity(t, {"a": row})["stationary"] is False for row in rng.normal(size=(400, n))]
    assert np.mean(flagged) < 0.04


def test_too_few_blocks_give_no_verdict():
    """Below STATIONARY_MIN_BLOCKS the verdict is None even for a clear ramp (a pass there would
    be no evidence); the drift columns are still reported from 3 blocks on."""
    from wetgran.tolerances import STATIONARY_MIN_BLOCKS
    t = np.arange(float(STATIONARY_MIN_BLOCKS - 1))
    st = stats.stationarity(t, {"a": 2.0 * t + 0.01 * np.sin(t)})
    assert st["stationary"] is None and st["a_drift"] == pytest.approx(2.0 * t[-1], rel=0.01)
    t6 = np.arange(float(STATIONARY_MIN_BLOCKS))
    assert stats.stationarity(t6, {"a": 2.0 * t6 + 0.01 * np.sin(t6)})["stationary"] is False


def test_stationarity_verdict():
    t = np.arange(10.0)
    rng = np.random.default_rng(4)
    flat = stats.stationarity(t, {"a": rng.normal(size=10), "b": np.full(10, 1.0)})
    assert flat["stationary"] is True and flat["b_drift"] == 0.0
    aged = stats.stationarity(t, {"a": rng.normal(size=10) * 0.01 + t, "b": np.full(10, 1.0)})
    assert aged["stationary"] is False and aged["a_drift"] == pytest.approx(9, rel=0.01)
    assert stats.stationarity([0.0, 1.0], {"a": [1.0, 2.0]})["stationary"] is None


def test_equilibration_finds_the_end_of_a_transient():
    rng = np.random.default_rng(5)
    x = np.r_[np.linspace(5.0, 0.0, 50), rng.normal(size=400)]
    t0, g, neff = stats.equilibration(x)
    assert 30 <= t0 <= 80 and g >= 1.0 and neff > 100


def test_bridge_balance_and_block_text():
    dk, sig = stats.bridge_balance(110, 100, 40)
    assert dk == 0.5 and math.isnan(sig)
    dk, sig = stats.bridge_balance(10, 10, 40, [4.0, 4.1, 3.9, 4.0, 4.05])
    assert dk == 0.0 and sig == 0.0
    v = [1.5, -2.25e-7, 3.0]
    assert np.allclose(stats.text_to_blocks(stats.blocks_to_text(v)), v)
    assert stats.text_to_blocks(float("nan")).size == 0


def test_sign_test_against_the_binomial_law():
    # 10 of 10 positive: p = 2 / 2^10 exactly
    assert stats.sign_test(np.ones(10)) == (10, 10, pytest.approx(2 / 1024))
    k, n, p = stats.sign_test([1, -1, 2, -2, 0, np.nan])
    assert (k, n) == (2, 4) and p == pytest.approx(1.0)


@pytest.fixture(scope="module")
def wet_sim():
    from wetgran.md import Simulation
    sim = Simulation(n=96, phi=0.7, temperature=0.2, s_crit=0.07, seed=2)
    sim.run(time=1.0)
    return sim


def test_recorder_blocks_equal_a_reset_per_block(wet_sim):
    """Block means from differences of the window integrals equal those of a measurement
    reset at every block boundary (same start state, so the same trajectory bitwise)."""
    from wetgran.md import Simulation
    from wetgran.md.blocks import BlockRecorder
    a, b = Simulation.from_state(wet_sim.state()), Simulation.from_state(wet_sim.state())
    a.reset_measurements()
    rec = BlockRecorder(a)
    ref = []
    for _ in range(4):
        a.run(time=0.5)
        rec.record()
        b.reset_measurements()
        b.run(time=0.5)
        o = b.observables()
        ref.append((o["bridges_per_particle"], o["temperature"], o["pressure"], o["pressure_tensor"][0][1]))
    s = rec.series()
    for k, col in zip(("K", "T_x", "P", "P_xy"), np.array(ref).T):
        assert np.allclose(s[k], col, rtol=1e-9, atol=1e-12), k
    assert np.allclose(np.diff(np.r_[s["t_start"][:1], s["t_end"]]), 0.5)


def test_bridge_balance_is_the_exact_change_of_instantaneous_k(wet_sim):
    """K_end - K_start = 2 (formations - ruptures) / N: every bridge forms at a collision and
    ends at a rupture (an exact identity of the engine's counters)."""
    from wetgran.md import Simulation
    from wetgran.md.blocks import BlockRecorder
    sim = Simulation.from_state(wet_sim.state())
    k0 = sim.observables()["bridges_per_particle_instant"]
    sim.reset_measurements()
    rec = BlockRecorder(sim)
    for _ in range(6):
        sim.run(time=0.4)
        rec.record()
    out = rec.summary()
    k1 = sim.observables()["bridges_per_particle_instant"]
    assert out["K_balance"] == pytest.approx(k1 - k0, abs=1e-12)
    assert out["blocks"] == 6 and out["age"] == pytest.approx(out["age_start"] + 2.4)
    for k in ("K", "T_x", "P", "P_xy", "lcf"):
        assert f"{k}_drift_sigma" in out and len(stats.text_to_blocks(out[f"{k}_blocks"])) == 6
    assert out["stationary"] in (True, False)


def test_md_run_rows_carry_stationarity_and_run_length():
    from wetgran.sweep.tasks import md_run
    r = md_run(dict(n=96, phi=0.7, temperature=0.2, measure_time=2.0, equilibrate_time=0.5, blocks=6, seed=1))
    assert r["age"] == pytest.approx(2.5) and r["age_start"] == pytest.approx(0.5)
    assert r["time_measured"] == pytest.approx(2.0)
    assert isinstance(r["stationary"], bool)
    assert 0.0 <= r["psi6"] <= 1.0 and math.isfinite(r["pressure_xy_err"])
    assert stats.mean_sem(stats.text_to_blocks(r["K_blocks"]))[0] == pytest.approx(r["bridges_per_particle"], rel=1e-9)
