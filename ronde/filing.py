"""The sim's recording in a run (ronde.run), which also files what the run's report is made
from as it records: the sim's alone, so that neither the run nor its picture process imports
the recording's MCAP writer, which they do not use.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import msgspec

from ronde import wire
from ronde.recording import Beside, Recording
from ronde.run import FILED, FRAME, FRAME_MESSAGES, Filed


class FilingRecording(Recording):
    """The sim's recording in a run, which also files the messages the report is made
    from into `filed`, a frame of FRAME_MESSAGES at a time (`Filed`, each after its
    length): the run reads those back at once, not the whole recording, and neither
    process holds them all in memory twice."""

    def __init__(
        self, path: Path, filed: Path, beside: Callable[[int], Beside] | None = None
    ) -> None:
        super().__init__(path, beside=beside)
        self._filed = filed.open("wb")
        self._kept: list[tuple[str, bytes]] = []
        self._filing: dict[str, bool] = {}  # whether a key's messages are filed

    def add(self, key: str, payload: bytes, t: float, checked: bool = False) -> None:
        super().add(key, payload, t, checked)
        filing = self._filing.get(key)
        if filing is None:
            filing = self._filing[key] = wire.topic_type(key) in FILED
        if filing:
            self._kept.append((key, payload))
            if len(self._kept) >= FRAME_MESSAGES:
                self.file(Filed(messages=self._kept))
                self._kept = []

    def file(self, frame: Filed) -> None:
        data = msgspec.msgpack.encode(frame)
        self._filed.write(FRAME.pack(len(data)) + data)

    def close(self) -> None:
        self.file(Filed(messages=self._kept))
        self._filed.close()
        super().close()
