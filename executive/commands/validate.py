"""``ironing validate FILE...``: check trees without running anything; every problem as file:line:col: path: message.

Hardware profiles (``format: ironing-hardware/1``) and scenarios
(``format: ironing-scenario/1``) are recognised by their format and checked as such.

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
        if str(path).endswith(".expect.yaml"):  # what a scenario of the suite must give: not a tree
            print(f"{path}: skipped (an expectation file of the scenario suite, see docs/mission.md)")
            continue
        other = _validate_other_format(path)
        if other is not None:
            problems += other
            continue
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


def _validate_other_format(path: str) -> int | None:
    """A hardware profile or a scenario is checked as one (their ``format:`` says so): its problem count.

    None for anything else (a tree file, or a file that cannot be read: the tree
    loader reports that). A profile's drivers are also built (no device is touched;
    not for profiles of the simulated world, whose drivers need one), so parameters
    a driver refuses in its constructor are found too.
    """
    from drivers.yamlsource import load

    try:
        data, _ = load(path)
    except ConfigError:
        return None
    kind = data.get("format") if isinstance(data, dict) else None
    try:
        if kind == "ironing-hardware/1":
            from drivers.profile import build_drivers, load_profile, make_clock

            from ..runner import needs_world

            profile = load_profile(path)
            try:
                if not needs_world(profile):  # simulated-world drivers are built with a world only
                    build_drivers(profile, make_clock(profile), None)
            except ConfigError:
                raise
            except Exception as e:  # a driver refusing its params, as `ironing run` reports it
                print(f"{path}: cannot build the drivers: {type(e).__name__}: {e}", file=sys.stderr)
                return 1
            roles = ", ".join(f"{role}: {spec.driver}" for role, spec in profile.devices.items()) or "no devices"
            print(f"{path}: ok (hardware profile, clock {profile.clock}; {roles})")
            return 0
        if kind == "ironing-scenario/1":
            from drivers.sim import load_scenario

            sc = load_scenario(path)
            print(f"{path}: ok (scenario: {len(sc.wrinkles)} wrinkles, {len(sc.bumps)} bumps)")
            return 0
    except ConfigError as e:
        for p in e.problems:
            print(str(p), file=sys.stderr)
        return len(e.problems)
    return None


def register(subparsers) -> None:
    parser = subparsers.add_parser("validate", help="check tree files (and hardware profiles, scenarios) without running them", description=__doc__)
    parser.add_argument("trees", nargs="+", metavar="FILE", help="tree file(s), hardware profiles or scenarios")
    parser.set_defaults(func=validate)
