"""Ctrl-C (SIGINT) that always ends as an interruption, whatever phase it lands in.

CasADi turns a SIGINT that arrives inside its C++ code into something else: Ipopt stops with
``NonIpopt_Exception_Thrown``, cvodes fails with ``CV_RHSFUNC_FAIL`` (a ``RuntimeError``), a build may fail.
:func:`interruptible` records the signal and turns whatever comes out of its block — a result or any
exception — into ``KeyboardInterrupt``. :func:`checkpoint` is the test hook: with
``OCP_ELASTICA_INTERRUPT_AT=<phase>`` in the environment the process sends itself SIGINT when it reaches that
phase, so that tests interrupt each phase at a known point instead of after a sleep. A SIGINT whose
``KeyboardInterrupt`` CasADi swallowed (its SWIG argument conversions call back into Python and discard what
they raise) is raised again at the next :func:`checkpoint`.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from collections.abc import Iterator

ENVIRONMENT = "OCP_ELASTICA_INTERRUPT_AT"
ANNOUNCE = "OCP_ELASTICA_ANNOUNCE_AT"
PHASES = ("validated", "build", "ipopt", "certificate", "refinement", "estimate", "outputs", "summary")
_pending = [False]  # a SIGINT was recorded inside an interruptible() block that has not ended yet
_blocks: list[list[bool]] = []  # the "hit" flags of the interruptible() blocks in progress, outermost first


def checkpoint(phase: str) -> None:
    """Test hooks: send SIGINT to this process if ``OCP_ELASTICA_INTERRUPT_AT`` names ``phase``; print
    ``entering <phase>`` on stderr if ``OCP_ELASTICA_ANNOUNCE_AT`` names it (so that a test can send a real
    SIGINT from outside while the process is inside the C++ code that follows). Raises ``KeyboardInterrupt`` if
    a SIGINT was recorded in the enclosing :func:`interruptible` block (and perhaps swallowed by CasADi)."""
    if _pending[0]:
        raise KeyboardInterrupt("interrupted")
    if os.environ.get(ENVIRONMENT) == phase:
        os.kill(os.getpid(), signal.SIGINT)
    if os.environ.get(ANNOUNCE) == phase:
        os.write(2, f"entering {phase}\n".encode())


@contextlib.contextmanager
def interruptible() -> Iterator[None]:
    """Run the block with a SIGINT handler that records the signal, calls the previous handler (or raises
    ``KeyboardInterrupt``); when the block ends — normally or by any exception — after a SIGINT, it raises
    ``KeyboardInterrupt``. Does nothing outside the main thread or where SIGINT is ignored."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGINT)
    if previous is signal.SIG_IGN:
        yield
        return
    hit = [False]
    outermost = not _pending[0]

    def handler(signum, frame):
        hit[0] = _pending[0] = True
        if callable(previous):
            previous(signum, frame)
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, handler)
    _blocks.append(hit)
    try:
        yield
    except BaseException:
        if hit[0]:
            raise KeyboardInterrupt("interrupted") from None
        raise
    finally:
        signal.signal(signal.SIGINT, previous)
        del _blocks[next(i for i, b in enumerate(_blocks) if b is hit)]
        if outermost:
            _pending[0] = False
    if hit[0]:
        raise KeyboardInterrupt("interrupted")


def acknowledge() -> None:
    """Mark the SIGINT recorded so far as handled (the caller keeps what was computed before it and carries on,
    e.g. to write it): the enclosing :func:`interruptible` blocks no longer turn their end into
    ``KeyboardInterrupt`` for it, and :func:`checkpoint` no longer raises; a later SIGINT interrupts again."""
    _pending[0] = False
    for hit in _blocks:
        hit[0] = False


_terminated = [False]  # a SIGTERM arrived and was turned into a SIGINT by terminable()


@contextlib.contextmanager
def terminable() -> Iterator[None]:
    """Within it, SIGTERM (``kill PID``, a batch system's time-out) ends the command as Ctrl-C does — the
    partial outputs removed, one line on stderr — by sending SIGINT to this process; :func:`terminated` then
    says so (the caller's exit code is 143, 128 + SIGTERM). Where SIGINT is ignored (``nohup``, a background
    job of a non-interactive shell) or outside the main thread a SIGTERM keeps its default meaning: the
    process ends at once."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:  # nothing would take it: end as before
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            os.kill(os.getpid(), signal.SIGTERM)
            return
        _terminated[0] = True
        os.kill(os.getpid(), signal.SIGINT)

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def terminated() -> bool:
    """Whether a SIGTERM arrived inside :func:`terminable` (and was handled as a Ctrl-C)."""
    return _terminated[0]


def cause() -> str:
    """What interrupted the command, for the messages it writes: "SIGTERM" (:func:`terminated`) or "Ctrl-C"."""
    return "SIGTERM" if terminated() else "Ctrl-C"
