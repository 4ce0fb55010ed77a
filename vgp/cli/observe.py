"""``vgp observe SCENARIO.yaml``: build and render the scenario's scene, run vision on it.

The simulated top camera (:mod:`vgp.exec.camera`) renders a frame; vision
(:mod:`vgp.vision.observe`) reads it with the scene's layout.

Prints the observed board in the scenario's own text form (the tokens of its ``initial:``
block for mixed pieces, of its ``bays:`` block for the port; ``?`` marks a cell or container
that cannot be read) and a line saying whether it matches the ground truth, writes the
camera image annotated with the cells, letters and confidences (``--png``, like the paper's
Fig. 7), and with ``--json`` one JSON object with
the confidences, the ground truth read back from the simulator and their comparison.

This module is imported by the CLI at start-up: MuJoCo and OpenCV load only when the command
runs.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from vgp.cli.argtypes import seed


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``observe`` command to the CLI's subparsers; ``func`` is :func:`run_observe`."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "observe", help="render a scenario's scene and read it with the vision pipeline",
        description="Build and render the scenario's scene in the simulator, read the top "
        "camera's frame with the vision pipeline, print the board as read and whether it "
        "matches the simulator's ground truth.")
    p.add_argument("scenario", metavar="SCENARIO.yaml", help="a mixed_pieces or port scenario")
    p.add_argument("--png", metavar="OUT.png", help="write the annotated camera image")
    p.add_argument("--seed", type=seed, default=0,
                   help="seed of the sensor noise and of --perturb (default 0)")
    p.add_argument("--perturb", action="store_true",
                   help="random camera error, lighting, blur and noise drawn from --seed")
    p.add_argument("--size", type=int, default=640, metavar="PX",
                   help="camera image width and height (default 640)")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object: observation, confidences, ground truth")
    p.set_defaults(func=run_observe)
    return p


def _load(path: str) -> Any:
    from vgp.errors import InputError
    from vgp.model.mixed_pieces import load_mixed_pieces
    from vgp.model.port import load_port
    from vgp.model.yamlio import load_yaml

    doc = load_yaml(path)
    domain = doc.get("domain")
    if domain == "mixed_pieces":
        return load_mixed_pieces(doc)
    if domain == "port":
        return load_port(doc)
    raise InputError(f"vision observes mixed_pieces and port scenarios, not {domain!r}",
                     doc.path, *doc.position("domain"))


def run_observe(args: argparse.Namespace) -> int:
    """Body of ``vgp observe``; exit status 0 (errors are raised as ``VgpError``)."""
    import numpy as np

    from vgp.errors import InputError
    from vgp.exec.camera import Perturbation, capture
    from vgp.model.mixed_pieces import grid_text
    from vgp.model.port import PortScenario
    from vgp.vision.compare import compare, compare_port

    if args.png and Path(args.png).suffix.lower() != ".png":  # before the rendering, not after
        raise InputError("--png writes a PNG image: give a file name ending in .png", args.png)
    from vgp.vision.observe import Observation, PortObservation, annotate, observe

    scenario = _load(args.scenario)
    if not 64 <= args.size <= 1280:
        raise InputError(f"--size must be 64..1280 pixels, not {args.size}")
    rng = np.random.default_rng(args.seed)
    perturbation = Perturbation.random(rng) if args.perturb else Perturbation(noise_sigma=2.0)
    out: dict[str, Any] = {"scenario": str(args.scenario), "seed": args.seed,
                           "perturbation": perturbation.__dict__}
    if isinstance(scenario, PortScenario):
        from vgp.exec.port_sim import PortSimulation

        psim = PortSimulation(scenario)
        try:
            frame = capture(psim, args.size, args.size, perturbation, rng)
            obs = observe(frame, scenario, psim.layout)
            ws = psim.world_state()
        finally:
            psim.close()
        assert isinstance(obs, PortObservation)
        text = obs.text()
        out["observed"] = obs.to_json()
        out["truth"] = {"bays": ws.text.splitlines(),
                        "misplaced": [m.container for m in ws.misplaced]}
        out["comparison"] = compare_port(scenario, ws.state, obs).to_json()
    else:
        from vgp.exec.sim import Simulation

        sim = Simulation.from_scenario(scenario)
        try:
            frame = capture(sim, args.size, args.size, perturbation, rng)
            obs = observe(frame, scenario, sim.layout)
            truth = sim.world_state()
        finally:
            sim.close()
        assert isinstance(obs, Observation)
        text = obs.text()
        out["observed"] = obs.to_json()
        out["truth"] = {"grid": grid_text(truth.grid).splitlines(),
                        "misplaced": [m.block for m in truth.misplaced]}
        out["comparison"] = compare(truth.grid, obs).to_json()
    if args.png:
        import cv2

        img = annotate(obs, scale=2 if args.size <= 480 else 1)
        path = Path(args.png)
        if not cv2.imwrite(str(path), cv2.cvtColor(img, cv2.COLOR_RGB2BGR)):
            raise InputError("cannot write the image", path)
        out["png"] = str(path)
    if args.json:
        print(json.dumps(out, default=str))
    else:
        from vgp.cli.labels import label_mapping

        sys.stdout.write(text)
        print(_verdict(out["comparison"]))
        if mapping := label_mapping(scenario):
            print(mapping)
        if args.png:
            print(f"annotated image: {args.png}")
    return 0


def _verdict(comparison: dict[str, Any]) -> str:
    """One line: does the reading match the simulator's ground truth, and where not."""
    diffs = comparison["differences"]
    if comparison["dm"] == 0 and not comparison["add"] and not comparison["delete"]:
        return "matches the ground truth (read back from the simulator)"
    where = "; ".join(
        f"{d['kind']} {d['label'] or ''} {d['expected'] or '-'} -> {d['observed'] or '-'}"
        .replace("  ", " ") for d in diffs) or "predicates differ"
    return (f"DIFFERS from the ground truth (read back from the simulator): dm "
            f"{comparison['dm']:g}; {where}")
