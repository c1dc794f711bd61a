"""One FMI 2.0 co-simulation FMU instance as the master drives it.

A thin layer over ``fmpy.fmi2.FMU2Slave``: instantiation with the bound parameter values applied
(before initialisation, as SSP requires), and a hot path that calls the FMU's C functions
directly with value-reference arrays and value pointers prepared once, pointing into the master's
own input and output vectors, so that a communication step builds no Python objects.
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import hashlib
import os
import shutil
import tempfile
import time
from pathlib import Path

import fmpy
import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2FMUstate, fmi2Real, fmi2ValueReference

from .errors import FmuCallError, MasterError
from .ssp import Component

_STATUS = {0: "OK", 1: "Warning", 2: "Discard", 3: "Error", 4: "Fatal", 5: "Pending"}
_EXTRACTED: dict[str, Path] = {}
_EXTRACT_ROOT: tempfile.TemporaryDirectory | None = None
#: Environment variable naming the persistent extraction folder; ``off`` extracts to a
#: temporary folder per process instead.
FMU_CACHE_ENV = "ACSR_FMU_CACHE"
_COMPLETE = ".acsr_extracted"
#: Cached extractions not used for this long are removed when a new one is made [s].
CACHE_MAX_IDLE = 30 * 86400.0


def fmu_cache_root() -> Path | None:
    """The persistent folder FMUs are extracted to, or None when caching is off.

    ``$ACSR_FMU_CACHE`` if set (``off`` disables the cache), else
    ``$XDG_CACHE_HOME/acsr-cosim/fmus`` (``~/.cache/acsr-cosim/fmus``).
    """
    value = os.environ.get(FMU_CACHE_ENV)
    if value is not None:
        return None if value.strip().lower() in ("off", "0", "no", "") else Path(value)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "acsr-cosim" / "fmus"


def _extract_persistent(fmu_path: Path, key: str, root: Path) -> Path | None:
    """Extract into ``root/<stem>_<key16>`` once, atomically; None if ``root`` is unusable.

    The folder is keyed by the FMU's content, so every process running the same FMU finds the
    same files at the same path with the same modification times. That is what lets code
    caches keyed by source path and time (numba's ``cache=True``) hit across processes: an FMU
    extracted to a new temporary folder per process recompiles its kernels every time.
    """
    folder = root / f"{fmu_path.stem}_{key[:16]}"
    marker = folder / _COMPLETE
    if marker.is_file():
        with contextlib.suppress(OSError):
            os.utime(marker)  # last use, for pruning
        return folder
    _prune(root)
    try:
        root.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{folder.name}_", dir=root))
    except OSError:
        return None
    try:
        fmpy.extract(str(fmu_path), str(staging))
        (staging / _COMPLETE).write_text(str(fmu_path) + "\n")
        try:
            os.rename(staging, folder)
        except OSError:  # another process won the race (or a stale incomplete folder)
            if not (folder / _COMPLETE).is_file():
                shutil.rmtree(folder, ignore_errors=True)
                os.rename(staging, folder)
    except OSError:
        return None
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)
    return folder if (folder / _COMPLETE).is_file() else None


def _prune(root: Path) -> None:
    """Remove cached extractions whose last use is older than :data:`CACHE_MAX_IDLE`."""
    now = time.time()
    with contextlib.suppress(OSError):
        for entry in root.iterdir():
            marker = entry / _COMPLETE
            with contextlib.suppress(OSError):
                if marker.is_file() and now - marker.stat().st_mtime > CACHE_MAX_IDLE:
                    shutil.rmtree(entry, ignore_errors=True)


def extracted_fmu(fmu_path: Path) -> Path:
    """Folder holding the extracted FMU, shared by every instance of it.

    Extracted once per content (SHA-256 of the file, so the same FMU in a re-extracted SSP is
    found again) into a persistent cache folder (:func:`fmu_cache_root`) shared by all
    processes, or, with the cache off or unwritable, into a temporary folder kept until the
    process exits: pythonfmu FMUs put their ``resources/`` on ``sys.path`` and their modules stay
    cached, so a folder deleted while the process lives can break a later instance
    (TOOLCHAIN.md). Cached folders are never deleted by the master.
    """
    global _EXTRACT_ROOT
    key = hashlib.sha256(fmu_path.read_bytes()).hexdigest()
    folder = _EXTRACTED.get(key)
    if folder is not None and folder.is_dir():
        return folder
    root = fmu_cache_root()
    folder = _extract_persistent(fmu_path, key, root) if root is not None else None
    if folder is None:
        if _EXTRACT_ROOT is None:
            _EXTRACT_ROOT = tempfile.TemporaryDirectory(prefix="acsr_fmus_")
            atexit.register(_EXTRACT_ROOT.cleanup)
        folder = Path(tempfile.mkdtemp(prefix=fmu_path.stem + "_", dir=_EXTRACT_ROOT.name))
        fmpy.extract(str(fmu_path), str(folder))
    _EXTRACTED[key] = folder
    return folder


class FmuUnit:
    """A running FMU instance of one system component.

    Parameters
    ----------
    component
        The checked component (model description read, parameter values bound).
    """

    def __init__(self, component: Component) -> None:
        md = component.model_description
        assert md is not None, "check the system (ssp.load_system) before instantiating it"
        self.name = component.name
        self.component = component
        self.can_get_set_state = bool(md.coSimulation.canGetAndSetFMUstate)
        self._dir = extracted_fmu(component.fmu_path)
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(self._dir),
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=self.name)
        self._instantiated = False
        self._do_step = self.fmu._functions["fmi2DoStep"]
        self._set_real = self.fmu._functions["fmi2SetReal"]
        self._get_real = self.fmu._functions["fmi2GetReal"]
        self._get_state = self.fmu._functions["fmi2GetFMUstate"]
        self._set_state = self.fmu._functions["fmi2SetFMUstate"]
        self._free_state = self.fmu._functions["fmi2FreeFMUstate"]
        self.n_in = 0
        self.n_out = 0
        self.steps = 0

    # -------------------------------------------------------------------- set-up

    def instantiate(self, start_time: float, stop_time: float | None) -> None:
        """Instantiate, apply the bound parameter values, run the initialisation mode.

        Parameters
        ----------
        start_time, stop_time
            Experiment interval [s] passed to ``fmi2SetupExperiment``.
        """
        try:
            self.fmu.instantiate(loggingOn=False)
        except Exception as exc:  # noqa: BLE001 - fmpy raises a bare Exception here
            raise FmuCallError(f"component '{self.name}': fmi2Instantiate failed ({exc})") from None
        self._instantiated = True
        self.component_ = self.fmu.component
        try:
            for value in self.component.parameters.values():
                var = self.component.variable(value.name)
                vr = [var.valueReference]
                if var.type == "Real":
                    self.fmu.setReal(vr, [float(value.value)])
                elif var.type in ("Integer", "Enumeration"):
                    self.fmu.setInteger(vr, [int(value.value)])
                elif var.type == "Boolean":
                    self.fmu.setBoolean(vr, [bool(value.value)])
                else:
                    self.fmu.setString(vr, [str(value.value)])
            self.fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
            self.fmu.enterInitializationMode()
            self.fmu.exitInitializationMode()
        except FMICallException as exc:
            raise FmuCallError(
                f"component '{self.name}': {exc} while applying parameters or initialising"
            ) from None

    def bind(self, in_vrs: list[int], inputs: np.ndarray, in_offset: int,
             out_vrs: list[int], outputs: np.ndarray, out_offset: int) -> None:
        """Point the hot path at slices of the master's input and output vectors.

        Parameters
        ----------
        in_vrs, out_vrs
            Value references of the connected Real inputs and of the recorded Real outputs.
        inputs, outputs
            The master's contiguous float64 vectors; this unit's values live at
            ``inputs[in_offset:in_offset+len(in_vrs)]`` and likewise for the outputs.  They must
            not be reallocated afterwards.
        """
        self.n_in, self.n_out = len(in_vrs), len(out_vrs)
        self._vr_in = (fmi2ValueReference * max(self.n_in, 1))(*in_vrs)
        self._vr_out = (fmi2ValueReference * max(self.n_out, 1))(*out_vrs)
        ptr = ctypes.POINTER(fmi2Real)
        self._in_ptr = ctypes.cast(inputs.ctypes.data + 8 * in_offset, ptr)
        self._out_ptr = ctypes.cast(outputs.ctypes.data + 8 * out_offset, ptr)
        self._keep = (inputs, outputs)  # the pointers borrow these buffers

    # ----------------------------------------------------------------- hot path

    def _fail(self, call: str, status: int, time: float) -> None:
        raise FmuCallError(
            f"component '{self.name}': {call} returned {_STATUS.get(status, status)} at t = "
            f"{time:.9g} s"
        )

    def set_inputs(self, time: float) -> None:
        """Copy this unit's slice of the master's input vector into the FMU."""
        if self.n_in:
            status = self._set_real(self.component_, self._vr_in, self.n_in, self._in_ptr)
            if status > 1:
                self._fail("fmi2SetReal", status, time)

    def do_step(self, time: float, step: float, final: bool = True) -> None:
        """``fmi2DoStep(time, step)``; any status worse than Warning raises FmuCallError.

        ``final`` is ``noSetFMUStatePriorToCurrentPoint``: False when the master may roll the
        FMU back to a state saved before this step.
        """
        status = self._do_step(self.component_, time, step, 1 if final else 0)
        if status > 1:
            self._fail("fmi2DoStep", status, time)

    def get_outputs(self, time: float) -> None:
        """Copy the FMU's recorded outputs into this unit's slice of the output vector."""
        if self.n_out:
            status = self._get_real(self.component_, self._vr_out, self.n_out, self._out_ptr)
            if status > 1:
                self._fail("fmi2GetReal", status, time)

    # -------------------------------------------------------------------- state

    def get_state(self, time: float) -> fmi2FMUstate:
        """A new saved FMU state (free it with :meth:`free_state`)."""
        state = fmi2FMUstate()
        status = self._get_state(self.component_, ctypes.byref(state))
        if status > 1:
            self._fail("fmi2GetFMUstate", status, time)
        return state

    def set_state(self, state: fmi2FMUstate, time: float) -> None:
        """Restore a saved FMU state (roll back)."""
        status = self._set_state(self.component_, state)
        if status > 1:
            self._fail("fmi2SetFMUstate", status, time)

    def free_state(self, state: fmi2FMUstate) -> None:
        """Release a saved FMU state."""
        self._free_state(self.component_, ctypes.byref(state))

    def require_state(self, purpose: str) -> None:
        """Raise MasterError unless the FMU can get and set its state."""
        if not self.can_get_set_state:
            raise MasterError(
                f"component '{self.name}' cannot get and set its FMU state "
                f"(canGetAndSetFMUstate is false), needed for {purpose}"
            )

    # ------------------------------------------------------------------ tear-down

    def close(self) -> None:
        """Terminate and free the instance (errors during tear-down are ignored); the extracted
        folder stays for later instances (see :func:`extracted_fmu`)."""
        if self._instantiated:
            self._instantiated = False
            try:
                self.fmu.terminate()
            except Exception:  # noqa: BLE001 - the instance may already be broken
                pass
            try:
                self.fmu.freeInstance()
            except Exception:  # noqa: BLE001
                pass
