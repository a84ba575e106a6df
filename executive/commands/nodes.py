"""``ironing nodes [NAME...]``: the node types a tree can use, with their ports and docs (all of it for a NAME)."""

from __future__ import annotations

import argparse
import difflib
import sys

CONTROL_DOCS = {
    "sequence": ("Tick children in order; FAILURE/RUNNING as soon as one is, SUCCESS when all succeed.",
                 ["memory (required, bool): true resumes the running child; false re-ticks earlier children",
                  "children (required): list of nodes"]),
    "selector": ("Tick children in order until one does not fail (alias: fallback); FAILURE when all fail.",
                 ["memory (required, bool): true resumes the running child; false re-checks earlier children",
                  "children (required): list of nodes"]),
    "parallel": ("Tick all children every tick; the policy decides when it succeeds; FAILURE when any fails.",
                 ["policy (required): all | one | selected",
                  "synchronise (bool, default false): do not re-tick children that already succeeded",
                  "selected (list of child names): for policy: selected",
                  "children (required): list of nodes"]),
    "subtree": ("An instance of another tree, with its own blackboard scope.",
                ["tree (required): the tree's name (this file or an included one)",
                 "ports: port -> value, \"{key}\" or \"{@key}\""]),
    "condition": ("SUCCESS if a blackboard condition holds, else FAILURE.",
                  ["check (required): {key, op, value} or {all|any: [...]} or {not: ...}"]),
    "retry": ("Run the child again after a FAILURE, up to `attempts` runs in all (alias: Retry).",
              ["attempts (required, int >= 1)", "child (required): a node"]),
    "timeout": ("FAILURE, halting the child, after `seconds` on the executive's clock (alias: Timeout).",
                ["seconds (required, number > 0)", "child (required): a node"]),
    "inverter": ("Swap the child's SUCCESS and FAILURE (alias: Inverter).", ["child (required): a node"]),
    "repeat": ("Run the child again after each SUCCESS, `count` runs in all; -1: forever (alias: Repeat).",
               ["count (required, int >= 1 or -1)", "child (required): a node"]),
    "switch": ("Tick the child whose case equals the variable's value, else the last one (alias: Switch).",
               ["variable (required): \"{key}\"", "cases (required): [value, ...], one per child but the last",
                "children (required): len(cases) + 1 nodes, the last the default"]),
    "force_success": ("SUCCESS whenever the child ends; RUNNING passes (alias: ForceSuccess).",
                      ["child (required): a node"]),
    "force_failure": ("FAILURE whenever the child ends; RUNNING passes (alias: ForceFailure).",
                      ["child (required): a node"]),
    "run_once": ("Run the child to its end once; afterwards end at once as it ended (alias: RunOnce).",
                 ["child (required): a node"]),
    "delay": ("RUNNING for `seconds` on the executive's clock, then the child (alias: Delay).",
              ["seconds (required, number > 0)", "child (required): a node"]),
    "keep_running_until_failure": ("RUNNING while the child succeeds (it runs again); FAILURE when it fails "
                                   "(alias: KeepRunningUntilFailure).", ["child (required): a node"]),
}
# BehaviorTree.CPP's names of composites with a memory by their name
CONTROL_DOCS["sequence"] = (CONTROL_DOCS["sequence"][0] + " ReactiveSequence is memory: false, "
                            "SequenceWithMemory memory: true.", CONTROL_DOCS["sequence"][1])
CONTROL_DOCS["selector"] = (CONTROL_DOCS["selector"][0] + " ReactiveFallback is memory: false.",
                            CONTROL_DOCS["selector"][1])
