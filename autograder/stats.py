"""Exact binomial bounds for the statistical checks.

A check that counts events of probability ``p`` in ``n`` independent trials passes when
the count lies in ``[low, high]``; :func:`binomial_bounds` chooses the narrowest such
interval whose two tails each hold at most ``alpha / 2`` of the probability, so a
correct agent fails with probability at most ``alpha``.
"""

from __future__ import annotations

import math


def _log_pmf(n: int, p: float, k: int) -> float:
    if p <= 0.0:
        return 0.0 if k == 0 else -math.inf
    if p >= 1.0:
        return 0.0 if k == n else -math.inf
    return (
        math.lgamma(n + 1)
        - math.lgamma(k + 1)
        - math.lgamma(n - k + 1)
        + k * math.log(p)
        + (n - k) * math.log1p(-p)
    )


def binomial_bounds(n: int, p: float, alpha: float) -> tuple[int, int]:
    """``(low, high)`` with P(X < low) <= alpha/2 and P(X > high) <= alpha/2, X ~ B(n, p)."""
    pmf = [math.exp(_log_pmf(n, p, k)) for k in range(n + 1)]
    low, tail = 0, 0.0
    while low < n and tail + pmf[low] <= alpha / 2:
        tail += pmf[low]
        low += 1
    high, tail = n, 0.0
    while high > 0 and tail + pmf[high] <= alpha / 2:
        tail += pmf[high]
        high -= 1
    return low, high


def tail_probability(n: int, p: float, low: int, high: int) -> float:
    """P(X < low) + P(X > high) for X ~ B(n, p): the false-failure probability."""
    return sum(math.exp(_log_pmf(n, p, k)) for k in range(n + 1) if k < low or k > high)
