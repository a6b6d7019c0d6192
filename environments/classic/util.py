"""Utilities for agent code, in the classic CS188 dialect.

The names here (``Counter``, ``flipCoin``, ``raiseNotDefined``, ``lookup``,
``PriorityQueue`` and a few helpers) are part of the student-facing contract.
"""

from __future__ import annotations

import heapq
import os
import random
import sys
import types


class NotDefinedError(NotImplementedError):
    """Raised by :func:`raiseNotDefined`: a method the student has still to write.

    ``method`` is the name of the unfinished function, ``filename`` and ``lineno`` where
    the call to ``raiseNotDefined`` stands.
    """

    def __init__(self, method: str, filename: str, lineno: int):
        self.method = method
        self.filename = filename
        self.lineno = lineno
        where = f"{os.path.basename(filename)} line {lineno}"
        super().__init__(f"{method} is not implemented yet ({where})")


def raiseNotDefined():
    """Mark a method as not written yet.

    The classic version printed a message and ended the whole program. Here it raises
    :class:`NotDefinedError`, so the grader can report which method is missing and go
    on grading everything else.
    """
    frame = sys._getframe(1)  # the unfinished method's frame
    code = frame.f_code
    method = code.co_name
    owner = frame.f_locals.get("self")
    if owner is not None:
        # Name the class that defines the method, not the subclass it was called on.
        for cls in type(owner).__mro__:
            if getattr(cls.__dict__.get(method), "__code__", None) is code:
                method = f"{cls.__name__}.{method}"
                break
        else:
            method = f"{type(owner).__name__}.{method}"
    raise NotDefinedError(method, code.co_filename, frame.f_lineno)


class Counter(dict):
    """A dict whose missing keys count as 0.

    Reading a missing key stores 0 under it (as the classic Counter did), so
    ``c[k] += 1`` works without initialisation. Extra operations::

        c.argMax()       the key with the largest value (None when empty)
        c.totalCount()   the sum of the values
        c.normalize()    scale the values to sum to 1 (in place)
        c.divideAll(d)   divide every value by d (in place)
        c.copy()         a Counter with the same entries
        a * b            dot product over the keys both have
        a + b, a - b     key-wise sum and difference
    """

    def __missing__(self, key):
        # Only a missing key gets here (dict's own lookup finds the others, without a
        # Python call: this is the hot path of tabular Q-learning on Pac-Man).
        dict.__setitem__(self, key, 0)
        return 0

    def incrementAll(self, keys, count):
        """Add ``count`` to the value of every key in ``keys``."""
        for key in keys:
            self[key] += count

    def argMax(self):
        """The key with the highest value; the first such key in insertion order."""
        best_key, best_value = None, None
        for key, value in self.items():
            if best_value is None or value > best_value:
                best_key, best_value = key, value
        return best_key

    def sortedKeys(self):
        """The keys, from the highest value to the lowest."""
        return sorted(self.keys(), key=lambda k: self[k], reverse=True)

    def totalCount(self):
        """The sum of all values."""
        return sum(self.values())

    def normalize(self):
        """Scale the values in place so that they sum to 1 (nothing when the sum is 0)."""
        total = float(self.totalCount())
        if total == 0:
            return
        for key in list(self.keys()):
            dict.__setitem__(self, key, dict.__getitem__(self, key) / total)

    def divideAll(self, divisor):
        """Divide every value by ``divisor``, in place."""
        divisor = float(divisor)
        for key in list(self.keys()):
            dict.__setitem__(self, key, dict.__getitem__(self, key) / divisor)

    def copy(self):
        """A new Counter with the same entries."""
        return Counter(dict.copy(self))

    def __mul__(self, other):
        """The dot product: the sum of ``self[k] * other[k]`` over the shared keys."""
        small, large = (self, other) if len(self) <= len(other) else (other, self)
        total = 0
        for key, value in small.items():
            if key in large:
                total += value * dict.__getitem__(large, key)
        return total

    def __add__(self, other):
        result = Counter(dict.copy(self))
        for key, value in other.items():
            result[key] = dict.get(result, key, 0) + value
        return result

    def __radd__(self, other):
        # Lets sum() start from 0.
        if other == 0:
            return self.copy()
        return self.__add__(other)

    def __sub__(self, other):
        result = Counter(dict.copy(self))
        for key, value in other.items():
            result[key] = dict.get(result, key, 0) - value
        return result

    def __iadd__(self, other):
        for key, value in other.items():
            self[key] += value
        return self


