"""rigkit: character animation from the skeleton to the crowd (Rust core, numpy arrays).

>>> import rigkit
>>> asset = rigkit.load("CesiumMan.glb")
>>> pose = asset.clips[0].sample(0.5)
>>> model = asset.skeleton.fk(pose)            # (J, 4, 4) float32
>>> positions, normals = asset.meshes[0].skin(model, method="dqs")

Every error rigkit raises is a ``rigkit.RigkitError`` (a ``ValueError``); arrays read from objects
are read-only copies.
"""

from ._rigkit import (
    Asset,
    Clip,
    Crowd,
    FileFormatError,
    Pose,
    RigkitError,
    RigkitFileNotFoundError,
    RigkitKeyError,
    RigkitOSError,
    Skeleton,
    SkinnedMesh,
    add_layer,
    blend,
    convert,
    load,
    retarget,
    solve_ik,
)
from . import expressive, motion, physics, skin, weights
from . import batch

__all__ = [
    "Asset",
    "Clip",
    "Crowd",
    "FileFormatError",
    "Pose",
    "RigkitError",
    "RigkitFileNotFoundError",
    "RigkitKeyError",
    "RigkitOSError",
    "Skeleton",
    "add_layer",
    "batch",
    "blend",
    "convert",
    "expressive",
    "motion",
    "physics",
    "SkinnedMesh",
    "load",
    "retarget",
    "skin",
    "solve_ik",
    "weights",
]
