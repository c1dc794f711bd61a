"""``acsr report`` and ``acsr study`` (issue 8), registered by :func:`add_report_commands`.

``acsr study`` = (build what is missing) + the paper's sweep + the report:

1. ``acsr build`` into ``--dist`` if its ``acsr_bo105.ssp`` is missing, and the study's
   controller variants (:func:`orchestrator.build.system.build_variants`) if a requested blade
   count or station variant needs them;
2. ``acsr sweep`` with the paper's defaults (mu 0.1 ... 0.4 step 0.05; none, ACSR, IMP, HHC)
   into ``<out>/sweep``, once per blade count (4 and 5) on that blade count's system file
   (``acsr_bo105.ssp``, ``acsr_bo105_nb5.ssp``), then the single-station IMP variants
   (``imp-midcabin``, ``imp-rearcabin``, Figs. 13/14, 4 blades) into the same folder;
3. ``acsr report --sweep <out>/sweep --out <out>``.

The sweeps are run through the ``acsr sweep`` command line itself (same options, same
parallelism), so the study is exactly what a user would run by hand.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

#: the paper's study (issue 8)
STUDY_MU = "0.1:0.4:0.05"
STUDY_CONTROLLERS = "none,acsr,imp,hhc"
STUDY_BLADES = "4,5"
STUDY_STATIONS = "imp-midcabin,imp-rearcabin"
#: sweep options passed through unchanged
PASS_THROUGH = ("step", "max_revs", "min_revs", "steady_rtol", "confirm", "rtol",
                "max_iterations")


class StudyError(ValueError):
    """A mistake in the ``acsr study`` / ``acsr report`` command line."""


def _cmd_report(args: argparse.Namespace) -> int:
    from . import write_report

    t0 = time.perf_counter()
    if args.jobs < 1:
        raise StudyError(f"--jobs {args.jobs} is outside the valid range 1..")
    result = write_report(args.sweep, args.out, attribution=not args.no_attribution,
                          mesh=not args.no_mesh, jobs=args.jobs)
    print(f"report: {result['report_md']} ({len(result['figures'])} figures, "
          f"{time.perf_counter() - t0:.1f} s)")
    for nb, rows in result["claims"].items():
        held = sum(r["holds"] == "yes" for r in rows)
        failed = sum(r["holds"] == "no" for r in rows)
        print(f"  Nb = {nb}: {held} claims hold, {failed} do not, "
              f"{len(rows) - held - failed} not measurable in this study")
    for line in result["study"].unconverged():
        print(f"  not converged: {line}")
    return 0


def _split(text: str) -> list[str]:
    return [p.strip() for p in text.split(",") if p.strip()]


def _ensure_built(dist: Path, blades: list[int], stations: list[str]) -> None:
    from orchestrator.case.controllers import controller_file, system_file

    if not (dist / system_file(4)).is_file():
        from orchestrator.build import build

        print(f"study: building the FMUs into {dist}/", flush=True)
        build(dist)
    need = [controller_file(s, 4) for s in stations]
    for nb in blades:
        if nb != 4:
            need += [controller_file(c, nb) for c in ("imp", "acsr", "hhc")]
            need.append(system_file(nb))
    if any(not (dist / n).is_file() for n in need):
        from orchestrator.build.system import build_variants

        print(f"study: building the controller variants into {dist}/", flush=True)
        build_variants(dist)


def _cmd_study(args: argparse.Namespace) -> int:
    from orchestrator import cli
    from orchestrator.case.controllers import STATION_NAMES, controller_file, system_file

    from . import write_report

    t0 = time.perf_counter()
    out = Path(args.out)
    dist = Path(args.dist)
    try:
        blades = [int(b) for b in _split(args.blades)]
    except ValueError:
        raise StudyError(f"--blades {args.blades!r} is not a comma list of integers") from None
    stations = _split(args.stations)
    unknown = [s for s in stations if s not in STATION_NAMES]
    if unknown:
        raise StudyError(f"--stations: '{unknown[0]}' is outside the valid set "
                         f"{', '.join(STATION_NAMES)}")
    if args.jobs < 1:
        raise StudyError(f"--jobs {args.jobs} is outside the valid range 1..")
    _ensure_built(dist, blades, stations)
    sweep = out / "sweep"
    common = ["--mu", args.mu, "--jobs", str(args.jobs), "--out", str(sweep), "--no-progress"]
    for name in PASS_THROUGH:
        value = getattr(args, name)
        if value is not None:
            common += [f"--{name.replace('_', '-')}", str(value)]
    status = 0
    runs = []
    for nb in blades:
        # each blade count runs on its own system file, whose Controller is that blade
        # count's IMP (the plant hash the controllers are checked against); the single-
        # station designs (4 blades) join the same sweep, so they branch from the same
        # baselines instead of running them again
        system = ["--system", str(dist / system_file(nb)), "--blades", str(nb)]
        controllers = _split(args.controller)
        if stations and nb == 4:
            controllers += [str(dist / controller_file(s, 4)) for s in stations]
        if controllers:
            runs.append([*system, "--controller", ",".join(controllers)])
    for run in runs:
        argv = ["sweep", *common, *run]
        print("study: acsr " + " ".join(argv), flush=True)
        status |= cli.main(argv)
    sweep_s = time.perf_counter() - t0
    result = write_report(sweep, out, attribution=not args.no_attribution, jobs=args.jobs)
    print(f"study: {result['report_md']}, {len(result['figures'])} figures; wall time "
          f"{(time.perf_counter() - t0) / 60:.1f} min (sweeps {sweep_s / 60:.1f} min)")
    return 1 if status else 0


def add_report_commands(sub) -> None:
    """Register ``report`` and ``study`` on the ``acsr`` sub-command parser."""
    rep = sub.add_parser(
        "report", help="figures, claims table and report.md/html of a finished sweep",
        description="Read every finished case below the sweep folder(s), draw the "
        "equivalents of the paper's Figs. 1-14, evaluate its claims on the measured numbers "
        "and write report.md, report.html, claims.json and img/*.png.")
    rep.add_argument("--sweep", action="append", default=None,
                     help="sweep folder (repeatable; default out/sweep)")
    rep.add_argument("--out", default="out/report", help="report folder (default out/report)")
    rep.add_argument("--no-attribution", action="store_true",
                     help="skip the IMP/ACSR force attribution (one harmonic balance per mu)")
    rep.add_argument("--no-mesh", action="store_true", help="skip the airframe mesh figure")
    rep.add_argument("--jobs", type=int, default=2, help="worker processes for the "
                     "figures and the attribution's harmonic balances (default 2)")
    rep.set_defaults(func=lambda a: _cmd_report(_default_sweep(a)))

    st = sub.add_parser(
        "study", help="the paper's study: sweep (4 and 5 blades, all controllers) + report",
        description="Build what is missing, run the paper's sweep (acsr sweep with its "
        "defaults) and the single-station IMP variants, then acsr report.")
    st.add_argument("--out", default="out/study", help="study folder (default out/study)")
    st.add_argument("--dist", default="dist", help="build folder (default dist)")
    st.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    st.add_argument("--mu", default=STUDY_MU, help=f"advance ratios (default {STUDY_MU})")
    st.add_argument("--controller", default=STUDY_CONTROLLERS,
                    help=f"controllers (default {STUDY_CONTROLLERS}; empty: none)")
    st.add_argument("--blades", default=STUDY_BLADES, help=f"blade counts (default "
                    f"{STUDY_BLADES})")
    st.add_argument("--stations", default=STUDY_STATIONS,
                    help=f"single-station IMP variants, 4 blades (default {STUDY_STATIONS}; "
                    "empty: none)")
    st.add_argument("--max-revs", type=int, default=None, help="revolutions per phase at most "
                    "(default that of acsr sweep)")
    st.add_argument("--min-revs", type=int, default=None)
    st.add_argument("--step", type=float, default=None)
    st.add_argument("--steady-rtol", type=float, default=None)
    st.add_argument("--confirm", type=int, default=None)
    st.add_argument("--rtol", type=float, default=None)
    st.add_argument("--max-iterations", type=int, default=None)
    st.add_argument("--no-attribution", action="store_true",
                    help="skip the IMP/ACSR force attribution in the report")
    st.set_defaults(func=_cmd_study)


def _default_sweep(args: argparse.Namespace) -> argparse.Namespace:
    if not args.sweep:
        args.sweep = ["out/sweep"]
    return args
