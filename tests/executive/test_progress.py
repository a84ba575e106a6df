"""executive.progress: a bar on a terminal, one line per item elsewhere; results never on its stream."""

from __future__ import annotations

import io

from executive.progress import ItemProgress


def test_without_a_terminal_each_item_is_one_numbered_line():
    stream = io.StringIO()
    with ItemProgress(12, "render", stream=stream) as p:
        p.done("a: 3 wrinkles")
        p.note("fitting ...")
        p.done("b: 1 wrinkle")
    assert stream.getvalue().splitlines() == ["[ 1/12] a: 3 wrinkles", "fitting ...", "[ 2/12] b: 1 wrinkle"]


def test_on_a_terminal_a_bar_is_drawn_and_the_lines_stay_above_it():
    stream = io.StringIO()
    with ItemProgress(2, "render", stream=stream, tty=True) as p:
        p.done("a: 3 wrinkles")
        p.done("b: 1 wrinkle")
    text = stream.getvalue()
    assert "a: 3 wrinkles\n" in text and "b: 1 wrinkle\n" in text
    assert "render:" in text and "0/2 [" in text  # tqdm's bar, redrawn in place
    assert "[1/2]" not in text
