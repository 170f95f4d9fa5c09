"""The map as viewer points: a bounded, deterministic subsample of the Gaussians with their
colours and radii, and the tree node each one decodes to per level."""
from __future__ import annotations

from typing import Optional

import numpy as np

#: Points shown of a map at most (more makes the viewer sluggish).
DEFAULT_POINT_BUDGET = 300_000


def subsample_indices(n: int, budget: int, seed: int = 0) -> np.ndarray:
    """Sorted indices of at most `budget` of n items: all of them when they fit, else a
    uniform random subset (fixed seed, so the same map gives the same points)."""
    if budget <= 0:
        raise ValueError(f"point budget must be positive, got {budget}")
    if n <= budget:
        return np.arange(n)
    return np.sort(np.random.default_rng(seed).choice(n, size=budget, replace=False))


def map_points(gaussian_map, budget: int = DEFAULT_POINT_BUDGET, tree=None,
               decoder: str = "path", head=None) -> dict:
    """Points of `gaussian_map` (a hierslam.GaussianMap): ``positions`` (M, 3), ``colors``
    (M, 3) in [0, 1], ``radii`` (M,) the Gaussians' radii, M <= budget; with a `tree` and a
    semantic map also ``levels`` (M, L) int32, the node id of each level (Tree.decode with
    `decoder`, and F as `head` for "path_head")."""
    idx = subsample_indices(len(gaussian_map), budget)
    out = {
        "positions": np.asarray(gaussian_map.means)[idx].astype(np.float32),
        "colors": np.clip(np.asarray(gaussian_map.colors)[idx], 0.0, 1.0).astype(np.float32),
        "radii": np.exp(np.asarray(gaussian_map.log_radii)[idx]).astype(np.float32),
    }
    if tree is not None and gaussian_map.semantic_dims > 0 and len(idx) > 0:
        if gaussian_map.semantic_dims != tree.dims:
            raise ValueError(f"the map has {gaussian_map.semantic_dims} semantic channels and the "
                             f"tree '{tree.name}' {tree.dims}: not the map's tree")
        out["levels"] = np.asarray(tree.decode(np.asarray(gaussian_map.semantics)[idx], decoder, head=head))
    return out


def level_points(points: dict, level: int) -> Optional[np.ndarray]:
    """The node ids of `level` for each point, or None without semantics."""
    levels = points.get("levels")
    return None if levels is None else levels[:, level]
