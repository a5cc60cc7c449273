"""Names of a worker on the ROS graph: its namespace ``<prefix>/<id>`` (no rclpy)."""

from __future__ import annotations

__all__ = ["DEFAULT_WORKER_NS", "worker_namespace"]

#: Namespace prefix of worker ``<id>``: its service is ``<prefix>/<id>/evaluate``.
DEFAULT_WORKER_NS = "/sa_qd/workers"


def worker_namespace(worker_id: str, prefix: str = DEFAULT_WORKER_NS) -> str:
    """``/sa_qd/workers/<id>``.

    Raises:
        ValueError: an id that is not a valid ROS name token (letters, digits, ``_``;
            not starting with a digit).
    """
    if not _is_token(worker_id):
        raise ValueError(f"worker id: expected ASCII letters, digits and '_' (not starting with a "
                         f"digit, at most 64), got {worker_id!r}")
    tokens = prefix.strip("/").split("/")
    if not prefix.startswith("/") or not all(_is_token(t) for t in tokens):
        raise ValueError(f"prefix: expected an absolute ROS namespace such as {DEFAULT_WORKER_NS} (ASCII "
                         f"letters, digits and '_' between '/'), got {prefix!r}")
    return f"{prefix.rstrip('/')}/{worker_id}"


def _is_token(name: str) -> bool:
    """A ROS name token: ASCII letters, digits, '_', not starting with a digit, 1..64 long."""
    return (0 < len(name) <= 64 and (name[0].isascii() and (name[0].isalpha() or name[0] == "_"))
            and all(c.isascii() and (c.isalnum() or c == "_") for c in name))
