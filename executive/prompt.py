"""What the debugger and replay share at their prompt: the command table and its help, line editing with
history across sessions and tab completion, compact values, and the tree drawn with paths.

A :class:`CommandSet` maps names (and aliases) to handlers with a usage line
and a one-line summary; ``help`` and ``--help`` are generated from it, so a
command is documented where it is defined.
"""

from __future__ import annotations

import difflib
import json
import os
import shlex
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, IO, Iterable, Iterator

from py_trees.common import Status

from .jsondata import jsonable
from .views import View

PROMPT = "(ironing) "
HISTORY_ENV = "IRONING_HISTORY"  # the history file (default ~/.ironing_history); empty: no history
HISTORY_LENGTH = 1000
SYMBOLS = {Status.RUNNING: "*", Status.SUCCESS: "✓", Status.FAILURE: "✕", Status.INVALID: " "}
LEGEND = "[*] running  [✓] succeeded  [✕] failed  [ ] not run this time  ● breakpoint  → stopped here"


@dataclass
class Command:
    name: str
    handler: Callable
    usage: str
    summary: str
    aliases: tuple[str, ...] = ()
    repeatable: bool = False  # an empty line repeats it (step, next, continue, finish)


@dataclass
class CommandSet:
    commands: list[Command] = field(default_factory=list)

    def add(self, name: str, usage: str, summary: str, aliases: tuple[str, ...] = (),
            repeatable: bool = False) -> Callable:
        def register(fn: Callable) -> Callable:
            self.commands.append(Command(name, fn, usage, summary, aliases, repeatable))
            return fn
        return register

    def find(self, word: str) -> Command | None:
        for c in self.commands:
            if word == c.name or word in c.aliases:
                return c
        return None

    def names(self) -> list[str]:
        return [c.name for c in self.commands] + [a for c in self.commands for a in c.aliases]

    def unknown(self, word: str) -> str:
        close = difflib.get_close_matches(word, self.names(), n=1)
        return f"unknown command {word!r}" + (f"; did you mean {close[0]}?" if close else "; try help")

    def help(self, word: str | None = None) -> list[str]:
        if word:
            c = self.find(word)
            if c is None:
                return [self.unknown(word)]
            also = f" (also: {', '.join(c.aliases)})" if c.aliases else ""
            return [f"{c.usage}{also}", f"    {c.summary}"]
        width = 20
        lines = []
        for c in self.commands:
            summary = c.summary + (f" (also {', '.join(c.aliases)})" if c.aliases else "")
            if len(c.usage) <= width:
                lines.append(f"{c.usage.ljust(width)}  {summary}")
            else:
                lines += [c.usage, f"{'':{width}}  {summary}"]
        return lines + ["An empty line repeats step, next, continue and finish; Tab completes commands, node "
                        "paths and keys; `help CMD` for one."]


class Shell:
    """What the debugger and the replay share: ``execute`` runs one command line of the shell's
    ``commands``, as a terminal and programs (the live view, tests) drive it; ``command`` runs one line and
    returns what it printed, ``complete`` the completions of its last word. A shell has ``out``,
    ``commands`` and ``completer()``."""

    out: IO[str]
    commands: CommandSet
    last_command: str = ""

    def say(self, text: str) -> None:
        self.out.write(text + "\n")

    def execute(self, line: str) -> None:
        """Run one command line. An empty line repeats the last command if it is repeatable; bad quoting
        and an unknown command are said (with the closest name), never raised."""
        if not line.strip():
            command = self.commands.find(self.last_command.split(" ", 1)[0]) if self.last_command else None
            if command is None or not command.repeatable:
                return
            line = self.last_command
        try:
            words = split(line)
        except ValueError as e:
            self.say(f"error: {e}")
            return
        command = self.commands.find(words[0])
        if command is None:
            self.say(self.commands.unknown(words[0]))
            return
        self.last_command = line
        self.before_command()
        command.handler(self, words[1:])
        self.out.flush()

    def before_command(self) -> None:
        """What a shell does before each command it runs (nothing here)."""

    def command(self, line: str) -> str:
        """Run one command; what it printed (a session's tick status lines go to its own output)."""
        import io

        out, self.out = self.out, io.StringIO()
        try:
            self.execute(line)
            return self.out.getvalue()
        finally:
            self.out = out

    def complete(self, line: str) -> list[str]:
        """Completions of the last word of ``line``: commands, node paths, blackboard keys."""
        return self.completer().candidates(line)


def split(line: str) -> list[str]:
    """The words of a command line (shell quoting); ValueError with the reason."""
    return shlex.split(line)


def absolute_key(key: str) -> str:
    """A blackboard key as the prompt takes it: ``@x``, ``x`` and ``/x`` are the root's ``/x``."""
    key = key[1:] if key.startswith("@") else key
    return key if key.startswith("/") else "/" + key


def compact(value, limit: int = 120) -> str:
    """One line for a value (its JSON rendering, arrays summarised), cut at ``limit`` for the screen."""
    data = jsonable(value)
    if isinstance(data, dict) and "ndarray" in data:
        shape = "x".join(str(n) for n in data["ndarray"])
        span = f" {data['min']:.4g}..{data['max']:.4g}" if "min" in data else ""
        text = f"array[{shape} {data['dtype']}]{span}"
    else:
        text = json.dumps(data, separators=(", ", ": "), ensure_ascii=False)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def blackboard_lines(storage: dict, key: str | None) -> list[str]:
    """``key = value`` lines: all keys, one key, or the keys in the scope ``key`` (``@x`` and ``x`` are ``/x``)."""
    keys = sorted(storage)
    if key:
        key = absolute_key(key)
        if key in storage:
            keys = [key]
        else:
            prefix = key.rstrip("/") + "/"
            keys = [k for k in keys if k.startswith(prefix)]
            if not keys:
                return [f"{key}: not set"]
    if not keys:
        return ["(the blackboard is empty)"]
    return [f"{k} = {compact(storage[k])}" for k in keys]


