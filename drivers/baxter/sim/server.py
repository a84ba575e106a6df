"""A rosbridge v2 server over a real WebSocket on 127.0.0.1, in its own thread, with a ROS side in-process.

It follows ROSBRIDGE_PROTOCOL.md (RobotWebTools/rosbridge_suite, ros1 branch):

- **status messages** (3.2): ``op: status`` with ``level``, ``msg`` and the
  ``id`` of the operation that caused it; each client's level is ``error``
  until it sends ``set_level`` (``info``, ``warning``, ``error``, ``none``;
  a bad level is dropped);
- **advertise** (3.4.1): a type the server cannot resolve, or a topic that
  exists with another type: error status, the message dropped; ``latch`` and
  ``queue_size`` are taken as rosbridge_server does (queue 100 by default);
- **unadvertise** (3.4.2): a topic the client does not advertise: warning;
- **publish** (3.4.3): a topic that does not exist (no type known for it)
  or a message that does not conform to the topic's type: error status,
  dropped; a message with fields missing: warning, the fields filled with
  defaults (a ``header`` may be left out); delivered to the ROS side and to
  every subscribed client;
- **subscribe** (3.4.4): an unknown topic without a type, an unknown type or
  a type other than the topic's: error; ``queue_length`` keeps the newest
  messages when the client's socket is slower than the topic (the oldest is
  dropped when the queue is full);
- **unsubscribe** (3.4.5), **call_service** (3.4.8): a service of the ROS
  side (:meth:`ros_service`) answers with ``values`` and ``result: true``;
  one that does not exist is an error status and a ``service_response``
  with ``result: false``. As rosbridge_server reads a client's messages in
  order, a service answer comes after everything the client sent before it
  took effect; everything goes out on a client's socket in the order it was
  produced (a service answer after the topic messages the ROS side
  published before it);
- an unknown op, or a message without ``op``: error status.

The ROS side (:meth:`ros_subscribe`, :meth:`ros_advertise`,
:meth:`ros_publish`) is what the emulated robot uses: its callbacks run in
the server's thread; ``ros_publish`` may be called from any thread.
:attr:`received` records every client message, for tests.
"""

from __future__ import annotations

import asyncio
import collections
import json
import threading
import time
from dataclasses import dataclass, field

from websockets.asyncio.server import serve

from .messages import TYPES, conform

LEVELS = {"info": 0, "warning": 1, "error": 2, "none": 3}


@dataclass
class _Subscription:
    id: object
    topic: str
    queue: collections.deque


@dataclass
class _Client:
    ws: object
    level: int = LEVELS["error"]
    subscriptions: dict = field(default_factory=dict)  # topic -> {sub id: _Subscription}
    advertised: set = field(default_factory=set)
    outbox: collections.deque = field(default_factory=collections.deque)  # answers and subscriptions, in order
    wakeup: asyncio.Event = field(default_factory=asyncio.Event)


