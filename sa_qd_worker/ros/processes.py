"""Start and end ROS 2 processes hygienically.

(In the package, not in tests/, because the package itself starts processes with it:
``sa-qd worker --nodes processes`` (its human and assistance nodes) and the temporary worker
of :mod:`.ros_client`; the tests and the scripts under ``scripts/`` use it too.)

Every process started through a :class:`RosProcessGroup` gets
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (unless the group is told otherwise), the
group's ``ROS_DOMAIN_ID`` and a ``ROS_LOG_DIR`` of its own; :meth:`RosProcessGroup.stop`
ends each one by its process id (SIGINT, then SIGTERM, then SIGKILL, to the process group
it leads) and removes the Fast DDS shared-memory files that appeared while the group ran
and that no live process still maps.
"""

from __future__ import annotations

import itertools
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

SHM_DIR = Path("/dev/shm")
_counter = itertools.count()


def unique_domain_id() -> int:
    """A ROS domain id in [1, 100] that differs between processes and successive calls."""
    return 1 + (os.getpid() * 7 + next(_counter) * 13 + int(time.time() * 1000)) % 100


def _fastdds_shm_files() -> set[str]:
    try:
        return {p.name for p in SHM_DIR.iterdir() if "fastrtps" in p.name or "fast_datasharing" in p.name}
    except OSError:
        return set()


def _mapped_shm_files(pids: set[int] | None = None) -> set[str]:
    """Names of /dev/shm files that some live process (of ``pids``, default any) maps or holds open."""
    used: set[str] = set()
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit() or (pids is not None and int(proc.name) not in pids):
            continue
        try:
            for line in (proc / "maps").read_text().splitlines():
                if "/dev/shm/" in line:
                    used.add(line.rsplit("/dev/shm/", 1)[1].split(" ")[0])
            for fd in (proc / "fd").iterdir():
                target = os.readlink(fd)
                if target.startswith("/dev/shm/"):
                    used.add(target[len("/dev/shm/"):])
        except OSError:
            continue
    return used


def _group_members(leaders: set[int]) -> set[int]:
    """Pids of the live processes whose process group is led by one of ``leaders``."""
    out: set[int] = set()
    for proc in Path("/proc").iterdir():
        if proc.name.isdigit():
            try:
                if int((proc / "stat").read_text().rsplit(")", 1)[1].split()[2]) in leaders:
                    out.add(int(proc.name))
            except (OSError, ValueError, IndexError):
                continue
    return out | leaders


def shm_files_of(pids: set[int]) -> set[str]:
    """The Fast DDS shared-memory files (and their ``_el`` / ``sem.*_mutex`` companions) that the
    processes ``pids`` or their process groups map or hold open now; nothing machine-global."""
    names = {n for n in _mapped_shm_files(_group_members(set(pids)))
             if "fastrtps" in n or "fast_datasharing" in n}
    return names | {n + "_el" for n in names} | {f"sem.{n}_mutex" for n in names}


