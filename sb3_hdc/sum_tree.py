"""A vectorized sum-tree: batched priority updates and proportional sampling, no per-sample Python loop."""

import numpy as np

from sb3_hdc.checks import check_int
from sb3_hdc.tensors import to_numpy


class SumTree:
    """
    Binary tree over ``capacity`` non-negative priorities where each node holds the sum of its
    children, so that sampling proportionally to priority and updating priorities are
    ``O(log capacity)`` per item. Every operation works on a whole batch of items at once, one
    numpy operation per tree level.

    Leaves live at ``[size, 2 * size)`` of a flat float64 array (``size`` = capacity rounded up to
    a power of two); node ``i`` has children ``2i`` and ``2i + 1``, the root is node 1. Parents
    are recomputed from their children, never by adding deltas, so rounding errors do not build up.

    Indices and priorities may be numpy arrays or tensors on any device (read through
    :func:`~sb3_hdc.tensors.to_numpy`).

    :param capacity: number of leaves (an integer >= 1)
    """

    def __init__(self, capacity: int) -> None:
        self.capacity = check_int("SumTree capacity", capacity, 1)
        self.size = 1 << max(0, (self.capacity - 1).bit_length())
        self.depth = self.size.bit_length() - 1
        self.nodes = np.zeros(2 * self.size, dtype=np.float64)

    @property
    def total(self) -> float:
        """Sum of all priorities."""
        return float(self.nodes[1])

    def __getitem__(self, indices: np.ndarray) -> np.ndarray:
        return self.nodes[self.size + to_numpy(indices)]

    def update(self, indices: np.ndarray, priorities: np.ndarray) -> None:
        """
        Set the priorities of leaves ``indices`` (a repeated index keeps its last priority).

        :param indices: leaf indices in ``[0, capacity)``
        :param priorities: non-negative finite priorities, same length
        """
        indices = to_numpy(indices, dtype=np.int64).reshape(-1)
        priorities = to_numpy(priorities, dtype=np.float64).reshape(-1)
        if indices.shape != priorities.shape:
            raise ValueError(f"{indices.size} indices but {priorities.size} priorities")
        if indices.size == 0:
            return
        if indices.min() < 0 or indices.max() >= self.capacity:
            raise IndexError(f"SumTree indices must be in [0, {self.capacity}), got [{indices.min()}, {indices.max()}]")
        if not np.all(np.isfinite(priorities)) or priorities.min() < 0:
            raise ValueError("Priorities must be finite and non-negative")
        if indices.size == 1:  # one new transition per env step: plain scalar walk up the tree
            node, tree = int(indices[0]) + self.size, self.nodes
            tree[node] = priorities[0]
            for _ in range(self.depth):
                node >>= 1
                tree[node] = tree[2 * node] + tree[2 * node + 1]
            return
        nodes = indices + self.size
        self.nodes[nodes] = priorities
        for _ in range(self.depth):
            # a parent listed twice gets the same sum twice: harmless, and cheaper than np.unique
            nodes >>= 1
            self.nodes[nodes] = self.nodes[2 * nodes] + self.nodes[2 * nodes + 1]

    def find(self, targets: np.ndarray) -> np.ndarray:
        """
        Leaf indices where the cumulative priority first exceeds each target.

        :param targets: values in ``[0, total)``
        :return: leaf indices, same shape
        """
        values = to_numpy(targets, dtype=np.float64, copy=True)
        nodes = np.ones(values.shape, dtype=np.int64)
        for _ in range(self.depth):
            left = 2 * nodes
            left_sum = self.nodes[left]
            # never walk into an empty subtree, even when rounding puts a target on its edge
            go_right = (values >= left_sum) & (self.nodes[left + 1] > 0)
            values -= left_sum * go_right
            nodes = left + go_right
        return np.minimum(nodes - self.size, self.capacity - 1)

    def sample(self, batch_size: int, rng: np.random.Generator | None = None) -> np.ndarray:
        """
        Draw ``batch_size`` leaves with probability proportional to priority, stratified:
        one uniform draw in each of ``batch_size`` equal slices of the total.

        :param batch_size: number of leaves to draw
        :param rng: random generator (default: numpy's global one, which SB3 seeds)
        :return: leaf indices
        """
        total = self.total
        if total <= 0:
            raise ValueError("Cannot sample from a SumTree whose priorities are all zero")
        uniform = rng.random(batch_size) if rng is not None else np.random.random(batch_size)
        targets = (np.arange(batch_size) + uniform) * (total / batch_size)
        return self.find(np.minimum(targets, np.nextafter(total, 0)))
