"""``acsr study`` / ``acsr report`` end to end on a reduced study (issue 8): two advance ratios,
one controller, 3 revolutions per phase (so nothing converges and the report must say so),
10 deg steps to fit the test budget.  The claims table's numbers are checked against the
case summaries read independently here; the loader is checked on both sweep layouts."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from orchestrator.cli import main as acsr
from orchestrator.report.claims import FIGURE_STATIONS
from orchestrator.report.loader import load_study
from orchestrator.report.writer import markdown_to_html

#: 36 steps per revolution at Omega = 44.4 rad/s [s]
STEP_10DEG = 2 * math.pi / 44.4 / 36


@pytest.fixture(scope="module")
def study(tmp_path_factory, dist) -> Path:
    out = tmp_path_factory.mktemp("study")
    args = [sys.executable, "-m", "orchestrator.cli", "study", "--dist", str(dist), "--out",
            str(out), "--mu", "0.2,0.3", "--controller", "imp", "--blades", "4",
            "--stations", "", "--max-revs", "3", "--min-revs", "3", "--jobs", "2",
            "--step", repr(STEP_10DEG), "--no-attribution"]
    proc = subprocess.run(args, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-3000:]
    return out


def _summaries(root: Path) -> list[dict]:
    return [json.loads(p.read_text()) for p in sorted(root.rglob("summary.json"))
            if not any(part.startswith(".") for part in p.relative_to(root).parts)]


def test_orchestrator_report_study_end_to_end(study):
    """Every figure the data allow, the report in Markdown and HTML, 12 claim rows whose
    numbers are this run's, and the unconverged phases flagged."""
    import matplotlib.image as mpimg

    md = (study / "report.md").read_text()
    page = (study / "report.html").read_text()
    record = json.loads((study / "claims.json").read_text())
    assert "<table" in page and "<img" in page
    expected = {"fig01", "fig02_03", "fig04", "fig05", "fig06", "fig07", "fig08", "fig09",
                "fig11", "fig12"}
    assert expected <= set(record["figures"])
    for path in record["figures"].values():
        image = mpimg.imread(path)
        assert image.shape[0] > 300 and image.shape[1] > 600
        assert Path(path).name in md
    # 3 revolutions per phase: nothing converged, and the report says so
    assert "**Not converged**" in md
    assert any("baseline" in line for line in record["unconverged"])
    assert any("imp" in line for line in record["unconverged"])
    rows = record["claims"]["4"]
    assert len(rows) == 12
    assert {r["holds"] for r in rows} <= {"yes", "no", "n/a"}
    # claim 1: the largest controlled acceleration at the Fig. 6-8 stations, from the summaries
    controlled = [s["controlled"] for s in _summaries(study / "sweep") if "controlled" in s]
    assert len(controlled) == 2
    worst = max(c["accel_nbrev_g"][st][ax] for c in controlled for st in FIGURE_STATIONS
                for ax in "xyz")
    assert rows[0]["measured"].startswith(f"{worst:.3f} g")
    assert rows[0]["holds"] == ("yes" if worst < 0.05 else "no")
    assert "not converged" in rows[0]["measured"]
    # claim 10: the largest total paper power of IMP
    power = max(c["actuators"]["power_total_W"] for c in controlled)
    assert f"max total Pw {power:.0f} W" in rows[9]["measured"]
    # claims that need ACSR or the station variants are not measurable here
    assert rows[7]["holds"] == "n/a" and rows[10]["holds"] == "n/a"


def test_orchestrator_report_loader_reads_both_layouts(study, tmp_path):
    """A flat case folder (``mu0.200_imp/summary.json`` with baseline and controlled blocks)
    and the branched sweep give the same table."""
    branched = load_study(study / "sweep")
    flat = tmp_path / "flat"
    for (mu, _nb, label), phase in branched.controlled.items():
        folder = flat / f"mu{mu:.3f}_{label}"
        folder.mkdir(parents=True)
        shutil.copy(phase.folder / "summary.json", folder / "summary.json")
    again = load_study(flat)
    assert set(again.controlled) == set(branched.controlled) == {(0.2, 4, "imp"),
                                                                 (0.3, 4, "imp")}
    assert set(again.baselines) == set(branched.baselines)
    for key, phase in branched.controlled.items():
        assert again.controlled[key].block == phase.block
    for key, phase in branched.baselines.items():
        assert again.baselines[key].block["accel_nbrev_g"] == phase.block["accel_nbrev_g"]


