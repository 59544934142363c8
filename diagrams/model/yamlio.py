"""YAML reading that remembers where every value came from (for file:line:col errors).

Mappings load as :class:`MDict` and sequences as :class:`MList`; both keep the 1-based
line and column of each key and item. Scalars are resolved as YAML 1.2 does for
numbers, so ``1e-6`` is a float, not a string (the YAML 1.1 trap).

This is the one reader of diagrams, creatures and experiments, which are untrusted
input (docs/threat-model.md): the tree is built from the parser's events without
recursion, only plain data tags are accepted, and the work is bounded (file size,
nesting depth, nodes after alias expansion; :data:`LIMITS`). Every problem is a
:class:`GaitflowError` at ``file:line:col``, never a traceback.
"""
from __future__ import annotations

import codecs
import os
import re
import stat
from pathlib import Path

import yaml

from gaitflow.blocks.framework.errors import GaitflowError, Loc
from gaitflow.blocks.framework.names import did_you_mean

_FLOAT_12 = re.compile(r"^[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?$")
#: What the YAML reader refuses (its own printable test), found before it sees the text.
_NON_PRINTABLE = re.compile("[^\x09\x0A\x0D\x20-\x7E\x85\xA0-\uD7FF\uE000-\uFFFD\U00010000-\U0010ffff]")
_TAG = "tag:yaml.org,2002:"
#: Tags that mean plain data; anything else (``!!python/...``, ``!custom``) is refused.
_SCALAR_TAGS = {_TAG + t for t in ("str", "int", "float", "bool", "null")}


def _limit(env: str, default: int) -> int:
    try:
        return max(int(os.environ.get(env, default)), 1)
    except ValueError:
        return default


#: Bounds on what one file may make the reader do; each is raised with its environment variable.
LIMITS = {
    "file_bytes": _limit("GAITFLOW_MAX_FILE_BYTES", 16 * 2**20),   # a diagram, creature or experiment file
    "nodes": _limit("GAITFLOW_MAX_YAML_NODES", 1_000_000),         # values after aliases are expanded
    "depth": _limit("GAITFLOW_MAX_YAML_DEPTH", 100),               # mappings and lists inside each other
}
_LIMIT_ENV = {"file_bytes": "GAITFLOW_MAX_FILE_BYTES", "nodes": "GAITFLOW_MAX_YAML_NODES",
              "depth": "GAITFLOW_MAX_YAML_DEPTH"}


def limit_hint(name: str) -> str:
    return f"the limit is {LIMITS[name]:,}; raise it with the environment variable {_LIMIT_ENV[name]}"


class MDict(dict):
    """A dict that knows the location of each key (``key_loc``) and value (``loc``)."""

    def __init__(self, *args, here: Loc | None = None, **kw):
        super().__init__(*args, **kw)
        self.here = here or Loc()
        self.key_locs: dict = {}
        self.value_locs: dict = {}

    def key_loc(self, key) -> Loc:
        return self.key_locs.get(key, self.here)

    def loc(self, key) -> Loc:
        return self.value_locs.get(key, self.key_loc(key))


class MList(list):
    """A list that knows the location of each item."""

    def __init__(self, *args, here: Loc | None = None):
        super().__init__(*args)
        self.here = here or Loc()
        self.item_locs: list[Loc] = []

    def loc(self, index: int) -> Loc:
        return self.item_locs[index] if 0 <= index < len(self.item_locs) else self.here


def _mark_loc(mark, file: str) -> Loc:
    return Loc(file, mark.line + 1, mark.column + 1) if mark is not None else Loc(file, 1, 1)


def _text_loc(text: str, index: int, file: str) -> Loc:
    line = text.count("\n", 0, index) + 1
    return Loc(file, line, index - (text.rfind("\n", 0, index) + 1) + 1)


_RESOLVER = yaml.resolver.Resolver()
_CONSTRUCTOR = yaml.SafeLoader("")


def _scalar(event, file: str):
    """One scalar's value: YAML 1.2 numbers, the safe loader's bools and nulls, else text."""
    loc = _mark_loc(event.start_mark, file)
    value = event.value
    tag = event.tag
    if tag in (None, "!"):
        tag = _RESOLVER.resolve(yaml.ScalarNode, value, event.implicit)
        if tag == _TAG + "str" and event.style is None and _FLOAT_12.match(value):
            tag = _TAG + ("float" if any(c in value for c in ".eE") else "int")
        elif tag not in _SCALAR_TAGS:      # timestamps and the like stay text
            tag = _TAG + "str"
    elif tag not in _SCALAR_TAGS:
        raise GaitflowError(f"tag {_short(_shown_tag(tag))!r} is not allowed", loc,
                            hint="files hold plain data: remove the tag (allowed: !!str, !!int, !!float, "
                                 "!!bool, !!null, !!map, !!seq)")
    if tag == _TAG + "int" and _FLOAT_12.match(value) and len(value.lstrip("+-")) > 1000:
        raise GaitflowError(f"integer of {len(value)} digits is too long", loc, hint="at most 1,000 digits")
    kind = tag[len(_TAG):]
    try:
        if tag == _TAG + "int" and _FLOAT_12.match(value):
            out = int(value)
        elif tag == _TAG + "float" and _FLOAT_12.match(value):
            out = float(value)
        else:   # the safe loader's own constructor of this tag (0x1f, .inf, yes, ~, ...)
            node = yaml.ScalarNode(tag, value, event.start_mark, event.end_mark, event.style)
            out = _CONSTRUCTOR.yaml_constructors[tag](_CONSTRUCTOR, node)
    except (yaml.YAMLError, ValueError, KeyError, IndexError, TypeError, OverflowError):   # IndexError: !!int ''
        raise GaitflowError(f"{_short(value)!r} is not a valid {kind}", loc,
                            hint=f"remove the !!{kind} tag, or give a {kind}") from None
    if isinstance(out, int) and not isinstance(out, bool) and out.bit_length() > 3400:
        raise GaitflowError("integer too large", loc, hint="at most 1,000 digits")
    return out


