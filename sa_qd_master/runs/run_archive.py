"""A finished or interrupted run's archive, read back from its data (no pickle).

Its own module so that :mod:`~sa_qd_master.runs.experiments` and
:mod:`~sa_qd_master.runs.summary` both use it without importing each other.
"""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from sa_qd_master.runs.config import RunConfig
    from sa_qd_master.runs.run_dir import RunDir

_LOG = logging.getLogger(__name__)


def load_run_archive(rd: RunDir, config: RunConfig | None = None) -> Any:
    """A run's archive from data only: ``archive.npz``, else (an older run with only
    ``archive.pkl``, never unpickled; or a damaged npz) its log replayed into a fresh search."""
    from sa_qd_master.runs.evaluation_record import read_records
    from sa_qd_master.runs.search_loop import rebuild_search
    from sa_qd_master.search.archive import load_archive

    config = config or rd.load_config()
    if rd.archive_path.exists():
        try:
            return load_archive(rd.archive_path, config.make_space())
        except ValueError as exc:
            _LOG.warning("%s; rebuilding the archive from %s", exc, rd.LOG)
    else:
        _LOG.warning("%s: no %s%s; rebuilding the archive from %s", rd.path, rd.archive_path.name,
                     " (an older version's archive.pkl is never unpickled)" if rd.legacy_pickles else "", rd.LOG)
    return rebuild_search(config, read_records(rd.log_path)).archive
