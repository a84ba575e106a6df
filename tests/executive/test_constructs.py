"""Every construct of ironing-tree/1, run on the simulated clock."""

from __future__ import annotations

import io
from types import SimpleNamespace

import pytest
from py_trees.common import Status

from executive import conditions
from executive.runner import run_tree
from drivers.yamlsource import Locator


@pytest.fixture
def run(tree_file, none_profile):
    def go(text: str, **kw):
        kw.setdefault("hardware", none_profile)
        kw.setdefault("max_ticks", 500)
        out = io.StringIO()
        result = run_tree(tree_file(text), out=out, **kw)
        result.text = out.getvalue()
        return result
    return go


def main(children: str, memory: str = "true") -> str:
    body = "\n".join("        " + line for line in children.strip("\n").splitlines())
    return f"trees:\n  main:\n    root:\n      type: sequence\n      memory: {memory}\n      children:\n{body}\n"


def node(result, path):
    return result.tree.by_path[path].inner


def test_retry_runs_the_child_again_up_to_attempts(run):
    r = run(main("- {type: Recorder, name: flaky, ports: {ticks: 1, result: FAILURE}, retry: 3}"))
    assert (r.outcome, r.exit_code, r.ticks) == ("FAILURE", 1, 3)
    assert node(r, "main/flaky").calls.count("initialise") == 3
    r = run(main("- {type: FailTimes, name: flaky, ports: {times: 2}, retry: 3}"))
    assert r.outcome == "SUCCESS" and r.ticks == 3


def test_timeout_counts_sim_seconds_and_halts_the_child(run):
    r = run(main("- {type: Recorder, name: slow, timeout: 1.0}"), rate=4.0)
    assert r.outcome == "FAILURE"
    assert r.sim_time == pytest.approx(1.0) and r.ticks == 5  # ticks at 0, .25, .5, .75; times out at 1.0
    assert node(r, "main/slow").calls == ["initialise", "terminate(INVALID)"]
    assert "main/slow: RUNNING -> FAILURE: timed out after 1 s" in r.text
    r = run(main("- {type: Wait, name: quick, ports: {seconds: 0.5}, timeout: 1.0}"))
    assert r.outcome == "SUCCESS" and r.sim_time == pytest.approx(0.5)


def test_inverter(run):
    r = run(main("- {type: condition, check: {key: missing_key, op: exists}, inverter: true}"))
    assert r.outcome == "SUCCESS"
    r = run(main("- {type: Log, ports: {message: hi}, inverter: true}"))
    assert r.outcome == "FAILURE"


def test_repeat_and_until(run):
    count = '{type: Increment, name: count, ports: {value: "{n}", result: "{n}"}'
    r = run(main(f"- {count}, repeat: 3}}"))
    assert r.outcome == "SUCCESS" and r.blackboard["/n"] == 3 and r.ticks == 3
    r = run(main(f"- {count}, until: {{key: n, op: '>=', value: 4}}}}"))
    assert r.outcome == "SUCCESS" and r.blackboard["/n"] == 4
    r = run(main(f"- {count}, until: {{key: n, op: '>=', value: 4}}, repeat: 2}}"))
    assert r.outcome == "FAILURE" and r.blackboard["/n"] == 2
    r = run(main(f"- {count}, repeat: -1}}"), max_ticks=7)
    assert (r.outcome, r.exit_code, r.blackboard["/n"]) == ("MAX_TICKS", 1, 7)


def test_while_guard_halts_the_child_when_false(run):
    r = run(main("""
- {type: SetValue, name: go, ports: {value: true, key: "{go}"}}
- type: parallel
  name: both
  policy: all
  children:
    - {type: Recorder, name: worker, guard: {key: go, op: "==", value: true}}
    - type: sequence
      name: stopper
      memory: true
      children:
        - {type: Wait, ports: {seconds: 0.2}}
        - {type: SetValue, ports: {value: false, key: "{go}"}}
"""))
    assert r.outcome == "FAILURE"
    worker = node(r, "main/both/worker")
    assert worker.calls == ["initialise", "terminate(INVALID)"] and worker.ticked == 3


