"""A console page for ``bench/console.py``: a WebSocket client in a process of its own.

``python -m bench.console_page PORT`` connects to the console on 127.0.0.1:PORT, prints
``connected`` once the history has arrived, then reads and decodes every message until
SIGTERM, when it prints how many updates it read. It imports nothing of regard, so it starts
in a fraction of a second, as a browser tab would open.
"""

from __future__ import annotations

import json
import os
import signal
import sys


def read_page(port: int) -> None:
    """Read and decode every message until SIGTERM; then print the updates read."""
    from websockets.sync.client import connect

    received = 0

    def finish(*_: object) -> None:
        print(received, flush=True)
        os._exit(0)

    signal.signal(signal.SIGTERM, finish)
    with connect(f"ws://127.0.0.1:{port}/ws", max_size=None) as websocket:
        json.loads(websocket.recv())  # the history
        print("connected", flush=True)
        while True:
            if json.loads(websocket.recv()).get("type") == "update":
                received += 1


if __name__ == "__main__":
    read_page(int(sys.argv[1]))
