"""The run's pictures: an mp4 of the perspective and top cameras side by side, PNG snapshots.

Shared by ``vgp execute`` (:mod:`vgp.cli.execute`) and ``vgp run`` (the simulated world of
:mod:`vgp.replan.sim_world`). OpenCV loads when a :class:`Frames` is made, not on import, so
the CLI's start-up stays light.

The video is H.264 in yuv420p (what browsers, GitHub, Jupyter and VS Code play), written by
the ffmpeg binary that the ``imageio-ffmpeg`` wheel ships: nothing is downloaded at run time.
Every panel has a label strip above it naming what it shows.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from vgp.errors import InputError, VgpError

if TYPE_CHECKING:
    import numpy as np

    from vgp.exec.motion import ActionLike
    from vgp.exec.physics import ArmSimulation, StepResult


class Frames:
    """Video frames every ``1 / fps`` simulated second of motion, and still frames between.

    ``caption`` is written on every frame; :meth:`hold` adds still frames (a step's result, a
    disturbance); PNG snapshots go to ``png_dir`` after each step. ``side`` gives a third
    picture to show on the right (RGB, any size; ``vgp run`` shows what vision read), and
    ``top_arm=False`` draws the top camera without the arm, as vision sees the board.
    """

    def __init__(self, video: str | None, png_dir: str | None, size: tuple[int, int],
                 fps: float, side: Callable[[], np.ndarray | None] | None = None,
                 top_arm: bool = True, side_label: Callable[[], str] | None = None) -> None:
        self.size, self.fps = size, fps
        self.side, self.top_arm = side, top_arm
        self.side_label = side_label or (lambda: "what vision read")
        self.caption = "start"
        self.pngs: list[str] = []
        self.frames = 0
        self.on_frame: Callable[[int], None] | None = None  # hears the count: progress
        self.writer: Any = None
        self.png_dir = Path(png_dir) if png_dir else None
        if self.png_dir is not None:
            try:
                self.png_dir.mkdir(parents=True, exist_ok=True)
            except OSError as e:
                raise InputError(f"cannot create the PNG directory: {e.strerror}",
                                 png_dir) from None
        if video:
            if Path(video).suffix.lower() != ".mp4":
                raise InputError("the video must be an .mp4 file", video)
            self.writer = _H264Writer(video, self.frame_shape(), fps)
        self.video = video

    def frame_shape(self) -> tuple[int, int]:
        """(width, height) of a whole frame: the panels side by side under their labels,
        padded to even sizes (yuv420p halves both)."""
        w, h = self.size
        panels = 3 if self.side is not None else 2
        return _even(panels * w), _even(h + _label_px(h))

    def image(self, sim: ArmSimulation) -> np.ndarray:
        """One frame (RGB): the labelled panels, the caption written over the first."""
        import cv2
        import numpy as np

        w, h = self.size
        pictures = [sim.render("perspective", w, h), sim.render("top", w, h,
                                                               show_arm=self.top_arm)]
        labels = ["scene (perspective camera)",
                  "top camera" + ("" if self.top_arm else " (as vision sees it, no arm)")]
        if self.side is not None:
            pictures.append(_letterbox(self.side(), w, h))
            labels.append(self.side_label())
        strip = _label_px(h)
        panels = [np.vstack([_label(text, w, strip), np.ascontiguousarray(p[..., :3])])
                  for text, p in zip(labels, pictures, strict=True)]
        rgb = np.hstack(panels)
        fw, fh = self.frame_shape()
        if rgb.shape[:2] != (fh, fw):  # odd sizes: pad to even with black
            padded = np.zeros((fh, fw, 3), np.uint8)
            padded[: rgb.shape[0], : rgb.shape[1]] = rgb
            rgb = padded
        scale = max(0.35, h / 600)
        cv2.putText(rgb, self.caption, (8, strip + 8 + round(30 * scale)),
                    cv2.FONT_HERSHEY_SIMPLEX, scale, (255, 255, 255), max(1, round(2 * scale)),
                    cv2.LINE_AA)
        return rgb

    def _frame(self, sim: ArmSimulation) -> None:
        self.writer.write(self.image(sim))
        self.frames += 1
        if self.on_frame is not None:
            self.on_frame(self.frames)

    def _png(self, sim: ArmSimulation, name: str) -> None:
        import cv2

        assert self.png_dir is not None
        path = self.png_dir / name
        if not cv2.imwrite(str(path), cv2.cvtColor(self.image(sim), cv2.COLOR_RGB2BGR)):
            raise VgpError(f"{path}: cannot write the PNG snapshot")
        self.pngs.append(str(path))

    def hold(self, sim: ArmSimulation, seconds: float) -> None:
        """Still frames of the scene as it is now, for ``seconds`` of playback."""
        if self.writer is not None:
            for _ in range(max(1, round(self.fps * seconds))):
                self._frame(sim)

    @staticmethod
    def result_caption(index: int, ok: bool) -> str:
        return f"after step {index + 1}: {'ok' if ok else 'FAILED'}"

    # ExecutionObserver
    def started(self, sim: ArmSimulation) -> None:
        if self.writer is not None:
            sim.set_frame_hook(lambda: self._frame(sim), 1.0 / self.fps)
        if self.png_dir is not None:
            self._png(sim, "step-000-start.png")

    def before(self, index: int, action: ActionLike) -> None:
        self.caption = f"step {index + 1}: (" + " ".join((action.name, *action.args)) + ")"

    def stepped(self, sim: ArmSimulation, result: StepResult) -> None:
        self.caption = self.result_caption(result.index, result.ok)
        self.hold(sim, 0.5)  # the result, for half a second
        if self.png_dir is not None:
            self._png(sim, f"step-{result.index + 1:03d}.png")

    def close(self) -> None:
        if self.writer is not None:
            self.writer.release()
            self.writer = None


class _H264Writer:
    """Frames (RGB, one size) to an H.264 yuv420p mp4 through imageio-ffmpeg's ffmpeg."""

    def __init__(self, path: str, size: tuple[int, int], fps: float) -> None:
        try:
            import imageio_ffmpeg
        except ImportError as e:
            raise VgpError(f"cannot write mp4 video: imageio-ffmpeg is not installed ({e}); "
                           "use --png-dir for snapshots instead") from None
        try:
            with open(path, "wb"):  # refuse an unwritable path here, not at the first frame
                pass
        except OSError as e:
            raise InputError(f"cannot write the video: {e.strerror}", path) from None
        self.path, self.size = path, size
        # faststart: the index first, so a browser plays the file while it loads
        self._gen = imageio_ffmpeg.write_frames(
            path, size, fps=fps, codec="libx264", pix_fmt_in="rgb24", pix_fmt_out="yuv420p",
            quality=None, macro_block_size=1, ffmpeg_log_level="error",
            output_params=["-crf", "23", "-preset", "veryfast", "-movflags", "+faststart"])
        self._gen.send(None)

    def write(self, rgb: np.ndarray) -> None:
        import numpy as np

        self._gen.send(np.ascontiguousarray(rgb))

    def release(self) -> None:
        try:
            self._gen.close()
        except (OSError, RuntimeError) as e:  # ffmpeg failed (disk full, ...)
            raise VgpError(f"{self.path}: writing the video failed: {e}") from None