def _shown_tag(tag: str) -> str:
    return "!!" + tag[len(_TAG):] if tag.startswith(_TAG) else tag


def _short(text: str, n: int = 60) -> str:
    return text if len(text) <= n else text[:n] + "..."


class _Open:
    """A mapping or list being built, with the key that waits for its value."""

    __slots__ = ("value", "anchor", "key", "key_loc", "size")

    def __init__(self, value, anchor):
        self.value, self.anchor, self.key, self.key_loc, self.size = value, anchor, _NO_KEY, None, 1


_NO_KEY = object()


def _copy(value):
    """A fresh copy of an anchored value (each use of an alias is its own value)."""
    if isinstance(value, MDict):
        out = MDict(((k, _copy(v)) for k, v in value.items()), here=value.here)
        out.key_locs, out.value_locs = dict(value.key_locs), dict(value.value_locs)
        return out
    if isinstance(value, MList):
        out = MList((_copy(v) for v in value), here=value.here)
        out.item_locs = list(value.item_locs)
        return out
    return value


def _build(events, file: str):
    """The document's value from the parser's events, without recursion."""
    stack: list[_Open] = []
    anchors: dict[str, tuple[object, int] | None] = {}   # None while the anchored value is open
    nodes = 0
    root = _NO_KEY

    def add(value, loc: Loc, size: int) -> None:
        nonlocal root
        if not stack:
            if root is not _NO_KEY:
                raise GaitflowError("a second YAML document in the file", loc, hint="give one document (no second ---)")
            root = value
            return
        top = stack[-1]
        top.size += size
        if isinstance(top.value, MList):
            top.value.append(value)
            top.value.item_locs.append(loc)
        elif top.key is _NO_KEY:
            if isinstance(value, (MDict, MList)) or value is None:
                raise GaitflowError("mapping keys must be plain scalars", loc)
            if value in top.value:
                raise GaitflowError(f"duplicate key {_short(str(value))!r}", loc,
                                    hint=f"first given at line {top.value.key_loc(value).line}")
            top.key, top.key_loc = value, loc
        else:
            top.value[top.key] = value
            top.value.key_locs[top.key] = top.key_loc
            top.value.value_locs[top.key] = loc
            top.key = _NO_KEY

    for event in events:
        loc = _mark_loc(event.start_mark, file)
        if isinstance(event, (yaml.StreamStartEvent, yaml.DocumentStartEvent, yaml.DocumentEndEvent)):
            continue
        if isinstance(event, yaml.StreamEndEvent):
            break
        if isinstance(event, yaml.AliasEvent):
            if event.anchor not in anchors:
                raise GaitflowError(f"unknown alias *{_short(event.anchor)}", loc, hint="define &name before *name")
            if anchors[event.anchor] is None:
                raise GaitflowError(f"alias *{_short(event.anchor)} refers to a value that contains it", loc,
                                    hint="a recursive alias has no end")
            value, size = anchors[event.anchor]
            nodes += size
            if nodes > LIMITS["nodes"]:
                raise GaitflowError("too many values after aliases are expanded", loc, hint=limit_hint("nodes"))
            add(_copy(value), loc, size)
            continue
        nodes += 1
        if nodes > LIMITS["nodes"]:
            raise GaitflowError("too many values", loc, hint=limit_hint("nodes"))
        if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            mapping = isinstance(event, yaml.MappingStartEvent)
            want = _TAG + ("map" if mapping else "seq")
            if event.tag not in (None, "!", want):
                raise GaitflowError(f"tag {_short(_shown_tag(event.tag))!r} is not allowed on a "
                                    f"{'mapping' if mapping else 'list'}", loc,
                                    hint="files hold plain data: remove the tag")
            if len(stack) >= LIMITS["depth"]:
                raise GaitflowError("mappings and lists nested too deeply", loc, hint=limit_hint("depth"))
            if event.anchor is not None:
                anchors[event.anchor] = None
            stack.append(_Open(MDict(here=loc) if mapping else MList(here=loc), event.anchor))
            continue
        if isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            done = stack.pop()
            if done.anchor is not None:
                anchors[done.anchor] = (done.value, done.size)
            add(done.value, done.value.here, done.size)
            continue
        # a scalar
        if event.tag is None and event.implicit[0] and event.value == "<<" and stack and \
                isinstance(stack[-1].value, MDict) and stack[-1].key is _NO_KEY:
            raise GaitflowError("merge keys (<<) are not supported", loc,
                                hint="write the keys out (a diagram can extend another with extends:)")
        value = _scalar(event, file)
        if event.anchor is not None:
            anchors[event.anchor] = (value, 1)
        add(value, loc, 1)
    return MDict(here=Loc(file, 1, 1)) if root is _NO_KEY else root


