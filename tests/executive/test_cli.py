"""The ``ironing`` commands as a user runs them: exit codes, one-line errors, no tracebacks."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import jsonschema
import yaml

from executive.cli import main
from executive.registry import BUILTIN
from executive.treeschema import SCHEMA_PATH, render

ROOT = Path(__file__).resolve().parents[2]


def ironing(*args, stdin: str | None = None, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "executive.cli", *map(str, args)], cwd=ROOT, input=stdin,
                          capture_output=True, text=True, timeout=60, **kw)


def test_validate_reports_every_problem_and_exits_2(tree_file, capsys):
    bad = tree_file("""
trees:
  main:
    root:
      type: sequence
      memory: true
      children:
        - {type: Wiat}
        - {type: Wait, name: w, ports: {seconds: soon}}
""")
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == [f"{bad}:8:12: trees.main.root.children[0].type: unknown node type 'Wiat'; did you mean Wait?",
                   f"{bad}:9:41: trees.main.root.children[1].ports.seconds: 'seconds' takes a float, got str 'soon'",
                   "2 problems"]
    assert main(["validate", "trees/demo.yaml"]) == 0
    assert "trees/demo.yaml: ok (4 trees, main: main)" in capsys.readouterr().out


def test_run_refuses_an_invalid_tree_and_a_missing_file(tree_file, capsys):
    bad = tree_file("trees:\n  main:\n    root: {type: Nope}\n")
    assert main(["run", str(bad), "--fast", "--hardware", "none"]) == 2
    assert capsys.readouterr().err.startswith(f"{bad}:4:12: trees.main.root.type: unknown node type 'Nope'")
    assert main(["run", "no/such/tree.yaml", "--fast"]) == 2
    assert capsys.readouterr().err.strip() == "no/such/tree.yaml: no such file"
    assert main(["run", "trees/demo.yaml", "--fast", "--hardware", "no_such_profile"]) == 2
    assert "no_such_profile.yaml: no hardware profile named 'no_such_profile' (trees/hardware has: " \
        in capsys.readouterr().err


def test_run_demo_as_the_readme_does(tmp_path):
    done = ironing("run", "trees/demo.yaml", "--fast", "--log", tmp_path / "log.jsonl")
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[-2].startswith("main: SUCCESS after 39 tick(s), 3.80 s sim time")
    assert lines[-1] == f"  tick log: {tmp_path / 'log.jsonl'}"
    assert (tmp_path / "log.jsonl").exists() and done.stderr == ""


def test_exit_code_1_on_failure_and_on_max_ticks(tree_file, capsys):
    failing = tree_file("trees:\n  main:\n    root: {type: Fail, ports: {message: nope}}\n")
    assert main(["run", str(failing), "--fast", "--hardware", "none"]) == 1
    assert main(["run", "trees/demo.yaml", "--fast", "--max-ticks", "5"]) == 1
    assert "main: MAX_TICKS after 5 tick(s)" in capsys.readouterr().out


def test_debug_from_a_pipe():
    done = ironing("debug", "trees/demo.yaml", "--fast",
                   stdin="break main/iteration/scan/capture_all/capture\ncontinue\nbb /main/iteration/scan\nquit\n")
    assert done.returncode == 1, done.stderr  # quit before the end
    out = done.stdout
    assert "(ironing) continue\n" in out
    assert "breakpoint 1: before main/iteration/scan/capture_all/capture (tick 13, t=1.20)" in out
    assert "/main/iteration/scan/homed = true" in out
    assert "halted the tree" in out and "main: QUIT after 12 tick(s)" in out


def test_replay_at_a_tick(tmp_path):
    log = tmp_path / "log.jsonl"
    assert ironing("run", "trees/demo.yaml", "--fast", "--log", log).returncode == 0
    done = ironing("replay", log, "--tick", 11, stdin="why\n")
    assert done.returncode == 0, done.stderr
    assert "replay of trees/demo.yaml: 39 record(s), SUCCESS after 39 tick(s)" in done.stdout
    assert "at tick 11 (t=1.00, root RUNNING)" in done.stdout
    assert "[✕] main/iteration/scan/home/slow_home  Wait: timed out after 1 s" in done.stdout
    assert "[*] main/iteration/scan/home/quick_home  Wait: 0.20 s left" in done.stdout
    assert "main/iteration/scan/home/quick_home [Wait] RUNNING: 0.20 s left" in done.stdout
    bad = ironing("replay", log, "--tick", 500)
    assert bad.returncode == 2 and "no tick 500 in the log (ticks 1..39)" in bad.stderr
    (tmp_path / "junk.jsonl").write_text("not json\n{}\n")
    junk = ironing("replay", tmp_path / "junk.jsonl")
    assert junk.returncode == 2 and junk.stderr.startswith(f"{tmp_path / 'junk.jsonl'}:1:1: not a tick log line")
    assert "Traceback" not in junk.stderr + bad.stderr


def test_nodes_lists_types_with_their_ports(capsys):
    assert main(["nodes"]) == 0
    out = capsys.readouterr().out
    assert "Wait  Stay RUNNING for a number of seconds on the executive's clock, then SUCCESS." in out
    assert "    seconds (param, float, default 1.0): how long to wait, s (>= 0)" in out
    assert "sequence  Tick children in order" in out and "timeout: SECONDS" in out
    assert main(["nodes", "Nope"]) == 2
    capsys.readouterr()
    assert main(["nodes", "--tree", "trees/demo.yaml"]) == 0
    assert "Scan  Home the mount (once per instance), then capture and light in parallel.  [trees/demo.yaml:73]\n" \
           "    frames (in, int, default 3): frames to fuse\n" in capsys.readouterr().out


def test_sigterm_halts_a_real_time_run(tree_file, tmp_path):
    """A wall-clock run (no --fast) halts on SIGTERM: terminate(INVALID) runs and the exit code is 143."""
    tree = tree_file(f"""
