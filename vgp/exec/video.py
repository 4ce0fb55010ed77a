"""The run's pictures: an mp4 of the perspective and top cameras side by side, PNG snapshots.

Shared by ``vgp execute`` (:mod:`vgp.cli.execute`) and ``vgp run`` (the simulated world of
:mod:`vgp.replan.sim_world`). OpenCV loads when a :class:`Frames` is made, not on import, so
the CLI's start-up stays light.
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
                 top_arm: bool = True) -> None:
        import cv2

        self.size, self.fps = size, fps
        self.side, self.top_arm = side, top_arm
        self.caption = "start"
        self.pngs: list[str] = []
        self.frames = 0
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
            w, h = size
            panels = 3 if side is not None else 2
            writer = cv2.VideoWriter(video, cv2.VideoWriter.fourcc(*"mp4v"), fps,
                                     (panels * w, h))
            if not writer.isOpened():
                raise VgpError(f"{video}: cannot write mp4 video: this OpenCV build "
                               f"({cv2.__version__}) has no 'mp4v' writer or the path is not "
                               "writable; use --png-dir for snapshots instead")
            self.writer = writer
        self.video = video

    def image(self, sim: ArmSimulation) -> np.ndarray:
        import cv2
        import numpy as np

        w, h = self.size
        pictures = [sim.render("perspective", w, h), sim.render("top", w, h,
                                                               show_arm=self.top_arm)]
        if self.side is not None:
            pictures.append(_letterbox(self.side(), w, h))
        both = np.hstack(pictures)
        bgr = np.ascontiguousarray(cv2.cvtColor(both, cv2.COLOR_RGB2BGR))
        scale = max(0.35, h / 600)
        cv2.putText(bgr, self.caption, (8, 8 + round(30 * scale)), cv2.FONT_HERSHEY_SIMPLEX,
                    scale, (255, 255, 255), max(1, round(2 * scale)), cv2.LINE_AA)
        return bgr

    def _frame(self, sim: ArmSimulation) -> None:
        self.writer.write(self.image(sim))
        self.frames += 1

    def _png(self, sim: ArmSimulation, name: str) -> None:
        import cv2

        assert self.png_dir is not None
        path = self.png_dir / name
        if not cv2.imwrite(str(path), self.image(sim)):
            raise VgpError(f"{path}: cannot write the PNG snapshot")
        self.pngs.append(str(path))

    def hold(self, sim: ArmSimulation, seconds: float) -> None:
        """Still frames of the scene as it is now, for ``seconds`` of playback."""
        if self.writer is not None:
            for _ in range(max(1, round(self.fps * seconds))):
                self._frame(sim)

    # ExecutionObserver
    def started(self, sim: ArmSimulation) -> None:
        if self.writer is not None:
            sim.set_frame_hook(lambda: self._frame(sim), 1.0 / self.fps)
        if self.png_dir is not None:
            self._png(sim, "step-000-start.png")

    def before(self, index: int, action: ActionLike) -> None:
        self.caption = f"step {index + 1}: (" + " ".join((action.name, *action.args)) + ")"

    def stepped(self, sim: ArmSimulation, result: StepResult) -> None:
        self.caption = f"after step {result.index + 1}: {'ok' if result.ok else 'FAILED'}"
        self.hold(sim, 0.5)  # the result, for half a second
        if self.png_dir is not None:
            self._png(sim, f"step-{result.index + 1:03d}.png")

    def close(self) -> None:
        if self.writer is not None:
            self.writer.release()
            self.writer = None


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
