"""Typed reads of parsed YAML values: each failure names the file and the field path."""
from __future__ import annotations

import difflib
import math
from typing import Any, Sequence

import numpy as np

from ..errors import ScenarioError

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


def show(x: Any) -> str:
    """A found value as the message shows it: numbers plainly, the rest with repr and type."""
    if isinstance(x, bool) or x is None:
        return f"{x!r} ({_type_name(x)})"
    if isinstance(x, (int, float)):
        return repr(x)
    text = repr(x)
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
        if isinstance(node, bool) or not isinstance(node, (int, float)):
            raise self.error(path, f"expected a number{unit and ' [' + unit + ']'}, got {show(node)}")
        v = float(node)
        if not math.isfinite(v):
            raise self.error(path, f"expected a finite number, got {node!r}")
        if gt is not None and not v > gt:
            raise self.error(path, f"must be > {gt:g}, got {show(node)}")
        if ge is not None and not v >= ge:
            raise self.error(path, f"must be >= {ge:g}, got {show(node)}")
        if le is not None and not v <= le:
            raise self.error(path, f"must be <= {le:g}, got {show(node)}")
        return v

    def integer(self, node: Any, path: str, *, ge: int | None = None, what: str = "an integer") -> int:
        if isinstance(node, bool) or not isinstance(node, int):
            if isinstance(node, float) and math.isfinite(node) and node.is_integer():
                node = int(node)
            else:
                raise self.error(path, f"expected {what}, got {show(node)}")
        if ge is not None and node < ge:
            raise self.error(path, f"must be {what} >= {ge}, got {node}")
        return int(node)

    def boolean(self, node: Any, path: str) -> bool:
        if not isinstance(node, bool):
            raise self.error(path, f"expected true or false, got {show(node)}")
        return node

    def string(self, node: Any, path: str) -> str:
        if not isinstance(node, str) or not node.strip():
            raise self.error(path, f"expected a non-empty text, got {show(node)}")
        return node

    def vec3(self, node: Any, path: str, unit: str = "m") -> np.ndarray:
        if not isinstance(node, list) or len(node) != 3:
            raise self.error(path, f"expected a list of 3 numbers [x, y, z] [{unit}], got {show(node)}")
        return np.array([self.number(x, join(path, i)) for i, x in enumerate(node)])

