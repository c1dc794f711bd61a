"""Read the finished cases of one or more sweep folders into one table (issue 8).

Accepted layouts (both at once, at any depth below the given folders):

* one folder per (mu, blades, controller), ``summary.json`` holding a ``baseline`` and, for a
  controller other than ``none``, a ``controlled`` block (``acsr sweep`` today);
* one folder per (mu, blades) with a baseline ``summary.json`` and per-controller subfolders
  whose ``summary.json`` hold the ``controlled`` block (and possibly a copy of the baseline).

Every ``summary.json`` found is read; its ``case`` block (``mu``, ``Nb``, ``controller``,
``controller_fmu``) says what it is.  Per (mu, Nb) one baseline is kept (preferred: converged,
then the one of the ``none`` case, then the longest run); every controlled block becomes one
entry per (mu, Nb, controller label).  Temporary folders of running sweeps (names starting
with ``.``) are skipped.
"""

from __future__ import annotations

import csv
import json
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

#: controller FMU stem (without a ``_nb<N>`` suffix) -> label used in the report
FMU_LABELS: dict[str, str] = {"ImpController": "imp", "AcsrController": "acsr",
                              "HhcController": "hhc", "ImpControllerMidcabin": "imp-midcabin",
                              "ImpControllerRearcabin": "imp-rearcabin",
                              "ImpControllerLegForces": "imp-legforces",
                              "AcsrControllerLegForces": "acsr-legforces",
                              "HhcControllerLegForces": "hhc-legforces"}


class ReportInputError(ValueError):
    """A sweep folder that cannot be reported (missing, or no finished case in it)."""


def controller_label(name: str | None, fmu: str | None = None) -> str:
    """Report label of a case's controller: ``none``, ``imp``, ``acsr``, ``hhc``,
    ``imp-midcabin`` ... (from the built-in name or the FMU file stem; unknown FMUs keep
    their stem)."""
    if name is None or str(name).lower() == "none":
        return "none"
    text = str(name)
    stem = Path(fmu).stem if fmu else (Path(text).stem if text.lower().endswith(".fmu")
                                       else text.lower())
    base = stem.split("_nb")[0]
    return FMU_LABELS.get(base, base.lower() if base.lower() in FMU_LABELS.values() else base)


@dataclass
class Phase:
    """One phase (baseline or controlled) of one case.

    Attributes
    ----------
    mu : float
        Advance ratio [-].
    blades : int
        Number of blades.
    controller : str
        ``none`` for a baseline, else the controller label.
    block : dict
        The ``baseline`` / ``controlled`` block of ``summary.json`` (Nb/rev hub loads [N, N m],
        accelerations [g], actuators [N, m, W], tip response).
    converged : bool
        This phase passed the periodic-steady-state test.
    revolutions : int
        Revolutions the phase ran.
    folder : Path
        The case folder.
    summary : dict
        The whole ``summary.json``.
    """

    mu: float
    blades: int
    controller: str
    block: dict
    converged: bool
    revolutions: int
    folder: Path
    summary: dict = field(repr=False)

    @property
    def timeseries(self) -> Path | None:
        """``timeseries.csv`` of the case, if written."""
        path = self.folder / "timeseries.csv"
        return path if path.is_file() else None


@dataclass
class Study:
    """Everything read from the sweep folders."""

    baselines: dict[tuple[float, int], Phase]
    controlled: dict[tuple[float, int, str], Phase]
    sources: list[Path]
    failed: list[str]

    def mus(self, blades: int | None = None) -> list[float]:
        """Advance ratios with a baseline (for ``blades``, default all), ascending."""
        return sorted({mu for mu, nb in self.baselines if blades in (None, nb)})

    def blade_counts(self) -> list[int]:
        """Blade counts present."""
        return sorted({nb for _, nb in self.baselines} | {nb for _, nb, _ in self.controlled})

    def controllers(self, blades: int | None = None) -> list[str]:
        """Controller labels present (for ``blades``)."""
        order = ["imp", "acsr", "hhc", "imp-midcabin", "imp-rearcabin"]
        labels = {c for _, nb, c in self.controlled if blades in (None, nb)}
        return sorted(labels, key=lambda c: (order.index(c) if c in order else 99, c))

    def series(self, controller: str, blades: int, getter) -> tuple[np.ndarray, np.ndarray,
                                                                     np.ndarray]:
        """``(mu, value, converged)`` arrays of ``getter(block)`` over the advance ratios of
        ``controller`` (``"none"``: the baselines) for ``blades``."""
        rows = []
        if controller == "none":
            items = [(mu, ph) for (mu, nb), ph in self.baselines.items() if nb == blades]
        else:
            items = [(mu, ph) for (mu, nb, c), ph in self.controlled.items()
                     if nb == blades and c == controller]
        for mu, ph in sorted(items, key=lambda item: item[0]):
            rows.append((mu, float(getter(ph.block)), ph.converged))
        if not rows:
            return np.array([]), np.array([]), np.array([], dtype=bool)
        mu, value, conv = zip(*rows, strict=True)
        return np.array(mu), np.array(value), np.array(conv, dtype=bool)

    def unconverged(self) -> list[str]:
        """One line per phase that did not pass the steady-state test."""
        lines = []
        for (mu, nb), ph in sorted(self.baselines.items()):
            if not ph.converged:
                lines.append(f"mu = {mu:g}, Nb = {nb}, baseline ({ph.revolutions} rev)")
        for (mu, nb, c), ph in sorted(self.controlled.items()):
            if not ph.converged:
                lines.append(f"mu = {mu:g}, Nb = {nb}, {c} ({ph.revolutions} rev)")
        return lines


