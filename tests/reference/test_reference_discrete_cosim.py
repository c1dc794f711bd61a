"""Stability of the discrete co-simulation map (reference/discrete_cosim.py, issues 6 and 7)."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from reference.discrete_cosim import (
    DiscreteCosim,
    DiscreteInputError,
    build_discrete_case,
    continuous_floquet,
    discrete_stability,
    fit_decay_rate,
    lag_perturbation_decay,
)

SLOW = os.environ.get("ACSR_SLOW") == "1"


@pytest.fixture(scope="module")
def rigid_case():
    return build_discrete_case(0.3, "rigid")


@pytest.fixture(scope="module")
def rigid_floquet(rigid_case):
    return continuous_floquet(rigid_case)[0]


def _mode(modes, dof: str, phase: int, freq: float):
    """The mode of blade DOF ``dof`` and inter-blade phase ``phase`` nearest ``freq`` [1/rev]
    (not a mode of the coupling scheme: connector share below 0.5)."""
    cands = [m for m in modes if m.blade_dof == dof and m.blade_phase == phase
             and getattr(m, "connector_share", 0.0) < 0.5 and abs(m.frequency_per_rev - freq)
             < 0.05]
    assert cands, f"no {dof} m={phase} mode near {freq}/rev"
    return min(cands, key=lambda m: abs(m.frequency_per_rev - freq))


def test_rigid_split_jacobi_is_unstable_and_its_physical_exponents_converge(rigid_case,
                                                                           rigid_floquet):
    """(1) The FMU-level finding (Jacobi on acsr_bo105.ssp: NaN after 191 steps) is
    reproduced: a plain run at 2 deg from the master's start blows up within 2 revolutions, and
    the discrete map has multipliers outside the unit circle (growth > 50 1/s, hub roll/pitch
    with cyclic flap; 3 deg here for the test's run time, 2 deg in the docs).  (2) As h -> 0
    the physical exponents of the discrete map converge to the continuous Floquet exponents at
    first order (held inputs): the errors of the collective and the progressive lag modes
    halve from 3 to 1.5 deg, the Richardson extrapolation lands within 2 % of Floquet, and the
    regressive lag mode and the slowest suspension mode agree within 1 % and 2 %."""
    jac_coarse = discrete_stability(rigid_case, "jacobi", 3.0)
    assert len(jac_coarse.unstable) >= 3
    worst = jac_coarse.modes[0]
    assert worst.decay_rate_per_s < -50.0
    assert worst.hub_dof in ("alx", "aly")
    cosim = DiscreteCosim(rigid_case, 2.0, "jacobi")
    with pytest.raises(ValueError, match="not finite"):
        cosim.run(360)
    assert 150 < cosim.time / cosim.dt < 260

    jac_fine = discrete_stability(rigid_case, "jacobi", 1.5)
    for dof, phase, freq in (("v1", 0, 0.6619), ("v1", 3, 1.8101)):
        fl = _mode(rigid_floquet.modes, dof, phase, freq).decay_rate_per_s
        e2 = _mode(jac_coarse.modes, dof, phase, freq).decay_rate_per_s - fl
        e1 = _mode(jac_fine.modes, dof, phase, freq).decay_rate_per_s - fl
        assert 1.7 < e2 / e1 < 2.3, (dof, phase, e2, e1)
        assert abs(2 * e1 - e2) < 0.02 * fl
    lag_f = rigid_floquet.regressive_lag()
    for disc in (jac_coarse, jac_fine):
        lag_d = disc.regressive_lag()
        assert abs(lag_d.decay_rate_per_s / lag_f.decay_rate_per_s - 1) < 0.01
        assert abs(lag_d.frequency_per_rev - lag_f.frequency_per_rev) < 0.002
        slow = [m for m in disc.modes if m.frequency_per_rev < 1e-6 and m.blade_fraction < 0.05
                and m.decay_rate_per_s > 0]
        assert abs(slow[0].decay_rate_per_s / 0.1841 - 1) < 0.02


def test_lag_perturbation_decay_matches_floquet(rigid_case, rigid_floquet):
    """Issue 7: a perturbation of the regressive lag mode in the co-simulation (core level,
    the case's converged-interface scheme at 2 deg; the FMUs step their cores bit for bit)
    decays at the Floquet damping of that mode within 10 %."""
    lag = rigid_floquet.regressive_lag()
    res = lag_perturbation_decay(rigid_case, "iterative", 2.0, revolutions=16,
                                 from_orbit=False, newton_iterations=2, skip_revs=4.0)
    # the lag response itself (cyclic lag coordinate, non-rotating frame): measured +0.3 %
    assert abs(res["decay_rate_lag_per_s"] / lag.decay_rate_per_s - 1) < 0.03
    assert abs(res["frequency_lag_hz"] / lag.frequency_hz - 1) < 0.01
    # what the airframe feels (hub side force): measured +4 % (other modes in the signal)
    assert abs(res["decay_rate_per_s"] / lag.decay_rate_per_s - 1) < 0.10


def test_fit_decay_rate_recovers_a_damped_sine():
    """The fit against a closed form: exp(-0.65 t) sin(2 pi 1.93 t + 0.4) plus a small
    faster-decaying component."""
    t = np.linspace(0.0, 1.5, 2000)
    y = np.exp(-0.65 * t) * np.sin(2 * np.pi * 1.93 * t + 0.4) + 0.01 * np.exp(-20 * t)
    sigma, f = fit_decay_rate(t[200:], y[200:], 1.9)
    assert abs(sigma - 0.65) < 0.005
    assert abs(f - 1.93) < 1e-3


def test_bad_input_names_the_parameter(rigid_case):
    with pytest.raises(DiscreteInputError, match="split"):
        build_discrete_case(0.3, "elastic")
    with pytest.raises(DiscreteInputError, match="mu"):
        build_discrete_case(0.9)
    with pytest.raises(DiscreteInputError, match="step_deg"):
        DiscreteCosim(rigid_case, 7.0)
    with pytest.raises(DiscreteInputError, match="algorithm"):
        DiscreteCosim(rigid_case, 2.0, "implicit")
    with pytest.raises(DiscreteInputError, match="extrapolation"):
        DiscreteCosim(rigid_case, 2.0, "iterative", extrapolation=1)
    with pytest.raises(DiscreteInputError, match="hub_substeps"):
        DiscreteCosim(rigid_case, 2.0, hub_substeps=0)
    with pytest.raises(DiscreteInputError, match="newton_iterations"):
        DiscreteCosim(rigid_case, 2.0, "iterative", newton_iterations=0)
    assert issubclass(DiscreteInputError, ValueError)


def test_cli_stability_writes_table_csv_and_png(tmp_path, capsys):
    """`acsr stability`: exit 0, the table, CSV columns, a PNG; a user mistake in a fresh
    process is one line with exit status 2 and no traceback."""
    from orchestrator.cli import main

    status = main(["stability", "--mu", "0.3", "--algorithm", "gauss-seidel", "--step-deg",
                   "3", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert status == 0
    assert "unstable multipliers: 10" in out and "| f [1/rev] |" in out
    with (tmp_path / "stability.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert {"discrete", "floquet"} <= {r["source"] for r in rows}
    assert any(float(r["multiplier_abs"]) > 1.0 for r in rows if r["source"] == "discrete")
    assert (tmp_path / "stability.png").stat().st_size > 10_000
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    for argv, word in ((["--step-deg", "7"], "step_deg"), (["--mu", "0.6"], "--mu"),
                       (["--controller", "missing.fmu"], "missing.fmu")):
        bad = subprocess.run([sys.executable, "-m", "orchestrator.cli", "stability", *argv],
                             capture_output=True, text=True, env=env, timeout=120)
        assert bad.returncode == 2
        assert bad.stderr.count("\n") == 1 and word in bad.stderr
        assert "Traceback" not in bad.stderr


@pytest.mark.skipif(not SLOW, reason="opt-in (ACSR_SLOW=1): builds the FMUs, about 60 s")
@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_core_cosim_equals_the_master_on_the_built_ssp(tmp_path_factory, rigid_case, algorithm):
    """The core-level scheme is what the master does with the FMUs: 40 steps of Jacobi /
    Gauss-Seidel (SSD order: Controller, Rotor, Fuselage) on acsr_bo105.ssp give the same hub
    loads and hub kinematics bit for bit."""
    from orchestrator.build import build
    from orchestrator.master import simulate

    dist = Path(tmp_path_factory.getbasetemp()) / "stab_dist"
    if not (dist / "acsr_bo105.ssp").is_file():
        build(dist)
    cosim = DiscreteCosim(rigid_case, 2.0, algorithm)
    n = 40
    res = simulate(dist / "acsr_bo105.ssp", n * cosim.dt, cosim.dt, algorithm=algorithm,
                   log=None, estimate_loop_gain=False)
    f_names = [f"Rotor.hub.{q}" for q in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")]
    h_names = [f"Fuselage.hub.{q}" for q in ("x", "y", "z", "rx", "ry", "rz", "vx", "vy", "vz",
                                             "wx", "wy", "wz", "ax", "ay", "az", "alx", "aly",
                                             "alz")]
    f_idx = [res.names.index(n_) for n_ in f_names]
    h_idx = [res.names.index(n_) for n_ in h_names]
    for k in range(n + 1):
        if k:
            cosim.step()
        np.testing.assert_array_equal(res.values[k, f_idx], cosim.F)
        np.testing.assert_array_equal(res.values[k, h_idx], cosim.y[cosim.i_hub])


@pytest.mark.skipif(not SLOW, reason="opt-in (ACSR_SLOW=1): about 40 s")
def test_instantaneous_split_destabilises_the_collective_lag_mode():
    """With M_inst the collective lag / hub yaw mode (v1, m = 0; a physical mode, connector
    share ~0) grows in the discrete map, at a rate that halves with the step (first-order hold
    error), while Floquet has it decaying: 1 deg and 0.5 deg Gauss-Seidel."""
    case = build_discrete_case(0.3, "instantaneous")
    fl = _mode(continuous_floquet(case)[0].modes, "v1", 0, 0.66).decay_rate_per_s
    assert fl > 0.5
    rates = []
    for h in (1.0, 0.5):
        st = discrete_stability(case, "gauss-seidel", h)
        lag = _mode(st.modes, "v1", 0, 0.64)
        assert lag.decay_rate_per_s < 0 and lag.connector_share < 0.1
        rates.append(lag.decay_rate_per_s - fl)
    assert 1.7 < rates[0] / rates[1] < 2.5


@pytest.mark.skipif(not SLOW, reason="opt-in (ACSR_SLOW=1): about 60 s")
def test_imp_loop_discrete_map_has_no_mode_slower_than_the_suspension(rigid_case):
    """Issue 7's 0.13 1/s: the discrete map with the IMP (one step delayed, one interface
    correction per step) has no mode decaying slower than the suspension's 0.184 1/s; its IMP
    modes (near Nb/rev, no blade share) agree with Floquet's within 5 %."""
    import tempfile

    from fmus.controller import load_controller
    from fmus.controller.fmu_adapter import DESIGN_FILE
    from orchestrator.build.controllers import controller_spec

    with tempfile.TemporaryDirectory() as tmp:
        spec = controller_spec("imp", work_dir=tmp)
        ctrl = load_controller(spec.resource_files[DESIGN_FILE])
    fl, _ = continuous_floquet(rigid_case, ctrl)
    st = discrete_stability(rigid_case, "iterative", 2.0, ctrl, newton_iterations=1)
    assert not st.unstable
    assert st.modes[0].decay_rate_per_s > 0.18
    imp_d = sorted(m.decay_rate_per_s for m in st.modes
                   if m.frequency_per_rev < 0.01 and m.blade_fraction < 0.01
                   and 1.0 < m.decay_rate_per_s < 1.4)
    imp_f = sorted(m.decay_rate_per_s for m in fl.modes
                   if m.frequency_per_rev < 0.01 and m.blade_fraction < 0.01
                   and 1.0 < m.decay_rate_per_s < 1.4)
    assert len(imp_d) >= 3 and len(imp_f) >= 3
    assert abs(imp_d[0] / imp_f[0] - 1) < 0.05
