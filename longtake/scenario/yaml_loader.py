"""The YAML loader of scenario files: safe, bounded, strict about duplicate keys, YAML 1.2 floats.

Bounded: before a document is built, its event stream (libyaml's parser, no recursion) is
scanned once and refused, in one line naming the line, when it nests deeper than
``MAX_DEPTH``, would expand through aliases to more than ``MAX_NODES`` values (an alias bomb),
or holds more than one document; an integer too long to fit a float is kept as a
:class:`HugeInteger` for the typed reader to refuse with its field path. The C loader of
libyaml (``yaml.CSafeLoader``) is used where PyYAML has it, the pure-Python one elsewhere.
"""
from __future__ import annotations

import re
from typing import Any

import yaml

from ..budget import WAYPOINTS_MAX
from ..errors import ScenarioError

__all__ = ["load_yaml", "HugeInteger", "MAX_DEPTH", "MAX_NODES", "MAX_BYTES"]

#: deepest nesting of lists and mappings a scenario may use (a scenario needs 4)
MAX_DEPTH = 64
#: most values a document may expand to, aliases expanded (a 10,000-waypoint plan: ~200,000)
MAX_NODES = 2_000_000
#: largest scenario file read [bytes]
MAX_BYTES = 64 * 1024 * 1024
#: integers with more digits than this cannot fit a float (1.8e308): kept as HugeInteger
_MAX_INT_CHARS = 330

#: libyaml's C parser where PyYAML was built with it (8x faster, bench/README.md),
#: else the pure-Python one; the resolver and constructors below are the same Python code
_BaseLoader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class HugeInteger:
    """An integer of the file too long to fit a float; the reader refuses it naming the field."""

    def __init__(self, text: str) -> None:
        self.digits = sum(c.isdigit() for c in text)

    def __repr__(self) -> str:
        return f"an integer of {self.digits} digits"


class _Loader(_BaseLoader):
    """Safe loader that rejects duplicate keys and reads ``1e-3`` as a float (YAML 1.2 style)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def _construct_mapping(loader: _Loader, node: yaml.MappingNode, deep: bool = False):
    loader.flatten_mapping(node)
    seen: set = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=True)
        try:
            dup = key in seen
            seen.add(key)
        except TypeError:
            raise yaml.constructor.ConstructorError(
                None, None, f"a mapping key must be a plain value, got {type(key).__name__}", key_node.start_mark
            )
        if dup:
            raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}", key_node.start_mark)
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def _construct_int(loader: _Loader, node: yaml.ScalarNode):
    if len(node.value) > _MAX_INT_CHARS:
        return HugeInteger(node.value)
    try:
        return yaml.constructor.SafeConstructor.construct_yaml_int(loader, node)
    except ValueError as e:  # int()'s own digit limit, or a malformed sexagesimal number
        raise yaml.constructor.ConstructorError(None, None, f"cannot read the integer: {e}", node.start_mark)


_Loader.add_constructor("tag:yaml.org,2002:int", _construct_int)


def _mark_locus(mark) -> str | None:
    return None if mark is None else f"line {mark.line + 1}"


def _scan(text: str, file: str) -> None:
    """Refuse, before building anything, a stream nested too deep, expanding too far, or of
    several documents (see the module docstring)."""
    depth = 0
    docs = 0
    stack: list[list] = [[0, None]]  # per open collection: [expanded size, anchor]
    sizes: dict[str, int] = {}
    aliased = False
    for ev in yaml.parse(text, Loader=_Loader):
        if isinstance(ev, yaml.DocumentStartEvent):
            docs += 1
            if docs > 1:
                raise ScenarioError("holds more than one YAML document (a '---' starts another here); "
                                    "a scenario file is one document", file=file, field=_mark_locus(ev.start_mark))
        elif isinstance(ev, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            depth += 1
            if depth > MAX_DEPTH:
                raise ScenarioError(f"lists and mappings nested more than {MAX_DEPTH} deep; a scenario needs "
                                    f"4 levels", file=file, field=_mark_locus(ev.start_mark))
            stack.append([1, ev.anchor])
        elif isinstance(ev, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            depth -= 1
            size, anchor = stack.pop()
            if anchor is not None:
                sizes[anchor] = size
            stack[-1][0] += size
        elif isinstance(ev, (yaml.ScalarEvent, yaml.AliasEvent)):
            if isinstance(ev, yaml.AliasEvent):
                size = sizes.get(ev.anchor, 1)
                aliased = True
            else:
                size = 1
                if ev.anchor is not None:
                    sizes[ev.anchor] = 1
            stack[-1][0] += size
        else:
            continue
        if sum(s for s, _ in stack) > MAX_NODES:
            if aliased:
                raise ScenarioError(f"expands to more than {MAX_NODES:,} values (aliases repeat what their "
                                    f"anchor holds); write the scenario without nested aliases",
                                    file=file, field=_mark_locus(ev.start_mark))
            raise ScenarioError(f"holds more than {MAX_NODES:,} values, far more than a scenario of "
                                f"{WAYPOINTS_MAX:,} waypoints (the most in one plan) needs", file=file,
                                field=_mark_locus(ev.start_mark))


def _yaml_error(file: str, exc: yaml.YAMLError) -> ScenarioError:
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
    context = getattr(exc, "context", None)
    what = f"{problem} ({context})" if context else problem
    if mark is not None:
        return ScenarioError(f"YAML syntax error at column {mark.column + 1}: {what}", file=file, field=f"line {mark.line + 1}")
    return ScenarioError(f"YAML syntax error: {what}", file=file)


def load_yaml(text: str, file: str) -> Any:
    """Parse ``text`` into plain Python values; a syntax error is a ScenarioError naming ``file``."""
    try:
        _scan(text, file)
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - _Loader is a SafeLoader
    except yaml.YAMLError as e:
        raise _yaml_error(file, e) from None