trees:
  main:
    root:
      type: sequence
      memory: true
      children:
        - {{type: Log, name: started, ports: {{message: started}}}}
        - {{type: Wait, name: forever, ports: {{seconds: 3600}}, on_halted: {{set: {{halted: true}}}}}}
""")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}  # the runner flushes by itself
    proc = subprocess.Popen([sys.executable, "-m", "executive.cli", "run", str(tree), "--hardware", "none",
                             "--rate", "50", "--log", str(tmp_path / "log.jsonl")],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    for line in proc.stdout:  # wait until the tree is running
        if "main/forever: INVALID -> RUNNING" in line:
            break
    proc.send_signal(signal.SIGTERM)
    rest, err = proc.communicate(timeout=30)
    assert proc.returncode == 143, err
    assert "main/forever: RUNNING -> INVALID (halted)" in rest and "main: INTERRUPTED" in rest
    records = [json.loads(line) for line in (tmp_path / "log.jsonl").read_text().splitlines()]
    assert records[-2]["type"] == "halt"
    assert {"key": "/halted", "by": "main/forever@hooks", "op": "INITIALISED", "new": True} \
        in records[-2]["writes"]
    assert records[-1]["outcome"] == "INTERRUPTED"


def test_json_schema_accepts_the_demo_and_rejects_mistakes():
    schema = json.loads(SCHEMA_PATH.read_text())
    assert SCHEMA_PATH.read_text() == render([])  # the shipped file is up to date (control types only)
    full = json.loads(render(list(BUILTIN)))
    assert "Wait" in full["$defs"]["node"]["properties"]["type"]["anyOf"][0]["enum"]
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    demo = yaml.safe_load((ROOT / "trees" / "demo.yaml").read_text())
    assert list(validator.iter_errors(demo)) == []
    bad = {"format": "ironing-tree/1", "trees": {"main": {"root": {"type": "sequence", "children": [
        {"type": "Wait", "retry": 0}]}}}}
    messages = [e.message for e in validator.iter_errors(bad)]
    assert "'memory' is a required property" in messages and "0 is less than the minimum of 1" in messages
    nodes = {"format": "ironing-tree/1", "trees": {"main": {"root": {"type": "Retry", "attempts": 2, "child": {
        "type": "timeout", "seconds": 1.5, "child": {"type": "Wait"}}}}}}
    assert list(validator.iter_errors(nodes)) == []
    nodes["trees"]["main"]["root"].pop("attempts")
    assert [e.message for e in validator.iter_errors(nodes)] == ["'attempts' is a required property"]


def test_replay_refuses_malformed_logs(tmp_path, capsys):
    header = '{"type":"header","format":"ironing-ticklog/1","nodes":[{"path":"main","name":"main",' \
             '"class":"behaviour","parent":null}]}'
    cases = {
        "bad_record": (header + '\n{"type":"tick","tick":1,"time":0,"status":"RUNNING","changes":[{"path":"x"}],'
                       '"writes":[]}\n', ":2:1: malformed tick record: changes/0: "),
        "bad_header": ('{"type":"header","format":"ironing-ticklog/1","nodes":[]}\n', ":1:1: malformed header"),
        "cyclic_header": (header.replace("null", "\"main\""), ":1:1: malformed header: nodes: the root comes first"),
        "not_a_log": ('{"type":"tick"}\n', ":1:1: not a tick log: the first line is not"),
        "empty": ("", ": empty tick log"),
    }
    for name, (text, expected) in cases.items():
        path = tmp_path / f"{name}.jsonl"
        path.write_text(text)
        assert main(["replay", str(path)]) == 2, name
        assert capsys.readouterr().err.strip().startswith(f"{path}{expected}"), name


def _interruptible() -> None:
    # a test runner's worker may ignore SIGINT, and an ignored signal stays ignored in its children (as in a
    # shell's background job): give the debugger the terminal user's default
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_at_the_debugger_prompt_halts_and_exits_130():
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    proc = subprocess.Popen([sys.executable, "-m", "executive.cli", "debug", "trees/demo.yaml", "--fast"],
                            cwd=ROOT, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env, preexec_fn=_interruptible)
    deadline = threading.Timer(180, proc.kill)  # whatever goes wrong, the test ends (imports included)
    deadline.start()
    proc.stdin.write("step 2\ntree\n")
    proc.stdin.flush()
    for line in proc.stdout:  # `tree` has answered with its legend: the debugger goes back to its input
        if line.lstrip().startswith("[*] running"):
            break

    def interrupt() -> None:
        # a SIGINT while a command still runs stops that command only (the debugger's rule); one at the idle
        # input ends the session: so again every 3 s, as a user would press Ctrl-C again, and a kill at 30 s
        for _ in range(10):
            if proc.poll() is not None:
                return
            proc.send_signal(signal.SIGINT)
            if stopped.wait(3.0):
                return
        proc.kill()

    stopped = threading.Event()
    presser = threading.Thread(target=interrupt)
    presser.start()
    try:  # stdin stays open (closing it could read as `quit`); stdout read to its end (never a full pipe)
        rest, err = proc.stdout.read(), proc.stderr.read()
        proc.wait()
    finally:
        stopped.set()
        presser.join()
        deadline.cancel()
    assert proc.returncode == 130, f"{rest[-2000:]}\n{err}"
    assert "main/iteration/scan/home/slow_home: RUNNING -> INVALID (halted)" in rest
    assert "main: INTERRUPTED after 2 tick(s)" in rest and "Traceback" not in err
