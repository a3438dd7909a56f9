"""Object clustering by perceivable properties (§9.7.4): agglomerative hierarchical clustering
and the elbow criterion, so that each cluster gets its own affordance network.

The robots know the objects' properties (§9.7.1.1): mass, width, height, friction and shape. The
features are these, each standardised (z-score over the objects seen; a constant one drops out),
shape one-hot. scikit-learn's `AgglomerativeClustering` (Ward linkage) merges bottom-up; at every
level the clustering is measured by the sum over clusters of the squared distances to their
means (ours: §9.7.4 says "the sum of the clusters' mean square error"; the per-cluster mean
hides how big a merged cluster is, the sum is what Ward's linkage minimises).

The elbow (ours, the thesis: "stop the agglomeration process if the error increases steeply from
one level to the next"): with SSE(k) the error at k clusters and Delta_k = SSE(k - 1) - SSE(k) the
increase of merging k clusters into k - 1, the chosen k is the one whose Delta_k is the largest
multiple of the next increase Delta_{k+1}; if that multiple is below `steep` (3), or Delta_k is
below `min_gain` (10 %) of SSE(1), the objects form one cluster.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from swarm.protocol import SeenObject

SHAPES = ("sphere", "cube", "cylinder")
"""The shapes of Tab. 9.3."""


def object_features(objects: Sequence[SeenObject]) -> np.ndarray:
    """(n, 4 + 3): mass, width, height, friction standardised, shape one-hot."""
    num = np.array([[o.mass, o.width, o.height, o.friction] for o in objects], dtype=float).reshape(-1, 4)
    sd = num.std(axis=0)
    z = np.where(sd > 0, (num - num.mean(axis=0)) / np.where(sd > 0, sd, 1.0), 0.0)
    shape = np.array([[o.shape == s for s in SHAPES] for o in objects], dtype=float).reshape(-1, len(SHAPES))
    return np.hstack([z, shape])


def sse(features: np.ndarray, labels: np.ndarray) -> float:
    """Sum over clusters of the squared distances to the cluster mean."""
    return float(sum(((features[labels == c] - features[labels == c].mean(axis=0)) ** 2).sum()
                     for c in np.unique(labels)))


def cluster_objects(features: np.ndarray, max_clusters: int = 8, steep: float = 3.0,
                    min_gain: float = 0.1) -> np.ndarray:
    """Cluster labels 0..k-1 for each object by the elbow criterion (module docstring)."""
    from sklearn.cluster import AgglomerativeClustering

    x = np.asarray(features, dtype=float)
    n = len(x)
    if n < 3:
        return np.zeros(n, dtype=np.int64)
    k_max = min(max_clusters + 1, n)
    labels = {1: np.zeros(n, dtype=np.int64)}
    for k in range(2, k_max + 1):
        labels[k] = AgglomerativeClustering(n_clusters=k, linkage="ward").fit_predict(x).astype(np.int64)
    err = {k: sse(x, lab) for k, lab in labels.items()}
    if err[1] <= 0:
        return labels[1]
    best, best_ratio = 1, 0.0
    for k in range(2, k_max):
        gain, next_gain = err[k - 1] - err[k], err[k] - err[k + 1]
        ratio = gain / max(next_gain, 1e-12 * err[1])
        if gain >= min_gain * err[1] and ratio > best_ratio:
            best, best_ratio = k, ratio
    return labels[best] if best_ratio >= steep else labels[1]
