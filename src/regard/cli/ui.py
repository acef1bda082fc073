"""``regard ui``: the operator console on a recorded session, or on a live one over Zenoh."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from regard.cli.console import fail, out_console, wait_until_interrupted
from regard.errors import RegardError


def register(app: typer.Typer) -> None:
    """Add this module's commands to ``app``."""

    @app.command("ui")
    def ui(
        session: Annotated[
            Path | None,
            typer.Argument(
                help="A recording (.mcap) written by regard; leave it out with --zenoh-connect."
            ),
        ] = None,
        speed: Annotated[
            float, typer.Option(help="Playback speed, session seconds per wall second.")
        ] = 1.0,
        host: Annotated[
            str, typer.Option(help="Address to listen on; beyond 127.0.0.1 a token is required.")
        ] = "127.0.0.1",
        port: Annotated[int, typer.Option(help="Port (0: any free one).")] = 8765,
        token: Annotated[
            str | None, typer.Option(help="Token (made up and printed when --host needs one).")
        ] = None,
        zenoh_connect: Annotated[
            list[str] | None,
            typer.Option(
                help="Watch and steer a live session on another machine instead: the Zenoh "
                "endpoint of the session (regard run --publish zenoh) or a router (repeat)."
            ),
        ] = None,
        zenoh_listen: Annotated[
            list[str] | None,
            typer.Option(help="Zenoh endpoint this console listens on (default: loopback)."),
        ] = None,
        zenoh_config: Annotated[
            Path | None,
            typer.Option(help="A Zenoh JSON5 configuration file (router, TLS, access control)."),
        ] = None,
        node: Annotated[
            str, typer.Option(help="The live session's node name (regard run --node).")
        ] = "regard",
        zenoh_namespace: Annotated[
            str,
            typer.Option(
                help="The live session's ROS namespace (its \\[session.zenoh] namespace, "
                "e.g. /robot1)."
            ),
        ] = "",
        wait: Annotated[
            float, typer.Option(help="Seconds to wait for the live session to answer.")
        ] = 10.0,
    ) -> None:
        """Watch a recorded session in the operator console: the same page as ``regard run
        --ui``, played back in session time (pause and resume it from the page). With
        ``--zenoh-connect``, watch and steer a live session running on another machine with
        ``--publish zenoh`` instead. Ctrl-C ends."""
        if zenoh_connect or zenoh_config is not None:
            if session is not None:
                fail("give a recording or --zenoh-connect, not both")
            from regard.cli.ui_remote import serve_live

            serve_live(
                zenoh_connect or [], zenoh_listen or [], zenoh_config, node, wait,
                host=host, port=port, token=token, namespace=zenoh_namespace,
            )  # fmt: skip
            return
        if session is None:
            fail("give a recording to play, or --zenoh-connect ENDPOINT to watch a live session")
        from regard.console.launch import serve_recording

        try:
            server, playback = serve_recording(
                session, speed=speed, host=host, port=port, token=token
            )
        except RegardError as exc:
            fail(exc)
        try:  # the line in the try: Ctrl-C may come as soon as it is read
            out_console().print(f"console: {server.url}  (Ctrl-C to end)", markup=False)
            wait_until_interrupted()
        except KeyboardInterrupt:
            pass
        finally:
            playback.stop()
            server.stop()