def load_text(text: str, file: str = "<input>"):
    """Parse YAML text into MDict/MList/scalars; every error carries its location."""
    bad = _NON_PRINTABLE.search(text)
    if bad:
        raise GaitflowError(f"control character U+{ord(bad.group()):04X} is not allowed in YAML",
                            _text_loc(text, bad.start(), file), hint="remove it (files are UTF-8 text)")
    events = yaml.parse(text, Loader=yaml.SafeLoader)
    try:
        return _build(events, file)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        raise GaitflowError(f"YAML syntax: {exc.problem or exc.context}", _mark_loc(mark, file)) from None
    except yaml.YAMLError as exc:   # the reader's own checks, should the one above miss a case
        raise GaitflowError(f"YAML: {_short(str(exc), 200)}", Loc(file, 1, 1)) from None


def load_mapping_file(path, keys, what: str, example: str) -> MDict:
    """A YAML file that must be a mapping with only the given top-level keys
    (``what``: "a diagram", "an experiment"; ``example``: the keys to suggest)."""
    data = load_file(path)
    if not isinstance(data, MDict):
        raise GaitflowError(f"{what} file must be a mapping ({example})",
                            getattr(data, "here", Loc(str(path), 1, 1)))
    data.here = Loc(str(path), 1, 1)
    for key in data:
        if key not in keys:
            raise GaitflowError(f"unknown key {_short(str(key))!r} in {what}", data.key_loc(key),
                                hint=did_you_mean(str(key), keys) or f"keys: {', '.join(keys)}")
    return data


def regular_file(path, loc: Loc | None = None, what: str = "file") -> Path:
    """``path`` if it names a regular file below the size limit; else an error at ``loc``
    (a directory, a device such as /dev/zero, a named pipe, /dev/stdin, a name too long)."""
    loc = loc or Loc(str(path))
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise GaitflowError(f"no such {what}: {_short(str(path), 200)}", loc) from None
    except (OSError, ValueError) as exc:   # ValueError: a NUL in the name
        raise GaitflowError(f"cannot read {_short(str(path), 200)}: {getattr(exc, 'strerror', None) or exc}",
                            loc) from None
    if not stat.S_ISREG(info.st_mode):
        kind = "a folder" if stat.S_ISDIR(info.st_mode) else "not a regular file"
        raise GaitflowError(f"cannot read {_short(str(path), 200)}: {kind}", loc,
                            hint=f"a {what} is a regular .yaml file")
    if info.st_size > LIMITS["file_bytes"]:
        raise GaitflowError(f"{_short(str(path), 200)} is too large ({info.st_size:,} bytes)", loc,
                            hint=limit_hint("file_bytes"))
    return Path(path)


def read_bytes(path, loc: Loc | None = None) -> bytes:
    """The contents of a regular file below the size limit (never blocks on a pipe)."""
    regular_file(path, loc)
    loc = loc or Loc(str(path))
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise GaitflowError(f"cannot read {_short(str(path), 200)}: {exc.strerror}", loc) from None
    with os.fdopen(fd, "rb") as fh:
        if not stat.S_ISREG(os.fstat(fd).st_mode):   # replaced since the check
            raise GaitflowError(f"cannot read {_short(str(path), 200)}: not a regular file", loc)
        try:
            data = fh.read(LIMITS["file_bytes"] + 1)
        except OSError as exc:
            raise GaitflowError(f"cannot read {_short(str(path), 200)}: {exc.strerror}", loc) from None
    if len(data) > LIMITS["file_bytes"]:
        raise GaitflowError(f"{_short(str(path), 200)} is too large", loc, hint=limit_hint("file_bytes"))
    return data


def decode(data: bytes, file: str) -> str:
    """UTF-8 text (a UTF-8 byte-order mark is dropped); other encodings are located errors."""
    if data.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE, codecs.BOM_UTF32_LE, codecs.BOM_UTF32_BE)):
        raise GaitflowError("the file is UTF-16 or UTF-32", Loc(file, 1, 1), hint="save it as UTF-8")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        col = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise GaitflowError(f"invalid UTF-8 (byte 0x{data[exc.start]:02x})", Loc(file, line, col),
                            hint="files are UTF-8 text") from None
    return text[1:] if text.startswith("\ufeff") else text


def load_file(path, loc: Loc | None = None) -> object:
    """Read and parse one YAML file; ``loc`` is where it was named (errors in finding it point there)."""
    return load_text(decode(read_bytes(path, loc), str(path)), str(path))
