"""The live view's web server: one page, its files, server-sent events and a command endpoint.

Standard library only (``http.server``): every request gets its own thread,
an event stream holds one thread per browser. Events go to each browser
through its own bounded queue: when a browser reads slowly (or not at all)
its oldest undelivered frames are dropped, so nothing the run does ever waits
on a browser. Every frame carries the whole state, so a dropped one costs
nothing but its moment.

Routes (the page uses them; they are also there for ``curl``):

``GET /``                 the page (``static/index.html``; ``/static/NAME`` for its script and style)
``GET /events``           ``text/event-stream``: ``tree`` once, then ``frame`` events, ``end`` at the run's end
``GET /state``            the latest frame as JSON
``GET /image/NAME?v=N``   a PNG or JPEG the frames refer to (height map, light images, colour bar)
``GET /value?key=KEY``    one blackboard value in full (JSON)
``GET /console?since=N``  the console lines after line N
``POST /command``         ``{"line": "step 5"}``: a debugger or replay command (JSON body, same origin only)

Commands are accepted only from the page's own origin (a JSON body and a
matching ``Origin``), and a loopback server answers only to loopback host
names, so another web site open in the same browser cannot drive the robot.
"""

from __future__ import annotations

import ipaddress
import json
import queue
import socket
import threading
import time
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any, Protocol
from urllib.parse import parse_qs, urlsplit

from ..errors import UsageError

DEFAULT_HOST = "127.0.0.1"
CLIENT_QUEUE = 4  # events waiting for one browser; beyond that its oldest are dropped
HEARTBEAT = 2.0  # s between keep-alive comments on an idle event stream (finds closed browsers)
STATIC = {"index.html": "text/html; charset=utf-8", "app.js": "text/javascript; charset=utf-8",
          "style.css": "text/css; charset=utf-8"}
LOOPBACK_NAMES = {"localhost", "127.0.0.1", "::1"}
MAX_BODY = 64 * 1024


class App(Protocol):
    """What the server asks of the live view."""

    def tree_event(self) -> str: ...
    def latest_frame(self) -> str | None: ...
    def image(self, name: str) -> tuple[bytes, str] | None: ...
    def value(self, key: str) -> Any: ...
    def console_since(self, n: int) -> dict: ...
    def command(self, line: str) -> tuple[int, dict]: ...


def parse_address(text: str) -> tuple[str, int]:
    """``PORT``, ``HOST:PORT`` or ``[IPv6]:PORT`` -> (host, port); the host defaults to 127.0.0.1.

    UsageError for anything else. Port 0 lets the system pick a free port.
    """
    text = str(text).strip()
    host, sep, port = text.rpartition(":")
    if not sep:
        host, port = DEFAULT_HOST, text
    if host.startswith("[") and host.endswith("]"):
        host = host[1:-1]
    if not host or (":" in host and not _is_ip(host)):
        raise UsageError(f"--serve {text}: give [HOST:]PORT, e.g. 8080, 127.0.0.1:8080 or [::1]:8080")
    try:
        number = int(port)
    except ValueError:
        number = -1
    if not 0 <= number <= 65535:
        raise UsageError(f"--serve {text}: the port must be a number from 0 to 65535")
    return host, number


def _is_ip(host: str) -> bool:
    try:
        ipaddress.ip_address(host)
        return True
    except ValueError:
        return False


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class _Client:
    """One browser's event stream: a bounded queue that drops the oldest event when full."""

    def __init__(self) -> None:
        self.queue: queue.Queue[bytes | None] = queue.Queue(CLIENT_QUEUE)
        self.dropped = 0
        self.cpu = 0.0  # CPU seconds its thread has taken

    def put(self, item: bytes | None) -> None:
        while True:
            try:
                self.queue.put_nowait(item)
                return
            except queue.Full:
                try:
                    self.queue.get_nowait()
                    self.dropped += 1
                except queue.Empty:
                    pass


class _HTTPServer(ThreadingHTTPServer):
    daemon_threads = True
    allow_reuse_address = True
    request_queue_size = 16


class _HTTPServer6(_HTTPServer):
    address_family = socket.AF_INET6