def test_orchestrator_report_user_mistakes(tmp_path, capsys):
    assert acsr(["report", "--sweep", str(tmp_path / "missing")]) == 2
    assert "does not exist" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert acsr(["report", "--sweep", str(tmp_path / "empty")]) == 2
    assert "no finished case" in capsys.readouterr().err
    assert acsr(["study", "--stations", "imp-cockpit", "--dist", str(tmp_path)]) == 2
    assert "imp-cockpit" in capsys.readouterr().err


def test_orchestrator_report_html_conversion():
    text = "# T\n\nsome `code` and **bold**\n\n| a | b |\n|---|---|\n| 1 \\| 2 | x |\n\n- item\n"
    page = markdown_to_html(text)
    assert "<h1>T</h1>" in page and "<code>code</code>" in page
    assert "<strong>bold</strong>" in page
    assert "<td>1 | 2</td>" in page and "<th>a</th>" in page and "<li>item</li>" in page


def _synthetic_summary(mu: float, fmu: str, force: float) -> dict:
    """A ``summary.json`` of the runner's schema with made-up numbers (for the report code)."""
    from orchestrator.case.description import STATIONS

    block = {"hub_loads_nbrev": {k: 100.0 for k in ("Fx_N", "Fy_N", "Fz_N", "Mx_Nm",
                                                    "My_Nm", "Mz_Nm")},
             "accel_nbrev_g": {st: {a: 0.01 for a in "xyz"} for st in STATIONS},
             "actuators": {"force_N": [force] * 4, "stroke_m": [1e-5] * 4,
                           "power_W": [force * 1e-3] * 4, "power_mean_W": [0.0] * 4,
                           "power_total_W": force * 4e-3, "power_mean_total_W": 0.0},
             "tip": {k: {"mean": 0.01, "peak_to_peak": 0.01}
                     for k in ("w_over_R", "v_over_R", "phi_rad")}}
    return {"case": {"mu": mu, "Nb": 4, "controller": fmu, "controller_fmu": fmu,
                     "steps_per_rev": 180, "step_s": 2 * math.pi / 44.4 / 180},
            "converged": True, "wall_s": 1.0, "baseline": block, "controlled": block,
            "steady_state": {"baseline": {"revolutions": 10, "converged": True},
                             "controlled": {"revolutions": 10, "converged": True}}}


def test_orchestrator_report_station_figures_and_claim(tmp_path):
    """Figs. 13/14 and the sensor-station claim from two single-station cases (flat layout,
    controllers named by their FMUs, rear-cabin forces twice the mid-cabin ones): the claim's
    number is their relative difference, |1 - 2| / 1.5 = 67 %."""
    from orchestrator.report.claims import evaluate
    from orchestrator.report.figures import all_figures

    flat = tmp_path / "stations"
    for mu in (0.2, 0.3):
        for stem, force in (("ImpControllerMidcabin", 1000.0), ("ImpControllerRearcabin",
                                                                2000.0)):
            folder = flat / f"mu{mu:.3f}_{stem}"
            folder.mkdir(parents=True)
            (folder / "summary.json").write_text(json.dumps(
                _synthetic_summary(mu, f"/x/{stem}.fmu", force)))
    st = load_study(flat)
    assert {c for _, _, c in st.controlled} == {"imp-midcabin", "imp-rearcabin"}
    figs = all_figures(st, tmp_path / "img", mesh=False)
    assert {"fig13", "fig14"} <= set(figs)
    row = evaluate(st, 4)[10]
    assert row.holds == "no"
    assert row.measured.startswith("force 67% (mu = 0.")
    assert ", power 67% (mu = 0." in row.measured
