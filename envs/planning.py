"""Grid path planning over a LiDAR world (used by the NAV2 checkpoints and the navigation experts)."""

import heapq
import math

import numpy as np

SQRT2 = float(np.sqrt(2))
MOVES = [(1, 0, 1.0), (-1, 0, 1.0), (0, 1, 1.0), (0, -1, 1.0), (1, 1, SQRT2), (1, -1, SQRT2), (-1, 1, SQRT2), (-1, -1, SQRT2)]


def free_grid(clearances, width: float, height: float, resolution: float, margin: float) -> np.ndarray:
    """
    Boolean grid ``[ix, iy]`` of cell centres whose clearance exceeds ``margin``.

    :param clearances: ``f(points (N, 2)) -> (N,)`` distances to the nearest obstacle
    """
    nx, ny = int(round(width / resolution)), int(round(height / resolution))
    ix, iy = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    centres = np.stack([(ix.reshape(-1) + 0.5) * resolution, (iy.reshape(-1) + 0.5) * resolution], axis=1)
    return (np.asarray(clearances(centres)) > margin).reshape(nx, ny)


def astar(grid: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> list[tuple[int, int]] | None:
    """Shortest 8-connected path of free cells from start to goal (no corner cutting), or None."""
    if not (grid[start] and grid[goal]):
        return None
    nx, ny = grid.shape
    # one numpy call for every cell's heuristic and Python lists for the lookups: the loop below runs per cell
    ix, iy = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    heuristics = np.hypot(goal[0] - ix, goal[1] - iy).tolist()
    free = np.asarray(grid, dtype=bool).tolist()
    best = {start: 0.0}
    parent: dict[tuple[int, int], tuple[int, int]] = {}
    frontier = [(0.0, 0.0, start)]
    while frontier:
        _, cost, cell = heapq.heappop(frontier)
        if cell == goal:
            path = [cell]
            while cell in parent:
                cell = parent[cell]
                path.append(cell)
            return path[::-1]
        if cost > best.get(cell, math.inf):
            continue
        x, y = cell
        for dx, dy, step in MOVES:
            nxt_x, nxt_y = x + dx, y + dy
            if not (0 <= nxt_x < nx and 0 <= nxt_y < ny) or not free[nxt_x][nxt_y]:
                continue
            if dx and dy and not (free[nxt_x][y] and free[x][nxt_y]):
                continue
            nxt = (nxt_x, nxt_y)
            new_cost = cost + step
            if new_cost < best.get(nxt, math.inf):
                best[nxt] = new_cost
                parent[nxt] = cell
                heapq.heappush(frontier, (new_cost + heuristics[nxt_x][nxt_y], new_cost, nxt))
    return None


def turning_points(points: np.ndarray, min_turn_degrees: float = 30.0, min_spacing: float = 0.6) -> np.ndarray:
    """Points of a polyline where its direction turns by more than ``min_turn_degrees``."""
    keep = []
    for i in range(1, len(points) - 1):
        before, after = points[i] - points[i - 1], points[i + 1] - points[i]
        cos = before @ after / max(np.linalg.norm(before) * np.linalg.norm(after), 1e-12)
        if np.degrees(np.arccos(np.clip(cos, -1, 1))) > min_turn_degrees:
            if not keep or np.linalg.norm(points[i] - keep[-1]) >= min_spacing:
                keep.append(points[i])
    return np.array(keep).reshape(-1, 2)
