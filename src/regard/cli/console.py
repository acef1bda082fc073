"""The console of every ``regard`` command: where output and errors go, and how they look.

One place for what every command shares:

- :func:`out_console` (stdout) and :func:`err_console` (stderr). Text lines are never wrapped
  (``soft_wrap``): a path broken over two lines cannot be copied. On a terminal, tables fit its
  width; into a file or a pipe (a script, a test) nothing is wrapped at all, whatever
  ``COLUMNS`` says, so the output is the same at any width.
- :func:`fail`: an error on stderr, ``error: ...``, and exit status :data:`USAGE_EXIT` (2, as
  for click's usage errors) for every usage and input error of every command.
- :func:`escape`: everything that is not regard's own markup (paths, messages, labels read from
  files) is escaped before Rich sees it, so ``r[/x]y`` prints as itself and cannot raise.
- :func:`check_output_dir` and :func:`check_output_file`: outputs are checked before the work,
  so a long run does not end in an ``OSError`` traceback.
- :class:`RegardGroup`: the root command group. It prints click's usage errors the same way (no
  box that wraps at the terminal's width) and turns a :class:`~regard.errors.RegardError` or an
  ``OSError`` that escaped a command into an error line and status 2 instead of a traceback.
"""

from __future__ import annotations

import os
import sys
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

import typer
from rich.console import Console
from rich.markup import escape as _rich_escape
from typer.core import TyperGroup

from regard.errors import RegardError

try:  # typer >= 0.20 ships its own copy of click
    from typer._click import exceptions as _click_exc
except ImportError:  # pragma: no cover - older typer on the real click
    from click import exceptions as _click_exc  # type: ignore[no-redef]

__all__ = [
    "INTERRUPTED_EXIT",
    "USAGE_EXIT",
    "OutputError",
    "RegardGroup",
    "check_output_dir",
    "check_output_file",
    "err_console",
    "escape",
    "fail",
    "out_console",
    "print_error",
    "wait_until_interrupted",
]

USAGE_EXIT = 2
"""Exit status of every usage or input error (a bad option, file or value), as click uses."""
INTERRUPTED_EXIT = 130
"""Exit status of a command that a signal paused or stopped short of its end (128 + SIGINT,
what a shell reports for Ctrl-C)."""

PIPE_WIDTH = 10_000
"""Console width, in characters, when the output is not a terminal: no table is ever wrapped."""


def _console(stderr: bool) -> Console:
    probe = Console(stderr=stderr)
    if probe.is_terminal:
        return Console(stderr=stderr, soft_wrap=True)
    return Console(stderr=stderr, soft_wrap=True, width=PIPE_WIDTH)


def out_console() -> Console:
    """The console for a command's results (stdout)."""
    return _console(stderr=False)


def err_console() -> Console:
    """The console for warnings and errors (stderr); never wraps a message."""
    return _console(stderr=True)


def escape(value: object) -> str:
    """``str(value)`` with Rich markup escaped: it prints as itself."""
    return _rich_escape(str(value))


def print_error(message: object, console: Console | None = None) -> None:
    """Print ``error: MESSAGE`` on stderr; the message is escaped, never wrapped."""
    (console or err_console()).print(
        f"[red]error:[/red] {escape(message)}", highlight=False, soft_wrap=True
    )


def fail(message: object, code: int = USAGE_EXIT) -> NoReturn:
    """Print ``error: MESSAGE`` on stderr and exit with ``code`` (2: a usage or input error)."""
    print_error(message)
    raise typer.Exit(code)


class OutputError(RegardError):
    """An output path that cannot be written: a file where a folder is needed, read-only, ..."""


def _nearest_existing(path: Path) -> Path:
    probe = path
    while not probe.exists() and probe.parent != probe:
        probe = probe.parent
    return probe


