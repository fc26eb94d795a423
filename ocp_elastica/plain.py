"""Plain Python values from numpy ones, where the API takes user values (a notebook computes them with numpy):
the validated problem, its JSON and ``to_dict()`` hold only Python's own numbers, strings and lists."""

from __future__ import annotations

from typing import Any

import numpy as np


def plain(value: Any) -> Any:
    """``value`` with numpy scalars made Python ones (``np.int64`` → int, ``np.float32`` → float, ``np.bool_`` →
    bool, ``np.complex128`` → complex, …) and arrays nested lists of them (a 1-D array a list, a 2-D one a list of
    lists, a 0-d one its scalar), tuples lists, inside dicts and lists too (those are copied); anything else as
    it is. The validation then accepts or refuses them as it does the Python values, with the same messages."""
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):  # a tuple where the file has a list: (0.5, 0) for [0.5, 0]
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist())  # tolist makes the items Python scalars (an object array's stay as they are)
    if isinstance(value, np.generic):
        return value.item()
    return value
