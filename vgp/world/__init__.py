"""vgp.world: the geometry execution and vision share; no MuJoCo, no OpenCV.

``layout`` (the mixed-pieces board in the world, the top camera's framing), ``port_layout``
(the port's cells and ship slots, the letters containers wear), ``camera`` (the pinhole camera
model and the image a camera gives: what vision reads) and ``glyphs`` (the letters painted on
the top faces). ``vgp.exec`` builds and renders scenes from these; ``vgp.vision`` reads images
with them; neither imports the other.
"""