def _check_dir(folder: Path, what: str, path: Path) -> None:
    """Raise :class:`OutputError` about ``path`` unless ``folder`` exists or can be created."""
    if folder.exists():
        if not folder.is_dir():
            raise OutputError(f"{what} {path}: {folder} is a file, not a directory")
        if not os.access(folder, os.W_OK | os.X_OK):
            raise OutputError(f"{what} {path}: {folder} is not writable")
        return
    existing = _nearest_existing(folder)
    if not existing.is_dir():
        raise OutputError(f"{what} {path}: {existing} is a file, not a directory")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise OutputError(f"{what} {path}: {existing} is not writable")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{what} {path}: cannot create {folder}: {exc.strerror or exc}") from exc


def check_output_dir(path: Path, what: str = "output folder") -> Path:
    """Create the directory ``path`` (and its parents) if needed, or fail naming it and why.

    Raises
    ------
    OutputError
        ``path`` or a parent is a file, or cannot be created or written.
    """
    _check_dir(path, what, path)
    return path


def check_output_file(path: Path, what: str = "output file") -> Path:
    """Check that ``path`` can be written as a file (its folder is created if needed), or fail.

    Raises
    ------
    OutputError
        ``path`` is a directory or a read-only file, or its folder cannot be created or written.
    """
    if path.is_dir():
        raise OutputError(f"{what} {path} is a directory, not a file")
    if path.exists() and not os.access(path, os.W_OK):
        raise OutputError(f"{what} {path} exists and is not writable")
    _check_dir(path.parent, what, path)
    return path


def _os_message(exc: OSError) -> str:
    where = exc.filename if exc.filename is not None else ""
    reason = exc.strerror or str(exc)
    return f"{where}: {reason}" if where else reason


class RegardGroup(TyperGroup):
    """The root group: usage errors, regard's errors and ``OSError`` become one error line.

    Click prints its usage errors in a Rich panel that wraps at the terminal's width; here they
    are printed unwrapped, after the usage line, with exit status 2. An error that escaped a
    command (a :class:`RegardError` or an ``OSError`` such as a full disk) is printed the same
    way, never as a traceback; programming errors still raise.
    """

    def main(
        self,
        args: Sequence[str] | None = None,
        prog_name: str | None = None,
        complete_var: str | None = None,
        standalone_mode: bool = True,
        windows_expand_args: bool = True,
        **extra: Any,
    ) -> Any:
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, False, windows_expand_args, **extra)
        try:
            rv = super().main(args, prog_name, complete_var, False, windows_expand_args, **extra)
        except _click_exc.NoArgsIsHelpError as exc:
            text = exc.format_message()  # empty where Rich printed the help already
            if text:
                sys.stdout.write(text + "\n")
            sys.exit(USAGE_EXIT)
        except _click_exc.ClickException as exc:
            console = err_console()
            ctx = getattr(exc, "ctx", None)
            if ctx is not None:
                console.print(escape(ctx.get_usage()), highlight=False)
                console.print(
                    f"Try {escape(repr(ctx.command_path + ' --help'))} for help.",
                    highlight=False,
                )
            print_error(exc.format_message(), console)
            sys.exit(exc.exit_code)
        except typer.Abort:
            err_console().print("aborted", highlight=False)
            sys.exit(1)
        except RegardError as exc:
            print_error(exc)
            sys.exit(USAGE_EXIT)
        except OSError as exc:
            print_error(_os_message(exc))
            sys.exit(USAGE_EXIT)
        sys.exit(rv if isinstance(rv, int) else 0)


def wait_until_interrupted(poll_s: float = 0.2) -> None:
    """Block until Ctrl-C (raises ``KeyboardInterrupt``), waking every ``poll_s`` seconds.

    A wait with no timeout (``threading.Event().wait()``) can miss Ctrl-C: when the kernel
    hands SIGINT to another of the process's threads (a server's, say), Python's handler runs
    only once the main thread next executes, and a main thread blocked forever never does. A
    wait that times out runs it within ``poll_s``.
    """
    idle = threading.Event()
    while not idle.wait(poll_s):
        pass
