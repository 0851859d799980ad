"""Command-line flags generated from the config dataclasses: one flag per field, its help from
the field's line in the class docstring (``Attributes:``), its default shown from the dataclass.

Why a field loop over :func:`dataclasses.fields` and not a library such as ``tyro``: the
configs are nested (``RunConfig.env.forecast.kappa``) but the published commands use short flat
flags (``--kappa``, ``-L``, ``--env-kwargs``); a loop of a few dozen lines keeps those flags and
argparse's one-line errors without a new dependency.

Flags default to "not given" (``argparse.SUPPRESS``), so a command knows which values the user
chose: the dataclass fills the rest, and a value that contradicts the method (a κ with
``--method lc``) is an error instead of being silently replaced.
"""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import re
import types
import typing
from collections.abc import Mapping, Sequence
from typing import Any

from forl_ma.utils.cli_args import json_object, key_value, word_or_json_object

__all__ = ["field_docs", "add_fields", "given_fields"]

#: flags whose name is not ``--field-name``: (class name, field) → flags
FLAG_NAMES: dict[tuple[str, str], tuple[str, ...]] = {
    ("EnvSpec", "kwargs"): ("--env-kwargs",),
    ("EnvSpec", "agents"): ("--forl-agents",),
    ("AlgoSpec", "kwargs"): ("--algo-kwargs",),
    ("ForecastSpec", "horizon"): ("-L", "--horizon"),
    ("RunConfig", "partners"): ("--partner",),
}
#: mapping fields given as a repeatable ``--flag KEY=VALUE`` (one entry per use)
PAIR_FIELDS = {("RunConfig", "partners")}


def field_docs(cls: type) -> dict[str, str]:
    """``{field: text}`` from the ``Attributes:`` section of ``cls``'s Google-style docstring."""
    doc = inspect.getdoc(cls) or ""
    out: dict[str, str] = {}
    section = doc.split("Attributes:", 1)[1] if "Attributes:" in doc else ""
    current = None
    for line in section.splitlines():
        m = re.match(r"^\s{4}(\w+):\s*(.*)$", line)
        if m:
            current = m.group(1)
            out[current] = m.group(2).strip()
        elif current and line.startswith(" " * 8):
            out[current] += " " + line.strip()
        elif line.strip() and not line.startswith(" "):
            break
    return out


def _dest(cls: type, name: str) -> str:
    return f"{cls.__name__}.{name}"


def _plain(tp: Any) -> Any:
    """``X | None`` → X; ``str | Callable`` → str (the command line gives text)."""
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        return str if str in args else _plain(args[0])
    return tp


def _word_or_mapping(tp: Any) -> bool:
    """``Mapping[...] | str`` (e.g. ``groups``: ``auto`` or a JSON object)."""
    if typing.get_origin(tp) not in (typing.Union, types.UnionType):
        return False
    args = typing.get_args(tp)
    return str in args and any(typing.get_origin(a) in (Mapping, dict) for a in args)


def add_fields(
    parser: argparse.ArgumentParser,
    cls: type,
    only: Sequence[str] | None = None,
    skip: Sequence[str] = (),
    choices: Mapping[str, Sequence[str]] | None = None,
) -> None:
    """Add one flag per field of dataclass ``cls`` (nested dataclass fields are not expanded:
    add them with their own call; JSON-object fields take a JSON object).

    Args:
        parser: the argparse (sub-)parser.
        cls: the dataclass.
        only: add only these fields; skip: leave these out.
        choices: allowed values per field name.
    """
    hints = typing.get_type_hints(cls)
    docs = field_docs(cls)
    group = parser.add_argument_group(cls.__name__, (inspect.getdoc(cls) or "").split("\n")[0])
    for f in dataclasses.fields(cls):
        if (only is not None and f.name not in only) or f.name in skip:
            continue
        tp = _plain(hints[f.name])
        default = (
            f.default
            if f.default is not dataclasses.MISSING
            else (f.default_factory() if f.default_factory is not dataclasses.MISSING else None)
        )
        shown = "per env" if default is None else (list(default) if isinstance(default, tuple) else default)
        help_text = f"{docs.get(f.name, '')} (default: {shown})".replace("%", "%%")
        flags = FLAG_NAMES.get((cls.__name__, f.name), (f"--{f.name.replace('_', '-')}",))
        kw: dict[str, Any] = dict(dest=_dest(cls, f.name), default=argparse.SUPPRESS, help=help_text)
        if tp is not bool:
            kw["metavar"] = f.name.upper()
        origin = typing.get_origin(tp)
        if (cls.__name__, f.name) in PAIR_FIELDS:
            kw.update(action="append", type=key_value, metavar="KEY=VALUE")
            kw["help"] += "; repeat the flag for several entries"
        elif _word_or_mapping(hints[f.name]):
            kw.update(type=word_or_json_object, metavar="WORD|JSON")
        elif tp is bool:
            kw["action"] = argparse.BooleanOptionalAction
        elif tp in (int, float, str):
            kw["type"] = tp
        elif origin is tuple:
            kw.update(nargs="+", type=typing.get_args(tp)[0])
        elif origin in (Mapping, dict) or dataclasses.is_dataclass(tp):
            kw.update(type=json_object, metavar="JSON")
        else:
            raise TypeError(f"no command-line form for {cls.__name__}.{f.name}: {tp!r}")
        if choices and f.name in choices:
            kw["choices"] = list(choices[f.name])
        group.add_argument(*flags, **kw)


def given_fields(ns: argparse.Namespace, cls: type) -> dict[str, Any]:
    """The fields of ``cls`` the user gave on the command line (others are absent)."""
    out = {}
    for f in dataclasses.fields(cls):
        dest = _dest(cls, f.name)
        if hasattr(ns, dest):
            value = getattr(ns, dest)
            if (cls.__name__, f.name) in PAIR_FIELDS:
                keys = [k for k, _ in value]
                dupes = sorted({k for k in keys if keys.count(k) > 1})
                if dupes:
                    raise ValueError(f"{flag_of(cls, f.name)} given twice for {dupes}")
                out[f.name] = dict(value)
                continue
            out[f.name] = tuple(value) if isinstance(value, list) else value
    return out


def flag_of(cls: type, name: str) -> str:
    """The command-line flag of field ``name`` of ``cls`` (for error messages)."""
    return FLAG_NAMES.get((cls.__name__, name), (f"--{name.replace('_', '-')}",))[-1]
