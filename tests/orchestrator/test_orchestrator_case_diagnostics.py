"""``orchestrator.case.diagnostics``: the decay-rate measurement of the IMP phase on a synthetic
run with a known transient, the smooth excitation start, argument checks, and one opt-in
(``ACSR_SLOW=1``) measurement of the co-simulation's held actuator transfer against the
controller's design loop matrix (docs/verify_imp.md section 3)."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

from orchestrator.case.diagnostics import _envelope, imp_transient_figure, loop_transfer
from orchestrator.case.summary import monitored_channels

NB, OMEGA, STEPS = 4, 44.4, 36


def _synthetic_run(folder: Path, rates: tuple[float, float], revs: int = 240) -> None:
    """A run folder whose controlled phase has Nb/rev amplitudes ``A (1 + a e^{-r1 t} +
    b e^{-r2 t})`` (a fast and a slow transient of known rates), 36 samples per revolution."""
    names, groups = monitored_channels()
    h = 2.0 * math.pi / OMEGA / STEPS
    t = np.arange(revs * STEPS) * h
    rng = np.random.default_rng(3)
    amp = rng.uniform(0.5, 2.0, len(names))
    phase = rng.uniform(0.0, 2 * np.pi, len(names))
    # per revolution constant envelope, so that each revolution's phasor is exact
    t_rev = np.floor(t / (STEPS * h)) * STEPS * h
    env = 1.0 + 0.5 * np.exp(-rates[0] * t_rev) + 1e-3 * np.exp(-rates[1] * t_rev)
    cols = amp * env[:, None] * np.cos(NB * OMEGA * t[:, None] + phase)
    head = ["time [s]", "phase (0 baseline, 1 controlled)"] + [f"{n} [x]" for n in names]
    rows = np.column_stack([t, np.ones_like(t), cols])
    with (folder / "timeseries.csv").open("w") as handle:
        handle.write(",".join(f'"{c}"' if "," in c else c for c in head) + "\n")
        np.savetxt(handle, rows, delimiter=",")
    (folder / "summary.json").write_text(json.dumps(
        {"case": {"steps_per_rev": STEPS, "step_s": h}}))


def test_diagnostics_transient_rates_of_a_known_two_rate_decay(tmp_path):
    """The fitted rates over revolutions 5-35 and 80-200 are the fast and the slow rate."""
    _synthetic_run(tmp_path, (1.2, 0.18))
    out = tmp_path / "transient.png"
    fitted = imp_transient_figure(str(tmp_path), str(out), {"design": 1.18})
    assert out.stat().st_size > 10_000
    for family, fit in fitted.items():
        assert fit["5-35"] == pytest.approx(1.2, rel=0.02), family
        assert fit["80-200"] == pytest.approx(0.18, rel=0.02), family


def test_diagnostics_excitation_ramp_is_smooth_and_reaches_one():
    ramp = 0.5
    values = [_envelope(t, 1.0, ramp) for t in np.linspace(0.9, 1.6, 71)]
    assert values[0] == 0.0 and values[-1] == 1.0
    assert np.all(np.diff(values) >= 0.0)
    assert _envelope(1.25, 1.0, ramp) == pytest.approx(0.5)
    assert _envelope(1.0, 1.0, 0.0) == 1.0


@pytest.mark.parametrize("kwargs, word", [({"amplitude": 0.0}, "amplitude"),
                                          ({"kinds": ("square",)}, "kinds"),
                                          ({"kinds": ()}, "kinds")])
def test_diagnostics_loop_transfer_bad_arguments_name_the_parameter(kwargs, word):
    with pytest.raises(ValueError, match=word):
        loop_transfer("no_such.ssp", **kwargs)


@pytest.mark.skipif(not os.environ.get("ACSR_SLOW"),
                    reason="opt-in (ACSR_SLOW=1): build, write a case and branch the "
                    "co-simulation five times, a few minutes")
def test_diagnostics_held_transfer_matches_the_controllers_design_loop(tmp_path, dist):
    """The co-simulation's sampled loop transfer from the command samples to the nine sensors
    (held, one step late) is the controller's design loop matrix within 4 %
    (measured 1.6 % with the 30-revolution baseline of docs/verify_imp.md), and far from the
    continuous-time ``H G_c``."""
    from orchestrator.case.prepare import write_case_system
    from orchestrator.case.verify import load_fmu_controller

    step = 2.0 * math.pi / OMEGA / 180
    case_ssp, _, _ = write_case_system(dist / "acsr_bo105.ssp", tmp_path, 0.3, 4, "imp", step)
    res = loop_transfer(str(case_ssp), baseline_revs=8, ramp_revs=2, revs=6, kinds=("held",))
    problem = load_fmu_controller(dist / "ImpController.fmu").problem
    G = res["held"][:len(res["sensors"])]
    # the sampled loop the design assumes (for target "sampled" also its effective matrix;
    # for the built target "continuous" the effective matrix is H G_design, checked below)
    G_loop = problem.design_loop_matrix()

    def rel(a, b):
        return np.linalg.norm(a - b, 2) / np.linalg.norm(b, 2)

    assert rel(G, G_loop) < 0.04
    assert rel(G, problem.hold_factor() * problem.design_matrix()) > 0.04
