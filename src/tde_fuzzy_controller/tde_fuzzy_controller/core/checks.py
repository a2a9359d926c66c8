"""
The checks every configuration of the core makes, in one place (numbers, per-joint vectors).

Each raises ValueError with a reason that starts with the field's name (and index), e.g.
``m_bar[1] = -1.0: must be > 0``, the same form the node's parameter schema uses, so a node
can hand it back to ``ros2 param set``. Plain Python and numpy only: the core reads no YAML.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

__all__ = ['check_joints', 'check_number', 'check_vector', 'is_int']


def is_int(value: Any) -> bool:
    """Return whether ``value`` is an integer (a bool is not)."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float, np.number)) and not isinstance(value, (bool, np.bool_))


def _bound(strict: bool, minimum: float) -> str:
    return f'{">" if strict else ">="} {minimum:g}'


def check_number(name: str, value: Any, *, minimum: float = 0.0, strict: bool = False,
                 unit: str = '') -> float:
    """Return ``value`` as float if it is a finite number ``>= minimum`` (``>`` if strict)."""
    if not (_is_number(value) and math.isfinite(value) and
            (value > minimum if strict else value >= minimum)):
        raise ValueError(f'{name} = {value!r}: must be a finite number '
                         f'{_bound(strict, minimum)} {unit}'.rstrip())
    return float(value)


def check_vector(name: str, values: Sequence[float], n: int, *, minimum: float = 0.0,
                 strict: bool = False, maximum: float | None = None) -> None:
    """
    Check a per-joint vector: ``n`` finite numbers ``>= minimum`` (``>`` if strict).

    With ``maximum``, each must also be ``<= maximum``.
    """
    try:
        length = len(values)
    except TypeError:
        raise ValueError(f'{name}: expected {n} numbers (one per joint), got {values!r}') \
            from None
    if isinstance(values, (str, bytes)) or length != n:
        raise ValueError(f'{name}: expected {n} values (one per joint), got {values!r}')
    for i, v in enumerate(values):
        if not _is_number(v):
            raise ValueError(f'{name}[{i}] = {v!r}: must be a number')
        if not math.isfinite(v):
            raise ValueError(f'{name}[{i}] = {v}: must be finite')
        if v < minimum or (strict and v == minimum):
            raise ValueError(f'{name}[{i}] = {v}: must be {_bound(strict, minimum)}')
        if maximum is not None and v > maximum:
            raise ValueError(f'{name}[{i}] = {v}: must be <= {maximum:g}')


def check_joints(joints: Sequence[str]) -> int:
    """Return the number of joints, or raise ValueError when the names are not unique."""
    if isinstance(joints, str) or len(joints) == 0:
        raise ValueError(f'joints: needs a sequence of joint names, got {joints!r}')
    if len(set(joints)) != len(joints) or not all(isinstance(j, str) and j for j in joints):
        raise ValueError(f'joints: names must be non-empty and unique, got {tuple(joints)}')
    return len(joints)
