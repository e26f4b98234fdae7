"""Pareto fronts: the settings no other setting beats on both cost and error."""

from typing import List, Sequence, Tuple


def pareto_front(points: Sequence[Tuple[float, float]]) -> List[int]:
    """Indices of the non-dominated points, for (cost, error) pairs where lower is better in both.

    A point is dominated when another is no worse in both and better in one. Ties (identical
    points) are all kept. Returned in order of increasing cost. Points with a None or NaN
    coordinate are never on the front."""
    valid = [i for i, (c, e) in enumerate(points)
             if c is not None and e is not None and c == c and e == e]
    front = []
    for i in valid:
        ci, ei = points[i]
        dominated = any(
            (points[j][0] <= ci and points[j][1] <= ei) and (points[j][0] < ci or points[j][1] < ei)
            for j in valid if j != i)
        if not dominated:
            front.append(i)
    return sorted(front, key=lambda i: (points[i][0], points[i][1]))
