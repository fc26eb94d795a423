"""The output files of a run, all or none.

:func:`prepare_directory` checks the output folder before any work is done (creating what is missing and
probing that a file can be made there); :class:`Staged` writes every output to a temporary file beside its
final name and renames them all at the end, removing the temporaries on any failure. Files are created with
the mode the umask gives (0666 & ~umask), like any other program's output.
"""

from __future__ import annotations

import argparse
import os
import secrets
import sys
from pathlib import Path


def folder(text: str) -> str:
    """The ``-o DIR`` of the commands (an argparse ``type``): an empty or blank DIR is refused — it would write
    into the current folder, which a shell variable that is unset (``-o "$OUT"``) does not mean."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a folder, got an empty name (for the current folder: -o .)")
    return text


class OutputError(Exception):
    """An output folder or file that cannot be used or written; the message is one line for the user."""


def say_line(line: str) -> None:
    """One line on stderr; a closed or full stderr is not worth a traceback."""
    try:
        print(line, file=sys.stderr, flush=True)
    except OSError:
        pass


def failure_exit(command: str, exc: BaseException, during: str = "") -> int:
    """Say why ``ocp-elastica <command>`` ended on ``exc`` with nothing written, and return its exit code: 130
    for Ctrl-C (interrupted ``during`` what, e.g. " while writing"), 1 for anything else (an internal error)."""
    if isinstance(exc, KeyboardInterrupt):
        say_line(f"ocp-elastica {command}: interrupted{during}; no output written")
        return 130
    say_line(f"ocp-elastica {command}: internal error ({type(exc).__name__}: {exc}); nothing written. "
             "Please report it.")
    return 1


def _reason(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def os_reason(exc: OSError) -> str:
    """Why ``exc`` failed, after the file it names if any ("out/a.json: Is a directory")."""
    return f"{exc.filename}: {exc.strerror}" if exc.filename and exc.strerror else exc.strerror or str(exc)


def _create(final: Path) -> tuple[int, Path]:
    """A new empty file next to ``final`` (hidden, random name, same suffix), opened for writing."""
    for _ in range(100):
        tmp = final.with_name(f".{final.name}.{secrets.token_hex(4)}.tmp{final.suffix}")
        try:
            return os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666), tmp
        except FileExistsError:
            continue
    raise FileExistsError(f"no free temporary name beside {final}")


def _missing(directory: Path) -> list[Path]:
    """``directory`` and its parents that do not exist yet, deepest first."""
    missing = []
    probe = directory
    while not probe.exists() and not probe.is_symlink() and probe != probe.parent:
        missing.append(probe)
        probe = probe.parent
    return missing


def not_a_folder(directory: str | Path) -> str | None:
    """Why ``directory`` cannot be an output folder because it, or the nearest of its parents that exists, is
    not a folder ("output folder X is not a folder", "... is inside P, which is not a folder"); None if not so."""
    directory = Path(directory)
    missing = _missing(directory)
    probe = missing[-1].parent if missing else directory
    if probe.exists() and not probe.is_dir():
        what = "is" if probe == directory else f"is inside {probe}, which is"
        return f"output folder {directory} {what} not a folder"
    return None


def prepare_directory(directory: str | Path) -> list[Path]:
    """Make ``directory`` usable for output before a run: create it (and missing parents) and create and
    remove a probe file in it. Returns the folders created, deepest first (see :func:`remove_created`).
    Raises :class:`OutputError` naming the folder and the reason (an existing regular file, a parent that is
    a file, a read-only or virtual file system, no permission); anything it created is removed again."""
    directory = Path(directory)
    created: list[Path] = []
    missing = _missing(directory)
    try:
        refused = not_a_folder(directory)
        if refused:
            raise OutputError(refused)
        for folder in reversed(missing):
            folder.mkdir()
            created.insert(0, folder)
        fd, tmp = _create(directory / "probe")
        os.close(fd)
        tmp.unlink()
    except OutputError:
        remove_created(created)
        raise
    except OSError as exc:
        remove_created(created)
        raise OutputError(f"output folder {directory} cannot be written ({_reason(exc)})") from None
    return created


def remove_created(folders: list[Path]) -> None:
    """Remove the folders :func:`prepare_directory` created, deepest first, as far as they are empty."""
    for folder in folders:
        try:
            folder.rmdir()
        except OSError:
            return


class Staged:
    """Outputs written to temporaries and renamed into place together by :meth:`commit`.

    Use as a context manager: leaving it by an exception (or without :meth:`commit`) removes every
    temporary. ``write_text(final, text)`` / ``write_bytes(final, data)`` stage a file."""

    def __init__(self) -> None:
        self._pairs: list[tuple[Path, Path]] = []

    def write_text(self, final: str | Path, text: str) -> None:
        """Stage ``text`` (UTF-8) as the content of ``final``; the data is on disk when this returns."""
        self.write_bytes(final, text.encode("utf-8"))

    def write_bytes(self, final: str | Path, data: bytes) -> None:
        """Stage ``data`` as the content of ``final``; the data is on disk when this returns."""
        final = Path(final)
        fd, tmp = _create(final)
        self._pairs.append((tmp, final))
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())

    def commit(self) -> list[Path]:
        """Rename every temporary onto its final name; returns the final paths. If a rename fails, the files
        already renamed and the temporaries are removed (none of the outputs stays) and :class:`OSError`
        propagates."""
        done: list[Path] = []
        try:
            for tmp, final in self._pairs:
                try:
                    os.replace(tmp, final)
                except OSError as exc:
                    raise OSError(exc.errno, exc.strerror, str(final)) from None
                done.append(final)
        except BaseException:
            for final in done:
                final.unlink(missing_ok=True)
            raise
        finally:
            self._pairs = self._pairs[len(done):]
            self.discard()
        return done

    def discard(self) -> None:
        """Remove every temporary not yet renamed."""
        for tmp, _ in self._pairs:
            try:
                tmp.unlink()
            except OSError:
                pass
        self._pairs = []

    def __enter__(self) -> "Staged":
        return self

    def __exit__(self, *exc) -> None:
        self.discard()
