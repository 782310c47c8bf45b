"""Checking a user's YAML file (docs/files.md §1): the reading and the field checks that the
place-network, world-script and scenario loaders share, refusing anything wrong with every
diagnostic at once, each naming file, line, column and the dotted field.

Reading runs in passes over the text:
1. the event stream, with bounds: a document with too many aliases, aliases that expand to
   too many nodes, a recursive alias or nesting too deep is refused here, before any node is
   built, so an alias bomb costs milliseconds; duplicate keys are found here too, and a
   syntax error is told in a user's words (`yamlsyntax`);
2. the round-trip loader, which keeps the line and column of every key and item;
3. `Source.check`: a model's types, walked field by field so that every wrong field is
   reported (msgspec stops at the first error and does not name dict keys in its paths),
   each leaf converted with msgspec in strict mode, and the fields that must be positive.
Each loader then checks its own rules on the plain data, reporting through its `Source`.
"""

from __future__ import annotations

import math
import re
import typing
from collections.abc import Collection
from dataclasses import dataclass, field
from enum import Enum

import msgspec
from ruamel.yaml import YAML
from ruamel.yaml.comments import CommentedMap, CommentedSeq, TaggedScalar
from ruamel.yaml.error import MarkedYAMLError, YAMLError
from ruamel.yaml.events import (
    AliasEvent,
    MappingEndEvent,
    MappingStartEvent,
    ScalarEvent,
    SequenceEndEvent,
    SequenceStartEvent,
)
from ruamel.yaml.reader import ReaderError
from ruamel.yaml.scalarbool import ScalarBoolean

from ronde.diagnostics import Diagnostic, InvalidInput, did_you_mean
from ronde.yamlsyntax import user_words

MAX_BYTES = 512 * 1024  # a real building is a few KiB; ruamel parses ~100 KiB/s
MAX_ALIASES = 100
MAX_ALIAS_NODES = 10_000  # nodes that aliases may add on top of those written out
MAX_DEPTH = 64

FieldPath = tuple[str | int, ...]  # a field's path: mapping keys as str, sequence indices as int
Root = CommentedMap | CommentedSeq


def document(
    text: str, file: str, root: type[Root], expected: str, empty: str | None = None
) -> Root:
    """The round-trip YAML document in `text`, after the bounds on size, aliases and depth
    and the duplicate-key check; refused as "empty file: expected {empty}" when it holds
    nothing, and as "expected {expected}, got ..." when its root is not a `root`."""
    if len(text) > MAX_BYTES:
        raise InvalidInput.single(file, _too_large())
    duplicates, position = _scan(text, file)
    if duplicates:
        raise InvalidInput(duplicates)
    try:
        found = YAML(typ="rt").load(text)
    except YAMLError as exc:
        raise _yaml_error(exc, text, file) from None
    if found is None:
        raise InvalidInput.single(file, f"empty file: expected {empty or expected}", 1, 1)
    if not isinstance(found, root):
        raise InvalidInput.single(file, f"expected {expected}, got {show(found)}", *position)
    return found


@dataclass
class _Collection:
    """An open mapping or sequence while scanning events."""

    path: FieldPath
    anchor: str | None
    mapping: bool
    nodes: int = 1
    keys: dict[str, int] = field(default_factory=dict)  # key -> its 1-based line
    key: str = "?"
    expect_key: bool = True
    index: int = 0

    def child_path(self) -> FieldPath:
        return self.path + ((self.key,) if self.mapping else (self.index,))

    def add(self, nodes: int, key: str = "?") -> None:
        """Account for a finished child node of `nodes` nodes."""
        self.nodes += nodes
        if not self.mapping:
            self.index += 1
        elif self.expect_key:
            self.key, self.expect_key = key, False
        else:
            self.expect_key = True


