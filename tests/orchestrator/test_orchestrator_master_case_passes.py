"""Interface passes per step of the iterative scheme on the helicopter case (issue 6).

The rotor/airframe interface (loop gain 0.99 at 2 deg) with the case's scheme (Newton on the
fixed interface Jacobian, rtol 1e-6, the controller explicit): with the cubic predictor and the
interface scales carried across ``run`` calls, one Newton correction converges every step once
the start transient has passed.  A pass count, not a timing.
"""

from __future__ import annotations

from orchestrator.master import Master


def test_orchestrator_master_case_two_passes_per_step(dist, tmp_path):
    from orchestrator.case.prepare import write_case_system
    from orchestrator.case.runner import CaseOptions, case_setup, rotor_interface_values

    system = dist / "acsr_bo105.ssp"
    options = CaseOptions(mu=0.3, controller="imp", progress=False, plots=False, csv=False)
    setup = case_setup(system, options)
    case_ssp, _, _ = write_case_system(system, tmp_path, 0.3, setup.nb, "imp", setup.step,
                                       rotor_values=rotor_interface_values(options))
    passes = []
    with Master(case_ssp, setup.master_options, log=None) as master:
        for _ in range(4):  # one revolution per call, as the case runner does
            stats = master.run(master.time + setup.rev_time).stats
            assert stats.not_converged_steps == 0
            assert stats.residual_max <= 1e-6
            passes.append(stats.iterations_total / stats.steps)
    # the start transient from the trim state takes more, then two passes per step
    assert passes[0] < 3.2, passes
    assert max(passes[2:]) < 2.02, passes
