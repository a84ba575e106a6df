"""The run's report as a person and a program read it: index.html in headless Chromium, summary.json and the
tick log against their shipped schemas."""

from __future__ import annotations

import io
import json
import sys
from pathlib import Path

import cv2
import jsonschema
import numpy as np
import pytest

from executive import ticklog
from executive.mission_report import schema as report_schema
from executive.report_html import render_html
from executive.runner import run_tree

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))
import browser  # noqa: E402


def test_a_mission_report_is_schema_valid_data_and_a_page_that_loads(tmp_path):
    browser.require(pytest)
    result = run_tree(ROOT / "trees" / "ironing.yaml", scenario=ROOT / "tests" / "scenarios" / "clean.yaml",
                      fast=True, report_dir=tmp_path, out=io.StringIO())
    summary = json.loads((tmp_path / "summary.json").read_text())
    jsonschema.validate(summary, report_schema())
    assert "report_errors" not in summary and summary["html"] == "index.html"
    assert summary["scenario"].endswith("clean.yaml") and summary["left"] == []
    validator = jsonschema.Draft202012Validator(ticklog.schema())
    for line in (tmp_path / "ticks.jsonl").read_text().splitlines():
        validator.validate(json.loads(line))
    with browser.Browser(width=1300, height=900) as b:
        b.open((tmp_path / "index.html").as_uri())
        title, images, spans, sections = b.script(
            "return [document.title, [...document.images].map(i => i.complete && i.naturalWidth),"
            " document.querySelectorAll('svg.timeline rect.span').length,"
            " [...document.querySelectorAll('h2')].map(h => h.textContent)]")
        png = b.screenshot()
    assert title == "ironing.yaml: SUCCESS" and result.exit_code == 0
    assert images and all(w and w > 500 for w in images), images  # every iteration's figure was found and drawn
    assert spans >= 5 and "Timeline of the node states" in sections and "What is left" in sections
    shot = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_GRAYSCALE)
    assert shot.shape[0] > 500 and shot.std() > 20  # not a blank page


def test_the_page_shows_heights_reasons_and_segment_times():
    summary = {"format": "ironing-report/1", "tree": "t.yaml", "outcome": "FAILURE", "exit_code": 1, "ticks": 9,
               "sim_time": 1.0, "wall_time": 0.1, "clock": "sim", "errors": [], "iterations": 1, "pulls_done": 0,
               "iron_actions_done": 1, "wrinkles_ironed": 1, "robot_time_s": 4.0, "travel_m": 0.0,
               "mission_outcome": "left: 1",
               "left": [{"what": "wrinkle 1", "why": "out of reach <of the right arm> " + "x" * 300, "check": "reach"}],
               "per_iteration": [{"iteration": 1, "done": [{"action": "iron wrinkle 0", "robot_time": 4.0,
                                                            "segments": {"approach": 1.5, "press": 2.5}}]}],
               "ground_truth": {"wrinkles": [{"index": 0, "height": 0.003, "max_height": 0.0002}]}}
    page = render_html(summary, None)
    assert "out of reach &lt;of the right arm&gt; " + "x" * 300 in page  # escaped, never cut
    assert "<td><span class=\"num\">3.00</span></td><td><span class=\"num\">0.20</span></td>" in page
    assert "iron: press" in page and "62%" in page