def flipCoin(p):
    """True with probability ``p`` (one call to ``random.random()``)."""
    return random.random() < p


def manhattanDistance(xy1, xy2):
    """The L1 distance between two points."""
    return abs(xy1[0] - xy2[0]) + abs(xy1[1] - xy2[1])


def normalize(vectorOrCounter):
    """A copy of a Counter or a list scaled so that its entries sum to 1."""
    if isinstance(vectorOrCounter, Counter):
        result = vectorOrCounter.copy()
        result.normalize()
        return result
    total = float(sum(vectorOrCounter))
    if total == 0:
        return list(vectorOrCounter)
    return [x / total for x in vectorOrCounter]


def sample(distribution, values=None):
    """Draw one value according to ``distribution`` (a Counter, or weights with values)."""
    if isinstance(distribution, Counter):
        items = sorted(distribution.items(), key=repr)
        distribution = [weight for _, weight in items]
        values = [value for value, _ in items]
    if sum(distribution) != 1:
        distribution = normalize(distribution)
    choice = random.random()
    cumulative = 0.0
    for weight, value in zip(distribution, values):
        cumulative += weight
        if choice < cumulative:
            return value
    return values[-1]


def chooseFromDistribution(distribution):
    """Draw from a Counter or from a list of ``(probability, value)`` pairs."""
    if isinstance(distribution, (dict, Counter)):
        return sample(distribution)
    choice = random.random()
    cumulative = 0.0
    for probability, value in distribution:
        cumulative += probability
        if choice <= cumulative:
            return value
    return distribution[-1][1]


def lookup(name, namespace):
    """Find ``name`` in ``namespace`` (a dict of globals) or in the modules it holds."""
    if name in namespace:
        return namespace[name]
    found = [
        getattr(value, name)
        for value in namespace.values()
        if isinstance(value, types.ModuleType) and hasattr(value, name)
    ]
    if len(found) == 1:
        return found[0]
    if len(found) > 1:
        raise Exception(f"the name {name!r} is ambiguous in the given namespace")
    raise Exception(f"{name!r} is neither a name nor in a module of the given namespace")


class Stack:
    """Last in, first out."""

    def __init__(self):
        self.list = []

    def push(self, item):
        self.list.append(item)

    def pop(self):
        return self.list.pop()

    def isEmpty(self):
        return not self.list


class Queue:
    """First in, first out."""

    def __init__(self):
        self.list = []

    def push(self, item):
        self.list.insert(0, item)

    def pop(self):
        return self.list.pop()

    def isEmpty(self):
        return not self.list


class PriorityQueue:
    """A queue that pops the item with the lowest priority first.

    ``push(item, priority)`` adds an entry; ``pop()`` removes and returns the item of
    lowest priority (ties in insertion order); ``update(item, priority)`` lowers the
    priority of an item already queued, adds it when absent, and does nothing when it is
    queued with an equal or lower priority.
    """

    def __init__(self):
        self.heap = []
        self.count = 0

    def push(self, item, priority):
        heapq.heappush(self.heap, (priority, self.count, item))
        self.count += 1

    def pop(self):
        _, _, item = heapq.heappop(self.heap)
        return item

    def isEmpty(self):
        return not self.heap

    def update(self, item, priority):
        for index, (queued_priority, count, queued_item) in enumerate(self.heap):
            if queued_item == item:
                if queued_priority <= priority:
                    return
                self.heap[index] = (priority, count, item)
                heapq.heapify(self.heap)
                return
        self.push(item, priority)


def __getattr__(name: str):
    # The classic util imported inspect; agent code that reached it as util.inspect still
    # can (imported when asked for: it costs a worker's start about 10 ms).
    if name == "inspect":
        import inspect

        return inspect
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
