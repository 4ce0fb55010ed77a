"""vgp.vision: reading the board's top view (the paper's §4).

``letters`` draws synthetic boards, ``features`` turns cells into statistics and the Frey &
Slate letter features, ``mlp`` is the one-hidden-layer backpropagation network, ``cells``
reads a rectified board image cell by cell and ``train`` fits the shipped model. ``board``
finds the board in a camera image and recovers the camera pose, ``register`` does it for the
port from depth, ``observe`` turns a frame into the observed world model and ``compare``
measures it against the expected one.

Vision reads images with the geometry of :mod:`vgp.world` (a camera model, a layout) and
imports nothing of :mod:`vgp.exec`: rendering a simulated image is execution's.
"""

from vgp.errors import VgpError


class VisionError(VgpError):
    """Vision input that cannot be used: a bad image shape, model file or symbol."""


__all__ = ["VisionError"]
