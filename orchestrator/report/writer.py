"""``report.md`` and ``report.html`` of a study: figures, headline table, claims table.

The HTML is a plain conversion of the Markdown this module writes (headings, paragraphs,
lists, pipe tables, images, inline code and bold), no extra dependency.
"""

from __future__ import annotations

import html
import json
import os
import re
import tempfile
from pathlib import Path

from .claims import CABIN, FIGURE_STATIONS, Claim
from .loader import Study

CAPTIONS: dict[str, str] = {
    "fig01": "Fig. 1 in spirit: the airframe mesh with the ACSR platform, actuators and stations",
    "fig02_03": "Figs. 2-3 in spirit: the coupled co-simulation and the loop with the internal "
                "model",
    "fig04": "Fig. 4: Nb/rev hub shears vs advance ratio, baseline and controlled",
    "fig05": "Fig. 5: Nb/rev hub moments vs advance ratio, baseline and controlled",
    "fig06": "Fig. 6: longitudinal (x) accelerations vs advance ratio, engaged / disengaged",
    "fig07": "Fig. 7: lateral (y) accelerations vs advance ratio, engaged / disengaged",
    "fig08": "Fig. 8: vertical (z) accelerations vs advance ratio, engaged / disengaged",
    "fig09": "Fig. 9: blade-tip flap, lag and torsion vs azimuth at mu = 0.3: no control, ACSR, "
             "IMP",
    "fig10": "Fig. 10: actuator control forces vs advance ratio, ACSR vs IMP",
    "fig11": "Fig. 11: actuator tip displacements (and strokes) vs advance ratio",
    "fig12": "Fig. 12: actuator power for IMP, paper's F Nb Omega W and true mean power",
    "fig13": "Fig. 13: control forces vs advance ratio, baseline measured at mid-cabin "
             "(station 1) vs rear cabin (station 2)",
    "fig14": "Fig. 14: actuator power vs advance ratio, station 1 vs station 2",
}


def _caption(key: str) -> str:
    base, _, nb = key.partition("_nb")
    text = CAPTIONS.get(base, key)
    return text + (f" (Nb = {nb})" if nb else "")


def headline_table(study: Study, blades: int = 4) -> list[str]:
    """Markdown rows: per mu, the largest Nb/rev acceleration [g] at the regulated cabin
    stations and at all Fig. 6-8 stations, baseline and per controller, and the IMP total
    force [N] and power [W]."""
    ctrls = [c for c in study.controllers(blades) if c in ("imp", "acsr", "hhc")]
    head = ["mu", "baseline cabin / all [g]"] + [f"{c.upper()} cabin / all [g]" for c in ctrls]
    head += [f"{c.upper()} sum force [N] / power [W]" for c in ctrls]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]

    def mx(block, stations):
        return max(block["accel_nbrev_g"][s][a] for s in stations for a in "xyz")

    def cell(phase):
        if phase is None:
            return "–"
        star = "" if phase.converged else " *"
        return f"{mx(phase.block, CABIN):.3f} / {mx(phase.block, FIGURE_STATIONS):.3f}{star}"

    for mu in study.mus(blades):
        row = [f"{mu:g}", cell(study.baselines.get((mu, blades)))]
        row += [cell(study.controlled.get((mu, blades, c))) for c in ctrls]
        for c in ctrls:
            p = study.controlled.get((mu, blades, c))
            row.append("–" if p is None else
                       f"{sum(p.block['actuators']['force_N']):.0f} / "
                       f"{p.block['actuators']['power_total_W']:.0f}")
        lines.append("| " + " | ".join(row) + " |")
    return lines


def _claims_table(rows: list[Claim]) -> list[str]:
    def esc(text: str) -> str:
        return text.replace("|", "\\|")

    out = ["| # | claim (paper) | where | criterion applied here | measured in this run | "
           "holds | why (where not) |", "|---|---|---|---|---|---|---|"]
    for k, r in enumerate(rows, 1):
        out.append(f"| {k} | {esc(r.claim)} | {esc(r.where)} | {esc(r.criterion)} | "
                   f"{esc(r.measured)} | **{r.holds}** | {esc(r.why)} |")
    return out


def study_wall_time(study: Study) -> tuple[float, float]:
    """(sum of the cases' wall times [s], wall time of the sweeps from their sweep.json [s]:
    each folder keeps the record of the last ``acsr sweep`` run into it, so a folder filled by
    several sweeps (``acsr study``: one per blade count) counts only the last)."""
    cases = {}
    for p in [*study.baselines.values(), *study.controlled.values()]:
        branch = p.summary.get("branch") or {}
        # a branched controller's wall time includes its baseline's: count the branch only
        cases[id(p.summary)] = (branch.get("branch_wall_s") if branch else None) or \
            p.summary.get("wall_s") or 0.0
    sweeps = 0.0
    for root in study.sources:
        path = root / "sweep.json"
        if path.is_file():
            try:
                sweeps += float(json.loads(path.read_text()).get("wall_s", 0.0))
            except ValueError:
                pass
    return float(sum(cases.values())), sweeps


