"""``AcsrSlave``: the base class of every acsr-cosim FMU adapter.

An adapter subclasses :class:`AcsrSlave`, declares its variables in ``__init__`` (cheap: the
builder and every ``fmi2Instantiate``/``fmi2Reset`` run it), builds its physics core from the
parameters in :meth:`AcsrSlave.setup` (called at ``fmi2ExitInitializationMode``) and advances
it in :meth:`AcsrSlave.step`.  The base class provides

- declarations with unit, description, start, min/max and explicit accessors, bound either to
  a value store (``self.values[name]``) or to an attribute path / array element of the
  adapter (``bind="core.q"``, ``bind=("hub_in", 3)``), resolved at every access so that state
  restores that replace objects never leave a stale binding;
- range checks of parameters and finiteness checks of inputs, reported in the FMU log (the
  message names the variable and its valid range) with a failed ``fmi2DoStep``
  (``fmi2Discard``) instead of an exception (``fmi2Fatal``) that some hosts do not survive;
- state hooks (:mod:`.state`): by deep copy, or, for an adapter that packs its arrays into one
  contiguous state vector (:meth:`~.state.FlatStateMixin.pack_state_arrays`), one vector copy
  into a pooled saved state; pickle serialisation either way.  The fast accessors and the
  output check then address that vector directly: the variables of consecutive packed arrays
  are one slice.
"""

from __future__ import annotations

import ctypes
import functools
import math
from collections.abc import Callable, Iterable, Sequence
from operator import attrgetter
from typing import Any, ClassVar

import numpy as np
from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status

from .errors import ParameterRangeError, range_violation
from .state import FlatStateMixin
from .variables import Boolean, Integer, Real, Variable, VariableRow

Binding = str | tuple[str, int] | None

_NEEDS_START = ("parameter", "input")
_MAX_PLANS = 256  # cached access plans per direction (one per distinct value-reference list)

#: Instance methods pythonfmu's C++ layer calls.  An exception escaping one of them becomes
#: fmi2Fatal, and pythonfmu 0.7 then releases its references to the instance, its class and
#: its log queue twice (once in its exception handler, once more in fmi2FreeInstance): the
#: host's heap is corrupted and the process crashes later, typically in the garbage
#: collector.  The wrapper below adds back exactly the one reference it will over-release.
FMI_ENTRY_POINTS: tuple[str, ...] = (
    "setup_experiment", "enter_initialization_mode", "exit_initialization_mode", "do_step",
    "terminate", "get_real", "get_integer", "get_boolean", "get_string", "set_real",
    "set_integer", "set_boolean", "set_string", "_get_fmu_state", "_set_fmu_state",
)

_py_incref = ctypes.pythonapi.Py_IncRef
_py_incref.argtypes = [ctypes.py_object]
_py_incref.restype = None


def _balance_pythonfmu_release(slave: Any) -> None:
    """One extra reference to each object pythonfmu releases twice after a fatal error."""
    for obj in (slave, type(slave), slave.log_queue):
        _py_incref(obj)


def _guard_entry_point(method: Callable[..., Any]) -> Callable[..., Any]:
    if getattr(method, "_acsr_guarded", False):
        return method

    @functools.wraps(method)
    def guarded(self: Any, *args: Any) -> Any:
        try:
            return method(self, *args)
        except BaseException as exc:
            if not getattr(exc, "_acsr_balanced", False):
                _balance_pythonfmu_release(self)
                exc._acsr_balanced = True  # type: ignore[attr-defined]
            raise

    guarded._acsr_guarded = True  # type: ignore[attr-defined]
    return guarded