def test_skip_if_skips_without_running(run):
    r = run(main("""
- {type: SetValue, ports: {value: true, key: "{skip}"}}
- {type: Recorder, name: never, skip_if: {key: skip, op: truthy}}
"""))
    assert r.outcome == "SUCCESS" and node(r, "main/never").calls == []


def test_hooks(run):
    r = run(main("""
- {type: Log, name: ok, ports: {message: hi}, on_success: {set: {done: true, "@count": 1}, log: finished}}
- type: selector
  name: either
  memory: true
  children:
    - {type: Fail, on_failure: {set: {failed: "yes"}, unset: [done]}}
    - type: parallel
      name: race
      policy: one
      children:
        - {type: Wait, ports: {seconds: 0.2}}
        - {type: Recorder, name: loser, on_halted: {set: {halted: true}}}
"""))
    assert r.outcome == "SUCCESS"
    bb = r.blackboard
    assert bb["/count"] == 1 and bb["/failed"] == "yes" and "/done" not in bb and bb["/halted"] is True
    assert node(r, "main/either/race/loser").calls[-1] == "terminate(INVALID)"


def test_parallel_policies(run):
    two = """
  children:
    - {type: Wait, name: short, ports: {seconds: 0.1}}
    - {type: Wait, name: long, ports: {seconds: 0.5}}
"""
    r = run(main("- type: parallel\n  name: p\n  policy: all" + two))
    assert r.outcome == "SUCCESS" and r.sim_time == pytest.approx(0.5)
    r = run(main("- type: parallel\n  name: p\n  policy: one" + two))
    assert r.outcome == "SUCCESS" and r.sim_time == pytest.approx(0.1)
    r = run(main("- type: parallel\n  name: p\n  policy: selected\n  selected: [short]\n  synchronise: true" + two))
    assert r.outcome == "SUCCESS" and r.sim_time == pytest.approx(0.1)
    r = run(main("- type: parallel\n  name: p\n  policy: all\n  children:\n    - {type: Fail}\n    - {type: Recorder}"))
    assert r.outcome == "FAILURE"


def test_sequence_memory_flag(run):
    body = """
- {type: Recorder, name: first, ports: {ticks: 1}}
- {type: Wait, name: second, ports: {seconds: 0.3}}
"""
    with_memory = run(main(body, memory="true"))
    without = run(main(body, memory="false"))
    assert node(with_memory, "main/first").ticked == 1
    assert node(without, "main/first").ticked == 4  # re-ticked while the second runs


def test_subtree_scopes_and_remapping(run):
    r = run("""
trees:
  main:
    root:
      type: sequence
      memory: true
      children:
        - {type: SetValue, ports: {value: 5, key: "{x}"}}
        - {type: subtree, name: one, tree: Copy, ports: {src: "{x}", dst: "{y}"}}
        - {type: subtree, name: two, tree: Copy, ports: {src: 7, dst: "{z}"}}
  Copy:
    ports:
      src: {direction: in, type: int}
      dst: {direction: out, type: int}
      label: {direction: in, type: str, default: copy}
    root:
      type: sequence
      memory: true
      children:
        - {type: Reader, name: read, ports: {source: "{src}", copy: "{tmp}"}}
        - {type: Reader, name: write, ports: {source: "{tmp}", copy: "{dst}"}}
        - {type: Reader, name: shout, ports: {source: "{tmp}", copy: "{@last}"}}
""")
    bb = r.blackboard
    assert r.outcome == "SUCCESS"
    assert bb["/y"] == 5 and bb["/z"] == 7 and bb["/last"] == 7
    assert bb["/main/one/tmp"] == 5 and bb["/main/two/tmp"] == 7 and "/tmp" not in bb
    assert bb["/main/one/label"] == "copy"  # the declared default, written into the instance's scope
    assert set(r.tree.by_path) >= {"main/one/read", "main/two/write"}


