"""USD in the binary crate format (.usdc), through PyPI ``usd-core``.

rigkit's core writes USD as ``.usda`` text (UsdSkel: skeleton, clips, skinned meshes; see
``rigkit convert``). This module turns that text into ``.usdc`` with usd-core's own writer, so the
binary file is exactly what Pixar's library makes of the text layer:

>>> import rigkit.usd
>>> rigkit.usd.save_usdc("CesiumMan.glb", "CesiumMan.usdc")   # needs: pip install usd-core

Command line: ``python -m rigkit.usd IN OUT.usdc``. usd-core is imported only when called.
"""

import os
import sys
import tempfile

__all__ = ["is_usdc", "save_usdc", "usda_to_usdc"]


def is_usdc(path):
    """True when the file at ``path`` starts with the crate format's magic bytes ``PXR-USDC``."""
    with open(path, "rb") as f:
        return f.read(8) == b"PXR-USDC"


def _pxr():
    try:
        from pxr import Sdf, Usd
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "rigkit.usd needs usd-core (Pixar's USD from PyPI): pip install usd-core"
        ) from e
    return Sdf, Usd


def _check_usdc(path):
    if os.path.splitext(os.fspath(path))[1].lower() != ".usdc":
        raise ValueError(f"{os.fspath(path)}: file name: expected a .usdc extension")


def usda_to_usdc(usda, usdc):
    """Writes the ``.usda`` layer ``usda`` as ``usdc`` (crate format) with usd-core.

    Writes through a temporary file beside ``usdc`` and renames it, so a failure leaves no partial
    file. Raises ``ValueError`` when ``usdc`` does not end in ``.usdc`` or usd-core refuses.
    """
    _check_usdc(usdc)
    Sdf, _ = _pxr()
    layer = Sdf.Layer.FindOrOpen(os.fspath(usda))
    if layer is None:
        raise ValueError(f"{os.fspath(usda)}: usd-core could not open the layer")
    usdc = os.fspath(usdc)
    folder = os.path.dirname(os.path.abspath(usdc))
    fd, tmp = tempfile.mkstemp(suffix=".usdc", dir=folder)
    os.close(fd)
    try:
        if not layer.Export(tmp):
            raise ValueError(f"{usdc}: usd-core could not write the layer")
        if not is_usdc(tmp):
            raise ValueError(f"{usdc}: usd-core did not write the crate format")
        # mkstemp makes the file private; give it the mode any new file gets.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, usdc)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def save_usdc(input, output):
    """Reads ``input`` (any file ``rigkit.load`` reads) and writes ``output`` as ``.usdc``.

    The stage is rigkit's ``.usda`` export (``rigkit.convert``), written by usd-core in the crate
    format; ``output`` must end in ``.usdc``.
    """
    _check_usdc(output)
    _pxr()
    from . import convert

    with tempfile.TemporaryDirectory() as tmp:
        usda = os.path.join(tmp, "stage.usda")
        convert(os.fspath(input), usda)
        usda_to_usdc(usda, output)


def main(argv=None):
    """``python -m rigkit.usd IN OUT.usdc``; prints ``rigkit: FILE: problem`` and exits 1 on error."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2:
        print("usage: python -m rigkit.usd IN OUT.usdc", file=sys.stderr)
        return 2
    try:
        save_usdc(args[0], args[1])
    except (ValueError, ImportError, OSError) as e:
        # rigkit's OSError carries (errno, message); print the message.
        text = e.args[-1] if isinstance(e, OSError) and len(e.args) == 2 else e
        print(f"rigkit: {text}", file=sys.stderr)
        return 1
    print(f"wrote {args[1]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
