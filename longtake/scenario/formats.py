"""Reading a scenario from a file: the YAML scenario format, and a registry of other formats.

:func:`load_scenario` reads the file's bytes once, asks each registered format in turn whether
the file is one of its own (``detect(path, data) -> bool``), and hands the first that claims it
to that format's loader (``load(path, data) -> Scenario``); a file no format claims is read as a
YAML scenario. To add an input format (a mission file of another program, say), write the two
functions in a module of this package and call :func:`register_format` at its end, then import
that module from ``__init__.py``.
"""
from __future__ import annotations

import codecs
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ..errors import ScenarioError
from .parser import parse_scenario
from .specs import Scenario
from .yaml_loader import MAX_BYTES

__all__ = ["InputFormat", "register_format", "input_formats", "load_scenario", "load_yaml_scenario", "decode_text"]


@dataclass(frozen=True)
class InputFormat:
    """An input format: its name (in messages), ``detect(path, data) -> bool`` and
    ``load(path, data) -> Scenario``; ``path`` is the file as the user named it, ``data`` its bytes."""

    name: str
    detect: Callable[[Path, bytes], bool]
    load: Callable[[Path, bytes], Scenario]


_FORMATS: list[InputFormat] = []


def register_format(name: str, detect: Callable[[Path, bytes], bool], load: Callable[[Path, bytes], Scenario]) -> InputFormat:
    """Register an input format, tried before the YAML scenario format in registration order.

    Args:
        name: the format's name, as messages show it (``"QGroundControl .plan"``).
        detect: ``(path, data) -> bool``, True when the file is of this format (by its suffix or
            its first bytes); it must not raise.
        load: ``(path, data) -> Scenario``; raises :class:`~longtake.errors.ScenarioError` naming
            the file and the field on bad input.

    Returns:
        The registered :class:`InputFormat`.
    """
    if any(f.name == name for f in _FORMATS):
        raise ValueError(f"an input format named {name!r} is already registered")
    fmt = InputFormat(name, detect, load)
    _FORMATS.append(fmt)
    return fmt


def input_formats() -> tuple[InputFormat, ...]:
    """The registered formats, in the order they are tried (the YAML scenario format is last)."""
    return tuple(_FORMATS)


_BOMS = (
    (codecs.BOM_UTF32_LE, "UTF-32"), (codecs.BOM_UTF32_BE, "UTF-32"),
    (codecs.BOM_UTF16_LE, "UTF-16"), (codecs.BOM_UTF16_BE, "UTF-16"),
)


def decode_text(data: bytes, file: str) -> str:
    """The text of a UTF-8 file (a UTF-8 byte-order mark is dropped); other encodings are refused
    in one line naming the line of the first bad byte."""
    for bom, name in _BOMS:
        if data.startswith(bom):
            raise ScenarioError(f"the file is {name} (it starts with a byte-order mark); save it as UTF-8",
                                file=file, field="line 1")
    if data.startswith(codecs.BOM_UTF8):
        data = data[len(codecs.BOM_UTF8):]
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        column = e.start - (data.rfind(b"\n", 0, e.start) + 1) + 1
        raise ScenarioError(f"byte 0x{data[e.start]:02x} at column {column} is not UTF-8; save the file as UTF-8",
                            file=file, field=f"line {line}") from None


def load_yaml_scenario(path: Path, data: bytes) -> Scenario:
    """The scenario format (docs/design.md "Scenario file"): UTF-8 YAML."""
    file = str(path)
    return parse_scenario(decode_text(data, file), file=file, base_dir=Path(path).parent)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file.

    Args:
        path: the file, in any registered format (see :func:`register_format`) or a YAML scenario.

    Returns:
        The validated :class:`Scenario`.

    Raises:
        ScenarioError: naming the file, the field path and what was expected.
    """
    file = str(path)
    p = Path(path)
    if not p.exists():
        raise ScenarioError("file not found", file=file)
    if not p.is_file():
        raise ScenarioError("not a file", file=file)
    try:
        size = p.stat().st_size
        if size > MAX_BYTES:
            raise ScenarioError(f"the file holds {size:,} bytes; a scenario file is at most {MAX_BYTES:,}", file=file)
        data = p.read_bytes()
    except OSError as e:
        raise ScenarioError(f"cannot read the file: {e.strerror or e}", file=file) from None
    for fmt in _FORMATS:
        if fmt.detect(Path(file), data):
            return fmt.load(Path(file), data)
    return load_yaml_scenario(Path(file), data)
