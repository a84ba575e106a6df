"""``--serve`` and ``--record`` through the ``ironing`` command (subprocesses, trees/demo.yaml)."""

from __future__ import annotations

import io
import json
import re
import subprocess
import sys
import time
import urllib.request

from executive.runner import run_tree

from .conftest import ROOT

DEMO = ROOT / "trees" / "demo.yaml"


def start(*args, stdin=subprocess.DEVNULL) -> tuple[subprocess.Popen, str]:
    """Start ``ironing ARGS`` and return it with the live view's URL (read from its stderr)."""
    proc = subprocess.Popen([sys.executable, "-m", "executive.cli", *map(str, args)], cwd=ROOT, stdin=stdin,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stderr.readline()
    match = re.match(r"live view: (http://127\.0\.0\.1:\d+/)$", line.strip())
    if match is None:
        proc.kill()
        raise AssertionError(f"no live view line, got {line!r}: {proc.communicate()}")
    return proc, match.group(1)


def get(url: str):
    with urllib.request.urlopen(url, timeout=10) as r:
        return json.loads(r.read())


def post(url: str, line: str) -> dict:
    req = urllib.request.Request(url + "command", data=json.dumps({"line": line}).encode(),
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=10) as r:
        return json.loads(r.read())


def wait_for(url: str, check, timeout: float = 60.0) -> dict:
    deadline = time.monotonic() + timeout
    while True:
        frame = get(url + "state")
        if frame is not None and check(frame):
            return frame
        assert time.monotonic() < deadline, f"the page never showed it; last frame: {frame}"
        time.sleep(0.05)


def test_replay_serves_a_tick_log_until_quit(tmp_path):
    run_tree(DEMO, fast=True, out=io.StringIO(), log_path=tmp_path / "ticks.jsonl")
    proc, url = start("replay", tmp_path / "ticks.jsonl", "--serve", "127.0.0.1:0")
    try:
        wait_for(url, lambda f: f["state"] == "paused" and f["replay"]["index"] == -1)
        assert post(url, "goto 12") == {"queued": "goto 12", "busy": False}
        frame = wait_for(url, lambda f: f["replay"]["index"] == 12)
        assert frame["tick"] == 13 and frame["statuses"]["main/init"] == "SUCCESS"
        post(url, "quit")
        out, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    assert "the browser at" in out  # stdin ended at once; the browser drove the replay


def test_debug_serves_the_session_after_the_script_ends():
    proc, url = start("debug", DEMO, "--fast", "--serve", "127.0.0.1:0", stdin=subprocess.PIPE)
    try:
        proc.stdin.write("break main/iteration/scan/capture_all/capture\ncontinue\n")
        proc.stdin.close()
        frame = wait_for(url, lambda f: (f.get("debug") or {}).get("stopped_at") is not None)
        assert frame["debug"]["stopped_at"] == {"when": "pre", "path": "main/iteration/scan/capture_all/capture"}
        assert frame["debug"]["breakpoints"] == [{"id": 1, "path": "main/iteration/scan/capture_all/capture",
                                                  "when": "pre", "on": None}]
        post(url, "continue")
        post(url, "quit")
        proc.wait(30)
        out, err = proc.stdout.read(), proc.stderr.read()
    finally:
        proc.kill()
    assert proc.returncode == 1, err  # quit before the tree's end
    assert "(ironing) continue" in out and "the browser at" in out


def test_run_serves_and_records(tmp_path):
    from mcap.reader import make_reader

    proc, url = start("run", DEMO, "--fast", "--serve", "127.0.0.1:0", "--record", tmp_path / "run.mcap")
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    with open(tmp_path / "run.mcap", "rb") as f:
        summary = make_reader(f).get_summary()
    topics = {c.topic for c in summary.channels.values()}
    assert {"/tree", "/log"} <= topics and summary.statistics.message_count > 39


def test_a_bad_address_is_a_usage_error():
    proc = subprocess.run([sys.executable, "-m", "executive.cli", "run", str(DEMO), "--serve", "host:port"],
                          cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "--serve host:port: the port must be a number" in proc.stderr
    assert "Traceback" not in proc.stderr
