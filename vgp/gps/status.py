"""How a planning call ended: one vocabulary from the engine up to the command line."""

from __future__ import annotations

from enum import StrEnum


class Status(StrEnum):
    """``unsolvable`` is a proof (the whole search space was searched); ``gave-up`` is an
    incomplete search that ended without a plan, which proves nothing; ``timeout`` is the
    clock or a node budget; ``error`` an invalid plan or a failed peer."""

    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"
    GAVE_UP = "gave-up"
    TIMEOUT = "timeout"
    ERROR = "error"