def test_include_relative_to_the_including_file(run, tree_file):
    tree_file("""
trees:
  Greet:
    root: {type: Log, ports: {message: hello}}
""", "lib/greet.yaml")
    tree_file("""
include: [greet.yaml]
trees:
  Twice:
    root:
      type: sequence
      memory: true
      children:
        - {type: subtree, name: a, tree: Greet}
        - {type: subtree, name: b, tree: Greet}
""", "lib/twice.yaml")
    r = run("""
include: [lib/twice.yaml]
trees:
  main:
    root: {type: subtree, tree: Twice, name: ignored_for_root}
""".replace(", name: ignored_for_root", ""))
    assert r.outcome == "SUCCESS" and "main/b: INVALID -> SUCCESS: hello" in r.text


def test_skill_errors_fail_the_node_and_are_recorded(run):
    r = run(main("""
- type: selector
  name: try
  memory: true
  children:
    - {type: Raiser, name: bug, ports: {message: kaputt}}
    - {type: Reader, name: unset, ports: {source: "{nothing}"}}
"""))
    assert r.outcome == "FAILURE"
    assert [(e["path"], e["error"]) for e in r.errors] == [
        ("main/try/bug", "RuntimeError: kaputt"),
        ("main/try/unset", "PortError: main/try/unset: input 'source' reads /nothing, which is not set")]
    assert "main/try/bug: error in update: RuntimeError: kaputt" in r.text


# ------------------------------------------------------------------ conditions
def evaluate(spec, values):
    problems = []
    cond = conditions.parse(spec, (), Locator("t.yaml"), problems)
    assert not problems, problems

    def get(c):
        return values[c.key]
    return conditions.evaluate(cond, get)[0]


@pytest.mark.parametrize("spec, expected", [
    ({"key": "n", "op": "==", "value": 3}, True),
    ({"key": "n", "op": "!=", "value": 3}, False),
    ({"key": "n", "op": "<", "value": 4}, True),
    ({"key": "n", "op": ">=", "value": 4}, False),
    ({"key": "n", "op": "in", "value": [1, 3]}, True),
    ({"key": "n", "op": "not_in", "value": [1, 3]}, False),
    ({"key": "gone", "op": "exists"}, False),
    ({"key": "gone", "op": "missing"}, True),
    ({"key": "gone", "op": "==", "value": None}, False),
    ({"key": "s", "op": "truthy"}, True),
    ({"key": "zero", "op": "falsy"}, True),
    ({"key": "s", "op": "<", "value": 1}, False),  # cannot compare: false, not an exception
    ({"key": "obj.a.b", "op": "==", "value": 2}, True),
    ({"key": "obj.a.nope", "op": "exists"}, False),
    ({"all": [{"key": "n", "op": "==", "value": 3}, {"key": "s", "op": "==", "value": "x"}]}, True),
    ({"any": [{"key": "gone", "op": "exists"}, {"not": {"key": "n", "op": "==", "value": 1}}]}, True),
])
def test_condition_operators(spec, expected):
    values = {"n": 3, "s": "x", "zero": 0, "obj": SimpleNamespace(a={"b": 2})}
    assert evaluate(spec, values) is expected


def test_condition_on_the_root_scope_from_a_subtree(run):
    r = run("""
trees:
  main:
    root:
      type: sequence
      memory: true
      children:
        - {type: SetValue, ports: {value: 2, key: "{level}"}}
        - {type: subtree, name: inner, tree: Check}
  Check:
    root:
      type: selector
      memory: true
      children:
        - {type: condition, name: local, check: {key: level, op: exists}}
        - {type: condition, name: root, check: {key: "@level", op: "==", value: 2}}
""")
    assert r.outcome == "SUCCESS"
    assert r.tree.by_path["main/inner/local"].outer.status is Status.FAILURE


