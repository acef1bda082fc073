"""``regard ui --zenoh-connect ...``: the operator console on a live session elsewhere."""

from __future__ import annotations

from pathlib import Path

from regard.cli.console import fail, out_console, wait_until_interrupted
from regard.errors import RegardError


def serve_live(
    connect: list[str],
    listen: list[str],
    config_file: Path | None,
    node: str,
    wait_s: float,
    *,
    host: str,
    port: int,
    token: str | None,
    namespace: str = "",
) -> None:
    """Serve the console of the session ``node`` reached on Zenoh until Ctrl-C."""
    from regard.console.remote_feed import serve_remote
    from regard.transport.zenoh_transport import ZenohConfig, ZenohTransport

    transport = None
    try:
        changes: dict[str, object] = {"node_name": "regard_console", "namespace": namespace}
        if connect:
            changes["connect"] = tuple(connect)
        if listen:
            changes["listen"] = tuple(listen)
        if config_file is not None:
            changes["config_file"] = str(config_file)
        transport = ZenohTransport(ZenohConfig(**changes))  # type: ignore[arg-type]
        server, remote = serve_remote(
            transport, node, host=host, port=port, token=token, wait_s=wait_s
        )
    except RegardError as exc:
        if transport is not None:
            transport.close()
        fail(exc)
    try:  # the line in the try: Ctrl-C may come as soon as it is read
        out_console().print(
            f"console: {server.url}  (session {node!r} on Zenoh; Ctrl-C to end)",
            markup=False,
            soft_wrap=True,
        )
        wait_until_interrupted()
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
        remote.close()
        transport.close()
