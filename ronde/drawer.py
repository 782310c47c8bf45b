"""A run's picture (run.png) drawn by a process of its own, so that the run process never
imports matplotlib (the best part of a second and some 45 MB).

The drawing process is forked once the run has planned, before its nodes (so that it holds
none of their modules) and before the run opens its session (ronde.launch), and waits.
Once the sim's clock runs it imports matplotlib and draws the building's map, while the
robots fly, then reads what the sim files for the run as it is written
(ronde.run.FiledReader), as the run does. When the run says the sim has ended it reads the
last of it, judges each task as the report does and draws the run over the map:
the same picture the run process would have drawn, from the same messages.
"""

from __future__ import annotations

import functools
import os
import select
import signal
from pathlib import Path

from ronde.launch import Forked, Launch
from ronde.run import FiledReader, RunResult, RunSpec, filed_path

NAME = "picture"  # the process's name, and its log's
READ_EVERY = 0.5  # s between two readings of what the sim filed, once the map is drawn
DRAWN_WITHIN = 60.0  # s the run waits for run.png once the sim has ended
MAP, RUN, NONE = b"m", b"r", b"x"  # what the run tells it: draw the map; the run; nothing


class Drawer:
    """The drawing process of a run of `spec`: `start` forks it, `progress` tells it when
    the sim's clock runs, `ended` that the sim has ended, `wait` waits for run.png; leaving
    the context without `wait` stops it, drawing nothing."""

    def __init__(self, spec: RunSpec) -> None:
        self.spec = spec
        self.filed = filed_path(spec)
        self.process: Forked | None = None
        self._tell = -1
        self._mapped = False

    def start(self) -> None:
        """Fork the drawing process (from a process with no zenoh session or thread yet)."""
        read, self._tell = os.pipe()
        launch = Launch(log_dir=self.spec.out / "logs")
        try:
            drawing = functools.partial(_draw, self.spec, self.filed, read, self._tell)
            self.process = launch.fork(NAME, drawing)
        finally:
            os.close(read)

    def progress(self, t: float) -> None:
        """The sims' time: the map is drawn once their clocks run."""
        if t > 0 and not self._mapped:
            self._mapped = True
            self._say(MAP)

    def ended(self) -> None:
        """The sim has ended, its filing complete: draw the run."""
        self._say(RUN)

    def wait(self) -> bool:
        """Wait for run.png; whether the drawing process drew it."""
        if self.process is None:
            return False
        code = self.process.wait(DRAWN_WITHIN)
        if code is None:
            self.process.kill()
            self.process.wait(DRAWN_WITHIN)
        self._close()
        return code == 0 and (self.spec.out / "run.png").exists()

    def _say(self, what: bytes) -> None:
        if self._tell >= 0:
            os.write(self._tell, what)

    def _close(self) -> None:
        if self._tell >= 0:
            os.close(self._tell)
            self._tell = -1

    def __enter__(self) -> Drawer:
        return self

    def __exit__(self, *exc: object) -> None:
        if self.process is not None and self.process.poll() is None:
            self._say(NONE)
            if self.process.wait(0.5) is None:
                self.process.send_signal(signal.SIGTERM)
                self.process.wait(DRAWN_WITHIN)
        self._close()


def _draw(spec: RunSpec, filed: Path, told: int, telling: int) -> None:
    """The drawing process's life (told by the run on `told`; `telling` is the run's end):
    the map once told the clock runs (or the run is over), what the sim files read every
    READ_EVERY s from then on, the run drawn once it is over; nothing when told so."""
    os.close(telling)
    reader = FiledReader(filed, [robot.name for robot in spec.robots])
    picture = None
    while True:
        readable, _, _ = select.select([told], [], [], READ_EVERY if picture else None)
        word = os.read(told, 1) if readable else b""
        if readable and word in (NONE, b""):
            return
        if picture is None:
            from ronde.picture import RunPicture  # matplotlib: now the clock runs
            from ronde.report import verdicts  # and what judges the run, not once it is over

            picture = RunPicture(spec)
        if word == RUN:
            break
        reader.read()
    reader.read()
    result = RunResult(spec, reader.logs, None, {}, "")
    picture.save(result, verdicts(result), spec.out / "run.png")
