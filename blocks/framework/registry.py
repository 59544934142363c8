"""The block registry: explicit, by dotted type name (docs/design.md §1).

Built-in libraries register when :func:`load_builtin` imports them. Other packages
add blocks through the entry-point group ``gaitflow.blocks``: each entry point names
a module (importing it registers its blocks) or a callable taking no arguments.
Nothing is discovered by parsing source, and no YAML file can import a path. A plugin
that fails to load is reported by name on stderr (and kept in :data:`FAILED_PLUGINS`);
every command that does not need its blocks still works.
"""
from __future__ import annotations

import difflib
import importlib
import sys
from collections.abc import Callable
from importlib.metadata import entry_points

from gaitflow.blocks.framework.block import Block

ENTRY_POINT_GROUP = "gaitflow.blocks"
_REGISTRY: dict[str, type[Block]] = {}
#: Post-run metrics by name: ``fn(result, **args) -> dict`` (see solvers.metrics).
_METRICS: dict[str, Callable[..., dict]] = {}
_BUILTIN_MODULES = (
    "gaitflow.blocks.library.sources",
    "gaitflow.blocks.library.math",
    "gaitflow.blocks.library.continuous",
    "gaitflow.blocks.library.discrete",
    "gaitflow.blocks.library.sinks",
    "gaitflow.blocks.library.nonlinear",
    "gaitflow.blocks.locomotion.control",
    "gaitflow.blocks.locomotion.body",
    "gaitflow.blocks.locomotion.ground",
    "gaitflow.blocks.locomotion.forces",
    "gaitflow.blocks.locomotion.gait",
    "gaitflow.blocks.locomotion.kinematics",
    "gaitflow.blocks.locomotion.world",
    "gaitflow.blocks.locomotion.vision",
    "gaitflow.blocks.locomotion.planning",
    "gaitflow.blocks.library.metrics",
    "gaitflow.blocks.locomotion.metrics",
)
_loaded = False
#: Entry points that failed to load: name -> "module:attr: ExceptionType: message".
FAILED_PLUGINS: dict[str, str] = {}


#: Old type names that still work in diagram files: alias -> the registered name.
ALIASES: dict[str, str] = {}


def register(type_name: str, aliases: tuple[str, ...] = ()):
    """Class decorator: ``@register("math.Gain")``; ``aliases``: former names of the type,
    still accepted in diagram files (a diagram written back uses the registered name)."""
    def deco(cls: type[Block]) -> type[Block]:
        for name in (type_name, *aliases):
            taken = _REGISTRY.get(name) or (_REGISTRY.get(ALIASES[name]) if name in ALIASES else None)
            if taken is not None and taken is not cls:
                raise ValueError(f"block type {name!r} is already registered by {taken.__module__}")
        cls.type_name = type_name
        _REGISTRY[type_name] = cls
        ALIASES.update({a: type_name for a in aliases})
        return cls
    return deco


def load_builtin() -> None:
    """Import the built-in libraries and the plugins' entry points, once."""
    global _loaded
    if _loaded:
        return
    _loaded = True
    for module in _BUILTIN_MODULES + tuple(_EXTRA_MODULES):
        importlib.import_module(module)
    try:
        plugins = list(entry_points(group=ENTRY_POINT_GROUP))
    except Exception as exc:   # unreadable package metadata
        plugins = []
        print(f"warning: cannot list gaitflow plugins: {type(exc).__name__}: {exc}", file=sys.stderr)
    for ep in plugins:
        try:
            obj = ep.load()
            if callable(obj):
                obj()
        except (Exception, SystemExit) as exc:   # one broken plugin must not stop every command
            what = f"{type(exc).__name__}: {str(exc)[:200]}"
            FAILED_PLUGINS[ep.name] = f"{ep.value}: {what}"
            print(f"warning: gaitflow plugin {ep.name!r} ({ep.value}) failed to load and is skipped: {what}",
                  file=sys.stderr)


#: Libraries of the locomotion system register here as they are added.
_EXTRA_MODULES: list[str] = []


def lookup(type_name: str) -> type[Block]:
    """The block class of a type name; KeyError with the nearest names otherwise."""
    load_builtin()
    try:
        return _REGISTRY[ALIASES.get(type_name, type_name)]
    except KeyError:
        raise KeyError(type_name) from None


def nearest_names(type_name: str, n: int = 3) -> list[str]:
    load_builtin()
    names = list(_REGISTRY)
    close = difflib.get_close_matches(type_name, names, n=n, cutoff=0.5)
    if not close:  # match on the last part: "Gain" -> "math.Gain"
        tail = type_name.rsplit(".", 1)[-1].lower()
        close = [k for k in names if k.rsplit(".", 1)[-1].lower() == tail][:n]
    return close


def all_blocks() -> dict[str, type[Block]]:
    load_builtin()
    return dict(sorted(_REGISTRY.items()))


def register_metric(name: str):
    """Function decorator: ``@register_metric("step_response")``. A metric reads what a
    run logged (``result.t``, ``result["block.port"]``) and returns a dict of figures."""
    def deco(fn: Callable[..., dict]) -> Callable[..., dict]:
        if name in _METRICS and _METRICS[name] is not fn:
            raise ValueError(f"metric {name!r} is already registered by {_METRICS[name].__module__}")
        _METRICS[name] = fn
        return fn
    return deco


def lookup_metric(name: str) -> Callable[..., dict]:
    load_builtin()
    return _METRICS[name]


def metric_names() -> list[str]:
    load_builtin()
    return sorted(_METRICS)
