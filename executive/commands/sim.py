"""``ironing sim``: tools for scenario authors.

- ``ironing sim render SCENARIO --out DIR``: render a recorded scan of the
  scenario (12 depth frames over the mount sweep, both light images and
  their references) plus ``truth.json`` and the per-pixel ``label.png``;
  with several scenarios, or ``--random N [--seed S]`` (the scenarios of
  ``ironing sim random S`` .. ``S+N-1``), ``DIR/NAME/`` for each (the
  scenario file's stem, or ``seed-S`` with its ``scenario.yaml``), with a
  progress bar: a training set for ``ironing train-classifier --scans DIR/*``;
- ``ironing sim show SCENARIO --out PNG``: draw the cloth's height map and
  albedo with the wrinkles and bumps marked;
- ``ironing sim random SEED --out FILE``: write a random valid scenario.

A bad scenario is reported as ``file:line:col: key: message`` lines (exit 2).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from executive._cli_util import check_figure_path

MAX_AMPLITUDE = 0.5  # rad: the mount's soft limits in the sim profile
def register(subparsers) -> None:
    p = subparsers.add_parser("sim", help="simulated world: render scans, draw scenarios")
    sub = p.add_subparsers(dest="sim_command", required=True, metavar="SIM_COMMAND")

    r = sub.add_parser("render", help="render a recorded scan of a scenario (and truth.json)")
    r.add_argument("scenario", nargs="*", help="scenario YAML file(s)")
    r.add_argument("--random", type=int, metavar="N", help="render N random scenarios instead (seeds S..S+N-1)")
    r.add_argument("--seed", type=int, default=0, metavar="S", help="first seed for --random (default 0)")
    r.add_argument("--out", required=True,
                   help="scan directory to write (several scenarios or --random: one directory per scan in it)")
    r.add_argument("--frames", type=int, default=12, help="depth frames over the mount sweep (default 12)")
    r.add_argument("--amplitude", type=float, default=0.10, help="sweep amplitude in rad (default 0.10)")
    r.set_defaults(func=_render)

    s = sub.add_parser("show", help="draw a scenario's height map and albedo to a PNG")
    s.add_argument("scenario", help="scenario YAML file")
    s.add_argument("--out", required=True, help="PNG file to write")
    s.set_defaults(func=_show)

    g = sub.add_parser("random", help="write a random valid scenario drawn from a seed")
    g.add_argument("seed", type=int)
    g.add_argument("--out", required=True, help="scenario YAML file to write")
    g.set_defaults(func=_random)


def _usage(message: str) -> Exception:
    from executive.cli import UsageError

    return UsageError(message)


def _render(args: argparse.Namespace) -> int:
    from drivers.sim import load_scenario, random_scenario, render_scan

    if args.frames < 1:
        raise _usage(f"--frames must be at least 1, got {args.frames}")
    # the simulated mount's axes stop at +-0.5 rad (trees/hardware/sim.yaml); nan or inf would hang the renderer
    if not 0.0 <= args.amplitude <= MAX_AMPLITUDE:
        raise _usage(f"--amplitude must be between 0 and {MAX_AMPLITUDE} rad, got {args.amplitude}")
    if args.random is not None:
        if args.scenario:
            raise _usage("sim render: give scenario files or --random N, not both")
        if args.random < 1 or args.seed < 0:
            raise _usage(f"--random takes N >= 1 and --seed S >= 0, got {args.random} and {args.seed}")
        scenes = [(f"seed-{k}", random_scenario(k)) for k in range(args.seed, args.seed + args.random)]
    elif not args.scenario:
        raise _usage("sim render: give a scenario file (or --random N)")
    else:  # every file is checked before the first is rendered: a long render is not lost to a typo
        scenes = [(Path(f).stem, load_scenario(f)) for f in args.scenario]
        names = [n for n, _ in scenes]
        twice = sorted({n for n in names if names.count(n) > 1})
        if len(scenes) > 1 and twice:
            raise _usage(f"sim render: two scenarios would write the same directory {args.out}/{twice[0]}/")
    if len(scenes) == 1 and args.random is None:
        _, sc = scenes[0]
        path, truth = _render_one(render_scan, sc, Path(args.out), args)
        print(f"wrote {path} ({args.frames} depth frames, 2 lights) and {path.parent / 'truth.json'} "
              f"({len(truth['wrinkles'])} wrinkles, {len(truth['bumps'])} bumps)")
        return 0
    return _render_many(render_scan, scenes, Path(args.out), args)


def _render_one(render_scan, sc, out: Path, args: argparse.Namespace):
    try:
        path = render_scan(sc, out, n_frames=args.frames, amplitude=args.amplitude)
    except OSError as e:
        raise _usage(f"{out}: cannot write the scan: {e}") from None
    return path, json.loads((path.parent / "truth.json").read_text())


def _render_many(render_scan, scenes, out: Path, args: argparse.Namespace) -> int:
    import yaml

    from executive.progress import ItemProgress

    with ItemProgress(len(scenes), "render") as progress:
        for name, sc in scenes:
            path, truth = _render_one(render_scan, sc, out / name, args)
            if args.random is not None:  # the scenario beside its scan, so a scan can be re-rendered or run
                (out / name / "scenario.yaml").write_text(
                    yaml.safe_dump(sc.to_dict(), sort_keys=False, default_flow_style=None))
            progress.done(f"{path.parent}: {len(truth['wrinkles'])} wrinkles, {len(truth['bumps'])} bumps")
    print(f"wrote {len(scenes)} scans to {out}/ ({args.frames} depth frames, 2 lights, truth.json and "
          f"label.png each)")
    return 0


def _show(args: argparse.Namespace) -> int:
    from drivers.sim import load_scenario
    from drivers.sim.show import draw_scenario

    check_figure_path(args.out, "--out")
    out = Path(args.out)
    sc = load_scenario(args.scenario)
    try:
        draw_scenario(sc, out)
    except OSError as e:
        raise _usage(f"{args.out}: cannot write: {e}") from None
    print(f"wrote {args.out}")
    return 0


def _random(args: argparse.Namespace) -> int:
    import yaml

    from drivers.sim import random_scenario

    if args.seed < 0:
        raise _usage(f"the seed is a number >= 0, not {args.seed}")
    sc = random_scenario(args.seed)
    try:
        Path(args.out).write_text(yaml.safe_dump(sc.to_dict(), sort_keys=False, default_flow_style=None))
    except OSError as e:
        raise _usage(f"{args.out}: cannot write: {e}") from None
    print(f"wrote {args.out} ({len(sc.wrinkles)} wrinkles, {len(sc.bumps)} bumps, texture {sc.texture})")
    return 0
