"""A WebSocket client of the Foxglove protocol (subprotocol ``foxglove.sdk.v1``) as the app
connects: it subscribes to every channel the moment it is advertised and hands every
advertised channel, status text and message (topic, log time ns, payload bytes) to the
caller. Used by the live-view tests (test/io, test/ros)."""
from __future__ import annotations

import asyncio
import json
import struct
import threading
from collections.abc import Callable

SUBPROTOCOL = "foxglove.sdk.v1"


async def subscribe_everything(port: int, stop: threading.Event, *,
                               on_channel: Callable[[dict], None],
                               on_status: Callable[[str], None],
                               on_message: Callable[[str, int, bytes], None],
                               on_connected: Callable[[], None] = lambda: None,
                               poll_s: float = 0.1) -> None:
    """Connect to ``ws://127.0.0.1:port`` and serve the callbacks until ``stop`` is set
    (checked every ``poll_s`` s)."""
    import websockets

    # close_timeout: the server does not always answer a client's close frame while it is
    # sending; the client waits for it at most this long (websockets' default is 10 s)
    ws = await websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL],
                                  max_size=None, close_timeout=0.5)
    on_connected()
    subscribed: dict[int, str] = {}
    async with ws:
        while not stop.is_set():
            try:
                m = await asyncio.wait_for(ws.recv(), poll_s)
            except asyncio.TimeoutError:
                continue
            if isinstance(m, str):
                d = json.loads(m)
                if d.get("op") == "advertise":
                    new = []
                    for c in d["channels"]:
                        on_channel(c)
                        new.append({"id": len(subscribed), "channelId": c["id"]})
                        subscribed[len(subscribed)] = c["topic"]
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": new}))
                elif d.get("op") == "status":
                    on_status(d.get("message", ""))
            elif m[0] == 1:                                         # message data
                sid, t_ns = struct.unpack_from("<IQ", m, 1)
                on_message(subscribed[sid], t_ns, bytes(m[13:]))
