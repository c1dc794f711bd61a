"""FMU state hooks: save and restore deep copies of an adapter's state; pickle serialisation.

pythonfmu 0.7 stores exactly the object ``_get_fmu_state`` returns and hands it back to
``_set_fmu_state``; its default state is a dict of variable values (no internal state) and its
default serialisation is JSON (fails on numpy arrays).  :class:`DeepCopyStateMixin` saves every
instance attribute except the FMI bookkeeping and the adapter's ``shared_attributes`` (read-only
data such as mode shapes), as a deep copy, and restores a fresh deep copy of it each time, so a
saved state can be restored any number of times and later steps never alter it.
"""

from __future__ import annotations

import copy
import pickle
from typing import Any, ClassVar

import numpy as np

#: Immutable values shared, not copied, by :func:`copy_state`.
_IMMUTABLE = (int, float, bool, complex, str, bytes, type(None), np.generic)

#: Attributes of pythonfmu's Fmi2Slave and of the adapter framework that are not model state.
FRAMEWORK_ATTRIBUTES: frozenset[str] = frozenset(
    {
        "vars",
        "instance_name",
        "resources",
        "visible",
        "log_queue",
        "guid",
        "author",
        "license",
        "version",
        "copyright",
        "modelName",
        "description",
        "default_experiment",
        "_var_by_name",
        "_bindings",
        "_get_plans",
        "_set_plans",
        "_output_checks",
    }
)


def copy_state(obj: Any, memo: dict[int, Any]) -> Any:
    """A deep copy of ``obj`` that is fast for what FMU states hold.

    Plain numeric numpy arrays are copied with ``ndarray.copy``, dicts, lists and tuples
    element by element, immutable scalars shared; anything else goes to ``copy.deepcopy``
    with the same ``memo``, so objects referenced twice are copied once (aliasing is kept)
    and the objects in ``memo`` beforehand (shared, read-only data) are never copied.
    ``copy.deepcopy`` of an adapter's state dict costs 20-60 us per call; this, a few us.
    """
    if isinstance(obj, _IMMUTABLE):
        return obj
    key = id(obj)
    if key in memo:
        return memo[key]
    kind = type(obj)
    if kind is np.ndarray and obj.dtype != object:
        result: Any = obj.copy()
    elif kind is dict:
        result = {}
        memo[key] = result
        for name, value in obj.items():
            result[name] = value if isinstance(value, _IMMUTABLE) else copy_state(value, memo)
        return result
    elif kind is list:
        result = []
        memo[key] = result
        result.extend(value if isinstance(value, _IMMUTABLE) else copy_state(value, memo)
                      for value in obj)
        return result
    elif kind is tuple:
        result = tuple(value if isinstance(value, _IMMUTABLE) else copy_state(value, memo)
                       for value in obj)
    else:
        return copy.deepcopy(obj, memo)
    memo[key] = result
    return result


class DeepCopyStateMixin:
    """``_get_fmu_state``/``_set_fmu_state`` by deep copy, serialisation by pickle.

    Class attributes
    ----------------
    shared_attributes : tuple of str
        Instance attributes that never change after initialisation (large read-only arrays):
        they are neither copied nor restored, also where other state objects (a core)
        refer to the same object.
    """

    shared_attributes: ClassVar[tuple[str, ...]] = ()

    def state_attribute_names(self) -> list[str]:
        """Names of the instance attributes that make up the FMU state."""
        excluded = FRAMEWORK_ATTRIBUTES.union(self.shared_attributes)
        return [name for name in vars(self) if name not in excluded]

    def _shared_memo(self) -> dict[int, Any]:
        """Deep-copy memo that maps every shared object to itself (never copied)."""
        attributes = vars(self)
        shared = (attributes[name] for name in self.shared_attributes if name in attributes)
        return {id(obj): obj for obj in shared}

    def _get_fmu_state(self) -> dict[str, Any]:
        attributes = vars(self)
        snapshot = {name: attributes[name] for name in self.state_attribute_names()}
        return copy_state(snapshot, self._shared_memo())

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        vars(self).update(copy_state(state, self._shared_memo()))

    @staticmethod
    def _fmu_state_to_bytes(state: dict[str, Any]) -> bytes:
        return pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)

    @staticmethod
    def _fmu_state_from_bytes(data: bytes) -> dict[str, Any]:
        # The bytes come from _fmu_state_to_bytes of this FMU (FMI serialised state).
        return pickle.loads(data)  # noqa: S301
