"""The live replay's Meshcat server, bound to one address and ending with its parent.

Meshcat's own server (``meshcat-server``) listens for browsers on every interface (its web
server calls ``listen(port)`` with no address) and, started in a session of its own, outlives
a killed parent. This one is Meshcat's server with two changes: the web server and the ZMQ
socket bind ``--host`` only (127.0.0.1 unless asked), and it ends as soon as ``--parent``
ends, however that process ended. Run as ``python -m uavland.viz.meshcat_server``; it prints
``zmq_url=...`` and ``web_url=...`` lines as Meshcat's server does.
"""

from __future__ import annotations

import argparse
import functools
from collections.abc import Sequence
from typing import Any

#: The address served by default: this machine only.
LOOPBACK = "127.0.0.1"


def _bridge_class() -> Any:
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class Bridge(ZMQWebSocketBridge):
        """Meshcat's bridge whose web server listens on ``self.host`` only."""

        def make_app(self) -> Any:
            app = super().make_app()
            # tornado's Application.listen(port, address=""): "" is every interface.
            app.listen = functools.partial(app.listen, address=self.host)
            return app

    return Bridge


def main(argv: Sequence[str] | None = None) -> int:
    """Serve until interrupted or until the parent process ends."""
    from uavland._lifetime import end_with

    parser = argparse.ArgumentParser(prog="python -m uavland.viz.meshcat_server")
    parser.add_argument("--host", default=LOOPBACK, help="address to serve on")
    parser.add_argument("--parent", type=int, help="end when this process ends (its PID)")
    args = parser.parse_args(argv)
    if args.parent is not None:
        end_with(args.parent)
    bridge = _bridge_class()(host=args.host)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":  # pragma: no cover - a subprocess
    raise SystemExit(main())