def _phase(summary: dict, name: str, folder: Path, label: str) -> Phase:
    case = summary["case"]
    state = summary.get("steady_state", {}).get(name, {})
    revs = state.get("revolutions", case.get("revolutions", {}).get(name, 0))
    return Phase(mu=round(float(case["mu"]), 6), blades=int(case["Nb"]), controller=label,
                 block=summary[name], converged=bool(state.get("converged",
                                                               summary.get("converged"))),
                 revolutions=int(revs), folder=folder, summary=summary)


def _better_baseline(new: Phase, old: Phase) -> bool:
    key_new = (new.converged, new.summary["case"].get("controller") in (None, "none"),
               new.revolutions)
    key_old = (old.converged, old.summary["case"].get("controller") in (None, "none"),
               old.revolutions)
    return key_new > key_old


def load_study(folders: list[str | Path] | str | Path) -> Study:
    """Read every finished case below ``folders``.

    Raises
    ------
    ReportInputError
        A folder does not exist, or no ``summary.json`` was found below any of them.
    """
    if isinstance(folders, (str, Path)):
        folders = [folders]
    roots = [Path(f) for f in folders]
    baselines: dict[tuple[float, int], Phase] = {}
    controlled: dict[tuple[float, int, str], Phase] = {}
    failed: list[str] = []
    for root in roots:
        if not root.is_dir():
            raise ReportInputError(f"sweep folder '{root}' does not exist (run `acsr sweep "
                                   f"--out {root}` or `acsr study` first)")
        failed += sorted(p.name.removesuffix(".failed.txt") for p in root.rglob("*.failed.txt"))
        for path in sorted(root.rglob("summary.json")):
            if any(part.startswith(".") for part in path.relative_to(root).parts):
                continue  # a case still running (temporary folder)
            try:
                summary = json.loads(path.read_text())
                case = summary["case"]
                label = controller_label(case.get("controller"), case.get("controller_fmu"))
            except (ValueError, KeyError, TypeError) as exc:
                raise ReportInputError(f"'{path}' is not a case summary of `acsr run` "
                                       f"({type(exc).__name__}: {exc})") from None
            folder = path.parent
            if "baseline" in summary:
                ph = _phase(summary, "baseline", folder, "none")
                key = (ph.mu, ph.blades)
                if key not in baselines or _better_baseline(ph, baselines[key]):
                    baselines[key] = ph
            if "controlled" in summary and label != "none":
                ph = _phase(summary, "controlled", folder, label)
                controlled[(ph.mu, ph.blades, label)] = ph
    if not baselines and not controlled:
        raise ReportInputError("no finished case (summary.json) below "
                               + ", ".join(f"'{r}'" for r in roots))
    return Study(baselines, controlled, roots, failed)


def read_last_revolutions(path: str | Path, columns: list[str], steps_per_rev: int
                          ) -> dict[int, dict[str, np.ndarray]]:
    """The last revolution of each phase of ``timeseries.csv``, for ``columns``.

    Parameters
    ----------
    path : path
        The CSV of ``acsr run`` (header ``name [unit]``, a ``phase`` column).
    columns : list of str
        Variable names without unit (``Rotor.tip.w``); ``time`` is always included.
    steps_per_rev : int
        Rows per revolution.

    Returns
    -------
    dict
        phase number (0 baseline, 1 controlled) -> name -> samples of its last revolution.

    Raises
    ------
    ReportInputError
        A requested column is missing (e.g. the runner did not record it).
    """
    with open(path, newline="") as handle:
        reader = csv.reader(handle)
        header = next(reader)
        names = [h.split(" [")[0] for h in header]
        phase_col = next(k for k, h in enumerate(header) if h.startswith("phase"))
        missing = [c for c in columns if c not in names]
        if missing:
            raise ReportInputError(f"'{path}' has no column '{missing[0]}' (not recorded by "
                                   "the runner)")
        idx = [0, *[names.index(c) for c in columns]]
        last: dict[int, deque] = {}
        for row in reader:
            ph = int(float(row[phase_col]))
            last.setdefault(ph, deque(maxlen=steps_per_rev)).append([float(row[k])
                                                                     for k in idx])
    out: dict[int, dict[str, np.ndarray]] = {}
    for ph, rows in last.items():
        a = np.array(rows)
        out[ph] = {"time": a[:, 0], **{c: a[:, k + 1] for k, c in enumerate(columns)}}
    return out


def case_info(phase: Phase) -> dict[str, Any]:
    """Step, steps per revolution and Nb of a phase's case."""
    case = phase.summary["case"]
    return {"steps_per_rev": int(case.get("steps_per_rev", 180)), "Nb": int(case["Nb"]),
            "step_s": float(case.get("step_s", 0.0))}
