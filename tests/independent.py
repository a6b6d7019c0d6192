"""An independent gridworld and value iteration, written from DESIGN section 3 alone.

It shares no code with environments/ or reference/: it parses the grid itself, builds
transition matrices with numpy and runs value iteration in matrix form. Tests compare
the project's outputs with it.
"""

from __future__ import annotations

import numpy as np

TERMINAL = "TERMINAL_STATE"
MOVES = {"north": (0, 1), "west": (-1, 0), "south": (0, -1), "east": (1, 0)}
SIDES = {
    "north": ("west", "east"),
    "south": ("west", "east"),
    "east": ("north", "south"),
    "west": ("north", "south"),
}


def parse(rows):
    rows = [row.split() for row in rows if row.strip()]
    height = len(rows)
    cells = {}
    for r, row in enumerate(rows):
        for x, token in enumerate(row):
            if token != "#":
                cells[(x, height - 1 - r)] = token
    return cells


def model(rows, noise, living):
    """States (terminal first, then x, then y), actions per state, T[s][a] = {s2: p}, R."""
    cells = parse(rows)
    states = [TERMINAL] + sorted(cells)
    actions, T, R = {TERMINAL: []}, {TERMINAL: {}}, {}
    for s in sorted(cells):
        token = cells[s]
        if token not in ("_", "S"):
            actions[s] = ["exit"]
            T[s] = {"exit": {TERMINAL: 1.0}}
            R[(s, "exit")] = float(token)
            continue
        actions[s] = list(MOVES)
        T[s] = {}
        for a in MOVES:
            outcome = {}
            for move, p in ((a, 1 - noise), (SIDES[a][0], noise / 2), (SIDES[a][1], noise / 2)):
                dx, dy = MOVES[move]
                target = (s[0] + dx, s[1] + dy)
                target = target if target in cells else s
                outcome[target] = outcome.get(target, 0.0) + p
            T[s][a] = outcome
            R[(s, a)] = living
    return states, actions, T, R


def value_iteration(rows, noise, living, discount, iterations):
    states, actions, T, R = model(rows, noise, living)
    index = {s: i for i, s in enumerate(states)}
    pairs = [(s, a) for s in states for a in actions[s]]
    P = np.zeros((len(pairs), len(states)))
    r = np.zeros(len(pairs))
    for k, (s, a) in enumerate(pairs):
        for s2, p in T[s][a].items():
            P[k, index[s2]] += p
        r[k] = R[(s, a)]
    V = np.zeros(len(states))
    for _ in range(iterations):
        V = _max_per_state(r + discount * (P @ V), pairs, states, index)
    Q = r + discount * (P @ V)
    values = {s: V[index[s]] for s in states}
    qvalues = {pair: Q[k] for k, pair in enumerate(pairs)}
    return values, qvalues


def _max_per_state(Q, pairs, states, index):
    V = np.full(len(states), -np.inf)
    for k, (s, _a) in enumerate(pairs):
        V[index[s]] = max(V[index[s]], Q[k])
    V[np.isneginf(V)] = 0.0
    return V
