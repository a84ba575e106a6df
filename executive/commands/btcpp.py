"""ironing export --btcpp TREE [--out FILE.xml] and ironing import --btcpp FILE.xml [--out TREE.yaml]:
trees as BehaviorTree.CPP v4 XML (for Groot2) and back (the control-flow subset; see docs/trees.md)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _write(text: str, out: str | None) -> None:
    from ..errors import UsageError

    if out is None:
        sys.stdout.write(text)
        return
    try:
        Path(out).write_text(text, encoding="utf-8")
    except OSError as e:
        raise UsageError(f"{out}: cannot write: {e.strerror or e}") from None
    print(f"wrote {out}", file=sys.stderr)


def export(args: argparse.Namespace) -> int:
    from ..btcpp import export_xml
    from ..loader import load_document

    _write(export_xml(load_document(args.tree, require_main=False)), args.out)
    return 0


def import_(args: argparse.Namespace) -> int:
    import yaml

    from ..btcpp import import_xml
    from ..errors import UsageError

    try:
        text = Path(args.file).read_text(encoding="utf-8")
    except OSError as e:
        raise UsageError(f"{args.file}: cannot read: {e.strerror or e}") from None
    doc = import_xml(text, args.file)
    _write(f"# imported from {Path(args.file).name} (BehaviorTree.CPP v4): check it with `ironing validate`\n"
           + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=110), args.out)
    return 0


def register(subparsers) -> None:
    e = subparsers.add_parser("export", help="write a tree as BehaviorTree.CPP v4 XML (for Groot2)",
                              description=export.__doc__ or __doc__)
    e.add_argument("--btcpp", action="store_true", required=True, help="BehaviorTree.CPP v4 XML (the one format)")
    e.add_argument("tree", help="the tree file (format ironing-tree/1)")
    e.add_argument("--out", metavar="FILE.xml", help="write there instead of stdout")
    e.set_defaults(func=export)
    i = subparsers.add_parser("import", help="read BehaviorTree.CPP v4 XML into an ironing-tree/1 file",
                              description=__doc__)
    i.add_argument("--btcpp", action="store_true", required=True, help="BehaviorTree.CPP v4 XML (the one format)")
    i.add_argument("file", metavar="FILE.xml")
    i.add_argument("--out", metavar="TREE.yaml", help="write there instead of stdout")
    i.set_defaults(func=import_)
