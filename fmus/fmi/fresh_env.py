"""Design time: run built FMUs in a fresh virtual environment with only numpy, scipy, fmpy.

``python -m fmus.fmi.fresh_env [--env DIR] [--reuse] FMU...`` creates a virtual environment
(from the base interpreter, no system site-packages), installs ``numpy``, ``scipy`` and
``fmpy`` at the versions of the current environment from PyPI, and runs, in that
environment's Python, from a neutral working folder and without ``PYTHONPATH``:

1. a check that neither this project (``fmus``) nor ``pythonfmu`` is importable;
2. ``fmpy.validation.validate_fmu`` and ``fmpy.simulate_fmu`` (defaults) of every FMU;
3. all FMUs instantiated side by side in one process, initialised and stepped in turn.

It prints a JSON report with the measured times (environment creation, installation, run).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

PACKAGES: tuple[str, ...] = ("numpy", "scipy", "fmpy")

_CHECK = r'''
import importlib.util, json, sys, time
report = {"project_importable": importlib.util.find_spec("fmus") is not None,
          "pythonfmu_importable": importlib.util.find_spec("pythonfmu") is not None,
          "fmus": {}}
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu
paths = sys.argv[1:]
for path in paths:
    entry = report["fmus"].setdefault(path, {})
    entry["problems"] = validate_fmu(path)
    start = time.perf_counter()
    try:
        result = simulate_fmu(path)
        entry["simulate"] = {"rows": len(result), "last": [float(x) for x in result[-1]],
                             "names": list(result.dtype.names)}
    except Exception as exc:
        entry["simulate"] = {"error": f"{type(exc).__name__}: {exc}"}
    entry["simulate_s"] = time.perf_counter() - start
slaves = []
try:
    for k, path in enumerate(paths):
        md = read_model_description(path)
        slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
                          modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName=f"side{k}")
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        outputs = [v.valueReference for v in md.modelVariables
                   if v.causality == "output" and v.type == "Real"]
        step = (md.defaultExperiment.stepSize if md.defaultExperiment
                and md.defaultExperiment.stepSize else 1e-3)
        slaves.append((path, slave, outputs, float(step)))
    for n in range(10):
        for path, slave, outputs, step in slaves:
            slave.doStep(n * step, step)
    report["side_by_side"] = {path: slave.getReal(outputs) for path, slave, outputs, _
                              in slaves}
finally:
    for _, slave, _, _ in slaves:
        slave.terminate()
        slave.freeInstance()
print("REPORT" + json.dumps(report), flush=True)
# pythonfmu 0.7's interpreter teardown in a Python host can abort the process after the work is
# done ("corrupted double-linked list", once in five CI runs here): the report is complete, so
# leave without the teardown (docs/fmi_tooling.md, "Process exit")
import os
os._exit(0)
'''


def _run(command: Sequence[str], **kwargs: Any) -> subprocess.CompletedProcess[str]:
    return subprocess.run(list(command), capture_output=True, text=True, check=False,
                          **kwargs)


def create_env(env_dir: Path, packages: Sequence[str] = PACKAGES) -> dict[str, float]:
    """Create ``env_dir`` and install ``packages`` pinned to the current versions.

    Returns
    -------
    dict
        ``venv_s`` and ``install_s``: wall times [s].
    """
    base = getattr(sys, "_base_executable", sys.executable)
    start = time.perf_counter()
    done = _run([base, "-m", "venv", str(env_dir)])
    if done.returncode:
        raise RuntimeError(f"python -m venv failed: {done.stderr.strip()}")
    venv_s = time.perf_counter() - start
    pins = [f"{name}=={metadata.version(name)}" for name in packages]
    start = time.perf_counter()
    done = _run([str(env_dir / "bin" / "python"), "-m", "pip", "install", "--quiet",
                 "--disable-pip-version-check", *pins])
    if done.returncode:
        raise RuntimeError(f"pip install {' '.join(pins)} failed: {done.stderr.strip()}")
    return {"venv_s": venv_s, "install_s": time.perf_counter() - start}


def check_fmus(env_dir: Path, fmus: Sequence[str | Path]) -> dict[str, Any]:
    """Run the checks of the module docstring in ``env_dir``; the parsed report."""
    paths = [str(Path(f).resolve()) for f in fmus]
    environment = {k: v for k, v in os.environ.items()
                   if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    with tempfile.TemporaryDirectory(prefix="acsr_fresh_run_") as work:
        script = Path(work) / "check_fmus.py"
        script.write_text(_CHECK)
        start = time.perf_counter()
        done = _run([str(env_dir / "bin" / "python"), str(script), *paths], cwd=work,
                    env=environment, timeout=600)
        elapsed = time.perf_counter() - start
    lines = [line for line in done.stdout.splitlines() if line.startswith("REPORT")]
    if done.returncode or not lines:
        raise RuntimeError(f"check in {env_dir} failed (exit {done.returncode}): "
                           f"{done.stderr.strip()[-2000:]}")
    report = json.loads(lines[-1][len("REPORT"):])
    report["run_s"] = elapsed
    return report


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: see the module docstring."""
    parser = argparse.ArgumentParser(prog="python -m fmus.fmi.fresh_env", description=__doc__)
    parser.add_argument("fmus", nargs="+", help="FMU files")
    parser.add_argument("--env", default="/tmp/acsr_fresh_env", help="environment folder")
    parser.add_argument("--reuse", action="store_true", help="reuse an existing environment")
    args = parser.parse_args(argv)
    env_dir = Path(args.env)
    timings: dict[str, float] = {}
    if not (args.reuse and (env_dir / "bin" / "python").exists()):
        timings = create_env(env_dir)
    report = check_fmus(env_dir, args.fmus)
    report.update(timings)
    print(json.dumps(report, indent=2))
    failed = report["project_importable"] or report["pythonfmu_importable"] or any(
        entry["problems"] or "error" in entry["simulate"] for entry in report["fmus"].values())
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
