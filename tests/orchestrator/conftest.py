"""Fixtures shared by the orchestrator tests: the two-DOF test FMUs and their SSP systems,
and the helicopter case's FMUs (``dist``, built once per test run).

They live in ``fixtures/orch_pytest_fixtures.py`` (loaded by path: the tests are no package);
this conftest makes them available to every test module of the folder.
"""

from __future__ import annotations

import fcntl
import importlib.util
import os
import sys
import tempfile
from pathlib import Path

import pytest


def _load(name: str):
    if name not in sys.modules:
        path = Path(__file__).parent / "fixtures" / f"{name}.py"
        spec = importlib.util.spec_from_file_location(name, path)
        sys.modules[name] = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(sys.modules[name])
    return sys.modules[name]


_fx = _load("orch_pytest_fixtures")
systems = _fx.systems
fmus = _fx.fmus
force_motion_ssp = _fx.force_motion_ssp
motion_motion_ssp = _fx.motion_motion_ssp
gain2_ssp = _fx.gain2_ssp


def shared_dist() -> Path:
    """Folder with every FMU and ``acsr_bo105.ssp``, built once per test run (all workers)."""
    run_id = os.environ.get("PYTEST_XDIST_TESTRUNUID", str(os.getpid()))
    folder = Path(tempfile.gettempdir()) / f"acsr_case_tests_{run_id}"
    folder.mkdir(exist_ok=True)
    with open(folder / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            if not (folder / "done").is_file():
                from orchestrator.build import build

                build(folder / "dist", verbose=False)
                (folder / "done").write_text("ok")
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
    return folder / "dist"


@pytest.fixture(scope="session")
def dist() -> Path:
    """The helicopter case's FMUs and system file (:func:`shared_dist`)."""
    return shared_dist()
