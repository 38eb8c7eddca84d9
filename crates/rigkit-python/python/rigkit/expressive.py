"""Expressive animation (rigkit.expressive): the cartoon animation filter on any sampled signal
and line-of-action posing of a chain.

>>> y = rigkit.expressive.cartoon_filter(x, dt=1/120, sigma=0.1, amplitude=1.0)
>>> pose, report = rigkit.expressive.line_of_action(skeleton, "hips", "head", points, view="front")
"""

from . import _rigkit

cartoon_filter = _rigkit.cartoon_filter
line_of_action = _rigkit.line_of_action

__all__ = ["cartoon_filter", "line_of_action"]
