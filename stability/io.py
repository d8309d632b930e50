"""Strict readers for every file and value crawlstance takes from a user.

One place decides what a number is: a real ``int`` or ``float`` (numpy's too), never a bool, a
string or a complex number, and finite unless said otherwise. JSON files are read as UTF-8;
``NaN``/``Infinity`` are refused by the field checks (which name the field), absurdly long
integer literals are refused and nesting is bounded. Every error is an
:class:`~stability.errors.InputError` naming the file and the field.
"""

from __future__ import annotations

import json
import math
import numbers
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from stability.errors import InputError

#: Deepest nesting accepted in a JSON file (a plan is about 5 deep).
MAX_JSON_DEPTH = 64
#: Longest integer literal accepted in a JSON file (digits).
MAX_INT_DIGITS = 30


def read_text(path: str | Path, what: str = "file") -> str:
    """The UTF-8 text of ``path``; an :class:`InputError` naming the file for anything else."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        raise InputError(f"{what} {p}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{what} {p}: is a directory, not a file") from None
    except OSError as exc:
        raise InputError(f"{what} {p}: cannot be read ({exc.strerror or exc})") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(
            f"{what} {p}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})"
        ) from None


def _constant(name: str) -> float:
    # NaN and Infinity (not JSON, but Python writes them) are read as floats so that the field
    # check that follows (``real``, ``real_array``: finite by default) names the field.
    return float(name)


def _int(literal: str) -> int:
    if len(literal.lstrip("-")) > MAX_INT_DIGITS:
        raise ValueError(f"an integer of {len(literal)} digits")
    return int(literal)


def _depth(obj: Any) -> int:
    depth, level = 0, [obj]
    while level:
        depth += 1
        if depth > MAX_JSON_DEPTH:
            return depth
        nxt: list[Any] = []
        for o in level:
            if isinstance(o, dict):
                nxt.extend(o.values())
            elif isinstance(o, list):
                nxt.extend(o)
        level = nxt
    return depth


def loads_json(text: str, what: str = "JSON") -> Any:
    """Parse JSON strictly (see the module docstring); ``what`` names the source in errors."""
    try:
        obj = json.loads(text, parse_constant=_constant, parse_int=_int)
    except RecursionError:
        raise InputError(f"{what}: nested deeper than {MAX_JSON_DEPTH} levels") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"{what}: not valid JSON ({exc.msg}, line {exc.lineno})") from None
    except ValueError as exc:
        raise InputError(f"{what}: {exc}") from None
    if _depth(obj) > MAX_JSON_DEPTH:
        raise InputError(f"{what}: nested deeper than {MAX_JSON_DEPTH} levels")
    return obj


def read_json(path: str | Path, what: str = "file") -> Any:
    """Read a JSON file strictly; errors name the file."""
    return loads_json(read_text(path, what), f"{what} {Path(path)}")


def is_real(value: Any) -> bool:
    """True for a real number that is not a bool (Python's or numpy's)."""
    return (
        isinstance(value, numbers.Real)
        and not isinstance(value, (bool, np.bool_))
        and not isinstance(value, complex)
    )


def real(
    value: Any,
    field: str,
    *,
    finite: bool = True,
    positive: bool = False,
    nonnegative: bool = False,
) -> float:
    """``value`` as a float, or an :class:`InputError` that names ``field`` and the value."""
    if not is_real(value):
        raise InputError(f"{field}: expected a number, got {_show(value)}")
    try:
        x = float(value)
    except OverflowError:
        raise InputError(f"{field}: {_show(value)} is too large for a float") from None
    if finite and not math.isfinite(x):
        raise InputError(f"{field}: expected a finite number, got {x}")
    if positive and not x > 0.0:
        raise InputError(f"{field}: must be > 0, got {x:g}")
    if nonnegative and not x >= 0.0:
        raise InputError(f"{field}: must be >= 0, got {x:g}")
    return x


def integer(value: Any, field: str, *, minimum: int | None = None) -> int:
    """``value`` as an int (Python's or numpy's, never a bool or a float), at least ``minimum``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise InputError(f"{field}: expected an integer, got {_show(value)}")
    n = int(value)
    if minimum is not None and n < minimum:
        raise InputError(f"{field}: must be >= {minimum}, got {n}")
    return n


def real_array(
    value: Any,
    field: str,
    shape: tuple[int, ...] | None = None,
    *,
    finite: bool = True,
) -> NDArray[np.float64]:
    """``value`` (nested lists or an array of real numbers) as a float64 array.

    ``shape`` entries of -1 match any length. Booleans, strings, complex numbers, None and ragged
    nesting are refused with the field named."""
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "iuf":
            raise InputError(f"{field}: expected real numbers, got an array of dtype {value.dtype}")
        arr = value.astype(np.float64, copy=False)
    else:
        _check_nested(value, field)
        try:
            arr = np.asarray(value, dtype=np.float64)
        except OverflowError:
            raise InputError(f"{field}: a value too large for a float") from None
        except (TypeError, ValueError):
            raise InputError(f"{field}: expected a (nested) list of numbers") from None
    if shape is not None:
        ok = arr.ndim == len(shape) and all(
            s in (-1, n) for s, n in zip(shape, arr.shape, strict=True)
        )
        if not ok:
            want = "(" + ", ".join("N" if s == -1 else str(s) for s in shape) + ")"
            raise InputError(f"{field}: expected shape {want}, got {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        raise InputError(f"{field}: contains a non-finite value (NaN or infinity)")
    return arr


def _check_nested(value: Any, field: str) -> None:
    stack = [value]
    while stack:
        v = stack.pop()
        if isinstance(v, (list, tuple)):
            stack.extend(v)
        elif isinstance(v, np.ndarray):
            if v.dtype.kind not in "iuf":
                raise InputError(f"{field}: expected real numbers, got dtype {v.dtype}")
        elif not is_real(v):
            raise InputError(f"{field}: expected numbers, got {_show(v)}")


def _show(value: Any) -> str:
    text = repr(value)
    if len(text) > 40:
        text = text[:37] + "..."
    return f"{text} ({type(value).__name__})"
