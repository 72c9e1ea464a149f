"""Typed reads of parsed YAML values: each failure names the file and the field path."""
from __future__ import annotations

import difflib
import math
import reprlib
from typing import Any, Sequence

import numpy as np

from ..errors import ScenarioError
from .yaml_loader import HugeInteger

__all__ = ["Reader", "show", "join", "suggest"]


def _type_name(x: Any) -> str:
    if x is None:
        return "nothing (null)"
    return {
        bool: "a boolean",
        int: "an integer",
        float: "a number",
        str: "a string",
        list: "a list",
        dict: "a mapping",
    }.get(type(x), type(x).__name__)


_repr = reprlib.Repr()
_repr.maxlevel, _repr.maxlist, _repr.maxdict, _repr.maxstring, _repr.maxother = 2, 4, 4, 40, 40


def show(x: Any) -> str:
    """A found value as the message shows it: numbers plainly, the rest with a short repr and
    the type (never longer than a line, whatever the value holds)."""
    if isinstance(x, bool) or x is None:
        return f"{x!r} ({_type_name(x)})"
    if isinstance(x, HugeInteger):
        return repr(x)
    if isinstance(x, int):
        return repr(x) if abs(x) < 10**20 else f"an integer of {len(str(abs(x)))} digits"
    if isinstance(x, float):
        return repr(x)
    text = _repr.repr(x)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{text} ({_type_name(x)})"


def join(path: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def suggest(key: str, known: Sequence[str]) -> str:
    close = difflib.get_close_matches(key, list(known), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


class Reader:
    """Typed reads of YAML nodes; every failure is a ScenarioError naming the file and field path."""

    def __init__(self, file: str) -> None:
        self.file = file

    def error(self, path: str, message: str) -> ScenarioError:
        return ScenarioError(message, file=self.file, field=path)

    def mapping(self, node: Any, path: str, known: Sequence[str], required: Sequence[str] = ()) -> dict:
        if not isinstance(node, dict):
            raise self.error(path or "(top level)", f"expected a mapping of {', '.join(known)}, got {show(node)}")
        for key in node:
            if not isinstance(key, str):
                raise self.error(path or "(top level)", f"keys must be names, got {show(key)}")
            if key not in known:
                raise self.error(
                    join(path, key), f"unknown key{suggest(key, known)}; expected one of {', '.join(known)}"
                )
        for key in required:
            if key not in node:
                raise self.error(join(path, key), "required, missing")
        return node

    def number(
        self,
        node: Any,
        path: str,
        *,
        gt: float | None = None,
        ge: float | None = None,
        le: float | None = None,
        unit: str = "",
    ) -> float:
        """A finite number within the bounds given (``gt``, ``ge``, ``le``), as a float.

        A bound's message names the range the field takes (``must be in [0.01, 100] m/s``).
        """
        u = f" {unit}" if unit else ""
        if isinstance(node, HugeInteger):
            raise self.error(path, f"expected a number{u}, got {show(node)}, which does not fit a float")
        if isinstance(node, bool) or not isinstance(node, (int, float)):
            raise self.error(path, f"expected a number{unit and ' [' + unit + ']'}, got {show(node)}")
        try:
            v = float(node)
        except OverflowError:
            raise self.error(path, f"expected a number{u}, got {show(node)}, which does not fit a float") from None
        if not math.isfinite(v):
            raise self.error(path, f"expected a finite number{u}, got {show(node)}")
        lo = f"({gt:g}" if gt is not None else (f"[{ge:g}" if ge is not None else None)
        rng = f"{lo}, {le:g}]{u}" if (lo is not None and le is not None) else None
        if gt is not None and not v > gt:
            raise self.error(path, f"must be {'in ' + rng if rng else f'> {gt:g}{u}'}, got {show(node)}")
        if ge is not None and not v >= ge:
            raise self.error(path, f"must be {'in ' + rng if rng else f'>= {ge:g}{u}'}, got {show(node)}")
        if le is not None and not v <= le:
            raise self.error(path, f"must be {'in ' + rng if rng else f'<= {le:g}{u}'}, got {show(node)}")
        return v

    def integer(self, node: Any, path: str, *, ge: int | None = None, le: int | None = None,
                what: str = "an integer") -> int:
        """A whole number within ``[ge, le]`` (a float with no fraction counts)."""
        if isinstance(node, bool) or not isinstance(node, int):
            if isinstance(node, float) and math.isfinite(node) and node.is_integer():
                node = int(node)
            else:
                raise self.error(path, f"expected {what}, got {show(node)}")
        if ge is not None and le is not None and not ge <= node <= le:
            raise self.error(path, f"must be {what} in [{ge}, {le}], got {show(node)}")
        if ge is not None and node < ge:
            raise self.error(path, f"must be {what} >= {ge}, got {show(node)}")
        if le is not None and node > le:
            raise self.error(path, f"must be {what} <= {le}, got {show(node)}")
        return int(node)

    def boolean(self, node: Any, path: str) -> bool:
        if not isinstance(node, bool):
            raise self.error(path, f"expected true or false, got {show(node)}")
        return node

    def string(self, node: Any, path: str, *, max_len: int = 200) -> str:
        """A non-empty text of at most ``max_len`` characters, on one line."""
        if not isinstance(node, str) or not node.strip():
            raise self.error(path, f"expected a non-empty text, got {show(node)}")
        if len(node) > max_len:
            raise self.error(path, f"expected a text of at most {max_len} characters, got {len(node)}")
        if any(c in node for c in "\n\r\x00"):
            raise self.error(path, f"expected a text on one line, got {show(node)}")
        return node

    def vec3(self, node: Any, path: str, unit: str = "m", *, bound: float | None = None) -> np.ndarray:
        """A list of 3 finite numbers; ``bound``: each at most that in magnitude."""
        if not isinstance(node, list) or len(node) != 3:
            raise self.error(path, f"expected a list of 3 numbers [x, y, z] [{unit}], got {show(node)}")
        if bound is None:
            return np.array([self.number(x, join(path, i), unit=unit) for i, x in enumerate(node)])
        return np.array([self.number(x, join(path, i), ge=-bound, le=bound, unit=unit) for i, x in enumerate(node)])

