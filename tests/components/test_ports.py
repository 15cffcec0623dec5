"""The component base: state copies are deep (a rollback must not see later changes)."""
from collections import namedtuple

import numpy as np

from components.ports import state_copy


def test_state_copy_is_deep_for_the_values_states_hold():
    state = {"x": np.arange(3.0), "inputs": {"a": 1.0, "b": [np.ones(2), 2]}, "n": 3,
             "t": (1.0, np.zeros(1)), "none": None}
    copied = state_copy(state)
    state["x"][0] = 9.0
    state["inputs"]["a"] = 5.0
    state["inputs"]["b"][0][1] = 7.0
    state["t"][1][0] = 4.0
    assert copied["x"][0] == 0.0 and copied["inputs"]["a"] == 1.0
    assert copied["inputs"]["b"][0][1] == 1.0 and copied["t"][1][0] == 0.0
    assert copied["n"] == 3 and copied["none"] is None and isinstance(copied["t"], tuple)


def test_state_copy_falls_back_to_deepcopy_for_other_types():
    Pair = namedtuple("Pair", "a b")
    pair = Pair(np.ones(2), [1.0])
    copied = state_copy(pair)
    pair.a[0] = 3.0
    assert type(copied) is Pair and copied.a[0] == 1.0
