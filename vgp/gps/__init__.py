"""The GPS-style means-ends engine: domain-independent, never imports simulation code."""

from vgp.gps.ground import GroundTask, ground
from vgp.gps.policy import Context, EstimatePolicy, Policy
from vgp.gps.search import Limits, SearchResult, dfs, gbfs, means_ends
from vgp.gps.status import Status
from vgp.gps.task import Operator, Task

__all__ = [
    "Context", "EstimatePolicy", "GroundTask", "Limits", "Operator", "Policy", "SearchResult",
    "Status", "Task", "dfs", "gbfs", "ground", "means_ends",
]
