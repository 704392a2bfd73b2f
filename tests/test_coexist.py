"""Coexistence (slab) runs: start, profile analysis, the `coexist` CLI.

References: the slab start's own construction (number of discs, no overlaps, the target
packing fractions), the exact tanh profile for the fit, and the homogeneous dry hard-disc
fluid (no interface: `separated` false, P_xx = P_yy within errors, exact for an isotropic
fluid).
"""
import json
import subprocess
import sys

import numpy as np
import pytest

from wetgran.md import Simulation
from wetgran.md.analysis import fit_tanh_profile, tanh_profile
from wetgran.md.coexist import measure, slab_simulation


def test_slab_start_is_a_dense_slab_in_a_gas_without_overlaps():
    sim = slab_simulation(n=600, temperature=0.2, aspect=4, phi=0.35, seed=3)
    Lx, Ly = sim.box
    assert sim.n == 600 and abs(Lx / Ly - 4) < 1e-12
    assert sim.max_overlap() <= 1e-9
    assert sim.bridge == "constant-force"
    x = np.mod(sim._st.pos[:, 0], Lx)
    area = np.pi * sim._st.diam**2 / 4
    central = np.abs(x - Lx / 2) < 0.2 * Lx
    far = np.abs(x - Lx / 2) > 0.45 * Lx
    phi_c = area[central].sum() / (0.4 * Lx * Ly)
    phi_f = area[far].sum() / (0.1 * Lx * Ly)
    assert phi_c > 0.6 and phi_f < 0.1


def test_fit_recovers_an_exact_tanh_profile():
    Lx = 80.0
    x = np.linspace(0.5, Lx - 0.5, 80)
    true = (0.05, 0.8, 18.0, 1.3, 40.0)
    fit = fit_tanh_profile(x, tanh_profile(x, *true), Lx)
    assert np.allclose(fit, true, rtol=1e-4, atol=1e-4)


def test_homogeneous_fluid_is_not_separated_and_isotropic():
    sim = Simulation(n=512, phi=0.3, aspect=4.0, dry=True, free_cooling=True, seed=2)
    sim.run(events=50_000)
    r = measure(sim, time=20.0, equilibrate=0.0, blocks=4, dt_sample=0.5)
    assert r.separated is False
    assert abs(r.pressure_normal - r.pressure_tangential) < 4 * np.hypot(r.pressure_normal_err, r.pressure_tangential_err) + 1e-3
    assert r.bridge == "none"


def test_local_pressure_profile_sums_to_the_box_pressure():
    # the x-binned virial + kinetic profile is a partition of the box's exact virial pressure
    sim = Simulation(n=512, phi=0.3, aspect=4.0, dry=True, free_cooling=True, seed=2)
    r = measure(sim, time=10.0, equilibrate=0.0, blocks=2, dt_sample=0.25)
    assert np.mean(r.profile_pxx) == pytest.approx(r.pressure_normal, rel=0.03)
    assert np.mean(r.profile_pyy) == pytest.approx(r.pressure_tangential, rel=0.03)
    # trajectories are unchanged by the profile slots (the kernel only adds to them)
    a = Simulation(n=256, phi=0.4, temperature=0.3, seed=4)
    b = Simulation(n=256, phi=0.4, temperature=0.3, seed=4)
    from wetgran.md import _kernels as K
    b._st.acc = np.concatenate([b._st.acc, np.zeros(20)])
    a.run(events=20000)
    b.run(events=20000)
    assert np.array_equal(a._st.pos, b._st.pos) and b._st.acc[K.NACC:].any()


def test_cold_slab_is_separated():
    # T_x = 0.08: bridges (E_cb/T = 12) cannot evaporate the slab within the run
    sim = slab_simulation(n=512, temperature=0.08, aspect=4, seed=1)
    r = measure(sim, time=12.0, equilibrate=3.0, blocks=3, dt_sample=1.0)
    assert r.separated is True
    assert r.phi_dense - r.phi_gas > 0.3
    assert r.phi_dense_err < 0.05 and r.phi_gas_err < 0.05
    assert np.isfinite(r.psi6_dense) and 0 <= r.psi6_dense <= 1
    assert r.n_steps >= 8 and r.bridge == "constant-force"


@pytest.mark.slow
def test_cli_keys_and_bad_input(tmp_path):
    prof = tmp_path / "p.csv"
    out = subprocess.run([sys.executable, "-m", "wetgran", "coexist", "--temperature", "0.08", "--n", "300",
                          "--aspect", "3", "--time", "4", "--blocks", "2", "--json", "--profile-out", str(prof)],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    for k in ("phi_gas", "phi_gas_err", "phi_dense", "phi_dense_err", "temperature_gas", "temperature_dense",
              "pressure_normal", "pressure_normal_err", "psi6_dense", "interface_width", "n", "aspect", "bridge",
              "n_steps", "separated"):
        assert k in d
    assert d["n"] == 300 and d["aspect"] == pytest.approx(3.0)
    assert prof.read_text().splitlines()[0] == "x,phi,phi_err,temperature_x,pressure_xx,pressure_yy"
    for args, msg in ((["--temperature", "0"], "temperature must be in (0, inf)"),
                      (["--temperature", "0.1", "--aspect", "1"], "aspect must be in [2, 6]"),
                      (["--temperature", "0.1", "--n", "10"], "n must be an integer >= 256"),
                      (["--temperature", "0.1", "--s-crit", "0.5"], "s_crit must be in (0, 0.2]")):
        bad = subprocess.run([sys.executable, "-m", "wetgran", "coexist", *args], capture_output=True, text=True,
                             timeout=60)
        assert bad.returncode == 2 and msg in bad.stderr and "Traceback" not in bad.stderr


def test_classify_dense_by_order_and_mobility():
    """The class boundaries are the module's constants (|Psi_6| 0.3 and 0.7, D = 1e-3 d^2/time)."""
    from wetgran.md.coexist import DENSE_MOBILE_MIN, PSI6_CRYSTAL_MIN, PSI6_LIQUID_MAX, classify_dense
    assert classify_dense(0.1, 0.01) == "wet liquid"
    assert classify_dense(PSI6_LIQUID_MAX, 0.01) == "hexatic-like"
    assert classify_dense(PSI6_CRYSTAL_MIN, 0.01) == "crystal-like"
    assert classify_dense(0.1, 0.5 * DENSE_MOBILE_MIN) == "arrested wet liquid"
    assert classify_dense(0.1, float("nan")) == "wet liquid"      # mobility not measured: not called arrested
    assert classify_dense(0.8, 0.01, separated=False) == "none"
    assert classify_dense(float("nan"), 0.01) == "none"
