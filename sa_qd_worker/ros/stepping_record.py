"""The stepping record of one episode: how the commands of the assistance node met the ticks.

Plain Python (no rclpy): the arm node feeds it (:meth:`SteppingRecord.command`,
:meth:`SteppingRecord.step`) and puts :meth:`SteppingRecord.to_dict` into the result
(``EvaluationResult.stepping``), the bag's ``metadata.yaml`` (``sa_qd.stepping_record``) and,
through the master, ``evaluations.jsonl``. docs/topics.md, "One commander per episode".
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

__all__ = ["FIELDS", "SteppingRecord", "tick_ranges"]


@dataclass
class SteppingRecord:
    """Counts of one episode (all ints).

    Attributes:
        ticks: control ticks the arm advanced.
        commands: commands received on the command topic.
        ticks_without_command: ticks advanced with no new command since the previous tick
            (wall-clock stepping: the arm held the last one, zero before the first).
        late_commands: commands not stamped on the tick they answer (TwistStamped; in
            sim-time stepping this fails the evaluation), or, in wall-clock stepping, stamped
            before the tick they were applied to.
        largest_gap: longest run of consecutive ticks without a new command.
        extra_commands: lockstep: commands beyond one per control period (queued for a later
            tick: a second publisher, or a node that publishes twice per period).
        publishers: most publishers of the command topic seen on the graph during the episode.
        last_command_tick: tick answered by the last command taken (-1: none).
    """

    ticks: int = 0
    commands: int = 0
    ticks_without_command: int = 0
    late_commands: int = 0
    largest_gap: int = 0
    extra_commands: int = 0
    publishers: int = 0
    last_command_tick: int = -1
    _gap: int = 0
    _fresh: bool = False

    def command(self, tick: int, *, late: bool = False, extra: bool = False) -> None:
        """A command arrived while tick ``tick`` was running (``late``: not stamped on it;
        ``extra``: one more in the same control period)."""
        self.commands += 1
        self.late_commands += int(late)
        self.extra_commands += int(extra)
        self.last_command_tick = int(tick)
        self._fresh = True

    def step(self) -> None:
        """The arm advanced one tick (with a new command, or holding the last one)."""
        self.ticks += 1
        if self._fresh:
            self._gap = 0
        else:
            self.ticks_without_command += 1
            self._gap += 1
            self.largest_gap = max(self.largest_gap, self._gap)
        self._fresh = False

    def saw_publishers(self, n: int) -> None:
        self.publishers = max(self.publishers, int(n))

    @property
    def clean(self) -> bool:
        """One publisher, every tick its command, none late: the episode is repeatable (on sim time)."""
        return (self.extra_commands == 0 and self.late_commands == 0 and self.ticks_without_command == 0
                and self.publishers <= 1)

    def to_dict(self) -> dict[str, int]:
        """The record without its private state (keys :data:`FIELDS`)."""
        return {k: v for k, v in asdict(self).items() if not k.startswith("_")}


#: Keys of :meth:`SteppingRecord.to_dict`, in order (the fields of ``sa_qd_msgs/SteppingRecord``).
FIELDS: tuple[str, ...] = tuple(SteppingRecord().to_dict())


def tick_ranges(first: int, last: int) -> str:
    """``"0-121"`` (or ``"0"``) for the ticks a node answered."""
    return f"{first}" if first == last else f"{first}-{last}"
