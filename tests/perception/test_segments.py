"""Hough segments: a broken wrinkle merged into one, distinct wrinkles kept, duplicates suppressed."""

import cv2
import numpy as np

from perception.segments import Segment, hough_segments, merge_collinear, suppress


def test_split_wrinkle_is_merged_into_one_segment():
    m = np.zeros((200, 300), np.uint8)
    cv2.line(m, (20, 50), (120, 80), 1, 2)
    cv2.line(m, (135, 84), (260, 122), 1, 2)  # same line, a 15-cell gap
    raw = hough_segments(m > 0, min_length=15, max_gap=4)
    assert len(raw) >= 2
    merged = merge_collinear(raw, max_offset=4, max_gap=20)
    assert len(merged) == 1
    s = merged[0]
    ends = sorted([(s.c0, s.r0), (s.c1, s.r1)])
    assert np.allclose(ends[0], (20, 50), atol=3) and np.allclose(ends[1], (260, 122), atol=3)


def test_crossing_and_parallel_wrinkles_stay_apart():
    segs = [Segment(0, 0, 100, 0), Segment(0, 20, 100, 20), Segment(50, -50, 50, 50)]
    assert len(merge_collinear(segs, max_offset=4, max_gap=20)) == 3


def test_non_maximum_suppression_keeps_the_best_of_overlapping_segments():
    a, b, c = Segment(0, 0, 100, 0, 0.9), Segment(10, 2, 90, 2, 0.7), Segment(0, 30, 100, 30, 0.5)
    kept = suppress([b, a, c], tol=4)
    assert kept == [a, c]


def test_long_gaps_are_bridged_only_where_allowed():
    a, b = Segment(0, 0, 100, 0), Segment(140, 1, 240, 1)  # a 40-cell gap
    assert len(merge_collinear([a, b], max_gap=12)) == 2
    assert len(merge_collinear([a, b], max_gap=12, long_gap=50, bridge_ok=lambda p, q: False)) == 2
    seen = []
    merged = merge_collinear([a, b], max_gap=12, long_gap=50, bridge_ok=lambda p, q: seen.append((p, q)) or True)
    assert len(merged) == 1 and abs(merged[0].length - 240) < 1
    assert np.allclose(sorted([seen[0][0][0], seen[0][1][0]]), [100, 140])  # the facing ends were asked


def test_a_cast_shadow_edge_steps_in_the_log_ratio_and_has_no_ridge():
    from perception.analysis import ridge_height, shadow_step
    from perception.fusion import HeightMap

    lr = np.zeros((100, 100), np.float32)
    lr[:50] = -1.2  # one side dark under light 1 only
    valid = np.ones_like(lr, bool)
    edge = Segment(10, 50, 90, 50)
    assert shadow_step(lr, valid, edge, 0.002) == np.float32(1.2)
    assert shadow_step(np.zeros_like(lr), valid, edge, 0.002) == 0.0  # albedo alone cancels in the ratio
    flat = HeightMap(np.zeros((100, 100), np.float32), valid, (0.0, 0.0), 0.002)
    assert abs(ridge_height(flat, edge)) < 1e-6
    ridge = flat.height.copy()
    ridge[48:53] = 0.002  # a 2 mm fold along the segment
    assert ridge_height(HeightMap(ridge, valid, (0.0, 0.0), 0.002), edge) > 0.0015


def test_a_short_better_scored_piece_does_not_keep_its_whole_wrinkle_twice():
    whole = Segment(0, 0, 200, 0, 0.87)  # the segment spanning the wrinkle
    piece = Segment(20, 1, 60, 1, 0.99)  # a Hough piece of the same wrinkle, scored a little higher
    assert suppress([piece, whole], tol=4) == [whole]


def test_parallel_flanks_of_one_fold_are_one_segment_but_distinct_wrinkles_stay():
    flank_a, flank_b = Segment(0, 0, 100, 0, 0.9), Segment(0, 10, 100, 10, 0.9)  # 10 cells apart
    assert len(suppress([flank_a, flank_b], tol=12)) == 1
    assert len(suppress([flank_a, Segment(0, 30, 100, 30, 0.9)], tol=12)) == 2


def test_a_long_faint_line_never_hides_a_short_clear_wrinkle():
    faint, clear = Segment(0, 0, 200, 0, 0.3), Segment(50, 1, 90, 1, 0.95)
    kept = suppress([faint, clear], tol=4, min_score=0.5)
    assert kept[0] is clear  # ranked first: it suppresses, it is not suppressed by the longer faint line


def test_a_segment_along_the_cloths_edge_is_the_edge_and_one_inside_or_across_it_is_not():
    from perception.segments import along_edge

    edges = [((0.0, 0.0), (200.0, 0.0)), ((200.0, 0.0), (200.0, 150.0))]  # cells
    band = 6.7  # 1 cm at 1.5 mm
    assert along_edge(Segment(20, 3, 120, 4), edges, band)  # on the edge
    assert along_edge(Segment(197, 30, 196, 100), edges, band)  # on the other edge
    assert not along_edge(Segment(20, 10, 120, 11), edges, band)  # 1.5 cm inside, parallel: a wrinkle
    assert not along_edge(Segment(60, -4, 66, 60), edges, band)  # across the edge
    assert not along_edge(Segment(20, 3, 120, 4), [], band)  # no seen edge (clipped cloth)


def test_the_end_of_a_curved_wrinkle_beyond_the_chord_that_suppressed_it_is_kept():
    chord = Segment(0, 0, 100, 0, 0.9)  # the longer piece: most of the arc
    bend = Segment(30, 1, 115, 20, 0.9)  # a piece along the arc's end, bending away from the chord
    assert suppress([chord, bend], tol=12) == [chord]  # without min_rest: one segment, as before
    kept = suppress([chord, bend], tol=12, min_rest=20)
    assert kept[0] is chord and len(kept) == 2
    rest = kept[1]
    assert rest.length >= 20 and (rest.c1, rest.r1) == (115, 20)  # the arc's end, to the piece's end
    assert rest.r0 > 12 - 1  # the stretch farther than tol from the chord only
    assert suppress([chord, bend], tol=12, min_rest=20, rest_ok=lambda r: False) == [chord]
    assert suppress([chord, bend], tol=12, min_rest=40) == [chord]  # a stretch shorter than min_rest: dropped
    straight = Segment(20, 2, 108, 2, 0.9)  # a collinear piece 8 cells past the chord's end: no rest
    assert suppress([chord, straight], tol=12, min_rest=20) == [chord]
