"""ironing render TREE --out tree.svg|tree.png|tree.pdf|tree.dot [--tree NAME]: draw a tree (Graphviz)."""

from __future__ import annotations

import argparse


def render(args: argparse.Namespace) -> int:
    from ..errors import UsageError
    from ..loader import load_document
    from ..render import render as draw

    document = load_document(args.tree, require_main=False)
    if args.subtree is not None and args.subtree not in document.trees:
        raise UsageError(f"{args.tree}: no tree {args.subtree!r}; trees: {', '.join(sorted(document.trees))}")
    try:
        path = draw(document, args.out, args.subtree)
    except (ValueError, RuntimeError) as e:
        raise UsageError(str(e)) from None
    except OSError as e:
        raise UsageError(f"{args.out}: cannot write: {e.strerror or e}") from None
    print(f"wrote {path}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("render", help="draw a tree as a graph (SVG, PNG, PDF through Graphviz, or DOT)",
                              description=__doc__)
    p.add_argument("tree", help="the tree file (format ironing-tree/1)")
    p.add_argument("--out", required=True, metavar="FILE", help="tree.svg, tree.png, tree.pdf or tree.dot")
    p.add_argument("--tree", dest="subtree", metavar="NAME", help="draw this tree of the file (default: main)")
    p.set_defaults(func=render)
