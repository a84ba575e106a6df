"""``ironing validate TREE.yaml...``: check trees without running anything; every problem as file:line:col: path: message.

The tree is built (no setup, no drivers) so that ports of different types bound to one
blackboard key are found too.
"""

from __future__ import annotations

import argparse
import sys

from drivers.yamlsource import ConfigError


def validate(args: argparse.Namespace) -> int:
    import py_trees

    from ..builder import build_tree
    from ..loader import load_document

    problems = 0
    for path in args.trees:
        try:
            document = load_document(path, require_main=False)
            if document.main is not None:
                build_tree(document)  # also checks the types of ports that share a blackboard key
                py_trees.blackboard.Blackboard.clear()
        except ConfigError as e:
            for p in e.problems:
                print(str(p), file=sys.stderr)
            problems += len(e.problems)
            continue
        trees = len(document.trees)
        what = f"main: {document.main}" if document.main is not None else "a library: no main tree"
        print(f"{path}: ok ({trees} tree{'s' if trees != 1 else ''}, {what})")
    if problems:
        print(f"{problems} problem{'s' if problems != 1 else ''}", file=sys.stderr)
        return 2
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser("validate", help="check tree files without running them", description=__doc__)
    parser.add_argument("trees", nargs="+", metavar="TREE", help="tree file(s)")
    parser.set_defaults(func=validate)
