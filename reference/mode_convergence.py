"""Fuselage-mode (N_e) convergence of the coupled Nb/rev results against the mode cut-off.

``python -m reference.mode_convergence [--blades 4,5] [--mu 0.3] [--multiples 4,6,8,10,12,14]
[--reference 250]`` prints, per blade number and advance ratio, the largest relative change of
the significant Nb/rev amplitudes (>= 1 % of their family's largest, as the acceptance rule)
between a fuselage model with every elastic mode up to ``k`` x Nb/rev (plus the
residual-flexibility vectors) and one with ``--reference`` elastic modes, for

* the baseline (actuators off);
* the nine-cabin-sensor IMP steady state with the controller designed on the coupled transfer
  of the cut-off model and held fixed while the plant gets the reference modes (a controller
  FMU of ``acsr build`` run against a Fuselage FMU with more modes);
* the same with the design following the model (each model designed on its own transfer).

This is the study that fixed the fuselage's default cut-off (``fmus.fuselage.model.
DEFAULT_CUTOFF_NBREV``, docs/fuselage.md "Reduced model").  Co-simulation's fixed rotor trim
(``trim="fixed"``), continuous-time IMP condition.  About 3 s per model on one core.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence

import numpy as np

from .case import build_case
from .compare import family
from .coupled_hb import ControlSpec, CoupledOptions, solve_coupled
from .coupled_plant import coupled_actuator_transfer

__all__ = ["CABIN_SENSORS", "cutoff_rows", "main", "worst_change"]

#: the default IMP's regulated channels (pilot, midcabin, rearcabin x, y, z accelerations)
CABIN_SENSORS = tuple(f"{s}.a{a}" for s in ("pilot", "midcabin", "rearcabin") for a in "xyz")


def worst_change(other: dict[str, float], ref: dict[str, float]) -> tuple[float, str]:
    """Largest relative change over the amplitudes >= 1 % of their family's largest.

    Regulated leg forces (``leg_force``) and zero amplitudes are excluded.  Returns
    ``(relative change, name)``.
    """
    big: dict[str, float] = {}
    for key, value in ref.items():
        big[family(key)] = max(big.get(family(key), 0.0), abs(value))
    worst, name = 0.0, ""
    for key, value in ref.items():
        if "leg_force" in key or value == 0.0 or abs(value) < 0.01 * big[family(key)]:
            continue
        rel = abs(other[key] - value) / abs(value)
        if rel > worst:
            worst, name = rel, key
    return worst, name


def _solve(n_blades: int, mu: float, n_e: int | None):
    options = CoupledOptions(trim="fixed")
    case = build_case(mu, n_blades=n_blades, n_elastic_modes=n_e)
    base = solve_coupled(case=case, options=options)
    design = coupled_actuator_transfer(case, base, CABIN_SENSORS)
    spec = ControlSpec("sensors", sensors=CABIN_SENSORS, design_transfer=design)
    ctrl = solve_coupled(case=case, options=options, control=spec, initial=base)
    return case, base, design, ctrl


def cutoff_rows(n_blades: int, mu: float, multiples: Sequence[float], n_reference: int
                ) -> list[dict]:
    """One row per cut-off multiple (see the module docstring).

    Parameters
    ----------
    n_blades : int
        Nb [-].
    mu : float
        Advance ratio [-].
    multiples : sequence of float
        Cut-offs ``k`` in multiples of Nb/rev [-], > 0.
    n_reference : int
        Elastic modes of the reference model [-]; must exceed every cut-off's count.

    Raises
    ------
    ValueError
        A cut-off multiple <= 0, or a reference with fewer modes than a cut-off.
    """
    if any(not k > 0 for k in multiples):
        raise ValueError(f"multiples = {list(multiples)} must all be in (0, inf)")
    options = CoupledOptions(trim="fixed")
    ref_case, ref_base, _, ref_ctrl = _solve(n_blades, mu, n_reference)
    freqs = ref_case.fuselage.frequencies_hz[6:]
    nb_rev_hz = n_blades * ref_case.params.Omega / (2.0 * math.pi)
    rows = []
    for k in multiples:
        n_e = int(np.count_nonzero(freqs <= k * nb_rev_hz))
        if n_e >= n_reference:
            raise ValueError(f"reference = {n_reference} modes must exceed the {n_e} modes "
                             f"below {k:g} x Nb/rev")
        case, base, design, ctrl = _solve(n_blades, mu, n_e)
        fixed = solve_coupled(case=ref_case, options=options, initial=ref_base, control=ControlSpec(
            "sensors", sensors=CABIN_SENSORS, design_transfer=design))
        rows.append({
            "Nb": n_blades, "mu": mu, "multiple": k, "n_elastic": n_e,
            "n_states": case.fuselage.state_space.n_states,
            "baseline": worst_change(ref_base.amplitudes(), base.amplitudes()),
            "imp_fixed_design": worst_change(fixed.amplitudes(), ctrl.amplitudes()),
            "imp_own_design": worst_change(ref_ctrl.amplitudes(), ctrl.amplitudes()),
        })
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point (module docstring)."""
    ap = argparse.ArgumentParser(prog="python -m reference.mode_convergence",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--blades", default="4,5", help="comma list of Nb (default 4,5)")
    ap.add_argument("--mu", default="0.3", help="comma list of advance ratios (default 0.3)")
    ap.add_argument("--multiples", default="4,6,8,10,12,14",
                    help="cut-offs in multiples of Nb/rev (default 4,6,8,10,12,14)")
    ap.add_argument("--reference", type=int, default=250,
                    help="elastic modes of the reference model (default 250)")
    a = ap.parse_args(argv)
    try:
        blades = [int(v) for v in a.blades.split(",")]
        mus = [float(v) for v in a.mu.split(",")]
        multiples = [float(v) for v in a.multiples.split(",")]
    except ValueError as exc:
        ap.error(f"malformed list: {exc}")
    print("| Nb | mu | cut-off [x Nb/rev] | N_e | states | baseline | IMP, design fixed | "
          "IMP, design follows | worst amplitude (fixed design) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for nb in blades:
        for mu in mus:
            for r in cutoff_rows(nb, mu, multiples, a.reference):
                print(f"| {nb} | {mu:.2f} | {r['multiple']:g} | {r['n_elastic']} | "
                      f"{r['n_states']} | {r['baseline'][0]:.1e} | "
                      f"{r['imp_fixed_design'][0]:.1e} | {r['imp_own_design'][0]:.1e} | "
                      f"{r['imp_fixed_design'][1]} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
