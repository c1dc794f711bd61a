"""FMU state hooks: one contiguous state vector with pooled saved states, or deep copies.

pythonfmu 0.7 stores exactly the object ``_get_fmu_state`` returns and hands it back to
``_set_fmu_state``; ``fmi2FreeFMUstate`` only drops its reference.  Its default state is a dict
of variable values (no internal state) and its default serialisation is JSON (fails on numpy
arrays).  Two mechanisms here, both with pickle serialisation:

:class:`DeepCopyStateMixin` (every adapter by default)
    saves every instance attribute except the FMI bookkeeping and the adapter's
    ``shared_attributes`` (read-only data such as mode shapes), as a deep copy, and restores a
    fresh deep copy of it each time, so a saved state can be restored any number of times and
    later steps never alter it.  20-60 us per call for an adapter with a physics core.

:class:`FlatStateMixin` (opt-in: the adapter calls :meth:`FlatStateMixin.pack_state_arrays`)
    keeps the adapter's float arrays as views of ONE contiguous float64 vector, so a saved
    state (:class:`FlatState`) is one copy of that vector, the adapter's immutable scalar
    attributes, shallow copies of its dicts of scalars and, through the adapter's
    :meth:`FlatStateMixin.state_core` hook, one copy of its physics core's own state vector
    (the core's ``state_vector``, ``state_scalars()`` and ``restore_state_vector()``).
    Restoring copies the vectors back in place.  Saved states are pooled: a state the host
    has freed (pythonfmu then holds no reference to it) is reused by the next save, so the
    hot path allocates nothing.  A few microseconds per call.
"""

from __future__ import annotations

import copy
import pickle
import sys
import sysconfig
from collections.abc import Callable, Sequence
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
        "_flat_layout",
        "_state_pool",
    }
)

#: Saved states kept for reuse per instance (a master holds one or two at a time).
STATE_POOL_SIZE = 8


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
    def _fmu_state_to_bytes(state: Any) -> bytes:
        return pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)

    @staticmethod
    def _fmu_state_from_bytes(data: bytes) -> Any:
        # The bytes come from _fmu_state_to_bytes of this FMU (FMI serialised state).
        return pickle.loads(data)  # noqa: S301


# ---------------------------------------------------------------------------- flat states
def _refcount_pooling_works() -> bool:
    """True where ``sys.getrefcount`` tells a held object from a free one (GIL CPython).

    The pool reuses a saved state only when the pool's own references are the only ones; a
    build where reference counts are deferred or biased (free-threaded CPython, PyPy) gets no
    pool (every save allocates), never a shared state.
    """
    if sys.implementation.name != "cpython" or sysconfig.get_config_var("Py_GIL_DISABLED"):
        return False
    probe = [FlatState()]
    free = [sys.getrefcount(s) for s in probe][0]
    held = probe[0]
    busy = [sys.getrefcount(s) for s in probe][0]
    del held
    return free == _FREE_REFCOUNT and busy == _FREE_REFCOUNT + 1


class FlatState:
    """A saved FMU state of a :class:`FlatStateMixin` adapter (pooled; pickles).

    Attributes
    ----------
    layout : tuple
        The layout key of the adapter when saved (array names and shapes, scalar and dict
        attribute names).
    vector : numpy.ndarray
        Copy of the adapter's state vector.
    attrs : tuple
        Values of the adapter's immutable scalar attributes, then shallow copies of its dicts
        of scalars (the layout's ``scalar_names``, ``dict_names``).
    extra : dict or None
        Deep copy (:func:`copy_state`) of any other state attribute (none in the FMUs here).
    core_vector : numpy.ndarray or None
        Copy of the physics core's state vector (None: no core).
    core_scalars : tuple
        The core's ``state_scalars()``.
    """

    __slots__ = ("layout", "vector", "attrs", "extra", "core_vector", "core_scalars")

    def __init__(self) -> None:
        self.layout: tuple = ()
        self.vector: np.ndarray | None = None
        self.attrs: tuple = ()
        self.extra: dict[str, Any] | None = None
        self.core_vector: np.ndarray | None = None
        self.core_scalars: tuple = ()


