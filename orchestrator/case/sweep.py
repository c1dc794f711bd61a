"""``acsr sweep``: many cases in parallel processes (or on a Dask cluster), each in its own folder.

Two layouts:

* **Branched** (``blades`` given; ``acsr sweep``): one folder per (mu, blades),
  ``<out>/mu0.300_nb4/``, in which one baseline is run and every controller branches from its
  snapshot (:func:`.branching.run_branched_case`): ``baseline/`` and one folder per controller,
  each with its ``summary.json``.  A case is one (mu, blades, controller), named
  ``mu0.300_nb4/imp`` (``mu0.300_nb4/baseline`` for ``none``).
* **Flat** (``blades`` None; what ``acsr verify`` reads): one folder per (mu, controller),
  ``<out>/mu0.300_imp/``, each case with its own baseline (:func:`.runner.run_case`).

In both, each job (a (mu, blades) group, or a flat case) runs in a worker
(:mod:`orchestrator.executors`: ``spawn`` processes, or Dask) into a temporary hidden sibling
folder that is renamed to its final name only when it has finished (``os.replace``): a folder
with a ``summary.json`` is always a complete case.  A rerun skips every finished case (and runs
only the missing controllers of a group, moving their folders into it); a failed case leaves
``<name>.failed.txt`` (reason and traceback) and no folder, is reported, and loses no other case.
``<out>/sweep.json`` lists each case with its status and, for finished ones, the largest Nb/rev
station acceleration baseline and controlled.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import time
import traceback
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path

from orchestrator.executors import check_executor, open_executor

from .errors import CaseError
from .prepare import CONTROLLERS, check_blades, check_mu

#: The paper's study (issue 8): advance ratios, controllers (none = the baseline), blades.
DEFAULT_MU = "0.1:0.4:0.05"
DEFAULT_CONTROLLERS = "none,acsr,imp,hhc"
DEFAULT_BLADES = "4,5"


@dataclass(frozen=True)
class SweepCase:
    """One case of a sweep: advance ratio [-], controller, folder name (relative to the sweep
    folder), blade count (None in the flat layout: the options' blades)."""

    mu: float
    controller: str
    name: str
    blades: int | None = None


@dataclass(frozen=True)
class SweepGroup:
    """One (mu, blades) folder of the branched layout and the controllers branched in it."""

    mu: float
    blades: int
    controllers: tuple[str, ...]
    name: str


def parse_mu_list(spec: str) -> list[float]:
    """``"0.1:0.4:0.05"`` (inclusive) or ``"0.1,0.3"`` or ``"0.3"`` -> advance ratios [-]."""
    text = spec.strip()
    try:
        parts = [float(p) for p in text.split(":" if ":" in text else ",") if p.strip()]
    except ValueError:
        parts = None
    if parts is None or (":" in text and len(parts) != 3):
        raise CaseError(f"--mu {spec!r} is not START:STOP:STEP or a comma-separated list of "
                        "numbers")
    if ":" in text:
        start, stop, step = parts
        if not step > 0.0 or not stop >= start:
            raise CaseError(f"--mu {spec}: need START <= STOP and STEP > 0")
        n = int(math.floor((stop - start) / step + 1e-9)) + 1
        values = [round(start + k * step, 10) for k in range(n)]
    else:
        values = parts
    if not values:
        raise CaseError(f"--mu {spec!r} gives no advance ratio")
    for mu in values:
        check_mu(mu)
    return values


def parse_controllers(spec: str) -> list[str]:
    """``"none,imp,acsr"`` -> names (built-in names checked; ``*.fmu`` paths kept as given)."""
    names = [p.strip() for p in spec.split(",") if p.strip()]
    if not names:
        raise CaseError("--controller gives no controller")
    for name in names:
        if name.lower() not in (*CONTROLLERS, "none") and not name.lower().endswith(".fmu"):
            raise CaseError(f"unknown controller '{name}'; valid: {', '.join(CONTROLLERS)}, "
                            "none, or the path of a controller FMU (*.fmu)")
    return names


def sweep_cases(mus: list[float], controllers: list[str]) -> list[SweepCase]:
    """The cases of a flat sweep, in order, with their folder names (``mu0.300_imp``)."""
    cases = []
    for mu in mus:
        for ctrl in controllers:
            label = Path(ctrl).stem if ctrl.lower().endswith(".fmu") else ctrl.lower()
            cases.append(SweepCase(mu, ctrl, f"mu{mu:.3f}_{label}"))
    return cases


def parse_blades(spec: str | int | Sequence[int]) -> list[int]:
    """``"4,5"`` (or an int, or a sequence) -> blade counts, each checked."""
    if isinstance(spec, int):
        values = [spec]
    elif isinstance(spec, str):
        try:
            values = [int(p) for p in spec.split(",") if p.strip()]
        except ValueError:
            raise CaseError(f"--blades {spec!r} is not a comma-separated list of whole "
                            "numbers") from None
    else:
        values = [int(b) for b in spec]
    if not values:
        raise CaseError(f"--blades {spec!r} gives no blade count")
    for nb in values:
        check_blades(nb)
    if len(set(values)) != len(values):
        raise CaseError(f"--blades {spec!r} names a blade count twice")
    return values


def sweep_groups(mus: list[float], controllers: list[str], blades: Sequence[int]
                 ) -> list[SweepGroup]:
    """The (mu, blades) folders of a branched sweep, in order (``mu0.300_nb4``)."""
    return [SweepGroup(mu, nb, tuple(controllers), f"mu{mu:.3f}_nb{nb}")
            for nb in blades for mu in mus]


def group_cases(group: SweepGroup) -> list[SweepCase]:
    """The cases of one group: ``<group>/<label>`` per controller (``baseline`` for none)."""
    from .branching import controller_label

    return [SweepCase(group.mu, c, f"{group.name}/{controller_label(c)}", group.blades)
            for c in group.controllers]


def _run_one(system: str, out: str, case: SweepCase, options_dict: dict) -> dict:
    """Worker: run one case into a temporary folder, then rename it (atomic)."""
    from .runner import CaseOptions, run_case

    final = Path(out) / case.name
    tmp = Path(tempfile.mkdtemp(prefix=f".{case.name}.", dir=out))
    try:
        options = CaseOptions(**{**options_dict, "mu": case.mu, "controller": case.controller,
                                 "progress": False})
        summary = run_case(system, tmp, options, log=None)
        # paths inside the summary name the final folder
        text = (tmp / "summary.json").read_text().replace(str(tmp), str(final))
        (tmp / "summary.json").write_text(text)
        os.replace(tmp, final)
        return {"status": "finished", "converged": summary["converged"],
                "wall_s": summary["wall_s"]}
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _run_group(system: str, out: str, group: SweepGroup, options_dict: dict) -> dict:
    """Worker: one baseline and its controller branches into a temporary folder, then renamed
    (or, when the group folder exists from an earlier run, its new controller folders moved
    in one by one).  Returns label -> status entry."""
    from .branching import BASELINE, controller_label, run_branched_case
    from .runner import CaseOptions

    final = Path(out) / group.name
    tmp = Path(tempfile.mkdtemp(prefix=f".{group.name}.", dir=out))
    try:
        options = CaseOptions(**{**options_dict, "mu": group.mu, "blades": group.blades,
                                 "progress": False})
        result = run_branched_case(system, tmp, group.controllers, options, log=None)
        for path in tmp.rglob("*.json"):  # paths inside name the final folder
            path.write_text(path.read_text().replace(str(tmp), str(final)))
        status = {}
        if result["baseline"] is not None:
            status[BASELINE] = {"status": "finished",
                                "converged": result["baseline"]["converged"],
                                "wall_s": result["baseline"]["wall_s"]}
        for label, summary in result["controllers"].items():
            status[label] = {"status": "finished", "converged": summary["converged"],
                             "wall_s": summary["wall_s"]}
        for label, reason in result["failed"].items():
            status[label] = {"status": "failed", "reason": reason}
        if not final.exists():
            os.replace(tmp, final)
        else:
            labels = {controller_label(c) for c in group.controllers} | {BASELINE}
            for label in sorted(labels):
                done = tmp / label
                if label == BASELINE and (final / BASELINE / "summary.json").is_file():
                    continue
                if done.is_dir():
                    shutil.rmtree(final / label, ignore_errors=True)
                    os.replace(done, final / label)
                    (final / f"{label}.failed.txt").unlink(missing_ok=True)
                elif (tmp / f"{label}.failed.txt").is_file():
                    os.replace(tmp / f"{label}.failed.txt", final / f"{label}.failed.txt")
            shutil.rmtree(tmp, ignore_errors=True)
        return status
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def run_sweep(system: str | Path, out: str | Path, mus: list[float], controllers: list[str],
              jobs: int = 1, options=None, log=print, blades: Sequence[int] | None = None,
              executor: str = "process", scheduler: str | None = None) -> dict:
    """Run the cases of a sweep; returns (and writes to ``out/sweep.json``) their statuses.

    Parameters
    ----------
    system : str or Path
        The helicopter SSP.
    out : str or Path
        Sweep folder.
    mus, controllers : list
        Advance ratios [-] and controller names (:func:`parse_mu_list`,
        :func:`parse_controllers`).
    jobs : int
        Worker processes, >= 1 (``process``; ``dask`` without a scheduler).
    options : CaseOptions, optional
        Options of every case (mu, controller, blades and progress are set per case).
    log : callable
        Progress lines (None: silent).
    blades : sequence of int, optional
        Blade counts: the branched layout, one baseline per (mu, blades) (module docstring).
        None: the flat layout, one folder per (mu, controller) with ``options.blades``.
    executor : str
        ``process`` or ``dask`` (:mod:`orchestrator.executors`).
    scheduler : str, optional
        Dask scheduler address (``tcp://host:port``); none: a local Dask cluster.

    Returns
    -------
    dict
        ``cases`` (one entry per case: name, mu, blades, controller, status, reason or
        converged and largest accelerations), ``failed`` (names), ``wall_s``, ``executor``.
    """
    from .runner import CaseOptions

    check_executor(executor, jobs, scheduler)
    say = log or (lambda *a, **k: None)
    options = options or CaseOptions()
    options.validate()
    base = {k: v for k, v in asdict(replace(options)).items()}
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    status: dict[str, dict] = {}
    if blades is None:
        cases = sweep_cases(mus, controllers)
        jobs_todo = []
        for case in cases:
            if _finished(out, case.name):
                status[case.name] = {"status": "skipped (finished before)"}
                say(f"  {case.name}: finished before, skipped")
            else:
                (out / f"{case.name}.failed.txt").unlink(missing_ok=True)
                _remove_stale_temporaries(out, case.name)
                jobs_todo.append((_run_one, case, [case]))
    else:
        groups = sweep_groups(mus, controllers, list(blades))
        cases, jobs_todo = [], []
        for group in groups:
            members = group_cases(group)
            cases += members
            missing = []
            for case in members:
                if _finished(out, case.name):
                    status[case.name] = {"status": "skipped (finished before)"}
                    say(f"  {case.name}: finished before, skipped")
                else:
                    (out / f"{case.name}.failed.txt").unlink(missing_ok=True)
                    missing.append(case)
            if missing:
                _remove_stale_temporaries(out, group.name)
                todo = replace(group, controllers=tuple(c.controller for c in missing))
                jobs_todo.append((_run_group, todo, missing))
    t0 = time.perf_counter()
    description = "no jobs"
    if jobs_todo:
        with open_executor(executor, min(jobs, len(jobs_todo)) if not scheduler else jobs,
                           scheduler) as pool:
            description = pool.description
            say(f"{len(jobs_todo)} job(s) on {description}")
            futures = {pool.submit(fn, str(system), str(out), item, base): (item, members)
                       for fn, item, members in jobs_todo}
            for future in pool.as_completed(futures):
                item, members = futures[future]
                try:
                    result = future.result()
                except Exception as exc:  # noqa: BLE001 - a failed job must not stop the rest
                    reason = _one_line(exc)
                    for case in members:
                        status[case.name] = {"status": "failed", "reason": reason}
                        _write_failed(out, case.name, reason, exc)
                        say(f"  {case.name}: FAILED: {reason}")
                    continue
                if isinstance(item, SweepGroup):
                    for case in members:
                        label = case.name.split("/", 1)[1]
                        status[case.name] = result.get(label, {
                            "status": "failed", "reason": "not run (internal error)"})
                        _say_status(say, case.name, status[case.name])
                else:
                    status[item.name] = result
                    _say_status(say, item.name, result)
    table = []
    for case in cases:
        entry = {"name": case.name, "mu": case.mu, "blades": case.blades or options.blades,
                 "controller": case.controller, **status[case.name]}
        summary_path = out / case.name / "summary.json"
        if summary_path.is_file():
            summary = json.loads(summary_path.read_text())
            entry["converged"] = summary["converged"]
            for phase in ("baseline", "controlled"):
                if phase in summary:
                    entry[f"max_accel_{phase}_g"] = max(
                        v for st in summary[phase]["accel_nbrev_g"].values() for v in st.values())
        table.append(entry)
    failed = [e["name"] for e in table if e["status"] == "failed"]
    result = {"cases": table, "failed": failed, "wall_s": time.perf_counter() - t0,
              "executor": description, "layout": "flat" if blades is None else "branched"}
    fd, tmp = tempfile.mkstemp(dir=out, prefix="sweep.json", suffix=".tmp")
    with os.fdopen(fd, "w") as handle:
        json.dump(result, handle, indent=2)
    os.replace(tmp, out / "sweep.json")
    say(f"{len(cases)} cases: {len(cases) - len(failed)} finished or skipped, "
        f"{len(failed)} failed{': ' + ', '.join(failed) if failed else ''}")
    return result


def _finished(out: Path, name: str) -> bool:
    return (out / name / "summary.json").is_file()


def _remove_stale_temporaries(out: Path, name: str) -> None:
    """Hidden temporary folders left by a worker that died (a finished job renames its own)."""
    parent = (out / name).parent
    for stale in parent.glob(f".{Path(name).name}.*"):
        if stale.is_dir():
            shutil.rmtree(stale, ignore_errors=True)


def _write_failed(out: Path, name: str, reason: str, exc: BaseException) -> None:
    path = out / f"{name}.failed.txt"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(reason + "\n\n" + "".join(traceback.format_exception(exc)))


def _say_status(say, name: str, entry: dict) -> None:
    if entry["status"] == "failed":
        say(f"  {name}: FAILED: {entry['reason']}")
    else:
        state = "converged" if entry.get("converged") else "NOT converged"
        say(f"  {name}: finished, {state}, {entry['wall_s']:.1f} s")


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}"