def markdown(study: Study, figures: dict[str, Path], claims: dict[int, list[Claim]],
             out: Path, title: str = "Paper study: Cribbs & Friedmann ACSR/IMP, reproduced"
             ) -> str:
    """The report as Markdown (figure links relative to ``out``)."""
    lines = [f"# {title}", ""]
    case_total, sweep_total = study_wall_time(study)
    n_cases = len({id(p.summary) for p in [*study.baselines.values(),
                                             *study.controlled.values()]})
    lines += [
        "What was run: " + ", ".join(
            f"Nb = {nb}: mu = {', '.join(f'{m:g}' for m in study.mus(nb))}; controllers "
            f"{', '.join(study.controllers(nb)) or 'none'}" for nb in study.blade_counts()) + ".",
        "",
        f"Sources: {', '.join(f'`{s}`' for s in study.sources)}; {n_cases} case summaries; "
        f"sum of the case wall times {case_total / 60:.1f} min"
        + (f", wall time of the last sweep run into the folder(s) {sweep_total / 60:.1f} min"
           if sweep_total else "") + ".",
        "",
    ]
    unconv = study.unconverged()
    if unconv:
        lines += ["**Not converged** (the periodic-steady-state test did not pass within "
                  "`--max-revs`; the numbers are those of the last revolution, marked * in the "
                  "tables and hollow in the figures):", ""]
        lines += [f"- {u}" for u in unconv] + [""]
    if study.failed:
        lines += ["**Failed cases** (no results): " + ", ".join(study.failed), ""]
    for nb in study.blade_counts():
        lines += [f"## Headline (Nb = {nb})", "",
                  "Largest Nb/rev acceleration over x, y, z at the regulated cabin stations "
                  "(pilot, mid-cabin, rear cabin) / at all Fig. 6-8 stations (also CG, front "
                  "actuator ends on airframe and platform), and the sum of the four force "
                  "amplitudes / total power F Nb Omega W. * = not converged.", ""]
        lines += headline_table(study, nb) + [""]
        lines += [f"## Claims of the paper against this run (Nb = {nb})", ""]
        lines += _claims_table(claims.get(nb, [])) + [""]
    lines += ["## Figures", ""]
    for key, path in figures.items():
        rel = os.path.relpath(path, out)
        lines += [f"### {_caption(key)}", "", f"![{_caption(key)}]({rel})", ""]
    return "\n".join(lines) + "\n"


_INLINE = [(re.compile(r"`([^`]+)`"), r"<code>\1</code>"),
           (re.compile(r"\*\*([^*]+)\*\*"), r"<strong>\1</strong>")]


def _inline(text: str) -> str:
    text = html.escape(text, quote=False)
    text = re.sub(r"!\[([^\]]*)\]\(([^)]+)\)",
                  lambda m: f'<img src="{m.group(2)}" alt="{m.group(1)}" style="max-width:100%">',
                  text)
    text = re.sub(r"\[([^\]]+)\]\(([^)]+)\)", r'<a href="\2">\1</a>', text)
    for pattern, repl in _INLINE:
        text = pattern.sub(repl, text)
    return text.replace("\\|", "|")


def markdown_to_html(text: str, title: str = "report") -> str:
    """Plain conversion of the Markdown subset this module writes."""
    body: list[str] = []
    lines = text.splitlines()
    k = 0
    in_list = False
    while k < len(lines):
        line = lines[k]
        if in_list and not line.startswith("- "):
            body.append("</ul>")
            in_list = False
        if line.startswith("#"):
            level = len(line) - len(line.lstrip("#"))
            body.append(f"<h{level}>{_inline(line[level:].strip())}</h{level}>")
        elif line.startswith("|"):
            rows = []
            while k < len(lines) and lines[k].startswith("|"):
                rows.append(lines[k])
                k += 1
            cells = [re.split(r"(?<!\\)\|", r.strip())[1:-1] for r in rows]
            body.append('<table border="1" cellspacing="0" cellpadding="4">')
            body.append("<tr>" + "".join(f"<th>{_inline(c.strip())}</th>" for c in cells[0])
                        + "</tr>")
            for row in cells[2:]:
                body.append("<tr>" + "".join(f"<td>{_inline(c.strip())}</td>" for c in row)
                            + "</tr>")
            body.append("</table>")
            continue
        elif line.startswith("- "):
            if not in_list:
                body.append("<ul>")
                in_list = True
            body.append(f"<li>{_inline(line[2:])}</li>")
        elif line.strip():
            body.append(f"<p>{_inline(line)}</p>")
        k += 1
    if in_list:
        body.append("</ul>")
    return ("<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\">"
            f"<title>{html.escape(title)}</title></head>\n<body style=\"font-family:sans-serif;"
            "max-width:1400px\">\n" + "\n".join(body) + "\n</body></html>\n")


def write_atomic(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file in the same folder."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    with os.fdopen(fd, "w", encoding="utf-8") as handle:
        handle.write(text)
    os.replace(tmp, path)
    return path
