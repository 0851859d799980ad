"""Checks at the library's boundary: values that arrive from users, files or the command line.

One helper per kind of check, each raising an error that names the offending field, so a
config with ``NaN`` deep inside ``env_kwargs`` fails before anything is built or written.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np


def require_finite(name: str, value: Any) -> Any:
    """Reject NaN and ±inf anywhere inside ``value`` (numbers, mappings, lists, tuples).

    Args:
        name: how the caller calls the value (e.g. ``"env_kwargs"``); nested paths are
            appended (``env_kwargs.glosa.v_min``, ``algo_kwargs.net_arch[1]``).
        value: the value to check; returned unchanged.
    Raises:
        ValueError: naming the first non-finite number found and its path.
    """
    if isinstance(value, bool):
        return value
    if isinstance(value, (int, float)):
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"{name} must be finite, got {value!r}")
        return value
    if isinstance(value, Mapping):
        for key, item in value.items():
            require_finite(f"{name}.{key}", item)
    elif isinstance(value, (list, tuple)):
        for i, item in enumerate(value):
            require_finite(f"{name}[{i}]", item)
    else:
        if isinstance(value, (np.ndarray, np.generic)) and np.issubdtype(np.asarray(value).dtype, np.floating):
            if not np.all(np.isfinite(value)):
                raise ValueError(f"{name} must be finite, got {value!r}")
    return value