class RosProcessGroup:
    """A set of ROS 2 processes sharing one isolated environment.

    Args:
        domain_id: ``ROS_DOMAIN_ID``; a fresh one from :func:`unique_domain_id` by default.
        log_dir: parent of the processes' ``ROS_LOG_DIR``; a temporary directory by default.
        localhost_only: set ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (default True).
        env: extra environment variables for every process.
    """

    def __init__(
        self,
        *,
        domain_id: int | None = None,
        log_dir: str | os.PathLike[str] | None = None,
        localhost_only: bool = True,
        env: Mapping[str, str] | None = None,
    ) -> None:
        if domain_id is not None and not 0 <= domain_id <= 232:
            raise ValueError(f"domain_id must be in [0, 232], got {domain_id}")
        self.domain_id = unique_domain_id() if domain_id is None else domain_id
        self._tmp = None
        if log_dir is None:
            self._tmp = tempfile.TemporaryDirectory(prefix="sa-qd-roslog-")
            log_dir = self._tmp.name
        self.log_dir = Path(log_dir)
        self.env = dict(os.environ)
        self.env.update(
            ROS_DOMAIN_ID=str(self.domain_id),
            ROS_LOG_DIR=str(self.log_dir),
            PYTHONUNBUFFERED="1",
        )
        if localhost_only:
            self.env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        if env:
            self.env.update(env)
        self.processes: list[subprocess.Popen[bytes]] = []
        self._shm_before = _fastdds_shm_files()

    def start(
        self,
        argv: Sequence[str],
        *,
        name: str | None = None,
        env: Mapping[str, str] | None = None,
        stdout: int | None = subprocess.PIPE,
        stderr: int | None = subprocess.STDOUT,
        cwd: str | os.PathLike[str] | None = None,
        stdin: int | None = None,
    ) -> subprocess.Popen[bytes]:
        """Start ``argv`` (a Python module is ``[sys.executable, '-m', mod, ...]``) in its own
        process group and return its Popen. ``name`` only labels its log directory; ``stdin``
        (default: inherited) is e.g. a pseudo-terminal's slave fd for a node that reads keys."""
        proc_env = dict(self.env)
        label = name or Path(str(argv[0])).name
        proc_env["ROS_LOG_DIR"] = str(self.log_dir / f"{label}-{len(self.processes)}")
        if env:
            proc_env.update(env)
        proc = subprocess.Popen(
            list(argv), env=proc_env, stdin=stdin, stdout=stdout, stderr=stderr, cwd=cwd,
            start_new_session=True,
        )
        self.processes.append(proc)
        return proc

    def python(self, *args: str, **kwargs) -> subprocess.Popen[bytes]:
        """Start ``python args...`` with this interpreter."""
        return self.start([sys.executable, *args], **kwargs)

    @staticmethod
    def end(proc: subprocess.Popen[bytes], *, grace_s: float = 5.0) -> int:
        """End one process by its id: SIGINT, SIGTERM, then SIGKILL to its process group.

        Returns:
            its exit status (negative: killed by that signal).
        """
        for sig, wait_s in ((signal.SIGINT, grace_s), (signal.SIGTERM, 2.0), (signal.SIGKILL, 5.0)):
            if proc.poll() is not None:
                break
            try:
                os.killpg(proc.pid, sig)
            except ProcessLookupError:
                break
            try:
                proc.wait(timeout=wait_s)
            except subprocess.TimeoutExpired:
                continue
        # Reap anything left in its group (children it started).
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        rc = proc.wait()
        for stream in (proc.stdout, proc.stderr):
            if stream is not None:
                stream.close()
        return rc

    def stop(self) -> None:
        """End every process of the group and remove its leftover shared-memory files (those
        its processes mapped, and those that appeared while it ran, unless a live process maps them)."""
        own = shm_files_of({p.pid for p in self.processes if p.poll() is None})
        for proc in reversed(self.processes):
            self.end(proc)
        self.processes.clear()
        new = ((_fastdds_shm_files() - self._shm_before) | own) & {p.name for p in SHM_DIR.glob("*")}
        if new:
            used = _mapped_shm_files()
            for name in new - used:
                try:
                    (SHM_DIR / name).unlink()
                except OSError:
                    pass
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    def apply_to_current_process(self) -> None:
        """Export the group's ROS variables into ``os.environ`` (call before ``rclpy.init``)."""
        for key in ("ROS_DOMAIN_ID", "ROS_LOG_DIR", "ROS_AUTOMATIC_DISCOVERY_RANGE"):
            if key in self.env:
                os.environ[key] = self.env[key]
        Path(self.env["ROS_LOG_DIR"]).mkdir(parents=True, exist_ok=True)

    def __enter__(self) -> RosProcessGroup:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def remove_stale_shm() -> list[str]:
    """Remove the Fast DDS shared-memory files in /dev/shm that no live process maps or holds
    open (left by processes that were killed); returns their names."""
    stale = sorted(_fastdds_shm_files() - _mapped_shm_files())
    for name in stale:
        try:
            (SHM_DIR / name).unlink()
        except OSError:
            pass
    return stale


if __name__ == "__main__":  # python -m sa_qd_worker.ros.processes --clean-shm
    if sys.argv[1:] == ["--clean-shm"]:
        print(f"removed {len(remove_stale_shm())} stale Fast DDS shared-memory file(s)")
    else:
        sys.exit("usage: python -m sa_qd_worker.ros.processes --clean-shm")