def _scan(text: str, file: str) -> tuple[list[Diagnostic], tuple[int, int]]:
    """Bound the document's aliases and depth before it is built; return its duplicate keys
    and the 1-based line and column of its root node."""
    events = YAML(typ="safe", pure=True).parse(text)  # twice as fast as round-trip events
    root = (1, 1)
    stack: list[_Collection] = []
    anchored: dict[str, int] = {}  # anchor -> nodes in the subtree it names
    aliases = alias_nodes = 0
    duplicates: list[Diagnostic] = []

    def refuse(mark: typing.Any, message: str) -> InvalidInput:
        return InvalidInput.single(file, message, mark.line + 1, mark.column + 1)

    def finish(nodes: int, key: str = "?") -> None:
        if stack:
            stack[-1].add(nodes, key)

    def start(mark: typing.Any) -> None:
        nonlocal root
        if not stack:
            root = (mark.line + 1, mark.column + 1)

    try:
        for event in events:
            if isinstance(event, MappingEndEvent | SequenceEndEvent):
                done = stack.pop()
                if done.anchor is not None:
                    anchored[done.anchor] = done.nodes
                finish(done.nodes)
            elif isinstance(event, MappingStartEvent | SequenceStartEvent):
                if len(stack) >= MAX_DEPTH:
                    raise refuse(event.start_mark, f"nested deeper than {MAX_DEPTH} levels")
                start(event.start_mark)
                path = stack[-1].child_path() if stack else ()
                mapping = isinstance(event, MappingStartEvent)
                stack.append(_Collection(path, event.anchor, mapping))
            elif isinstance(event, AliasEvent):
                aliases += 1
                if aliases > MAX_ALIASES:
                    raise refuse(event.start_mark, f"more than {MAX_ALIASES} aliases")
                if any(open_.anchor == event.anchor for open_ in stack):
                    raise refuse(event.start_mark, f"alias *{event.anchor} refers to itself")
                nodes = anchored.get(event.anchor, 1)
                alias_nodes += nodes
                if alias_nodes > MAX_ALIAS_NODES:
                    raise refuse(
                        event.start_mark,
                        f"aliases expand to more than {MAX_ALIAS_NODES} nodes",
                    )
                finish(nodes)
            elif isinstance(event, ScalarEvent):
                start(event.start_mark)
                if event.anchor is not None:
                    anchored[event.anchor] = 1
                parent = stack[-1] if stack else None
                if parent is not None and parent.mapping and parent.expect_key:
                    duplicate = _duplicate(parent, event, file)
                    if duplicate is not None:
                        duplicates.append(duplicate)
                finish(1, event.value)
    except YAMLError as exc:
        raise _yaml_error(exc, text, file) from None
    return duplicates, root


def _duplicate(mapping: _Collection, key: ScalarEvent, file: str) -> Diagnostic | None:
    first = mapping.keys.get(key.value)
    if first is None:
        mapping.keys[key.value] = key.start_mark.line + 1
        return None
    return Diagnostic(
        file,
        key.start_mark.line + 1,
        key.start_mark.column + 1,
        dotted((*mapping.path, key.value)),
        f"duplicate key {key.value!r} (first given at line {first})",
    )


def _yaml_error(exc: YAMLError, text: str, file: str) -> InvalidInput:
    if isinstance(exc, ReaderError):
        line, column = _line_column(text, exc.position)
        offset = len(text[: exc.position].encode("utf-8"))
        return InvalidInput.single(
            file,
            f"binary data: character U+{exc.character:04X} at byte offset {offset} is not text",
            line,
            column,
        )
    if isinstance(exc, MarkedYAMLError) and exc.problem_mark is not None:
        mark = exc.problem_mark
        message = user_words(exc.problem or "", text, mark.line + 1)
        if message is None:
            message = exc.problem or "invalid YAML"
            if exc.context and exc.context_mark is not None:
                message += f" ({exc.context} at line {exc.context_mark.line + 1})"
        return InvalidInput.single(file, message, mark.line + 1, mark.column + 1)
    return InvalidInput.single(file, f"invalid YAML: {exc}")


