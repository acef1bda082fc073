"""The terminal's view of a guided procedure, and the console beside it (``--ui``).

:class:`TerminalProgress` prints the progress events of :mod:`regard.runtime.progress` (the
same events the operator console shows): each calibration prompt and what was collected for it,
each online-training step and checkpoint, and the operator's commands.
:func:`open_console` starts the console on a procedure when ``--ui`` was given and prints its
address; :func:`linger` keeps it open on the result for ``--ui-hold`` seconds.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from rich.console import Console

from regard.cli.console import escape
from regard.runtime.operator import HaltableRobot, RunControl
from regard.runtime.progress import ProgressEvent, ProgressHub

__all__ = ["TerminalProgress", "UiOptions", "linger", "open_console"]


@dataclass(frozen=True, slots=True)
class UiOptions:
    """Where the console of a procedure listens.

    Attributes
    ----------
    host
        Address; beyond loopback a token is required (made up and printed when not given).
    port
        Port (0: any free one).
    token
        The console's token, or ``None``.
    hold_s
        Seconds the console stays open on the result after the procedure ends (0: none;
        Ctrl-C or the page's Stop ends it sooner).
    """

    host: str = "127.0.0.1"
    port: int = 8765
    token: str | None = None
    hold_s: float = 0.0


class TerminalProgress:
    """Prints progress events on a Rich console (subscribe it to the procedure's hub)."""

    def __init__(self, console: Console) -> None:
        self.console = console

    def __call__(self, event: ProgressEvent) -> None:
        d = event.data
        kind = event.kind
        if kind == "calibration.prompt":
            self.console.print(f"[bold cyan]>>[/bold cyan] {escape(str(d['text']))}")
        elif kind == "calibration.collected":
            self.console.print(
                f"   {escape(str(d['target']))}: gaze seen in {d['seen']} of {d['frames']} "
                f"frames (round {d['round']})",
                style="dim",
                highlight=False,
            )
        elif kind == "online.step":
            flag = "" if d["valid"] else "  [red]invalid (nothing learned)[/red]"
            self.console.print(
                f"step {d['step']:4d}  t {d['t_s']:7.1f} s  goal {d['goal']:<6}  "
                f"score {d['score']:5.1f} {'in band' if d['in_band'] else '       '}  "
                f"levels h{d['head']} n{d['navigation']} g{d['gesture']} "
                f"v{d['volume']}  reward {d['reward']:+6.1f}{flag}",
                highlight=False,
            )
        elif kind == "experiment.say":
            self.console.print(escape(str(d["text"])), highlight=False)
        elif kind == "online.checkpoint":
            self.console.print(
                f"   checkpoint at step {d['step']}: {escape(str(d['path']))}",
                style="dim",
                highlight=False,
            )
        elif kind == "operator":
            detail = f" ({escape(str(d['detail']))})" if d.get("detail") else ""
            self.console.print(f"[yellow]operator: {d['command']}{detail}[/yellow]")


def open_console(
    console: Console,
    hub: ProgressHub,
    control: RunControl,
    robot: HaltableRobot | None,
    ui: UiOptions,
    *,
    procedure: str,
    info: dict[str, Any],
) -> tuple[Any, Any]:
    """Start the console on ``hub``'s procedure and print its address; ``(server, feed)``.

    Raises
    ------
    regard.errors.DependencyNotInstalled
        Without the ``console`` extra.
    regard.errors.ConfigError
        If it cannot listen where asked.
    """
    from regard.console.progress_feed import serve_progress

    server, feed = serve_progress(
        hub, control, robot, procedure=procedure, info=info,
        host=ui.host, port=ui.port, token=ui.token,
    )  # fmt: skip
    console.print(f"console: {server.url}", markup=False, soft_wrap=True)
    return server, feed


def linger(server: Any, control: RunControl, hold_s: float) -> None:
    """Keep the console open on the result for ``hold_s`` s, or until Stop or Ctrl-C."""
    deadline = time.monotonic() + hold_s
    try:
        while time.monotonic() < deadline and not control.stopping:
            time.sleep(0.1)
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
