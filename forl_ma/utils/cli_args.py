"""argparse value types shared by the command-line entry points."""

from __future__ import annotations

import argparse
import json


def json_object(text: str) -> dict:
    """Parse a JSON object given on the command line, e.g. ``'{"continuous": true}'``."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"not valid JSON: {exc}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError("must be a JSON object, e.g. '{\"continuous\": true}'")
    return value
