"""The TensorBoard tracker: event files in the run directory (``<run>/tensorboard``), read with
``tensorboard --logdir <run>`` or, for many runs, ``tensorboard --logdir <their parent>``.

Each generation is one event: the scalars ``best``, ``mean``, ``std``, ``evaluations``, ``seconds`` and
``round`` and the histogram ``fitness`` (the generation's fitness distribution), at step = generation.
At the end: ``best_fitness``, ``solved``, ``generation_solved``, and the held-out ``validation_fitness`` and
``test_fitness`` where the run has them. ``gaframe resume`` appends to the same directory, after a
``SessionLog.START`` at the resumed generation, so TensorBoard drops what the interrupted run logged past
its checkpoint and shows each generation once.
"""

from __future__ import annotations

import math
import socket
import struct
import time
from pathlib import Path
from typing import Any, Mapping

import numpy as np

SCALARS = ("best", "mean", "std", "evaluations", "seconds", "round")


class EventFile:
    """An event file as TensorBoard reads it (records of a length, its CRC, the serialized ``Event`` and its
    CRC, after a first ``file_version`` event), written in the run's thread and flushed without an
    ``fsync``. tensorboardX's ``FileWriter`` hands each event to a writer thread through a queue, which
    costs more than the writing, and its ``EventsWriter`` syncs the file to the disk on each flush and at
    the close: 1-3 ms a run, beside an MLflow store's own syncs, for a file TensorBoard reads from the
    page cache as well. What the operating system has not written yet when the machine loses power is
    lost, as a run's generations after its checkpoint are."""

    def __init__(self, path: Path) -> None:
        from tensorboardX.proto.event_pb2 import Event

        self.file = open(path, "wb")  # noqa: SIM115 - kept open for the run, closed in close()
        self.write_event(Event(wall_time=time.time(), file_version="brain.Event:2"))

    def write_event(self, event: Any) -> None:
        from tensorboardX.record_writer import masked_crc32c

        data = event.SerializeToString()
        header = struct.pack("Q", len(data))
        self.file.write(b"".join((header, struct.pack("I", masked_crc32c(header)), data,
                                  struct.pack("I", masked_crc32c(data)))))

    def flush(self) -> None:
        self.file.flush()

    def close(self) -> None:
        self.file.close()


class TensorboardTracker:
    """``--track tensorboard``; options (``--set track.tensorboard.KEY=VALUE`` or ``[track.tensorboard]``):

    - ``logdir``: where the event files go (default: ``tensorboard`` in the run directory; a run kept in
      memory, ``gaframe.evolve`` without ``out``, must name one);
    - ``bins``: the fitness histogram's bins (default 30);
    - ``flush_seconds``: how long events wait in memory at most (default 5).
    """

    def __init__(self, logdir: str | None = None, bins: int = 30, flush_seconds: float = 5.0) -> None:
        if isinstance(bins, bool) or not isinstance(bins, int) or bins < 1:
            raise ValueError(f"bins must be a whole number >= 1, not {bins!r}")
        if isinstance(flush_seconds, bool) or not isinstance(flush_seconds, (int, float)) or flush_seconds <= 0:
            raise ValueError(f"flush_seconds must be a number > 0, not {flush_seconds!r}")
        self.logdir = logdir
        self.bins = bins
        self.flush_seconds = float(flush_seconds)
        self.writer: Any = None
        self.flushed = 0.0

    def start(self, run: Any, resumed: Mapping[str, Any] | None) -> dict[str, Any]:
        if self.logdir is not None:
            where = Path(self.logdir)
        elif resumed and resumed.get("logdir"):
            where = Path(str(resumed["logdir"]))
        elif run.path is not None:
            where = Path(run.path) / "tensorboard"
        else:
            raise ValueError("a run kept in memory has no directory for its event files: pass logdir= "
                             "(or give the run a directory)")
        where = where.resolve()
        where.mkdir(parents=True, exist_ok=True)
        # a resume in the same second must not reuse the name; TensorBoard reads the files in name order
        self.writer = EventFile(where / f"events.out.tfevents.{time.time():.0f}.{socket.gethostname()}"
                                        f".{time.time_ns()}.gaframe")
        self.flushed = time.monotonic()
        if resumed:
            from tensorboardX.proto.event_pb2 import SessionLog

            # what the interrupted run logged after its checkpoint is played again: drop it
            self._event(int(run.generation) + 1, session_log=SessionLog(status=SessionLog.START))
        return {"logdir": str(where)}

    def _histogram(self, fitness: np.ndarray) -> Any:
        from tensorboardX.proto.summary_pb2 import HistogramProto

        values = np.asarray(fitness, dtype=np.float64).ravel()
        values = values[np.isfinite(values)]
        if values.size == 0:
            return None
        low, high = float(values.min()), float(values.max())
        bins = self.bins if high > low else 1
        width = (high - low) / bins if high > low else 1.0
        # np.histogram's own checks cost 0.2 ms a generation; equal bins need only this
        counts = np.bincount(np.minimum(((values - low) / width).astype(np.int64), bins - 1), minlength=bins)
        edges = low + width * np.arange(1, bins + 1)
        edges[-1] = max(high, low + width)
        return HistogramProto(min=low, max=high, num=float(values.size), sum=float(values.sum()),
                              sum_squares=float(np.dot(values, values)), bucket_limit=edges.tolist(),
                              bucket=counts.astype(np.float64).tolist())

    def _write(self, values: dict[str, float], step: int, fitness: np.ndarray | None = None) -> None:
        from tensorboardX.proto.summary_pb2 import Summary

        summary = Summary(value=[Summary.Value(tag=tag, simple_value=value) for tag, value in values.items()])
        if fitness is not None:
            histogram = self._histogram(fitness)
            if histogram is not None:
                summary.value.add(tag="fitness", histo=histogram)
        self._event(step, summary=summary)

    def _event(self, step: int, **fields: Any) -> None:
        from tensorboardX.proto.event_pb2 import Event

        self.writer.write_event(Event(wall_time=time.time(), step=step, **fields))
        if time.monotonic() - self.flushed >= self.flush_seconds:
            self.writer.flush()
            self.flushed = time.monotonic()

    def log(self, stats: Any, fitness: np.ndarray) -> None:
        self._write({key: float(getattr(stats, key)) for key in SCALARS}, int(stats.generation), fitness)

    def finish(self, run: Any, result: Any, files: list[Path]) -> None:
        final = {"best_fitness": result.best_fitness, "solved": float(result.solved),
                 "generation_solved": result.generation_solved, "validation_fitness": result.validation_fitness,
                 "test_fitness": result.test_fitness}
        self._write({key: float(value) for key, value in final.items()
                     if value is not None and not math.isnan(float(value))}, int(result.generations))
        self.writer.close()

    def failed(self, run: Any, status: str) -> None:
        if self.writer is not None:
            self.writer.close()