def _copy_into(saved: np.ndarray | None, live: np.ndarray) -> np.ndarray:
    """``live`` copied into the pooled buffer ``saved`` when it fits, else a new copy."""
    if saved is None or saved.shape != live.shape:
        return live.copy()
    saved[...] = live
    return saved


#: sys.getrefcount of a pooled state nobody else holds, seen in `for s in pool:` (the list,
#: the loop variable, getrefcount's argument)
_FREE_REFCOUNT = 3
POOLING = _refcount_pooling_works()


def _compile_layout_functions(array_names: Sequence[str], views: Sequence[np.ndarray],
                              scalar_names: Sequence[str], dict_names: Sequence[str]
                              ) -> tuple[Callable[..., Any], ...]:
    """Straight-line functions over an adapter's ``__dict__`` for one layout.

    ``intact(a)``: every packed attribute still holds its view; ``save(a)``: tuple of the
    scalar values and copies of the dicts; ``restore(a, saved)``: the inverse (fresh copies
    of the dicts, so a saved state stays unaltered).  Generated once per layout from the
    attribute names (identifiers, checked) because a loop over names costs several times
    more per call than these few subscripts.
    """
    for name in (*array_names, *scalar_names, *dict_names):
        if not name.isidentifier():
            raise ValueError(f"state attribute name {name!r} is not an identifier")
    bound = ", ".join(f"v{i}=_views[{i}]" for i in range(len(array_names)))
    checks = " and ".join(f"a.get({name!r}) is v{i}" for i, name in enumerate(array_names))
    values = [f"a[{name!r}]" for name in scalar_names]
    values += [f"a[{name!r}].copy()" for name in dict_names]
    writes = [f"    a[{name!r}] = s[{i}]" for i, name in enumerate(scalar_names)]
    writes += [f"    a[{name!r}] = s[{len(scalar_names) + i}].copy()"
               for i, name in enumerate(dict_names)]
    source = "\n".join([
        f"def intact(a{', ' + bound if bound else ''}):",
        f"    return {checks or 'True'}",
        "def save(a):",
        f"    return ({', '.join(values)}{',' if values else ''})",
        "def restore(a, s):",
        *(writes or ["    pass"]),
    ])
    namespace: dict[str, Any] = {"_views": tuple(views)}
    exec(compile(source, "<fmus.fmi.state layout>", "exec"), namespace)  # noqa: S102
    return namespace["intact"], namespace["save"], namespace["restore"]


class StateLayout:
    """Where an adapter's state lives: the packed vector and the attribute names.

    Attributes
    ----------
    vector : numpy.ndarray
        The live state vector (the packed arrays are views of it).
    arrays : tuple of (str, tuple of int, int)
        Attribute name, shape and offset in ``vector`` of each packed array.
    views : tuple of numpy.ndarray
        The packed arrays (views of ``vector``), in ``arrays`` order.
    scalar_names, dict_names, extra_names : tuple of str
        Immutable scalar attributes (saved by reference), dicts of scalars (shallow copies),
        anything else (deep copies).
    key : tuple
        Identifies the layout in a saved state (equal layouts have equal keys).
    n_attributes : int
        ``len(vars(adapter))`` when the layout was made (a change triggers a refresh).
    intact, save, restore : callable
        See :func:`_compile_layout_functions`.
    """

    __slots__ = ("vector", "arrays", "views", "scalar_names", "dict_names", "extra_names",
                 "key", "n_attributes", "intact", "save", "restore")

    def __init__(self, vector: np.ndarray, arrays: tuple, views: tuple, scalar_names: tuple,
                 dict_names: tuple, extra_names: tuple, n_attributes: int) -> None:
        self.vector = vector
        self.arrays = arrays
        self.views = views
        self.scalar_names = scalar_names
        self.dict_names = dict_names
        self.extra_names = extra_names
        self.key = (tuple((name, shape) for name, shape, _ in arrays), scalar_names,
                    dict_names, extra_names)
        self.n_attributes = n_attributes
        self.intact, self.save, self.restore = _compile_layout_functions(
            [name for name, _, _ in arrays], views, scalar_names, dict_names)

    def offset(self, name: str) -> int | None:
        """Offset of the packed array ``name`` in :attr:`vector` (None: not packed)."""
        for array_name, _, start in self.arrays:
            if array_name == name:
                return start
        return None


