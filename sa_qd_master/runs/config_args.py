"""The argparse bridge of a run configuration: command-line values as configuration overrides.

:func:`sa_qd_master.runs.config.from_args` applies what :func:`cli_overrides` returns to a
``RunConfig``; this module knows the configuration only by its keys.
"""

from __future__ import annotations

import argparse
import tomllib
from collections.abc import Iterable, Mapping
from typing import Any

from sa_qd_master.runs.config_schema import ConfigError

__all__ = ["cli_overrides", "cli_values", "parse_set_value"]


def cli_values(args: argparse.Namespace | Mapping[str, Any] | None) -> dict[str, Any]:
    """A copy of ``args`` (an argparse namespace, a mapping or None) as a dict."""
    return dict(vars(args)) if isinstance(args, argparse.Namespace) else dict(args or {})


def parse_set_value(text: str) -> Any:
    """The value of a ``--set key=value`` item: TOML if it parses, else the bare string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text  # bare string


def cli_overrides(values: Mapping[str, Any], *, keys: Iterable[str], tables: Iterable[str]) -> dict[str, Any]:
    """``{key: value}`` overrides of ``values``: every top-level key of ``keys`` whose value
    is not None, every dotted key under one of ``tables`` (``"dispatch.max_retries"``), then
    each ``"key=value"`` of ``values["set"]`` (later ones win). Other entries are ignored.

    Raises:
        ConfigError: a malformed ``--set`` item.
    """
    keys, tables = set(keys), tuple(tables)
    overrides: dict[str, Any] = {}
    for key, value in values.items():
        if value is None:
            continue
        if key in keys or ("." in key and key.split(".")[0] in tables):
            overrides[key] = value
    for item in values.get("set") or ():
        if "=" not in item:
            raise ConfigError(f"--set {item!r}: expected key=value")
        key, text = item.split("=", 1)
        overrides[key.strip()] = parse_set_value(text.strip())
    return overrides
