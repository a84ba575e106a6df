"""Order and direction of actions: the paper's greedy rule, an exact optimum and local search.

Each action offers one or two *options* (entry point, exit point): a slide
can run either way when both are reachable, a press has entry = exit. The
travel of a tour is the sum of the straight-line xy distances from each
action's exit to the next one's entry (plus from ``start`` to the first
entry when a start point is given): the lifted transits of the iron.

- :func:`greedy`: the paper's rule. Start with a given action (the most
  probable wrinkle), entering it at the end nearest ``start`` (its first
  option without a start), then always go to the nearest free end point.
- :func:`exact`: dynamic programming over (visited set, last action,
  direction), O(2^n n^2); used up to ``EXACT_LIMIT`` actions.
- :func:`improve`: local search from a tour: flip one action's direction,
  move one action elsewhere in its best direction (Or-opt), reverse a
  stretch of the tour with every action in it reversed (2-opt), until no
  move shortens the tour. It never returns a longer tour than it was given.
"""

from __future__ import annotations

import numpy as np

EXACT_LIMIT = 10

Option = tuple[tuple[float, float], tuple[float, float]]  # (entry, exit)
Tour = list[tuple[int, int]]  # (action index, option index)


def _d(a, b) -> float:
    return float(np.hypot(a[0] - b[0], a[1] - b[1]))


def travel(tour: Tour, options: list[list[Option]], start=None) -> float:
    """Transit length of ``tour``."""
    total = 0.0
    prev = start
    for i, b in tour:
        entry, exit_ = options[i][b]
        if prev is not None:
            total += _d(prev, entry)
        prev = exit_
    return total


def greedy(options: list[list[Option]], first: int, start=None) -> Tour:
    """The paper's greedy tour beginning with action ``first``."""
    if not options:
        return []
    if start is None:
        b0 = 0
    else:
        b0 = min(range(len(options[first])), key=lambda b: (_d(start, options[first][b][0]), b))
    tour = [(first, b0)]
    left = set(range(len(options))) - {first}
    pos = options[first][b0][1]
    while left:
        i, b = min(((i, b) for i in sorted(left) for b in range(len(options[i]))),
                   key=lambda ib: (_d(pos, options[ib[0]][ib[1]][0]), ib))
        tour.append((i, b))
        left.remove(i)
        pos = options[i][b][1]
    return tour


def exact(options: list[list[Option]], start=None) -> Tour:
    """The shortest tour over all orders and directions (dynamic programming)."""
    n = len(options)
    if n == 0:
        return []
    nodes = [(i, b) for i in range(n) for b in range(len(options[i]))]
    k = len(nodes)
    act = np.array([i for i, _ in nodes])
    entry = np.array([options[i][b][0] for i, b in nodes], float)
    exit_ = np.array([options[i][b][1] for i, b in nodes], float)
    cost = np.linalg.norm(exit_[:, None, :] - entry[None, :, :], axis=2)  # cost[from, to]
    full = (1 << n) - 1
    dp = np.full((1 << n, k), np.inf)
    parent = np.full((1 << n, k), -1, dtype=np.int64)
    s = np.zeros(k) if start is None else np.linalg.norm(entry - np.asarray(start, float), axis=1)
    for node in range(k):
        dp[1 << act[node], node] = s[node]
    bits = 1 << act
    for mask in range(1, full + 1):
        cur = dp[mask]
        if not np.isfinite(cur).any():
            continue
        total = cur[:, None] + cost
        best_from = np.argmin(total, axis=0)
        best = total[best_from, np.arange(k)]
        free = (bits & mask) == 0
        for node in np.nonzero(free & np.isfinite(best))[0]:
            new = mask | int(bits[node])
            if best[node] < dp[new, node]:
                dp[new, node] = best[node]
                parent[new, node] = best_from[node]
    node = int(np.argmin(dp[full]))
    mask, tour = full, []
    while node >= 0:
        tour.append(nodes[node])
        prev = int(parent[mask, node])
        mask &= ~int(bits[node])
        node = prev
    return tour[::-1]


def improve(tour: Tour, options: list[list[Option]], start=None, max_passes: int = 50) -> Tour:
    """Local search (direction flips, Or-opt moves, 2-opt reversals) from ``tour``: first improvement,
    each move's change of travel computed from the few transits it changes (O(1)), so that one pass
    over all O(n^2) moves stays fast for large sets (150 wrinkles: well under a second)."""
    best = list(tour)
    for _ in range(max_passes):
        move = _first_improving_move(best, options, start)
        if move is None:
            break
        best = move
    return best


def _first_improving_move(tour: Tour, options: list[list[Option]], start) -> Tour | None:
    """The first neighbour of ``tour`` (in the order: flips, Or-opt moves, 2-opt reversals) that is
    shorter by more than 1e-12 m, or None."""
    n = len(tour)
    entry = [options[i][b][0] for i, b in tour]
    exit_ = [options[i][b][1] for i, b in tour]

    def c(a, b) -> float:
        return 0.0 if a is None or b is None else _d(a, b)

    def before(p):  # where the iron is before tour[p]
        return exit_[p - 1] if p > 0 else start

    def after(p):  # where it goes after tour[p]
        return entry[p + 1] if p + 1 < n else None

    for p in range(n):  # flip one action
        i, b = tour[p]
        for b2 in range(len(options[i])):
            if b2 == b:
                continue
            e2, x2 = options[i][b2]
            delta = c(before(p), e2) + c(x2, after(p)) - c(before(p), entry[p]) - c(exit_[p], after(p))
            if delta < -1e-12:
                return tour[:p] + [(i, b2)] + tour[p + 1:]
    for p in range(n):  # Or-opt: move one action, in either direction
        i = tour[p][0]
        removed = c(before(p), after(p)) - c(before(p), entry[p]) - c(exit_[p], after(p))
        rest = tour[:p] + tour[p + 1:]
        r_entry = entry[:p] + entry[p + 1:]
        r_exit = exit_[:p] + exit_[p + 1:]
        for q in range(n):
            if q == p:
                continue
            left = r_exit[q - 1] if q > 0 else start
            right = r_entry[q] if q < n - 1 else None
            for b2 in range(len(options[i])):
                e2, x2 = options[i][b2]
                delta = removed + c(left, e2) + c(x2, right) - c(left, right)
                if delta < -1e-12:
                    return rest[:q] + [(i, b2)] + rest[q:]
    two_way = [len(options[i]) == 2 for i, _ in tour]
    for p in range(n - 1):  # 2-opt: reverse a stretch, each action reversed (its inner transits keep their lengths)
        if not two_way[p]:
            continue
        for q in range(p + 2, n + 1):
            if not two_way[q - 2] or not two_way[q - 1]:
                break  # this and every longer stretch from p hold a one-way action
            last_after = entry[q] if q < n else None
            delta = c(before(p), exit_[q - 1]) + c(entry[p], last_after) - c(before(p), entry[p]) \
                - c(exit_[q - 1], last_after)
            if delta < -1e-12:
                seg = tour[p:q]
                return tour[:p] + [(i, 1 - b) for i, b in reversed(seg)] + tour[q:]
    return None
