"""A tree drawn as a graph: Graphviz DOT (as py_trees' ``display.render_dot_tree`` does), SVG/PNG/PDF through ``dot``.

Nodes are the YAML nodes of the main tree with subtree instances expanded (each in a dashed box named after
its tree), labelled with their name and type and with their decorator attributes; shapes follow py_trees'
drawing: composites as boxes (sequence, selector, parallel, switch), decorator nodes as octagons,
conditions as ellipses, behaviours as rounded boxes.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from .spec import DECORATOR_NODES, Document, NodeSpec

STYLE = {"sequence": ("box", "#fdd49e", "→"), "selector": ("box", "#c6dbef", "?"), "parallel": ("box", "#d9f0a3", "⇉"),
         "switch": ("box", "#fcc5c0", "⇄"), "condition": ("ellipse", "#f0f0f0", ""), "action": ("box", "#ffffff", "")}
FORMATS = (".dot", ".svg", ".png", ".pdf")


def _q(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _decorations(spec: NodeSpec) -> list[str]:
    d = spec.deco
    out = []
    if d.inverter:
        out.append("inverter")
    if d.timeout is not None:
        out.append(f"timeout {d.timeout:g} s")
    if d.retry is not None:
        out.append(f"retry {d.retry}")
    if d.repeat is not None:
        out.append(f"repeat {d.repeat}")
    out += [k for k, v in (("until", d.until), ("while", d.while_), ("skip_if", d.skip_if)) if v is not None]
    out += list(d.hooks)
    return out


def tree_dot(document: Document, tree: str | None = None) -> str:
    """The DOT text of ``tree`` (default the document's main tree)."""
    name = tree or document.main or next(iter(document.trees))
    lines = ["digraph tree {", '  graph [rankdir=TB, fontname="Helvetica", fontsize=11, nodesep=0.25, ranksep=0.4];',
             '  node [fontname="Helvetica", fontsize=10, style="filled", penwidth=1];', "  edge [arrowsize=0.6];"]
    counter = [0]

    def add(spec: NodeSpec, path: str, indent: str) -> str:
        counter[0] += 1
        ident = f"n{counter[0]}"
        if spec.kind == "subtree":
            inner = document.trees[spec.tree].root
            lines.append(f"{indent}subgraph cluster_{ident} {{")
            lines.append(f'{indent}  label={_q("subtree " + spec.tree)}; style=dashed; color="#888888"; fontsize=9;')
            child = add_node(inner, path, indent + "  ", extra=_decorations(spec))
            lines.append(f"{indent}}}")
            return child
        return add_node(spec, path, indent)

    def add_node(spec: NodeSpec, path: str, indent: str, extra: list[str] | None = None) -> str:
        counter[0] += 1
        ident = f"n{counter[0]}"
        kind = "decorator" if spec.kind in DECORATOR_NODES else spec.kind
        shape, fill, mark = STYLE.get(kind, ("octagon", "#e5d8bd", ""))
        if spec.kind in ("sequence", "selector") and not spec.memory:
            mark += " (reactive)"
        title = path.rsplit("/", 1)[-1]
        label = f"{mark} {title}".strip() if mark else title
        sub = spec.type if kind in ("action", "decorator") else ("" if kind != "condition" else "condition")
        notes = (extra or []) + _decorations(spec)
        parts = [label] + ([sub] if sub and sub != title else []) + ([", ".join(notes)] if notes else [])
        style = '"filled,rounded"' if kind == "action" else '"filled"'
        lines.append(f"{indent}{ident} [label={_q(chr(10).join(parts))}, shape={shape}, fillcolor={_q(fill)}, "
                     f"style={style}, tooltip={_q(path)}];")
        for child in spec.children:
            child_id = add(child, f"{path}/{child.name}", indent)
            lines.append(f"{indent}{ident} -> {child_id};")
        return ident

    add_node(document.trees[name].root, name, "  ")
    lines.append("}")
    return "\n".join(lines) + "\n"


def render(document: Document, out: str | Path, tree: str | None = None) -> Path:
    """Write the tree to ``out``: DOT text for .dot, else Graphviz's ``dot`` draws it (RuntimeError without it)."""
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(f"{out}: --out ends in one of {', '.join(FORMATS)}")
    text = tree_dot(document, tree)
    if suffix == ".dot":
        out.write_text(text, encoding="utf-8")
        return out
    dot = shutil.which("dot")
    if dot is None:
        raise RuntimeError(f"drawing {suffix} needs Graphviz's dot (Debian: apt-get install graphviz); "
                           f"--out {out.with_suffix('.dot').name} writes the DOT text without it")
    done = subprocess.run([dot, f"-T{suffix[1:]}", "-o", str(out)], input=text, text=True, capture_output=True,
                          timeout=120)
    if done.returncode != 0:
        raise RuntimeError(f"dot failed: {done.stderr.strip()}")
    return out
