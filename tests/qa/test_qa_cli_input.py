"""Bad input a user gives the ``ironing`` commands: one line naming the file (and line), exit 2, never a hang."""

from __future__ import annotations

from pathlib import Path

import pytest

from executive.cli import main

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "trees" / "demo.yaml"
DEFAULT_SCENARIO = ROOT / "trees" / "scenarios" / "default.yaml"


def run(capsys, *argv) -> tuple[int, list[str]]:
    try:
        code = main([str(a) for a in argv])
    except SystemExit as e:  # argparse's own usage errors
        code = e.code
    return code, capsys.readouterr().err.strip().splitlines()


@pytest.mark.parametrize("rate", ["inf", "nan", "0", "-2"])
def test_a_rate_that_is_not_a_finite_positive_number_is_refused(capsys, rate):
    # --rate inf made a tick take no sim time: --fast ran forever
    code, err = run(capsys, "run", DEMO, "--fast", "--rate", rate)
    assert code == 2 and err[-1].endswith(f"argument --rate: must be a finite number > 0, not {rate}")


@pytest.mark.parametrize("amplitude", ["nan", "inf", "-0.1", "0.6"])
def test_sim_render_refuses_an_amplitude_the_mount_cannot_sweep(capsys, tmp_path, amplitude):
    # --amplitude nan hung the renderer
    code, err = run(capsys, "sim", "render", DEFAULT_SCENARIO, "--out", tmp_path / "scan", "--amplitude", amplitude)
    assert code == 2 and err == [f"--amplitude must be between 0 and 0.5 rad, got {float(amplitude)}"]
    assert not (tmp_path / "scan").exists()


def test_a_control_character_is_reported_at_its_line_and_column(capsys, tmp_path):
    bad = tmp_path / "tree.yaml"
    bad.write_bytes(b"format: ironing-tree/1\ntrees:\n  main: {root: {type: Wa\x07it}}\n")
    code, err = run(capsys, "validate", bad)
    assert code == 2 and err == [f"{bad}:3:25: malformed YAML: control character U+0007 (a binary file?)",
                                 "1 problem"]


def test_trees_of_the_wrong_type_is_said_once(capsys, tmp_path):
    bad = tmp_path / "tree.yaml"
    bad.write_text("format: ironing-tree/1\ntrees: 5\n")
    code, err = run(capsys, "validate", bad)
    assert code == 2 and err == [f"{bad}:2:1: trees: a mapping of tree name -> definition", "1 problem"]


def test_a_profile_whose_driver_is_not_a_name_is_a_problem_at_its_line(capsys, tmp_path):
    profile = tmp_path / "rig.yaml"
    profile.write_text("format: ironing-hardware/1\nclock: sim\ndevices:\n  lights: {driver: []}\n")
    code, err = run(capsys, "run", DEMO, "--fast", "--hardware", profile)
    assert code == 2 and err == [f"{profile}:4:12: devices.lights.driver: a driver type name, not []"]


@pytest.mark.parametrize("make", [
    lambda d: d,  # a directory
    lambda d: (d / "empty.yaml", (d / "empty.yaml").write_text(""))[0],
    lambda d: (d / "junk.yaml", (d / "junk.yaml").write_bytes(bytes(range(256))))[0],
    lambda d: d / "missing.yaml",
], ids=["directory", "empty", "binary", "missing"])
@pytest.mark.parametrize("command", [["validate"], ["run", "--fast"], ["debug", "--fast"], ["nodes", "--tree"]])
def test_a_tree_that_is_not_a_tree_file_is_one_line_naming_it(capsys, tmp_path, make, command):
    path = make(tmp_path)
    argv = command[:1] + ([str(path)] if command[0] != "nodes" else []) + command[1:]
    if command[0] == "nodes":
        argv = ["nodes", "--tree", str(path)]
    code, err = run(capsys, *argv)
    assert code == 2
    assert err and err[0].startswith(str(path)) and "Traceback" not in "\n".join(err)
    assert len([line for line in err if line != "1 problem"]) == 1