class LiveServer:
    """Serves the page for ``app`` on ``host:port`` (bound at construction: a busy port fails at once)."""

    def __init__(self, host: str, port: int, app: App):
        self.app = app
        self.host = host
        self.loopback = is_loopback(host)
        self._clients: set[_Client] = set()
        self._lock = threading.Lock()
        self._cpu_done = 0.0  # CPU seconds of requests and event streams that have ended
        self.closing = threading.Event()
        cls = _HTTPServer6 if ":" in host else _HTTPServer
        try:
            self._httpd = cls((host, port), _handler(self))
        except OSError as e:
            raise UsageError(f"--serve {host}:{port}: cannot serve the live view there: {e.strerror or e}") from None
        self.port = self._httpd.server_address[1]
        self._thread: threading.Thread | None = None

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        if host in ("0.0.0.0", "[::]"):
            host = socket.gethostname()
        return f"http://{host}:{self.port}/"

    def start(self) -> None:
        self._thread = threading.Thread(target=self._httpd.serve_forever, kwargs={"poll_interval": 0.2},
                                        name="live-view-server", daemon=True)
        self._thread.start()

    @property
    def cpu_seconds(self) -> float:
        """CPU time the server's threads have taken so far (for bench/live.py)."""
        with self._lock:
            return self._cpu_done + sum(c.cpu for c in self._clients)

    def account(self, seconds: float) -> None:
        with self._lock:
            self._cpu_done += seconds

    @property
    def clients(self) -> int:
        with self._lock:
            return len(self._clients)

    def broadcast(self, event: str, data: str) -> None:
        """Queue one event for every connected browser (never blocks)."""
        item = f"event: {event}\ndata: {data}\n\n".encode()  # encoded once for every browser
        with self._lock:
            clients = list(self._clients)
        for c in clients:
            c.put(item)

    def drain(self, timeout: float) -> None:
        """Wait up to ``timeout`` s for every browser's queue to empty (the last frame delivered)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self._lock:
                if all(c.queue.empty() for c in self._clients):
                    return
            time.sleep(0.02)

    def close(self) -> None:
        """End every event stream and stop serving."""
        self.closing.set()
        with self._lock:
            clients = list(self._clients)
        for c in clients:
            c.put(None)
        self._httpd.shutdown()
        self._httpd.server_close()

    # ------------------------------------------------------------ used by the handler
    def add(self) -> _Client:
        c = _Client()
        with self._lock:
            self._clients.add(c)
        return c

    def remove(self, c: _Client) -> None:
        with self._lock:
            self._clients.discard(c)
            self._cpu_done += c.cpu

    def host_allowed(self, header: str | None) -> bool:
        """A loopback server answers only to loopback names (no DNS rebinding); another to any."""
        if not self.loopback:
            return True
        if not header:
            return False
        name = urlsplit("//" + header).hostname or ""
        return name in LOOPBACK_NAMES or name == self.host


def _handler(server: LiveServer) -> type[BaseHTTPRequestHandler]:
    class Handler(BaseHTTPRequestHandler):
        protocol_version = "HTTP/1.1"
        server_version = "ironing-live"

        def log_message(self, format: str, *args) -> None:  # the run's console is not for HTTP lines
            pass

        # ---------------------------------------------------- replies
        def _send(self, status: int, body: bytes, ctype: str, cache: str = "no-store") -> None:
            self.send_response(status)
            self.send_header("Content-Type", ctype)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", cache)
            self.send_header("X-Content-Type-Options", "nosniff")
            self.end_headers()
            if self.command != "HEAD":
                self.wfile.write(body)

        def _json(self, status: int, data: Any) -> None:
            self._send(status, json.dumps(data, separators=(",", ":")).encode(), "application/json")

        def _error(self, status: int, message: str) -> None:
            self._json(status, {"error": message})

        # ---------------------------------------------------- GET
        def do_GET(self) -> None:  # noqa: N802 (http.server's names)
            started = time.thread_time()
            try:
                self._get()
            finally:
                if urlsplit(self.path).path != "/events":  # an event stream accounts for itself
                    server.account(time.thread_time() - started)

        def _get(self) -> None:
            if not server.host_allowed(self.headers.get("Host")):
                return self._error(HTTPStatus.FORBIDDEN, "unknown host name")
            url = urlsplit(self.path)
            query = parse_qs(url.query)
            path = url.path
            try:
                if path in ("/", "/index.html"):
                    return self._static("index.html")
                if path.startswith("/static/"):
                    return self._static(path[len("/static/"):])
                if path == "/events":
                    return self._events()
                if path == "/state":
                    frame = server.app.latest_frame()
                    return self._send(200, (frame or "null").encode(), "application/json")
                if path.startswith("/image/"):
                    found = server.app.image(path[len("/image/"):])
                    if found is None:
                        return self._error(HTTPStatus.NOT_FOUND, "no such image (yet)")
                    return self._send(200, found[0], found[1], cache="max-age=600")
                if path == "/value":
                    key = (query.get("key") or [""])[0]
                    return self._send(200, json.dumps(server.app.value(key)).encode(), "application/json")
                if path == "/console":
                    try:
                        since = int((query.get("since") or ["0"])[0])
                    except ValueError:
                        since = 0
                    return self._json(200, server.app.console_since(since))
                return self._error(HTTPStatus.NOT_FOUND, f"no page {path}")
            except (BrokenPipeError, ConnectionResetError):
                pass

        do_HEAD = do_GET

        def _static(self, name: str) -> None:
            if name not in STATIC:
                return self._error(HTTPStatus.NOT_FOUND, f"no file {name}")
            body = resources.files(__package__).joinpath("static", name).read_bytes()
            self._send(200, body, STATIC[name], cache="no-cache")

        def _events(self) -> None:
            client = server.add()
            started = time.thread_time()
            try:
                self.send_response(200)
                self.send_header("Content-Type", "text/event-stream")
                self.send_header("Cache-Control", "no-store")
                self.send_header("Connection", "close")
                self.end_headers()
                self.close_connection = True
                first = f"event: tree\ndata: {server.app.tree_event()}\n\n"
                frame = server.app.latest_frame()
                if frame is not None:
                    first += f"event: frame\ndata: {frame}\n\n"
                self.wfile.write(first.encode())
                self.wfile.flush()
                while not server.closing.is_set():
                    try:
                        item = client.queue.get(timeout=HEARTBEAT)
                    except queue.Empty:
                        item = b": keep-alive\n\n"
                    if item is None:
                        break
                    self.wfile.write(item)
                    self.wfile.flush()
                    client.cpu = time.thread_time() - started
            except (BrokenPipeError, ConnectionResetError, TimeoutError, OSError):
                pass  # the browser went away
            finally:
                server.remove(client)

        # ---------------------------------------------------- POST
        def do_POST(self) -> None:  # noqa: N802
            if not server.host_allowed(self.headers.get("Host")):
                return self._error(HTTPStatus.FORBIDDEN, "unknown host name")
            if urlsplit(self.path).path != "/command":
                return self._error(HTTPStatus.NOT_FOUND, "POST goes to /command")
            origin = self.headers.get("Origin")
            if origin is not None and urlsplit(origin).netloc != self.headers.get("Host"):
                return self._error(HTTPStatus.FORBIDDEN, "commands come from the live view's own page")
            if (self.headers.get("Content-Type") or "").split(";")[0].strip() != "application/json":
                return self._error(HTTPStatus.UNSUPPORTED_MEDIA_TYPE, 'send {"line": "..."} as application/json')
            try:
                length = int(self.headers.get("Content-Length") or 0)
            except ValueError:
                length = -1
            if not 0 < length <= MAX_BODY:
                return self._error(HTTPStatus.BAD_REQUEST, "a command is a small JSON body")
            try:
                body = json.loads(self.rfile.read(length))
                line = body["line"]
                if not isinstance(line, str):
                    raise TypeError
            except (ValueError, KeyError, TypeError):
                return self._error(HTTPStatus.BAD_REQUEST, 'send {"line": "COMMAND"}')
            status, reply = server.app.command(line)
            self._json(status, reply)

    return Handler
