"""Run and campaign reports: one self-contained folder whose index.html a browser shows with
its video playing for the run's duration, every image and plot drawn and no console error.

The page is opened in headless Chromium (Debian's ``chromium``; found on PATH, else installed
with apt-get where this runs as root; the test skips, saying why, only where neither works).
A copy of the page gets a probe script that reports, once everything has loaded, what the
browser itself measured: the video's duration and decoding, each image's natural size, every
error event and console.error."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from vgp.cli import main

os.environ.setdefault("MUJOCO_GL", "egl")

SCENARIO = """domain: mixed_pieces
cell_size: 0.05
arm: [0, 0]
initial: |
  A . .
  . . X
goal: |
  . . A
  X . .
events:
  - {at_step: 1, move: [1, 2], to: [1, 1]}
"""

PROBE = """<script>
(() => {
  const errors = [];
  window.addEventListener("error", e => errors.push(
      e.message || ("failed to load " + (e.target.src || e.target.currentSrc || "?"))), true);
  const log = console.error;
  console.error = (...a) => { errors.push(a.join(" ")); log(...a); };
  function done() {
    const v = document.querySelector("video");
    const out = {errors,
      images: [...document.images].map(i => [i.getAttribute("src"), i.complete,
                                             i.naturalWidth, i.naturalHeight]),
      video: v ? {duration: v.duration, readyState: v.readyState, width: v.videoWidth,
                  error: v.error ? v.error.code : null} : null};
    const pre = document.createElement("pre");
    pre.id = "vgp-probe";
    pre.textContent = JSON.stringify(out);
    document.body.appendChild(pre);
  }
  window.addEventListener("load", () => {
    const v = document.querySelector("video");
    if (!v || v.readyState >= 1) { done(); return; }
    v.addEventListener("loadedmetadata", done);
    v.addEventListener("error", done);
  });
})();
</script>"""


def _chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if found := shutil.which(name):
            return found
    if os.geteuid() != 0 or shutil.which("apt-get") is None:
        pytest.skip("no chromium on PATH and no apt-get as root to install Debian's")
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    got = subprocess.run(["apt-get", "install", "-y", "-qq", "chromium"], env=env,
                         capture_output=True, text=True, timeout=900)
    if got.returncode != 0 or shutil.which("chromium") is None:
        pytest.skip(f"apt-get install chromium failed: {got.stderr.strip()[-300:]}")
    return str(shutil.which("chromium"))


def _browse(page: Path, screenshot: Path | None = None) -> dict[str, object]:
    """What Chromium measured on ``page`` (through a probed copy beside it)."""
    chromium = _chromium()
    probed = page.with_name("probe.html")
    probed.write_text(page.read_text(encoding="utf-8").replace("</body>", PROBE + "</body>"),
                      encoding="utf-8")
    flags = [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--mute-audio",
             "--allow-file-access-from-files", "--virtual-time-budget=20000"]
    run = subprocess.run([*flags, "--dump-dom", probed.as_uri()], capture_output=True,
                         text=True, timeout=180)
    found = re.search(r'<pre id="vgp-probe">(.*?)</pre>', run.stdout, re.S)
    assert found, f"no probe result; chromium said: {run.stderr[-800:]}"
    if screenshot is not None:
        subprocess.run([*flags, f"--screenshot={screenshot}", "--window-size=1300,2400",
                        page.as_uri()], capture_output=True, timeout=180, check=False)
    probed.unlink()
    result: dict[str, object] = json.loads(found[1].replace("&quot;", '"').replace("&amp;", "&"))
    return result


def _check_images(seen: dict[str, object], folder: Path, at_least: int) -> None:
    images = seen["images"]
    assert isinstance(images, list) and len(images) >= at_least, images
    for src, complete, w, h in images:
        assert complete and w > 0 and h > 0, f"{src} not drawn"
        assert (folder / src).is_file()
    assert seen["errors"] == [], seen["errors"]


def test_run_report_plays_its_video_and_draws_everything(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sc = tmp_path / "s.yaml"
    sc.write_text(SCENARIO, encoding="utf-8")
    folder = tmp_path / "report"
    assert main(["run", str(sc), "--report", str(folder), "--db", str(tmp_path / "p.sqlite"),
                 "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    page = folder / "index.html"
    assert data["report"] == str(page) and (folder / "run.mp4").is_file()
    assert json.loads((folder / "run.json").read_text(encoding="utf-8"))["steps"] == data["steps"]
    text = page.read_text(encoding="utf-8")
    assert text.count("<tr") == data["steps"] + 1  # the timeline: a row per step
    assert sum(data["replans"].values()) >= 1 and "planned cost" in text
    seen = _browse(page, tmp_path / "run.png")
    video = seen["video"]
    assert isinstance(video, dict) and video["error"] is None and video["readyState"] >= 1
    assert video["width"] == 3 * 480
    assert abs(video["duration"] - data["video_s"]) <= 0.2, (video, data["video_s"])
    _check_images(seen, folder, 6)  # three boards, three plots


def test_experiment_report_draws_its_table_and_plot(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = tmp_path / "campaign"
    assert main(["experiment", "--episodes", "2", "--symbolic", "--domain", "mixed_pieces",
                 "--rows", "4", "--cols", "4", "--blocks", "5", "--labels", "2",
                 "--improve", "0", "--report", str(folder)]) == 0
    out = capsys.readouterr().out
    page = folder / "index.html"
    assert out.splitlines()[-1] == f"report: {page}"
    table = json.loads((folder / "experiment.json").read_text(encoding="utf-8"))
    text = page.read_text(encoding="utf-8")
    assert all(f"<td>{p}</td>" in text for p in table)  # a row per policy
    seen = _browse(page)
    assert seen["video"] is None
    _check_images(seen, folder, 1)


def test_report_folder_that_cannot_be_made_is_refused_up_front(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x", encoding="utf-8")
    sc = tmp_path / "s.yaml"
    sc.write_text(SCENARIO, encoding="utf-8")
    assert main(["run", str(sc), "--symbolic", "--report", str(blocker)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{blocker}: a report is a folder") and err.count("\n") == 1
