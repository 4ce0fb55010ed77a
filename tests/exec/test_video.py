"""The run's video: H.264 yuv420p (plays in browsers), labelled panels, the vision panel naming
the step whose frame it shows, one step numbering with the monitor's lines."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest

from vgp.exec.physics import ArmSimulation
from vgp.exec.video import Frames
from vgp.model.mixed_pieces import MixedPiecesScenario
from vgp.replan.disturb import Disturbance
from vgp.replan.domain import adapter_for
from vgp.replan.learning import Learner
from vgp.replan.loop import StepLine, run_episode
from vgp.replan.replanner import Replanner
from vgp.replan.sim_world import SimWorld, SimWorldOptions


def _scenario() -> MixedPiecesScenario:
    initial = (("A", None, None), (None, None, None))
    goal = ((None, None, "A"), (None, None, None))
    return MixedPiecesScenario(2, 3, 0.05, (0, 0), initial, goal)


def _meta(path: Path) -> dict[str, object]:
    reader = imageio_ffmpeg.read_frames(str(path))
    meta: dict[str, object] = next(reader)
    reader.close()
    return meta


def _spy(monkeypatch: pytest.MonkeyPatch) -> list[tuple[str, str]]:
    """Records the caption and the vision panel's label of every video frame written."""
    seen: list[tuple[str, str]] = []
    inner = Frames._frame

    def frame(self: Frames, sim: ArmSimulation) -> None:
        seen.append((self.caption, self.side_label()))
        inner(self, sim)

    monkeypatch.setattr(Frames, "_frame", frame)
    return seen


def test_episode_video_is_h264_yuv420p_with_the_vision_panel_of_its_step(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    seen = _spy(monkeypatch)
    sc = _scenario()
    video = tmp_path / "run.mp4"
    options = SimWorldOptions(frame_size=(160, 120), fps=4.0, event_hold_s=0.5)
    world = SimWorld(sc, [Disturbance(1, "move", cell=(0, 1), to=(1, 2))], 0, 0.0, str(video),
                options=options)
    adapter = adapter_for(sc)
    lines: list[StepLine] = []
    try:
        report = run_episode(adapter, world, Replanner(adapter, "learned", None,
                                                       Learner.fresh(adapter.domain, 0)),
                             store=False, monitor=lines.append)
    finally:
        world.close()
    assert report.success, report.reason
    meta = _meta(video)
    assert meta["codec"] == "h264" and str(meta["pix_fmt"]).startswith("yuv420p")
    # three panels of 160 x 120 under a 16 px label strip
    assert meta["size"] == (480, 136)
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(video))
    assert frames == len(seen) > 0 and seconds == pytest.approx(frames / 4.0, abs=0.3)
    # The monitor counts steps from 1, as the video's captions do.
    assert [line.step for line in lines] == list(range(1, report.steps + 1))
    results = {(c, v) for c, v in seen if c.startswith("after step")}
    assert results, seen[:5]
    for caption, label in results:  # a step's result is shown with that step's reading
        n = caption.split()[2].rstrip(":")
        assert label == f"what vision read after step {n}", (caption, label)


def test_frame_has_a_label_strip_above_each_panel(tmp_path: Path) -> None:
    world = SimWorld(_scenario(), video_path=str(tmp_path / "v.mp4"),
                     options=SimWorldOptions(frame_size=(160, 120)))
    try:
        assert world.frames is not None
        img = world.frames.image(world.sim)
    finally:
        world.close()
    assert img.shape == (136, 480, 3)
    strip, body = img[:16], img[16:]
    for k in range(3):  # each strip: text (bright pixels) on a dark ground
        panel = strip[:, 160 * k : 160 * (k + 1)]
        assert np.median(panel) < 60 and (panel > 200).any(), k
    assert body.std() > 10  # pictures under the strips


def test_unwritable_video_path_is_bad_input(tmp_path: Path) -> None:
    from vgp.errors import InputError

    with pytest.raises(InputError, match="cannot write the video"):
        Frames(str(tmp_path / "missing" / "v.mp4"), None, (64, 48), 4.0)