def test_nodes_name_shows_what_each_status_means(capsys):
    assert main(["nodes", "ExecuteIron"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("ExecuteIron  Iron each planned action")
    assert "    - FAILURE on a robot fault, an e-stop or the watchdog." in out  # the docstring beyond its first line


def test_nodes_of_an_unknown_type_is_an_error_with_a_suggestion(capsys):
    assert main(["nodes", "ExecuteIrno"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err == "ExecuteIrno: unknown node type 'ExecuteIrno'; did you mean ExecuteIron?\n"


@pytest.mark.parametrize("out", ["figure.txt", "no_suffix", "."])
def test_sim_show_wants_a_figure_file(capsys, tmp_path, out):
    # matplotlib appended .png to a name without a suffix (the message named another file) or raised on .txt
    target = tmp_path / out
    code, err = run(capsys, "sim", "show", DEFAULT_SCENARIO, "--out", target)
    assert code == 2 and err == [f"{target}: --out names a figure file ending in .png, .svg, .pdf"]
    assert list(tmp_path.iterdir()) == []


def test_sim_random_refuses_a_negative_seed(capsys, tmp_path):
    code, err = run(capsys, "sim", "random", "-5", "--out", tmp_path / "s.yaml")
    assert code == 2 and err == ["the seed is a number >= 0, not -5"]


def test_a_report_directory_that_is_a_file_is_refused_before_the_run(capsys, tmp_path):
    report = tmp_path / "summary.json"
    report.write_text("{}")
    code, err = run(capsys, "run", DEMO, "--fast", "--report", report)
    assert code == 2 and err == [f"{report}: --report names a directory, but this is a file"]


def test_validate_checks_profiles_and_scenarios_by_their_format(capsys, tmp_path):
    lab = ROOT / "trees" / "hardware" / "lab.yaml"
    scenario = ROOT / "tests" / "scenarios" / "six_wrinkles.yaml"
    assert main(["validate", str(lab), str(scenario), str(DEMO)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith(f"{lab}: ok (hardware profile, clock wall; mount: cia402_mount")
    assert out[1] == f"{scenario}: ok (scenario: 6 wrinkles, 0 bumps)"
    assert out[2] == f"{DEMO}: ok (4 trees, main: main)"
    bad = tmp_path / "rig.yaml"
    bad.write_text("format: ironing-hardware/1\nclock: sim\ndevices:\n  lights: {driver: cia401_lights, "
                   "params: {node_id: 900}}\n")
    assert main(["validate", str(bad)]) == 2
    assert capsys.readouterr().err.splitlines() == [
        f"{bad}:4:44: devices.lights.params.node_id: 900 is greater than the maximum of 127", "1 problem"]


def test_debug_and_replay_help_list_the_prompt_commands():
    from executive.cli import build_parser

    sub = next(a for a in build_parser()._subparsers._actions if a.dest == "command").choices
    debug_help, replay_help = sub["debug"].format_help(), " ".join(sub["replay"].format_help().split())
    assert "commands at the prompt (or one per line from a pipe):" in debug_help
    assert "quit                  halt the tree" in debug_help and "delete [N...]" in debug_help
    assert "watch KEY" in debug_help and "``" not in debug_help + replay_help  # no RST in --help
    assert "step [N] apply the next N records" in replay_help and "tick N jump to the state after tick N" in replay_help


def test_a_figure_path_matplotlib_would_mangle_is_refused_before_any_work(tmp_path, capsys):
    from executive.cli import main

    analysis = tmp_path / "a.json"
    analysis.write_text('{"format": "ironing-analysis/1", "clear": true, "threshold": 0.5, "bumps": [], "wrinkles": []}')
    for argv in (["plan", str(analysis), "--figure", str(tmp_path / "p.txt")],
                 ["analyze", str(tmp_path / "no-scan"), "--figure", str(tmp_path / "f")]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert "\n" not in err and "--figure names a figure file ending in .png" in err