class Source:
    """One file's positions by field path, and the diagnostics found in it; the fields
    `positive` names, (model, field name), must be positive."""

    def __init__(self, file: str, positive: Collection[tuple[type, str]] = ()) -> None:
        self.file = file
        self.positive = positive
        self.values: dict[FieldPath, tuple[int, int]] = {}  # 0-based line, column
        self.keys: dict[FieldPath, tuple[int, int]] = {}
        self.diagnostics: list[Diagnostic] = []

    def report(self, path: FieldPath, message: str, *, key: bool = False) -> None:
        """Add a diagnostic at the field `path` (its key if `key`), else its nearest parent."""
        line, column = self._position(path, key)
        self.diagnostics.append(
            Diagnostic(self.file, line + 1, column + 1, dotted(path) or None, message)
        )

    def line(self, path: FieldPath) -> int:
        """The 1-based line the field `path` is written on, else its nearest parent."""
        return self._position(path, key=False)[0] + 1

    def _position(self, path: FieldPath, key: bool) -> tuple[int, int]:
        """The 0-based line and column of the field `path` (its key if `key`), else of its
        nearest parent."""
        position = self.keys.get(path) if key else None
        if position is None:  # the root is always written, so some parent is found
            ends = range(len(path), -1, -1)
            position = self.values[next(path[:end] for end in ends if path[:end] in self.values)]
        return position

    def plain(self, node: object, path: FieldPath) -> object:
        """Plain Python data from the round-trip tree, noting every key's and item's position."""
        if isinstance(node, CommentedMap):
            self.values.setdefault(path, (node.lc.line, node.lc.col))
            out = {}
            for key, value in node.items():
                name = _scalar(key)
                child = (*path, str(name))
                position = node.lc.data.get(key)
                if position is not None:
                    self.keys[child] = (position[0], position[1])
                    self.values[child] = (position[2], position[3])
                out[name] = self.plain(value, child)
            return out
        if isinstance(node, CommentedSeq):
            self.values.setdefault(path, (node.lc.line, node.lc.col))
            items = []
            for index, item in enumerate(node):
                line, column = node.lc.data[index]
                self.values[(*path, index)] = (line, column)
                items.append(self.plain(item, (*path, index)))
            return items
        return _scalar(node)

    def check(self, value: object, tp: typing.Any, path: FieldPath) -> bool:
        """Report every way `value` does not fit the type `tp`; whether it fits."""
        if isinstance(tp, type) and issubclass(tp, msgspec.Struct):
            return self._check_struct(value, tp, path)
        origin, args = typing.get_origin(tp), typing.get_args(tp)
        if origin is dict:
            if not isinstance(value, dict):
                self.report(path, f"expected a mapping, got {show(value)}")
                return False
            fits = True
            for key, item in value.items():
                child = (*path, str(key))
                if not isinstance(key, str):
                    fits = False
                    self.report(child, f"expected a name, got {show(key)}{_quote(key)}", key=True)
                fits = self.check(item, args[1], child) and fits
            return fits
        if origin is list:
            if not isinstance(value, list):
                self.report(path, f"expected a list, got {show(value)}")
                return False
            return all([self.check(item, args[0], (*path, i)) for i, item in enumerate(value)])
        if origin is tuple:
            if not isinstance(value, list) or len(value) != len(args):
                self.report(path, f"expected a list of {len(args)} items, got {show(value)}")
                return False
            return all([self.check(item, args[i], (*path, i)) for i, item in enumerate(value)])
        return self._check_leaf(value, tp, path)

    def _check_struct(self, value: object, tp: type[msgspec.Struct], path: FieldPath) -> bool:
        what = _kind(tp)
        if not isinstance(value, dict):
            self.report(path, f"expected a mapping for a {what}, got {show(value)}")
            return False
        fields = {f.encode_name: f for f in msgspec.structs.fields(tp)}
        fits = True
        for key in value:
            if key not in fields:
                fits = False
                allowed = ", ".join(fields)
                hint = did_you_mean(str(key), fields, list_known=False)
                self.report(
                    (*path, str(key)),
                    f"unknown field {key!r} in a {what}{hint}; allowed: {allowed}",
                    key=True,
                )
        for name, info in fields.items():
            if name not in value:
                if info.required:
                    fits = False
                    self.report((*path, name), f"missing required field {name!r} of a {what}")
            elif not self.check(value[name], info.type, (*path, name)):
                fits = False
            elif (tp, info.name) in self.positive and value[name] is not None and value[name] <= 0:
                fits = False
                self.report((*path, name), f"must be positive, got {value[name]!r}")
        return fits

    def _check_leaf(self, value: object, tp: typing.Any, path: FieldPath) -> bool:
        try:
            converted = msgspec.convert(value, tp, strict=True)
        except msgspec.ValidationError as exc:
            self.report(path, _leaf_message(value, tp, exc))
            return False
        if isinstance(converted, float) and not math.isfinite(converted):
            self.report(path, f"must be a finite number, got {show(value)}")
            return False
        return True


def _kind(tp: type) -> str:
    """`PlaceNetwork` -> `place network`."""
    return re.sub(r"(?<=[a-z])(?=[A-Z])", " ", tp.__name__).lower()


def _scalar(value: object) -> object:
    """A round-trip scalar as the plain Python value msgspec expects."""
    if isinstance(value, bool | ScalarBoolean):
        return bool(value)
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        return float(value)
    if isinstance(value, str):
        return str(value)
    return value


def _leaf_message(value: object, tp: typing.Any, exc: msgspec.ValidationError) -> str:
    if isinstance(tp, type) and issubclass(tp, Enum):
        allowed = [str(member.value) for member in tp]
        return (
            f"unknown {tp.__name__.lower()} {show(value)}"
            f"{did_you_mean(str(value), allowed, list_known=False)};"
            f" allowed: {', '.join(allowed)}"
        )
    expected = {
        str: "text",
        float: "a number",
        float | None: "a number or null",
        int | None: "a whole number or null",
        bool: "true or false",
    }.get(tp)
    if expected is None:
        message = str(exc)
        return message[:1].lower() + message[1:]
    hint = _quote(value) if tp is str else ""
    return f"expected {expected}, got {show(value)}{hint}"


def show(value: object) -> str:
    """A value as the user wrote it, in YAML words."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, TaggedScalar):
        return f"a value tagged {value.tag.value}"
    if isinstance(value, str | int | float):
        return repr(value)
    return f"{type(value).__name__} {value}"


def _quote(value: object) -> str:
    """A hint for a number or boolean written where a name belongs."""
    return f" (quote it: '{show(value)}')" if isinstance(value, int | float) else ""


def dotted(path: FieldPath) -> str:
    """`("routes", 3, "to")` -> `routes[3].to`."""
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else f".{part}" if out else part
    return out


def _line_column(text: str, position: int) -> tuple[int, int]:
    """1-based line and column of the character at `position` in `text`."""
    before = text[:position]
    return before.count("\n") + 1, position - (before.rfind("\n") + 1) + 1


def _too_large() -> str:
    return f"file too large: more than {MAX_BYTES // 1024} KiB"
