"""argparse value types shared by the command-line entry points."""

from __future__ import annotations

import argparse
import json


def positive_int(text: str) -> int:
    """An argparse type: an integer > 0 (e.g. ``--jobs 2``)."""
    v = int(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {v}")
    return v


def json_object(text: str) -> dict:
    """Parse a JSON object given on the command line, e.g. ``'{"continuous": true}'``."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"not valid JSON: {exc}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError("must be a JSON object, e.g. '{\"continuous\": true}'")
    return value


def key_value(text: str) -> tuple[str, str]:
    """Parse ``KEY=VALUE`` (e.g. ``--partner evader_0=random``); the value may contain ``=``."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip() or not value.strip():
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    return key.strip(), value.strip()


def word_or_json_object(text: str) -> str | dict:
    """A JSON object (text starting with ``{``) or a plain word such as ``auto``."""
    return json_object(text) if text.lstrip().startswith("{") else text
