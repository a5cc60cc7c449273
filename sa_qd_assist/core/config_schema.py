"""A small schema library for strict TOML configurations: typed dataclass fields, the
coercion of a parsed value to its field's kind, the check that names the bad key, a settings
section built from a TOML table with strict keys, and TOML text of a value.

:mod:`sa_qd_master.runs.config` describes a run with these (:class:`Section` per TOML table),
:mod:`sa_qd_worker.sim.study` a study file; it lives in the core layer so that both can import it.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping
from dataclasses import field
from typing import Any

__all__ = ["ConfigError", "Section", "coerce", "require", "toml_value", "typed_field"]


class ConfigError(ValueError):
    """Invalid configuration; the message names the key and the bad value."""


def typed_field(default: Any, kind: str, doc: str = "") -> Any:
    """Dataclass field with a parse ``kind``: int, float, str, bool (suffix ? = optional)."""
    return field(default=default, metadata={"kind": kind, "doc": doc})


def coerce(key: str, value: Any, kind: str) -> Any:
    """``value`` as ``kind`` (int, float, str, bool; suffix ? = None allowed).

    Raises:
        ConfigError: ``value`` is not of that kind (the message starts with ``key``).
    """
    optional = kind.endswith("?")
    base = kind.rstrip("?")
    if value is None:
        if optional:
            return None
        raise ConfigError(f"{key}: expected {base}, got None")
    if base == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{key}: expected int, got {value!r}")
        return int(value)
    if base == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{key}: expected float, got {value!r}")
        return float(value)
    if base == "str":
        if not isinstance(value, str):
            raise ConfigError(f"{key}: expected str, got {value!r}")
        return value
    if base == "bool":
        if not isinstance(value, bool):
            raise ConfigError(f"{key}: expected bool, got {value!r}")
        return value
    raise AssertionError(kind)  # pragma: no cover


def require(ok: bool, key: str, expected: str, value: Any) -> None:
    """Raise ``ConfigError("<key>: expected <expected>, got <value>")`` unless ``ok``."""
    if not ok:
        raise ConfigError(f"{key}: expected {expected}, got {value!r}")


class Section:
    """Mixin: build a settings dataclass from a TOML table with strict keys."""

    _section: str = ""

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Any:
        if not isinstance(data, Mapping):
            raise ConfigError(f"{cls._section}: expected a table, got {data!r}")
        fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
        kwargs = {}
        for key, value in data.items():
            if key not in fields:
                raise ConfigError(
                    f"{cls._section}.{key}: unknown key (known: {', '.join(fields)})"
                )
            kwargs[key] = coerce(f"{cls._section}.{key}", value, fields[key].metadata["kind"])
        return cls(**kwargs)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)  # type: ignore[call-overload]


def toml_value(value: Any) -> str:
    """``value`` (bool, int, float, str or a list of them) as TOML text."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # JSON string escapes are valid TOML basic strings
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} as TOML")
