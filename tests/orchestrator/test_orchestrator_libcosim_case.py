"""Cross-check with a third-party master on the helicopter case (issue 6 item 8): the case SSP
of ``acsr build`` runs unchanged in OSP libcosim (``CosimExecution.from_ssp_file``, integer
nanosecond step) and its fixed-step results equal our Jacobi master's at the same step.

Both masters must start alike.  libcosim transfers the connections during initialisation
mode, when the Rotor's outputs are not yet computed, so its Fuselage initialises with hub
loads 0; our master initialises each FMU with its start values and then sets the inputs from
the initial outputs.  Binding the Fuselage's hub-load inputs to 0 in the SSP (a plain SSP
parameter set) gives both the same start.

When explicit coupling is stable on the case (a weak rotor/airframe loop), the Nb/rev
amplitudes of the monitored outputs over the last of three revolutions must agree within 1 %.
Where explicit coupling diverges with the current interface split (loop gain >= 1, both runs
grow until the Rotor refuses a step), the test says so and compares the time series sample by
sample over the steps both complete (the first revolution), which is also meaningful: the same
divergent trajectory, step for step.

Both masters run in child processes with the Rotor's numpy kernels (``ACSR_NO_NUMBA=1``, the
same FMU): libcosim extracts the FMU afresh per run, so the numba kernels would compile in its
process every time (15 s of CPU, a minute on a loaded machine); the numba and numpy kernels
agree to round-off (docs/rotor_verification.md).  ``acsr bench case`` times libcosim with
numba.
"""

from __future__ import annotations

import sys
import warnings

import numpy as np
import pytest

from orchestrator.benchmark import libcosim_series_in_child, run_child_json
from orchestrator.case.harmonics import harmonic_phasors
from orchestrator.ssp import rewrite_ssp

pytest.importorskip("libcosimpy.CosimExecution",
                    reason="libcosimpy is not installed (pip install libcosimpy): no libcosim "
                    "cross-check of the case")

STEPS_PER_REV = 180
SIGNALS = ["Fuselage.pilot.ax", "Fuselage.pilot.az", "Fuselage.rearcabin.ay", "Fuselage.cg.ax",
           "Fuselage.hub.az", "Rotor.hub.Fx", "Rotor.hub.Fz", "Rotor.hub.Mx", "Rotor.hub.My"]


_OURS = """
import json, os, sys
import numpy as np
from orchestrator.errors import FmuCallError
from orchestrator.master import Master, MasterOptions
ssp, out = sys.argv[1], sys.argv[5]
h, per_rev, revs = float(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
rows, names, stopped = [], [], None
options = MasterOptions(step=h, algorithm="jacobi", estimate_loop_gain=False)
with Master(ssp, options, log=None) as m:
    try:
        for _ in range(revs):
            r = m.run(m.time + per_rev * h)
            names = r.names
            rows.append(r.values[:-1])
    except FmuCallError as exc:
        stopped = [m.time, str(exc)]
np.save(out, np.vstack(rows) if rows else np.empty((0, 0)))
print("RESULT " + json.dumps({"names": names, "stopped": stopped}), flush=True)
os._exit(0)
"""


def test_orchestrator_libcosim_case_matches_our_jacobi(dist, tmp_path):
    omega = 44.4
    step_ns = round(2 * np.pi / omega / STEPS_PER_REV * 1e9)  # libcosim: whole nanoseconds
    h = step_ns * 1e-9
    ssp = rewrite_ssp(dist / "acsr_bo105.ssp", tmp_path / "case.ssp", parameters={
        "Fuselage": {f"hub.{n}": 0.0 for n in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")}})
    revs = 3
    n_steps = revs * STEPS_PER_REV
    numpy_kernels = {"ACSR_NO_NUMBA": "1"}
    info, _ = run_child_json([sys.executable, "-c", _OURS, str(ssp), repr(h),
                              str(STEPS_PER_REV), str(revs), str(tmp_path / "ours.npy")],
                             600, "our Jacobi child", numpy_kernels)
    ours, names = np.load(tmp_path / "ours.npy"), info["names"]
    # libcosim as far as our run went (past a refused step its teardown can abort)
    diverged = info["stopped"] is not None
    theirs = libcosim_series_in_child(ssp, step_ns, STEPS_PER_REV if diverged else n_steps,
                                      SIGNALS, tmp_path, env=numpy_kernels)
    assert theirs is not None
    if not diverged:
        assert theirs["ok"] and theirs["steps"] == n_steps
        last = slice(n_steps - STEPS_PER_REV, n_steps)
        for signal in SIGNALS:
            mine = abs(harmonic_phasors(ours[last, names.index(signal)], 4))
            other = abs(harmonic_phasors(theirs["series"][signal][last], 4))
            assert other == pytest.approx(mine, rel=0.01), signal
        return
    # explicit coupling diverges on this interface: say so, compare sample by sample
    warnings.warn(f"explicit (Jacobi) coupling diverges on the case with the current interface "
                  f"split (our run stopped at t = {info['stopped'][0]:.4g} s: "
                  f"{info['stopped'][1]}); compared with libcosim sample by sample over the "
                  "first revolution instead of the Nb/rev amplitudes", stacklevel=1)
    n = STEPS_PER_REV
    assert len(ours) >= n and theirs["steps"] >= n
    for signal in SIGNALS:
        mine = ours[:n, names.index(signal)]
        other = theirs["series"][signal][:n]
        scale = np.max(np.abs(mine))
        assert np.max(np.abs(other - mine)) <= 1e-9 * scale, signal
    assert np.max(np.abs(ours[:n, names.index("Fuselage.pilot.az")])) > 100.0  # it diverges
    np.testing.assert_allclose(theirs["series"]["time"][:n], np.arange(n) * h, atol=1e-12)
