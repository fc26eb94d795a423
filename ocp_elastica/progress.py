"""Progress reports and the time limit of a solve.

A :func:`monitor` context holds the deadline (``solver.time_limit``, seconds of wall time from its start) and
where progress goes (a text stream, or None for silence). :func:`ocp_elastica.refinement.solve` reports the
mesh being solved and the estimate reached and stops refining past the deadline;
:meth:`ocp_elastica.solve.Solver.solve` runs Ipopt under :func:`watching`, which reports the Ipopt iteration
count while it runs and stops Ipopt at the deadline. Lines are written at most once per :data:`INTERVAL`
seconds.

Ipopt is watched with a wall-clock timer (``SIGALRM``): its handler runs between Ipopt's iterations (CasADi
checks for Python signals there), reads the iteration count from the running solver's statistics, and at
the deadline raises, which makes Ipopt stop with its current iterate. The built solver itself carries no
callback, so the solver cache is unaffected. Signals only reach the main thread: elsewhere Ipopt runs
unwatched, and the deadline is checked between solves only.
"""

from __future__ import annotations

import contextlib
import io
import math
import signal
import threading
import time
from dataclasses import dataclass, field
from typing import Callable, Iterator, TextIO

INTERVAL = 1.0
"""Seconds between two progress lines, at least."""

RETRY = 0.5
"""Seconds after which a time-out strikes again while the watched block still runs: CasADi discards what the
handler raises inside its argument conversions, and the run would then go on unwatched. Long enough for a
stopped Ipopt to return (a strike in the conversion of its results would lose what it hands back: a point of the
interrupted run without its multipliers, not the stopped iterate; README, Using it, time limit)."""


@dataclass
class Monitor:
    """Deadline (``time.perf_counter()`` value, or None) and progress stream (None: silent) of a solve."""

    deadline: float | None = None
    stream: TextIO | None = None
    time_limit: float | None = None
    started: float = field(default_factory=time.perf_counter)
    label: str = ""
    _last: float = -math.inf

    def expired(self) -> bool:
        """True once the deadline has passed."""
        return self.deadline is not None and time.perf_counter() >= self.deadline

    def say(self, text: str) -> None:
        """Write ``text`` as one line, unless a line was written less than :data:`INTERVAL` seconds ago."""
        now = time.perf_counter()
        if self.stream is None or now - self._last < INTERVAL:
            return
        self._last = now
        print(f"ocp-elastica: [{now - self.started:5.1f} s] {text}", file=self.stream, flush=True)


_current: Monitor | None = None


def current() -> Monitor | None:
    """The active monitor, if any."""
    return _current


@contextlib.contextmanager
def monitor(time_limit: float | None = None, stream: TextIO | None = None) -> Iterator[Monitor]:
    """Make a monitor active for the enclosed solve: deadline ``time_limit`` seconds from now (None: none),
    progress on ``stream`` (None: silent). Nested in another, it keeps the earlier deadline and the outer
    stream when it has none, so the CLI's reporting reaches the solves of the refinement."""
    global _current
    outer = _current
    deadline = None if time_limit is None else time.perf_counter() + time_limit
    limit = time_limit
    if outer is not None:
        if outer.deadline is not None and (deadline is None or outer.deadline <= deadline):
            deadline, limit = outer.deadline, outer.time_limit
        stream = stream if stream is not None else outer.stream
    mon = Monitor(deadline, stream, limit)
    if outer is not None:
        mon.started, mon._last = outer.started, outer._last
    _current = mon
    try:
        yield mon
    finally:
        if outer is not None:
            outer._last = max(outer._last, mon._last)
        _current = outer


class _TimeUp(Exception):
    """Raised by the timer's handler at the deadline, inside Ipopt (which stops) or just before it."""


@contextlib.contextmanager
def watching(nlpsol) -> Iterator[Callable[[], bool]]:
    """Watch the Ipopt run of ``nlpsol`` inside the block under the active monitor: a progress line with the
    iteration count every :data:`INTERVAL` seconds, and Ipopt stopped at the deadline. Yields
    ``timed_out()``. Without a monitor, or outside the main thread, the block runs unwatched."""
    mon = _current
    flag = {"hit": False, "inside": False}
    if (mon is None or (mon.deadline is None and mon.stream is None)
            or threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGALRM) not in (signal.SIG_DFL, None)):
        yield lambda: flag["hit"]
        return
    t0 = time.perf_counter()

    def arm() -> None:
        wait = INTERVAL if mon.deadline is None else min(INTERVAL, mon.deadline - time.perf_counter())
        signal.setitimer(signal.ITIMER_REAL, max(wait, 1e-4))

    def handler(signum, frame):
        if mon.expired():
            flag["hit"] = True
            if flag["inside"]:
                signal.setitimer(signal.ITIMER_REAL, RETRY)  # again, should this one be lost
                raise _TimeUp
            signal.setitimer(signal.ITIMER_REAL, 1e-4)  # just before the block: strike again inside it
            return
        try:
            iterations = len(nlpsol.stats().get("iterations", {}).get("inf_pr", []))
        except Exception:  # noqa: BLE001 - statistics are a courtesy; never let them stop a solve
            iterations = None
        count = f"iteration {iterations}" if iterations is not None else "running"
        mon.say(f"{mon.label}: Ipopt {count}, {time.perf_counter() - t0:.0f} s on this mesh")
        arm()

    previous = signal.signal(signal.SIGALRM, handler)
    # CasADi reports our stop on stderr as a warning about an interrupt: that is not news, keep it out
    hush = contextlib.redirect_stderr(io.StringIO()) if mon.deadline is not None else contextlib.nullcontext()
    try:
        arm()
        with hush:
            flag["inside"] = True
            try:
                yield lambda: flag["hit"]
            except _TimeUp:
                flag["inside"] = False  # no further strike raises
                flag["hit"] = True
            except Exception:
                flag["inside"] = False
                # CasADi's SWIG argument conversions discard what the handler raises and fail otherwise
                # (a wrong-arguments error): after the deadline, whatever leaves the block is the time-out
                if not flag["hit"]:
                    raise
            finally:
                flag["inside"] = False
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