class FlatStateMixin(DeepCopyStateMixin):
    """FMU state as one contiguous vector plus scalars, with pooled saved states.

    Opt-in: until the adapter calls :meth:`pack_state_arrays` the deep-copy hooks of
    :class:`DeepCopyStateMixin` are used.  After it, the contract is

    - the packed arrays are modified in place, never rebound (``a[:] = ...``, not
      ``self.a = ...``): a rebound array is detected at the next save and repacked, at the
      cost of a slow save;
    - every other state attribute holds an immutable value (number, string, None), a dict
      whose values are immutable, or anything else (then deep-copied on every save: slow);
    - the physics core returned by :meth:`state_core` (shared: list it in
      ``shared_attributes``) has a ``state_vector`` (contiguous float64 array holding its
      complete state), ``state_scalars()`` (tuple) and ``restore_state_vector(vector,
      scalars)``.
    """

    def pack_state_arrays(self, names: Sequence[str]) -> np.ndarray:
        """Move the float arrays at attributes ``names`` into one contiguous state vector.

        Each attribute is rebound to a view of the new vector with the array's shape and
        values.  Call again (for instance in ``setup``) when an array's size changes.

        Parameters
        ----------
        names : sequence of str
            Attribute names of float arrays of this adapter (direct attributes), in the
            order they are laid out.

        Returns
        -------
        numpy.ndarray
            The state vector (float64).

        Raises
        ------
        ValueError
            A name is not an attribute holding a numeric numpy array, or appears twice.
        """
        attributes = vars(self)
        if len(set(names)) != len(names):
            raise ValueError(f"pack_state_arrays: names {list(names)} contain duplicates")
        sources = []
        for name in names:
            value = attributes.get(name)
            if not isinstance(value, np.ndarray) or value.dtype.kind not in "fiub":
                raise ValueError(f"pack_state_arrays: attribute {name!r} is "
                                 f"{type(value).__name__}, not a numeric numpy array")
            sources.append((name, value.shape, np.asarray(value, dtype=np.float64)))
        arrays = []
        offset = 0
        for name, shape, _ in sources:
            arrays.append((name, tuple(shape), offset))
            offset += int(np.prod(shape, dtype=np.int64))
        vector = np.zeros(offset)
        for (name, shape, start), (_, _, source) in zip(arrays, sources, strict=True):
            view = vector[start:start + source.size].reshape(shape)
            view[...] = source
            attributes[name] = view
        self._install_layout(vector, tuple(arrays))
        return vector

    def state_core(self) -> Any:
        """The physics core whose state vector is saved with the adapter's (None: none)."""
        return None

    # ------------------------------------------------------------------ internals
    def _install_layout(self, vector: np.ndarray, arrays: tuple) -> StateLayout:
        attributes = vars(self)
        packed = {name for name, _, _ in arrays}
        scalars, dicts, extra = [], [], []
        for name in self.state_attribute_names():
            if name in packed:
                continue
            value = attributes[name]
            if isinstance(value, _IMMUTABLE):
                scalars.append(name)
            elif type(value) is dict and all(isinstance(v, _IMMUTABLE)
                                             for v in value.values()):
                dicts.append(name)
            else:
                extra.append(name)
        views = tuple(attributes[name] for name, _, _ in arrays)
        layout = StateLayout(vector, arrays, views, tuple(scalars), tuple(dicts), tuple(extra),
                             0)
        self._flat_layout = layout
        if "_state_pool" not in attributes:
            self._state_pool: list[FlatState] = []
        layout.n_attributes = len(attributes)
        # fast get_real/set_real plans address the vector: recompile them
        plans = (attributes.get("_get_plans"), attributes.get("_set_plans"))
        for cache in plans:
            if cache:
                cache.clear()
        if attributes.get("_output_checks") is not None:
            self._output_checks = None
        return layout

    def _refresh_layout(self) -> StateLayout:
        """Re-derive the layout after attributes were added or packed arrays rebound."""
        layout = self._flat_layout
        attributes = vars(self)
        intact = all(attributes.get(name) is view
                     for (name, _, _), view in zip(layout.arrays, layout.views, strict=True))
        if intact:
            return self._install_layout(layout.vector, layout.arrays)
        self.pack_state_arrays([name for name, _, _ in layout.arrays])
        return self._flat_layout

    def _adopt_layout(self, key: tuple) -> StateLayout:
        """Repack the arrays to the shapes of a saved state's layout ``key``."""
        arrays = []
        offset = 0
        for name, shape in key[0]:
            arrays.append((name, tuple(shape), offset))
            offset += int(np.prod(shape, dtype=np.int64))
        vector = np.zeros(offset)
        attributes = vars(self)
        for name, shape, start in arrays:
            attributes[name] = vector[start:start + int(np.prod(shape, dtype=np.int64))
                                      ].reshape(shape)
        return self._install_layout(vector, tuple(arrays))

    def _restore_other_layout(self, state: FlatState) -> None:
        """Restore a state saved under another layout (other array sizes, or attributes added
        since): arrays repacked to the saved shapes, attributes by the saved names."""
        arrays_key, scalar_names, dict_names, _ = state.layout
        layout = self.__dict__.get("_flat_layout")
        if layout is not None and not layout.intact(self.__dict__):
            layout = self._refresh_layout()  # packed arrays rebound: repack them first
        if layout is None or layout.key[0] != arrays_key:
            layout = self._adopt_layout(state.layout)
        layout.vector[...] = state.vector
        attributes = self.__dict__
        names = (*scalar_names, *dict_names)
        for k, (name, saved) in enumerate(zip(names, state.attrs, strict=True)):
            attributes[name] = saved.copy() if k >= len(scalar_names) else saved
        if state.extra:
            attributes.update(copy_state(state.extra, self._shared_memo()))
        self._install_layout(layout.vector, layout.arrays)

    def _acquire_state(self) -> FlatState:
        pool = self._state_pool
        if POOLING:
            refcount = sys.getrefcount
            for state in pool:
                if refcount(state) == _FREE_REFCOUNT:
                    return state
        state = FlatState()
        if POOLING and len(pool) < STATE_POOL_SIZE:
            pool.append(state)
        return state

    # ------------------------------------------------------------------ FMI hooks
    def _get_fmu_state(self) -> Any:
        attributes = self.__dict__
        layout = attributes.get("_flat_layout")
        if layout is None:
            return DeepCopyStateMixin._get_fmu_state(self)
        if len(attributes) != layout.n_attributes or not layout.intact(attributes):
            layout = self._refresh_layout()  # attributes added or packed arrays rebound
        state = self._acquire_state()
        state.vector = _copy_into(state.vector, layout.vector)
        state.layout = layout.key
        state.attrs = layout.save(attributes)
        state.extra = (copy_state({name: attributes[name] for name in layout.extra_names},
                                  self._shared_memo()) if layout.extra_names else None)
        core = self.state_core()
        if core is None:
            state.core_vector = None
            state.core_scalars = ()
        else:
            state.core_vector = _copy_into(state.core_vector, core.state_vector)
            state.core_scalars = core.state_scalars()
        return state

    def _set_fmu_state(self, state: Any) -> None:
        if type(state) is not FlatState:
            DeepCopyStateMixin._set_fmu_state(self, state)
            if self.__dict__.get("_flat_layout") is not None:
                self._refresh_layout()
            return
        attributes = self.__dict__
        layout = attributes.get("_flat_layout")
        key = state.layout
        if (layout is None or (key is not layout.key and key != layout.key)
                or not layout.intact(attributes)):
            self._restore_other_layout(state)
        else:
            layout.vector[...] = state.vector
            layout.restore(attributes, state.attrs)
            if state.extra:
                attributes.update(copy_state(state.extra, self._shared_memo()))
        if state.core_vector is not None:
            core = self.state_core()
            if core is not None:
                core.restore_state_vector(state.core_vector, state.core_scalars)