# ------------------------------------------------------------------ substitutions
def test_substitution_replaces_nodes_by_path_and_keeps_their_decorators(run):
    tree = main("""
- {type: Recorder, name: slow, ports: {ticks: -1}, timeout: 0.3}
- type: sequence
  name: grip
  memory: true
  children:
    - {type: Fail, name: close}
    - {type: Log, name: never, ports: {message: x}}
""")
    r = run(tree, substitutions={"main/grip/*": "Succeed", "main/slow": {"type": "Wait", "ports": {"seconds": 1.0}}})
    assert r.outcome == "FAILURE" and r.sim_time == pytest.approx(0.3)  # the timeout still applies
    assert "main/slow: RUNNING -> FAILURE: timed out after 0.3 s" in r.text
    assert r.tree.by_path["main/slow"].type == "Wait (substituted for Recorder)"
    r = run(tree, substitutions=["main/slow=Succeed", "main/grip/close=Succeed"])
    assert r.outcome == "SUCCESS" and r.ticks == 1


def test_substitution_errors(run, tree_file):
    from drivers.yamlsource import ConfigError

    tree = main("- {type: Log, name: hello, ports: {message: x}}")
    with pytest.raises(ConfigError, match="substitution 'main/helo' matches no node; did you mean main/hello"):
        run(tree, substitutions=["main/helo=Succeed"])
    rules = tree_file("""
format: ironing-substitutions/1
substitute:
  main/hello: Sucseed
  main/x: {type: Wait, ports: {secs: 1}}
""", "subs.yaml")
    with pytest.raises(ConfigError) as e:
        run(tree, substitutions=str(rules))
    assert [(p.line, p.message.split(";")[0]) for p in e.value.problems] == [
        (3, "unknown node type 'Sucseed'"), (4, "Wait has no port 'secs'")]
    with pytest.raises(ConfigError, match="expected PATTERN=TYPE"):
        run(tree, substitutions=["main/hello"])


def test_decorator_nodes(run):
    r = run(main("""
- type: retry
  name: again
  attempts: 3
  child:
    type: Timeout
    seconds: 0.2
    child: {type: Recorder, name: slow}
"""))
    assert r.outcome == "FAILURE" and r.sim_time == pytest.approx(0.8)  # 3 attempts of 0.2 s, a tick between
    assert node(r, "main/again/timeout/slow").calls.count("terminate(INVALID)") == 3
    assert "main/again/timeout: RUNNING -> FAILURE: timed out after 0.2 s" in r.text
    count = '{type: Increment, ports: {value: "{n}", result: "{n}"}}'
    r = run(main(f"- {{type: repeat, count: 4, child: {count}}}\n- {{type: inverter, child: {{type: Fail}}}}"))
    assert r.outcome == "SUCCESS" and r.blackboard["/n"] == 4


def test_decorator_node_errors(tree_file):
    from drivers.yamlsource import ConfigError
    from executive.loader import load_document

    path = tree_file(main("""
- {type: retry, name: a, child: {type: Fail}}
- {type: timeout, name: b, seconds: 0, child: {type: Fail}}
- {type: inverter, name: c, children: [{type: Fail}]}
- {type: repeat, name: d, count: 2}
"""))
    with pytest.raises(ConfigError) as e:
        load_document(path)
    assert [(p.line, p.message) for p in e.value.problems] == [
        (8, "a retry node needs attempts: a number of attempts >= 1"),
        (9, "a timeout node needs seconds: a number of seconds > 0, not 0"),
        (10, "an inverter node has one child: child: NODE"),
        (11, "a repeat node needs child: NODE")]


def test_conditions_with_list_values_in_a_tree(run):
    r = run(main("""
- {type: SetValue, ports: {value: 2, key: "{n}"}}
- {type: condition, name: listed, check: {key: n, op: in, value: [1, 2]}}
- {type: Log, ports: {message: ok}, skip_if: {key: n, op: not_in, value: [1, 2]}}
"""))
    assert r.outcome == "SUCCESS"
