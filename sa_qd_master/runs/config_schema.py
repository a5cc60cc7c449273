"""The schema library of the run configuration; it lives in :mod:`sa_qd_assist.core.config_schema`
(the core layer, so that the worker's study file reads with it too). Re-exported here."""

from sa_qd_assist.core.config_schema import (
    ConfigError,
    Section,
    coerce,
    require,
    toml_value,
    typed_field,
)

__all__ = ["ConfigError", "Section", "coerce", "require", "toml_value", "typed_field"]