DECORATOR_DOCS = [
    "inverter: true            swap SUCCESS and FAILURE",
    "timeout: SECONDS          FAILURE (child halted) after SECONDS on the executive's clock",
    "retry: ATTEMPTS           run again after a FAILURE, up to ATTEMPTS runs in all",
    "repeat: N                 run again after a SUCCESS, N runs in all (-1: forever; with until: the limit)",
    "until: CONDITION          after each SUCCESS, stop with SUCCESS once CONDITION holds",
    "while: CONDITION          checked every tick; false halts the child and FAILS (alias: guard)",
    "skip_if: CONDITION        checked when the node starts; true SUCCEEDS without running it",
    "on_success|on_failure|on_halted: {set: {key: value}, unset: [key], log: text}",
]


def _describe(name: str, out, full: bool = False) -> bool:
    """One node type's summary and ports; with ``full`` also the rest of its docstring (what each status means).

    An unknown name is said on stderr; returns False for it.
    """
    import inspect

    from ..registry import UnknownBehaviour, behaviour_class
    from skills.ports import type_name

    if name in CONTROL_DOCS:
        doc, lines = CONTROL_DOCS[name]
        out.write(f"{name}  {doc}\n")
        for line in lines:
            out.write(f"    {line}\n")
        return True
    try:
        cls = behaviour_class(name)
    except UnknownBehaviour as e:
        from ..registry import names

        close = difflib.get_close_matches(name, list(names()) + list(CONTROL_DOCS), n=1)
        print(f"{name}: {e}" + (f"; did you mean {close[0]}?" if close else "; `ironing nodes` lists them"),
              file=sys.stderr)
        return False
    out.write(f"{name}  {cls.doc()}\n")
    for port in cls.PORTS:
        default = "" if port.required else f", default {port.default!r}"
        out.write(f"    {port.name} ({port.direction}, {type_name(port.type)}{default}): {port.doc}\n")
    if not cls.PORTS:
        out.write("    (no ports)\n")
    rest = (inspect.getdoc(cls) or "").split("\n", 1)[1:] if full else []
    if rest and rest[0].strip():
        out.write("\n" + "\n".join(f"    {line}".rstrip() for line in rest[0].strip("\n").splitlines()) + "\n")
    return True


def _trees(path: str, out) -> int:
    """The trees a file defines or includes, with their ports: what a subtree instance can name."""
    from ..loader import load_document
    from skills.ports import REQUIRED, type_name

    document = load_document(path, require_main=False)
    for name, tree in sorted(document.trees.items()):
        main = " (main)" if name == document.main else ""
        doc = f"  {tree.doc}" if tree.doc else ""
        out.write(f"{name}{main}{doc}  [{tree.file}:{tree.line}]\n")
        for port in tree.ports.values():
            default = "" if port.default is REQUIRED else f", default {port.default!r}"
            doc = f": {port.doc}" if port.doc else ""
            out.write(f"    {port.name} ({port.direction}, {type_name(port.type)}{default}){doc}\n")
    return 0


def nodes(args: argparse.Namespace) -> int:
    from ..registry import names

    out = sys.stdout
    if args.tree:
        return _trees(args.tree, out)
    if args.schema:
        from ..treeschema import render
        out.write(render(names()))
        return 0
    if args.names:
        ok = [_describe(n, out, full=True) for n in args.names]
        return 0 if all(ok) else 2
    out.write("Control nodes:\n")
    for name in CONTROL_DOCS:
        _describe(name, out)
    out.write("\nDecorators (attributes of any node, applied in this order from the inside out):\n")
    for line in DECORATOR_DOCS:
        out.write(f"    {line}\n")
    out.write("\nBehaviours:\n")
    for name in names():
        _describe(name, out)
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser("nodes", help="list the node types trees can use", description=__doc__)
    parser.add_argument("names", nargs="*", help="describe only these types")
    parser.add_argument("--tree", metavar="FILE", help="list the trees FILE defines or includes, with their ports")
    parser.add_argument("--schema", action="store_true",
                        help="print the tree files' JSON Schema (for editors), with the types registered here and "
                             "each one's port names")
    parser.set_defaults(func=nodes)
