"""copy_state: the fast deep copy behind every FMU state (fmus.fmi.state)."""

from __future__ import annotations

import copy

import numpy as np

from fmus.fmi.state import copy_state


class _Opaque:
    def __init__(self) -> None:
        self.data = np.arange(3.0)


def test_fmi_state_copy_is_deep_and_keeps_aliasing():
    shared = np.ones(4)
    inner = np.zeros(3)
    state = {"a": inner, "b": [inner, 2.0, "s"], "c": (inner, None), "d": {"x": 1, "y": inner},
             "e": _Opaque(), "f": shared, "g": np.array([object()], dtype=object), "h": 3}
    memo = {id(shared): shared}
    out = copy_state(state, memo)
    # fresh, independent containers and arrays
    assert out is not state and out["a"] is not inner and out["e"] is not state["e"]
    out["a"][0] = 5.0
    assert inner[0] == 0.0
    # aliasing kept: one copy shared wherever the original was shared
    assert out["b"][0] is out["a"] and out["c"][0] is out["a"] and out["d"]["y"] is out["a"]
    # memo entries (read-only shared data) are not copied
    assert out["f"] is shared
    # everything else equals copy.deepcopy's result
    ref = copy.deepcopy(state, {id(shared): shared})
    assert np.array_equal(out["e"].data, ref["e"].data) and out["e"].data is not state["e"].data
    assert out["g"][0] is not state["g"][0]  # object arrays go through deepcopy
    assert out["h"] == 3 and out["b"][1:] == [2.0, "s"] and out["c"][1] is None
