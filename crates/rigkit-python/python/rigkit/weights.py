"""Automatic skin weights on any mesh: bone heat (Baran & Popović 2007, Blender's Automatic Weights).

    joints, weights, report = rigkit.weights.heat(vertices, faces, bones)

``vertices`` (V, 3) and ``bones`` (B, 2, 3) (each bone's head and tail, in the vertices' space)
float32 or float64; ``faces`` (F, 3) integers. Returns ``joints`` (V, K) uint16 (indices into
``bones``), ``weights`` (V, K) float32 summing to 1 per vertex, and a dict saying how many vertices
the heat solve weighted and how many the distance fallback took (parts of the mesh that see no
bone), with the mesh's degenerate, non-manifold, boundary and clamped edge counts.
Bad input (no faces, a face repeating a vertex, NaN, bones far outside the mesh) raises rigkit.RigkitError (a ValueError).
"""

from . import _rigkit

__all__ = ["heat"]


def heat(vertices, faces, bones, parents=None, max_influences=4, prune=0.05):
    """Bone-heat weights: ``(joints (V, K), weights (V, K), report)``, K = ``max_influences``.

    Weights below ``prune`` are dropped before normalising (Blender: 0.05).
    """
    return _rigkit.heat(vertices, faces, bones, parents, max_influences, prune)