def _label_px(h: int) -> int:
    """Height of the label strip above panels ``h`` pixels high."""
    return _even(max(16, round(h / 15)))


def _even(n: int) -> int:
    return n + (n % 2)


def _label(text: str, w: int, h: int) -> np.ndarray:
    """A dark strip ``w`` x ``h`` with ``text`` in it (RGB)."""
    import cv2
    import numpy as np

    strip = np.full((h, w, 3), 40, np.uint8)
    scale = 0.6 * h / 24
    thick = max(1, round(h / 24))
    (tw, _), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, thick)
    if tw > w - 8:  # too long for the panel: smaller, not cut
        scale *= (w - 8) / tw
    cv2.putText(strip, text, (4, round(h * 0.72)), cv2.FONT_HERSHEY_SIMPLEX, scale,
                (235, 235, 235), thick, cv2.LINE_AA)
    return strip


def _letterbox(rgb: np.ndarray | None, w: int, h: int) -> np.ndarray:
    """``rgb`` scaled to fit a ``w`` x ``h`` picture, centred on black (all black for None)."""
    import cv2
    import numpy as np

    out = np.zeros((h, w, 3), np.uint8)
    if rgb is None:
        return out
    scale = min(w / rgb.shape[1], h / rgb.shape[0])
    sw, sh = max(1, round(rgb.shape[1] * scale)), max(1, round(rgb.shape[0] * scale))
    small = cv2.resize(np.ascontiguousarray(rgb), (sw, sh), interpolation=cv2.INTER_AREA)
    x0, y0 = (w - sw) // 2, (h - sh) // 2
    out[y0 : y0 + sh, x0 : x0 + sw] = small[..., :3]
    return out
