"""The paper study report (issue 8): figures, claims table, ``report.md`` / ``report.html``.

``write_report(sweeps, out)`` reads every finished case below the sweep folders
(:mod:`.loader`: one folder per (mu, blades, controller), or per (mu, blades) with controller
subfolders), draws the equivalents of the paper's Figs. 1-14 (:mod:`.figures`), evaluates the
paper's claims on the measured numbers (:mod:`.claims`, with the force attribution of
:mod:`.attribution`) and writes ``out/report.md``, ``out/report.html``, ``out/claims.json`` and
the PNGs under ``out/img``.
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

from .attribution import Attribution, attribute_forces
from .claims import Claim, evaluate
from .figures import all_figures
from .loader import ReportInputError, Study, load_study
from .writer import markdown, markdown_to_html, write_atomic

__all__ = ["Attribution", "Claim", "ReportInputError", "Study", "load_study", "write_report"]


def write_report(sweeps: list[str | Path] | str | Path, out: str | Path = "out/report",
                 attribution: bool = True, mesh: bool = True, log=print,
                 jobs: int = 1) -> dict:
    """Write the report of the study found below ``sweeps`` into ``out``.

    Parameters
    ----------
    sweeps : path or list of paths
        Sweep folders (``acsr sweep --out``).
    out : path
        Report folder (``report.md``, ``report.html``, ``claims.json``, ``img/*.png``).
    attribution : bool
        Compute the IMP/ACSR force attribution (one coupled harmonic balance per mu).
    mesh : bool
        Draw the airframe mesh (about 1 s).
    log : callable or None
        Progress lines.
    jobs : int
        Parallel processes for the figures and the attribution's coupled harmonic balances,
        >= 1.

    Returns
    -------
    dict
        ``report_md``, ``report_html``, ``claims_json``, ``figures`` (name -> path),
        ``claims`` (blades -> list of row dicts).

    Raises
    ------
    ReportInputError
        No finished case below the folders, or a folder missing.
    """
    say = log or (lambda *a, **k: None)
    study = load_study(sweeps)
    out = Path(out)
    img = out / "img"
    figures = all_figures(study, img, mesh=mesh, jobs=jobs)
    say(f"  {len(figures)} figures in {img}")
    claims: dict[int, list[Claim]] = {}
    attributions: dict[int, list[Attribution]] = {}
    for nb in study.blade_counts():
        rows = attribute_forces(study, nb, jobs=jobs) if attribution else None
        if rows:
            attributions[nb] = rows
        claims[nb] = evaluate(study, nb, rows)
    text = markdown(study, figures, claims, out)
    md = write_atomic(out / "report.md", text)
    page = write_atomic(out / "report.html", markdown_to_html(text, "paper study"))
    record = {"claims": {nb: [asdict(c) for c in rows] for nb, rows in claims.items()},
              "attribution": {nb: [asdict(a) for a in rows] for nb, rows in
                              attributions.items()},
              "unconverged": study.unconverged(), "failed": study.failed,
              "figures": {k: str(v) for k, v in figures.items()}}
    cj = write_atomic(out / "claims.json", json.dumps(record, indent=2))
    say(f"  wrote {md}, {page}, {cj}")
    return {"report_md": md, "report_html": page, "claims_json": cj, "figures": figures,
            "claims": record["claims"], "study": study}
