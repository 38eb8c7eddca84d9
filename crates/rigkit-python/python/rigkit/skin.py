"""Skinning on any data: a palette of (J, 4, 4) matrices, per-vertex joints and weights of any width K.

Arrays may be float32 or float64, in any memory order; results are float32. Weights are
normalised per vertex; a vertex whose weights sum to zero, a joint index outside the palette or a
non-finite value raise ``rigkit.RigkitError`` (a ``ValueError``).

``threads`` caps the threads a call uses. By default a mesh of fewer than 16,384 vertices is
skinned on the calling thread alone, since waking a second thread for a few tens of microseconds
of work costs about as much as it saves; a larger one on rayon's pool (``RAYON_NUM_THREADS``).

To skin the same mesh every frame, bind its influences once and pass only the new palette::

    influences = rigkit.skin.Influences(joints, weights)
    positions, normals = influences.skin(palette, rest_positions, rest_normals, method="dqs")
"""

from typing import Optional, Tuple

import numpy as np

from . import _rigkit

Influences = _rigkit.Influences

__all__ = ["Influences", "lbs", "dqs", "cor", "rigid"]

_Result = Tuple[np.ndarray, Optional[np.ndarray]]


def lbs(palette, joints, weights, positions, normals=None, threads=None) -> _Result:
    """Linear blend skinning: each vertex transformed by the weighted sum of its joints' matrices.

    Returns ``(positions (V, 3), normals (V, 3) or None)``.
    """
    return _rigkit.skin("lbs", palette, joints, weights, positions, normals, threads)


def dqs(palette, joints, weights, positions, normals=None, threads=None) -> _Result:
    """Dual quaternion skinning (Kavan et al. 2008): no collapse under twist. Scale and shear in the
    palette are blended linearly and applied before the rigid part.

    Returns ``(positions (V, 3), normals (V, 3) or None)``.
    """
    return _rigkit.skin("dqs", palette, joints, weights, positions, normals, threads)


def rigid(palette, joints, weights, positions, normals=None, threads=None) -> _Result:
    """Rigid skinning: each vertex follows the joint with its largest weight.

    Returns ``(positions (V, 3), normals (V, 3) or None)``.
    """
    return _rigkit.skin("rigid", palette, joints, weights, positions, normals, threads)


def cor(palette, joints, weights, positions, faces, normals=None, threads=None) -> _Result:
    """Centre-of-rotation skinning (Le & Hodgins 2016): no collapse under twist and no bulge at bent
    joints. Each vertex's centre is computed from the weights over ``faces`` (F, 3), then the vertex
    turns by its bones' blended rotation about the linearly blended centre.

    Returns ``(positions (V, 3), normals (V, 3) or None)``.
    """
    return _rigkit.skin_cor(palette, joints, weights, positions, faces, normals, threads)