class AcsrSlave(FlatStateMixin, Fmi2Slave):
    """Base class of FMU adapters (a pythonfmu ``Fmi2Slave``).

    Class attributes
    ----------------
    parameter_error_policy : {"defer", "raise"}
        What an invalid parameter (or a ``ValueError`` from :meth:`setup`) does at
        ``fmi2ExitInitializationMode``.  ``"defer"`` (default): log the message at status
        error, return normally, and make every later ``fmi2DoStep`` return ``fmi2Discard``
        with the message logged again; every host survives this.  ``"raise"``: raise, which
        pythonfmu reports as ``fmi2Fatal`` during initialisation (fmpy raises and survives;
        libcosim is reported to abort its process).  Either way no exception corrupts the
        host: see :data:`FMI_ENTRY_POINTS`.
    check_outputs_finite : bool
        After each step, check that every Real output is finite; a non-finite output fails
        the step and the instance (``fmi2Discard`` from then on).
    shared_attributes : tuple of str
        Read-only instance attributes left out of saved FMU states.

    State: deep copies (:class:`~.state.DeepCopyStateMixin`) unless the adapter calls
    :meth:`~.state.FlatStateMixin.pack_state_arrays` (then :class:`~.state.FlatStateMixin`).
    """

    parameter_error_policy: ClassVar[str] = "defer"
    check_outputs_finite: ClassVar[bool] = True

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        for name in FMI_ENTRY_POINTS:
            if name in cls.__dict__:
                setattr(cls, name, _guard_entry_point(cls.__dict__[name]))

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._var_by_name: dict[str, Variable] = {}
        #: value reference -> (array path, index) for array-bound variables
        self._bindings: dict[int, tuple[str, int]] = {}
        #: compiled access plans: (count, first, last value reference) -> [(vrs, plan), ...]
        self._get_plans: dict[tuple[int, int, int], list[Any]] = {}
        self._set_plans: dict[tuple[int, int, int], list[Any]] = {}
        self._output_checks: tuple[list[Any], list[Any]] | None = None
        #: value store of variables declared without a binding: name -> value
        self.values: dict[str, Any] = {}
        #: start time and current communication point [s]
        self.start_time = 0.0
        self.time = 0.0
        self._invalid_parameters: dict[str, str] = {}
        self._nonfinite_inputs: dict[str, float] = {}
        self._failure: str | None = None

    # ------------------------------------------------------------------ hooks for adapters
    def setup(self) -> None:
        """Build the physics core from the parameters (``fmi2ExitInitializationMode``).

        Raise ``ValueError`` with a message naming the parameter and its valid range for
        parameter combinations the core rejects.  Default: nothing.
        """

    def step(self, current_time: float, step_size: float) -> bool | None:
        """Advance the core from ``current_time`` by ``step_size`` [s] using the inputs.

        Return ``False`` to reject the step (``fmi2Discard``); ``None`` or ``True`` accepts it.
        """
        raise NotImplementedError(f"{type(self).__name__}.step is not implemented")

    # ------------------------------------------------------------------ declarations
    def declare(self, var: Variable, *, bind: Binding = None) -> Variable:
        """Register ``var`` with explicit getter/setter bound to ``bind``.

        Parameters
        ----------
        var : Real, Integer or Boolean (from :mod:`fmus.fmi.variables`)
            The declaration; a getter/setter it already has is kept.
        bind : str, (str, int) or None
            Storage: ``None`` -> ``self.values[var.name]``; ``"a.b"`` -> attribute ``b`` of
            ``self.a``; ``("a.b", i)`` -> element ``i`` of the array ``self.a.b``.  Resolved
            at every access.
        """
        if var.name in self._var_by_name:
            raise ValueError(f"variable {var.name!r} is declared twice")
        causality = var.causality_name
        if var.start is None and (causality in _NEEDS_START or var.initial_name in ("exact",
                                                                                     "approx")):
            raise ValueError(f"{var.name}: a {causality} with initial={var.initial_name!r} "
                             "needs a start value")
        own_accessors = var.getter is None and var.setter is None
        getter, store = self._accessors(var, bind)
        try:
            if var.start is not None:
                store(var.start)
            elif bind is None:
                store(False if isinstance(var, Boolean) else 0 if isinstance(var, Integer)
                      else 0.0)
        except (AttributeError, IndexError, TypeError) as exc:
            raise ValueError(f"{var.name}: cannot write its start value to the binding "
                             f"{bind!r} ({type(exc).__name__}: {exc})") from exc
        if var.getter is None:
            var.getter = getter
        if var.setter is None:
            var.setter = self._checked_setter(var, store)
        self.register_variable(var, nested=False)
        self._var_by_name[var.name] = var
        if isinstance(bind, tuple) and own_accessors:
            self._bindings[var.value_reference] = (bind[0], int(bind[1]))
        self._output_checks = None
        self._get_plans.clear()
        self._set_plans.clear()
        return var

    def declare_real(self, name: str, *, bind: Binding = None, **attributes: Any) -> Real:
        """Declare a :class:`~fmus.fmi.variables.Real` (keywords as its constructor)."""
        return self.declare(Real(name, **attributes), bind=bind)  # type: ignore[return-value]

    def declare_integer(self, name: str, *, bind: Binding = None, **attributes: Any) -> Integer:
        """Declare an :class:`~fmus.fmi.variables.Integer` (keywords as its constructor)."""
        return self.declare(Integer(name, **attributes), bind=bind)  # type: ignore[return-value]

    def declare_boolean(self, name: str, *, bind: Binding = None, **attributes: Any) -> Boolean:
        """Declare a :class:`~fmus.fmi.variables.Boolean` (keywords as its constructor)."""
        return self.declare(Boolean(name, **attributes), bind=bind)  # type: ignore[return-value]

    def declare_table(
        self,
        attribute: str,
        rows: Iterable[VariableRow | Sequence[Any]],
        *,
        causality: str,
        variability: str | None = None,
        initial: str | None = None,
        depends_on: Sequence[str] | None = None,
        feedthrough: Sequence[str] | None = None,
    ) -> np.ndarray:
        """Declare one Real variable per row, bound to the elements of a new float array.

        Parameters
        ----------
        attribute : str
            Name of the adapter attribute that receives the array (``self.<attribute>``);
            with a dotted path the array is set on the object at that path, which must exist.
        rows : iterable of VariableRow or tuples ``(name, unit, start, description, min, max)``
            One row per variable, in array order.
        causality, variability, initial, depends_on, feedthrough
            As for :class:`~fmus.fmi.variables.Real`, the same for every row.

        Returns
        -------
        numpy.ndarray
            The array (float64, start values), also stored at ``attribute``.
        """
        table = [row if isinstance(row, VariableRow) else VariableRow(*row) for row in rows]
        array = np.array([row.start for row in table], dtype=float)
        parent_path, _, leaf = attribute.rpartition(".")
        parent = attrgetter(parent_path)(self) if parent_path else self
        setattr(parent, leaf, array)
        for index, row in enumerate(table):
            self.declare_real(
                row.name,
                bind=(attribute, index),
                causality=causality,
                variability=variability,
                initial=initial,
                start=row.start if _table_needs_start(causality, initial) else None,
                unit=row.unit,
                min=row.min,
                max=row.max,
                description=row.description or None,
                depends_on=depends_on,
                feedthrough=feedthrough,
            )
        return array

    def reject_step(self, message: str) -> bool:
        """Log ``message`` (status error) and return ``False``: ``step`` rejects this step.

        For conditions the host can correct (a communication step the design does not
        support, say); the instance stays usable.  Use as ``return self.reject_step(...)``.
        """
        self.log(message, Fmi2Status.error)
        return False

    def variable(self, name: str) -> Variable:
        """The declared variable called ``name``."""
        try:
            return self._var_by_name[name]
        except KeyError:
            raise KeyError(f"no variable named {name!r}") from None

    @property
    def declared_variables(self) -> list[Variable]:
        """Declared variables in value-reference order."""
        return list(self.vars.values())

    def check_bindings(self) -> None:
        """Evaluate every getter once; raise ``ValueError`` naming a binding that fails.

        The builder calls this on a freshly constructed instance: every bound attribute must
        exist after ``__init__`` (before :meth:`setup`), because hosts may read variables then.
        """
        for var in self.vars.values():
            try:
                var.getter()
            except Exception as exc:
                raise ValueError(
                    f"variable {var.name!r}: its binding cannot be read after __init__ "
                    f"({type(exc).__name__}: {exc})"
                ) from exc

    # ------------------------------------------------------------------ FMI life cycle
    def setup_experiment(
        self, start_time: float, stop_time: float | None = None, tolerance: float | None = None
    ) -> None:
        self.start_time = float(start_time)
        self.time = float(start_time)

    def exit_initialization_mode(self) -> None:
        problems = list(self._invalid_parameters.values())
        if not problems:
            try:
                self.setup()
            except ValueError as exc:
                problems.append(str(exc))
        if not problems:
            return
        message = "initialisation failed: " + "; ".join(problems)
        if self.parameter_error_policy == "raise":
            raise ParameterRangeError(message)
        self._failure = message
        self.log(message, Fmi2Status.error)

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._failure is not None:
            self.log(f"doStep at t = {current_time!r} s refused: {self._failure}",
                     Fmi2Status.error)
            return False
        if self._invalid_parameters:
            self.log(f"doStep at t = {current_time!r} s refused: "
                     + "; ".join(self._invalid_parameters.values()), Fmi2Status.error)
            return False
        if self._nonfinite_inputs:
            listing = ", ".join(f"{n} = {v!r}" for n, v in self._nonfinite_inputs.items())
            self.log(f"doStep at t = {current_time!r} s refused: non-finite input {listing}",
                     Fmi2Status.error)
            return False
        try:
            accepted = self.step(current_time, step_size)
        except Exception as exc:  # noqa: BLE001 - reported to the host, never raised into it
            return self._fail(f"doStep at t = {current_time!r} s failed: "
                              f"{type(exc).__name__}: {exc}")
        if accepted is False:
            return False
        if self.check_outputs_finite:
            bad = self._nonfinite_outputs()
            if bad:
                return self._fail(f"doStep at t = {current_time!r} s produced non-finite "
                                  f"output {bad}")
        self.time = current_time + step_size
        return True

    # ------------------------------------------------------------------ internals
    def _fail(self, message: str) -> bool:
        self._failure = message
        self.log(message, Fmi2Status.error)
        return False

    def _accessors(
        self, var: Variable, bind: Binding
    ) -> tuple[Callable[[], Any], Callable[[Any], None]]:
        name = var.name
        if bind is None:
            # through self at every access: state restores replace self.values

            def get_value() -> Any:
                return self.values[name]

            def set_value(value: Any) -> None:
                self.values[name] = value

            return get_value, set_value
        if isinstance(bind, tuple):
            path, index = bind
            get_array = attrgetter(path)

            def get_element() -> Any:
                return get_array(self)[index]

            def set_element(value: Any) -> None:
                get_array(self)[index] = value

            return get_element, set_element
        parent_path, _, leaf = bind.rpartition(".")
        get_parent = attrgetter(parent_path) if parent_path else None

        def get_attribute() -> Any:
            return getattr(get_parent(self) if get_parent else self, leaf)

        def set_attribute(value: Any) -> None:
            setattr(get_parent(self) if get_parent else self, leaf, value)

        return get_attribute, set_attribute

    def _checked_setter(self, var: Variable, store: Callable[[Any], None]) -> Callable:
        name = var.name
        causality = var.causality_name
        if causality == "parameter" and not isinstance(var, Boolean):
            minimum, maximum, unit = var.minimum, var.maximum, getattr(var, "unit", None)

            def set_parameter(value: Any) -> None:
                store(value)
                message = range_violation(name, value, minimum, maximum, unit)
                if message is None:
                    self._invalid_parameters.pop(name, None)
                else:
                    self._invalid_parameters[name] = message

            return set_parameter
        if causality == "input" and isinstance(var, Real):
            isfinite = math.isfinite

            def set_input(value: float) -> None:
                store(value)
                nonfinite = self._nonfinite_inputs
                if not isfinite(value):
                    nonfinite[name] = value
                elif nonfinite:
                    nonfinite.pop(name, None)

            return set_input
        return store

    def _nonfinite_outputs(self) -> str:
        checks = self._output_checks
        if checks is None:
            checks = self._output_checks = self._compile_output_checks()
        runs, scalars = checks
        isfinite = math.isfinite
        for get_array, start, stop in runs:
            # a sum is finite if every element is (an overflow is confirmed below)
            if not isfinite(sum(get_array(self)[start:stop].tolist())):
                break
        else:
            for name, getter in scalars:
                if not isfinite(getter()):
                    return f"{name} = {float(getter())!r}"
            return ""
        for v in self.vars.values():
            if isinstance(v, Real) and v.causality_name == "output" and not isfinite(v.getter()):
                return f"{v.name} = {float(v.getter())!r}"
        return ""

    def _compile_output_checks(self) -> tuple[list[Any], list[Any]]:
        """Runs ``(array getter, start, stop)`` covering every array-bound Real output
        (consecutive elements of the packed state vector merged), and the other outputs'
        ``(name, getter)``."""
        layout = self.__dict__.get("_flat_layout")
        arrays: dict[str, Any] = {}
        packed: list[int] = []
        scalars = []
        for v in self.vars.values():
            if not (isinstance(v, Real) and v.causality_name == "output"):
                continue
            binding = self._bindings.get(v.value_reference)
            offset = _packed_offset(layout, binding)
            if offset is not None:
                packed.append(offset + binding[1])
            elif binding is None:
                scalars.append((v.name, v.getter))
            else:
                arrays.setdefault(binding[0], attrgetter(binding[0]))
        runs: list[Any] = [(get_array, 0, None) for get_array in arrays.values()]
        get_vector = attrgetter("_flat_layout.vector")
        for index in sorted(set(packed)):
            if runs and runs[-1][0] is get_vector and runs[-1][2] == index:
                runs[-1] = (get_vector, runs[-1][1], index + 1)
            else:
                runs.append((get_vector, index, index + 1))
        return runs, scalars

    # ------------------------------------------------------------------ fast accessors
    # pythonfmu calls get_real/set_real with the value references of one fmi2GetReal /
    # fmi2SetReal call.  Masters repeat the same lists every step: each list is compiled
    # once into a plan of runs (consecutive elements of one bound array, or of the packed
    # state vector: a slice copy; any other variable: its getter/setter).  Plans hold
    # attribute paths, never objects, so they stay valid when a state restore replaces the
    # arrays; packing the arrays again clears them.

    def _plan(self, vrs: tuple[int, ...], for_set: bool) -> list[Any]:
        plan: list[Any] = []
        layout = self.__dict__.get("_flat_layout")
        for vr in vrs:
            var = self.vars.get(vr)
            if not isinstance(var, Real):
                raise TypeError(f"Variable with valueReference={vr} is not of type Real!")
            binding = self._bindings.get(vr)
            fast = binding is not None and (not for_set or var.causality_name == "input")
            if fast and not isinstance(attrgetter(binding[0])(self), np.ndarray):
                fast = False  # slices and tolist() need a numpy array
            if fast:
                path, index = binding
                offset = _packed_offset(layout, binding)
                if offset is not None:
                    path, index = "_flat_layout.vector", offset + index
                last = plan[-1] if plan else None
                if last is not None and last[0] == path and last[2] == index:
                    last[2] = index + 1
                    last[3].append(var.name)
                    continue
                plan.append([path, attrgetter(path), index + 1, [var.name], index])
            else:
                plan.append([None, var.setter if for_set else var.getter, 0, [var.name], 0])
        return plan

    def _cached_plan(self, plans: dict[tuple[int, int, int], list[Any]], vrs: list[int],
                     for_set: bool) -> list[Any]:
        """The plan of ``vrs`` from ``plans``, compiled and cached on first use; ``plans``
        maps (count, first, last) to ``[(vrs, plan), ...]`` (a lookup without hashing the
        whole list)."""
        bucket = plans.get((len(vrs), vrs[0], vrs[-1]))
        if bucket is not None:
            for known, candidate in bucket:
                if known == vrs:
                    return candidate
        if len(plans) > _MAX_PLANS:
            plans.clear()
        plan = self._plan(tuple(vrs), for_set=for_set)
        plans.setdefault((len(vrs), vrs[0], vrs[-1]), []).append((list(vrs), plan))
        return plan

    def get_real(self, vrs: list[int]) -> list[float]:
        if not vrs:
            return []
        plan = self._cached_plan(self._get_plans, vrs, False)
        if len(plan) == 1:
            path, accessor, stop, _names, start = plan[0]
            if path is not None:
                return accessor(self)[start:stop].tolist()
        values: list[float] = []
        for path, accessor, stop, _names, start in plan:
            if path is None:
                values.append(float(accessor()))
            else:
                values.extend(accessor(self)[start:stop].tolist())
        return values

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        if not vrs:
            return
        plan = self._cached_plan(self._set_plans, vrs, True)
        isfinite = math.isfinite
        if len(plan) == 1 and plan[0][0] is not None:
            _path, accessor, stop, names, start = plan[0]
            accessor(self)[start:stop] = values
            if not isfinite(sum(values)) or self._nonfinite_inputs:
                self._track_nonfinite(names, values)
            return
        position = 0
        for path, accessor, stop, names, start in plan:
            if path is None:
                accessor(values[position])
                position += 1
                continue
            count = stop - start
            chunk = values[position:position + count]
            accessor(self)[start:stop] = chunk
            position += count
            if not isfinite(sum(chunk)) or self._nonfinite_inputs:
                self._track_nonfinite(names, chunk)

    def _track_nonfinite(self, names: Sequence[str], values: Sequence[float]) -> None:
        nonfinite = self._nonfinite_inputs
        for name, value in zip(names, values, strict=True):
            if math.isfinite(value):
                nonfinite.pop(name, None)
            else:
                nonfinite[name] = value


for _name in FMI_ENTRY_POINTS:
    setattr(AcsrSlave, _name, _guard_entry_point(getattr(AcsrSlave, _name)))
del _name


def _packed_offset(layout: Any, binding: tuple[str, int] | None) -> int | None:
    """Offset in the packed state vector of the 1-D array of ``binding`` (None: not packed)."""
    if layout is None or binding is None or "." in binding[0]:
        return None
    for name, shape, start in layout.arrays:
        if name == binding[0]:
            return start if len(shape) == 1 else None
    return None


def _table_needs_start(causality: str, initial: str | None) -> bool:
    return causality in _NEEDS_START or initial in ("exact", "approx")
