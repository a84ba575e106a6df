"""A small rosbridge v2 server for tests: JSON over a real WebSocket on 127.0.0.1, in a thread.

It speaks the part of the protocol a client uses (``advertise``,
``unadvertise``, ``publish``, ``subscribe``, ``unsubscribe``,
``call_service``), records every message it receives, and plays a Baxter:
a published ``/robot/set_super_enable`` is answered on ``/robot/state``,
and tests push ``/robot/joint_states`` or an e-stop with :meth:`publish`.
:meth:`drop` cuts every connection (and refuses new ones), as a cable pulled
mid-trajectory.
"""

from __future__ import annotations

import asyncio
import json
import threading
import time

from websockets.asyncio.server import serve

ASSEMBLY = {"enabled": False, "stopped": False, "error": False, "estop_button": 0, "estop_source": 0}


class RosbridgeServer:
    def __init__(self, answer_enable: bool = True) -> None:
        self.answer_enable = answer_enable
        self.received: list[dict] = []
        self.assembly = dict(ASSEMBLY)
        self.services: dict[str, dict] = {}
        self._subscriptions: dict[object, set[str]] = {}
        self._cond = threading.Condition()
        self._loop = asyncio.new_event_loop()
        self._ready = threading.Event()
        self._refuse = False
        self._thread = threading.Thread(target=self._run, name="rosbridge-test-server", daemon=True)
        self._thread.start()
        if not self._ready.wait(5.0):
            raise RuntimeError("test rosbridge server did not start")

    # -- server thread -------------------------------------------------
    def _run(self) -> None:
        asyncio.set_event_loop(self._loop)
        self._loop.run_until_complete(self._main())

    async def _main(self) -> None:
        self._stop = asyncio.Event()
        async with serve(self._handle, "127.0.0.1", 0) as server:
            self.port = server.sockets[0].getsockname()[1]
            self._server = server
            self._ready.set()
            await self._stop.wait()

    async def _handle(self, ws) -> None:
        if self._refuse:
            await ws.close()
            return
        self._subscriptions[ws] = set()
        try:
            async for raw in ws:
                msg = json.loads(raw)
                with self._cond:
                    self.received.append(msg)
                    self._cond.notify_all()
                await self._react(ws, msg)
        except Exception:  # a dropped connection ends the handler
            pass
        finally:
            self._subscriptions.pop(ws, None)

    async def _react(self, ws, msg: dict) -> None:
        op = msg.get("op")
        if op == "subscribe":
            self._subscriptions[ws].add(msg["topic"])
            if msg["topic"] == "/robot/state":
                await self._send(ws, "/robot/state", self.assembly)
        elif op == "unsubscribe":
            self._subscriptions[ws].discard(msg["topic"])
        elif op == "publish" and msg["topic"] == "/robot/set_super_enable" and self.answer_enable:
            self.assembly["enabled"] = bool(msg["msg"]["data"])
            await self._broadcast("/robot/state", self.assembly)
        elif op == "call_service":
            answer = {"op": "service_response", "id": msg.get("id"), "service": msg["service"],
                      "values": self.services.get(msg["service"], {}), "result": True}
            await ws.send(json.dumps(answer))

    async def _send(self, ws, topic: str, payload: dict) -> None:
        await ws.send(json.dumps({"op": "publish", "topic": topic, "msg": payload}))

    async def _broadcast(self, topic: str, payload: dict) -> None:
        for ws, topics in list(self._subscriptions.items()):
            if topic in topics:
                try:
                    await self._send(ws, topic, payload)
                except Exception:  # that client is gone
                    pass

    async def _drop_all(self) -> None:
        self._refuse = True
        for ws in list(self._subscriptions):
            ws.transport.abort()

    # -- test side -----------------------------------------------------
    def publish(self, topic: str, payload: dict) -> None:
        """Send ``payload`` on ``topic`` to every client subscribed to it."""
        asyncio.run_coroutine_threadsafe(self._broadcast(topic, payload), self._loop).result(2.0)

    def set_estop(self, pressed: bool) -> None:
        self.assembly.update(stopped=pressed, estop_button=1 if pressed else 0, enabled=not pressed)
        self.publish("/robot/state", self.assembly)

    def drop(self) -> None:
        """Cut every connection now and refuse new ones."""
        asyncio.run_coroutine_threadsafe(self._drop_all(), self._loop).result(2.0)

    def allow(self) -> None:
        """Accept connections again (the cable is back)."""
        self._refuse = False

    def messages(self, op: str | None = None, topic: str | None = None) -> list[dict]:
        with self._cond:
            return [m for m in self.received if (op is None or m.get("op") == op)
                    and (topic is None or m.get("topic") == topic)]

    def wait_for(self, predicate, timeout: float = 2.0) -> bool:
        """Wait (bounded, real time: the socket is asynchronous) until ``predicate(received)`` holds."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while not predicate(self.received):
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(left)
            return True

    def close(self) -> None:
        self._loop.call_soon_threadsafe(self._stop.set)
        self._thread.join(5.0)
