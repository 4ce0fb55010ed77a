"""What the renders print on the port's containers, said where it is not their own name."""

from __future__ import annotations

from typing import Any


def label_mapping(scenario: Any) -> str | None:
    """One line naming every container whose top face shows another letter (vision reads 12
    letters, so the others wear one of them); None for mixed pieces or when all wear their own
    names."""
    from vgp.model.port import PortScenario
    from vgp.world.port_layout import container_labels

    if not isinstance(scenario, PortScenario):
        return None
    labels = container_labels(c.name for c in scenario.containers)
    other = [f"{name} wears {letter}" for name, letter in labels.items()
             if letter != name.upper()]
    if not other:
        return None
    return ("letters on the containers in the renders (vision reads 12 letters): "
            + ", ".join(other))