def tree_lines(root: View, below: str | None = None, depth: int | None = None, marks: dict[str, str] | None = None,
               ) -> list[str]:
    """The tree as paths, indented, with status, type and feedback (only for nodes that ran: no stale text).

    ``below``: only this node's subtree; ``depth``: levels shown under it; ``marks``:
    path -> a marker drawn before the node (breakpoints, where the tick stands).
    """
    marks = marks or {}
    start = _find(root, below) if below else root
    if start is None:
        return [f"no node {below!r}"]
    lines = []

    def walk(v: View, level: int) -> None:
        msg = f": {v.message}" if v.message and v.status is not Status.INVALID else ""
        mark = marks.get(v.path, " ")
        lines.append(f"{mark}{'  ' * level}[{SYMBOLS[v.status]}] {v.path}  {v.type}{msg}")
        if depth is not None and level >= depth:
            if v.children:
                lines.append(f" {'  ' * (level + 1)}... {len(v.children)} child node(s)")
            return
        for c in v.children:
            walk(c, level + 1)

    walk(start, 0)
    return lines


def _find(root: View, path: str) -> View | None:
    stack = [root]
    while stack:
        v = stack.pop()
        if v.path == path:
            return v
        stack.extend(v.children)
    return None


def tree_args(args: list[str]) -> tuple[str | None, int | None]:
    """``tree [PATH] [DEPTH]`` in either order; ValueError for a bad depth."""
    below, depth = None, None
    for a in args:
        if a.isdigit():
            depth = int(a)
        elif a.lstrip("-").isdigit():
            raise ValueError("usage: tree [PATH] [DEPTH] (DEPTH >= 0)")
        else:
            below = a
    return below, depth


class Completer:
    """Tab completion for readline: command names first, then node paths (segment by segment) and keys."""

    def __init__(self, commands: CommandSet, paths: Callable[[], Iterable[str]], keys: Callable[[], Iterable[str]]):
        self.commands, self.paths, self.keys = commands, paths, keys
        self._matches: list[str] = []

    def candidates(self, line: str) -> list[str]:
        """What may follow ``line`` (the whole input so far) as completions of its last word."""
        words = line.split(" ")
        word = words[-1]
        if len(words) == 1:
            return sorted(n + " " for n in self.commands.names() if n.startswith(word))
        if word.startswith("@") or (words[0] in ("set", "bb", "p", "print", "watch") and not word.count("/") > 1
                                    and word.startswith("/")):
            prefix = "@" if word.startswith("@") else ""
            keys = [prefix + (k[1:] if prefix else k) for k in self.keys()]
            return sorted(k for k in keys if k.startswith(word))
        out = set()
        for p in self.paths():
            if p.startswith(word):
                rest = p[len(word):]
                cut = rest.find("/")
                out.add(p if cut < 0 else p[: len(word) + cut + 1])
        return sorted(out)

    def complete(self, text: str, state: int) -> str | None:
        if state == 0:
            import readline

            self._matches = self.candidates(readline.get_line_buffer()[: readline.get_endidx()])
        return self._matches[state] if state < len(self._matches) else None


def history_path() -> Path | None:
    value = os.environ.get(HISTORY_ENV)
    if value is not None:
        return Path(value) if value else None
    return Path.home() / ".ironing_history"


def read_commands(stream: IO[str], interactive: bool, completer: Completer | None = None,
                  on_interrupt: Callable[[], None] | None = None) -> Iterator[str]:
    """Commands from a terminal (prompt, line editing, history across sessions, Tab completion) or a pipe.

    At a terminal, Ctrl-C at the prompt gives a new prompt (``on_interrupt``
    is told), as in gdb and pdb; the end of input (Ctrl-D) ends the session.
    """
    if not interactive:
        while True:
            # what the last command printed is out before the next one is waited for (a pipe buffers
            # stdout: a program feeding commands one by one would wait for an answer forever)
            sys.stdout.flush()
            line = stream.readline()
            if not line:
                return
            yield line
    try:
        import readline
    except ImportError:  # pragma: no cover (no line editing on this platform)
        readline = None
    history = history_path()
    if readline is not None:
        if completer is not None:
            readline.set_completer(completer.complete)
            readline.set_completer_delims(" \t")
            readline.parse_and_bind("tab: complete")
        if history is not None and history.exists():
            try:
                readline.read_history_file(history)
            except OSError:
                pass
        readline.set_history_length(HISTORY_LENGTH)
    try:
        while True:
            try:
                yield input(PROMPT)
            except KeyboardInterrupt:
                print("^C (quit or Ctrl-D to end the session)")
                if on_interrupt is not None:
                    on_interrupt()
            except EOFError:
                print()
                return
    finally:
        if readline is not None and history is not None:
            try:
                readline.write_history_file(history)
            except OSError:
                pass


def command_lines(commands: Iterable[str], repeat: bool = False) -> Iterator[str]:
    """The commands of a script or prompt, stripped, without ``#`` comments; blank lines skipped, or with
    ``repeat`` (a terminal) given as "" so that the caller can repeat the last command."""
    for line in commands:
        line = line.strip()
        if line.startswith("#"):
            continue
        if line or repeat:
            yield line