class RosbridgeServer:
    def __init__(self, host: str = "127.0.0.1", port: int = 0, types: dict | None = None) -> None:
        self.types = TYPES if types is None else types  # the message types this server can load
        self.received: list[dict] = []
        self.topics: dict[str, str] = {}  # topic -> type, as the ROS graph knows it
        self._ros_callbacks: dict[str, list] = {}
        self._services: dict[str, tuple[str, object]] = {}  # name -> (type, handler)
        self._latched: dict[str, dict] = {}
        self._clients: list[_Client] = []
        self._cond = threading.Condition()
        self._loop = asyncio.new_event_loop()
        self._ready = threading.Event()
        self._refuse = False
        self._host, self._port = host, port
        self._thread = threading.Thread(target=self._run, name="rosbridge-server", daemon=True)
        self._thread.start()
        if not self._ready.wait(5.0):
            raise RuntimeError("rosbridge server did not start")

    # ------------------------------------------------------------ ROS side
    def ros_advertise(self, topic: str, kind: str) -> None:
        self.topics.setdefault(topic, kind)

    def ros_subscribe(self, topic: str, kind: str, callback) -> None:
        """``callback(msg)`` for every message published on ``topic`` (in the server's thread)."""
        self.topics.setdefault(topic, kind)
        self._ros_callbacks.setdefault(topic, []).append(callback)

    def ros_service(self, name: str, kind: str, handler) -> None:
        """A service ``name`` of type ``kind``: ``handler(args) -> values`` (in the server's thread)."""
        self._services[name] = (kind, handler)

    def ros_publish(self, topic: str, msg: dict, latch: bool = False) -> None:
        """Publish from the ROS side (any thread): to every client subscribed to ``topic``."""
        if latch:
            self._latched[topic] = msg
        self._loop.call_soon_threadsafe(self._deliver, topic, msg, None)

    # ------------------------------------------------------------ server thread
    def _run(self) -> None:
        asyncio.set_event_loop(self._loop)
        self._loop.run_until_complete(self._main())

    async def _main(self) -> None:
        self._stop = asyncio.Event()
        async with serve(self._handle, self._host, self._port) as server:
            self.port = server.sockets[0].getsockname()[1]
            self._ready.set()
            await self._stop.wait()

    async def _handle(self, ws) -> None:
        if self._refuse:
            await ws.close()
            return
        client = _Client(ws)
        self._clients.append(client)
        sender = asyncio.ensure_future(self._send_queued(client))
        try:
            async for raw in ws:
                try:
                    msg = json.loads(raw)
                except ValueError:
                    self._status(client, "error", f"Received a message that is not JSON: {raw[:80]!r}")
                    continue
                with self._cond:
                    self.received.append(msg)
                    self._cond.notify_all()
                self._react(client, msg)
        except Exception:  # a dropped connection ends the handler
            pass
        finally:
            sender.cancel()
            if client in self._clients:
                self._clients.remove(client)

    def _status(self, client: _Client, level: str, text: str, op_id=None) -> None:
        if LEVELS[level] < client.level:
            return
        out = {"op": "status", "level": level, "msg": text}
        if op_id is not None:
            out["id"] = op_id
        self._send(client, out)

    def _send(self, client: _Client, out: dict) -> None:
        client.outbox.append(out)
        client.wakeup.set()

    @staticmethod
    async def _send_now(client: _Client, out: dict) -> None:
        try:
            await client.ws.send(json.dumps(out))
        except Exception:  # that client is gone
            pass

    async def _send_queued(self, client: _Client) -> None:
        """Everything in the order it was produced; a subscription's entry sends its queue's oldest message."""
        while True:
            await client.wakeup.wait()
            client.wakeup.clear()
            while client.outbox:
                entry = client.outbox.popleft()
                if isinstance(entry, _Subscription):
                    if not entry.queue:
                        continue  # its message was dropped (queue_length) and a newer one already went
                    entry = {"op": "publish", "topic": entry.topic, "msg": entry.queue.popleft()}
                await self._send_now(client, entry)

    def _deliver(self, topic: str, msg: dict, origin: _Client | None) -> None:
        if origin is not None:
            for callback in self._ros_callbacks.get(topic, ()):
                callback(msg)
        for client in self._clients:
            for sub in client.subscriptions.get(topic, {}).values():
                sub.queue.append(msg)
                client.outbox.append(sub)
                client.wakeup.set()

    def _react(self, client: _Client, msg: dict) -> None:
        op, op_id = msg.get("op"), msg.get("id")
        if op is None:
            self._status(client, "error", f"Received a message without an op: {json.dumps(msg)[:80]}", op_id)
            return
        handler = getattr(self, f"_op_{op}", None)
        if handler is None:
            self._status(client, "error", f"Unknown operation: {op}", op_id)
            return
        try:
            handler(client, msg, op_id)
        except Exception as exc:  # as rosbridge's protocol.incoming: an operation that raises is an error status
            self._status(client, "error", f"{op}: {type(exc).__name__}: {exc}", op_id)

    def _op_set_level(self, client: _Client, msg: dict, op_id) -> None:
        if msg.get("level") in LEVELS:
            client.level = LEVELS[msg["level"]]

    def _op_advertise(self, client: _Client, msg: dict, op_id) -> None:
        topic, kind = msg.get("topic"), msg.get("type")
        if not isinstance(topic, str) or not isinstance(kind, str):
            self._status(client, "error", "advertise: needs a topic and a type", op_id)
        elif kind not in self.types:
            self._status(client, "error", f"advertise: Unable to load the manifest for message type {kind}", op_id)
        elif self.topics.get(topic, kind) != kind:
            self._status(client, "error", f"advertise: {topic} already exists with type {self.topics[topic]}, "
                                          f"not {kind}", op_id)
        else:
            self.topics[topic] = kind
            client.advertised.add(topic)
            self._status(client, "info", f"advertise: {topic} ({kind})", op_id)

    def _op_unadvertise(self, client: _Client, msg: dict, op_id) -> None:
        topic = msg.get("topic")
        if topic not in client.advertised:
            self._status(client, "warning", f"unadvertise: {topic} is not advertised by this client", op_id)
        client.advertised.discard(topic)

    def _op_publish(self, client: _Client, msg: dict, op_id) -> None:
        topic = msg.get("topic")
        kind = self.topics.get(topic)
        if kind is None:
            self._status(client, "error", f"publish: topic {topic} does not exist", op_id)
            return
        errors, warnings, full = conform(kind, msg.get("msg", {}))
        if errors:
            self._status(client, "error", f"publish: the message does not conform to {kind}: {'; '.join(errors)}",
                         op_id)
            return
        for warning in warnings:
            self._status(client, "warning", f"publish: {warning}", op_id)
        if msg.get("latch"):
            self._latched[topic] = full
        self._deliver(topic, full, client)

    def _op_subscribe(self, client: _Client, msg: dict, op_id) -> None:
        topic, kind = msg.get("topic"), msg.get("type")
        known = self.topics.get(topic)
        if kind is None and known is None:
            self._status(client, "error", f"subscribe: cannot infer the type of {topic}: it does not exist", op_id)
            return
        if kind is not None and kind not in self.types:
            self._status(client, "error", f"subscribe: Unable to load the manifest for message type {kind}", op_id)
            return
        if kind is not None and known is not None and kind != known:
            self._status(client, "error", f"subscribe: {topic} has type {known}, not {kind}", op_id)
            return
        self.topics.setdefault(topic, kind)
        length = msg.get("queue_length") or 0
        queue = collections.deque(maxlen=length if length > 0 else None)
        sub = client.subscriptions.setdefault(topic, {})[op_id] = _Subscription(op_id, topic, queue)
        if topic in self._latched:
            queue.append(self._latched[topic])
            client.outbox.append(sub)
            client.wakeup.set()

    def _op_unsubscribe(self, client: _Client, msg: dict, op_id) -> None:
        subs = client.subscriptions.get(msg.get("topic"), {})
        for sub in list(subs.values()) if op_id is None else [subs.get(op_id)]:
            if sub is not None:
                sub.queue.clear()  # nothing more of it goes out
                subs.pop(sub.id, None)

    def _op_call_service(self, client: _Client, msg: dict, op_id) -> None:
        service = msg.get("service")
        out = {"op": "service_response", "service": service}
        if op_id is not None:
            out["id"] = op_id
        if service in self._services:
            _, handler = self._services[service]
            out.update(values=handler(msg.get("args") or {}), result=True)
        else:
            self._status(client, "error", f"call_service: service {service} does not exist", op_id)
            out.update(values={}, result=False)
        # after what the ROS side published from other threads until now (call_soon_threadsafe before this)
        self._loop.call_soon(self._send, client, out)

    # ------------------------------------------------------------ control
    async def _drop_all(self) -> None:
        self._refuse = True
        for client in list(self._clients):
            client.ws.transport.abort()

    def drop(self) -> None:
        """Cut every connection now and refuse new ones (a cable pulled)."""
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
