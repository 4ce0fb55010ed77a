"""Independent jobs (an experiment's replicates, a benchmark's instances) run one after the
other, or as Ray tasks on a local Ray started for them or on an existing cluster.

Ray is an optional extra (``pip install 'vgp[ray]'``) and is imported only here, and only when
it is used: the sequential path never imports it. Results come back in the order of the
arguments, never in the order the tasks finish, so a merge of them is the same however many
workers ran them.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

from vgp.errors import InputError

A = TypeVar("A")
R = TypeVar("R")

NO_RAY = "Ray is not installed: pip install 'vgp[ray]'"


def check_ray(workers: int, address: str | None) -> None:
    """Refuse, before any work, parallel jobs when Ray is missing."""
    if workers > 1 or address:
        import importlib.util

        if importlib.util.find_spec("ray") is None:
            raise InputError(NO_RAY)


def run_tasks(fn: Callable[[A], R], args_list: Sequence[A], workers: int = 1,
              address: str | None = None,
              on_result: Callable[[int, R], None] | None = None) -> list[R]:
    """``[fn(a) for a in args_list]``: in this process when ``workers`` is 1 and there is no
    ``address``; otherwise as Ray tasks, on a local Ray of ``workers`` CPUs started and shut
    down here, or on the cluster at ``address`` (``auto``, ``ray://host:10001``, ...).
    ``on_result(index, result)`` hears of each result as it arrives (for progress only: in
    completion order under Ray)."""
    if workers < 1:
        raise InputError("--workers must be at least 1")
    if workers == 1 and not address:
        out = []
        for i, a in enumerate(args_list):
            out.append(fn(a))
            if on_result:
                on_result(i, out[-1])
        return out
    check_ray(workers, address)
    return _on_ray(fn, args_list, workers, address, on_result)


def _on_ray(fn: Callable[[A], R], args_list: Sequence[A], workers: int, address: str | None,
            on_result: Callable[[int, R], None] | None) -> list[R]:
    import logging
    import os

    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # nothing sent from a campaign
    # Ray runs its workers at nice 15 by default: beside any other load they starved (100x
    # slower under two busy processes), and planner clocks that never bind at nice 0 did.
    # A local Ray started here is the campaign itself: its workers run at our priority.
    os.environ.setdefault("RAY_worker_niceness", str(os.nice(0)))
    import ray

    started_here = not ray.is_initialized()
    if started_here:
        options: dict[str, Any] = {"include_dashboard": False, "logging_level": logging.ERROR,
                                   "log_to_driver": False, "configure_logging": True}
        try:
            if address:
                _probe(address)
                ray.init(address=address, **options)
            else:
                ray.init(num_cpus=workers, **options)
        except (ConnectionError, ValueError, RuntimeError) as e:
            raise InputError(f"cannot start or join Ray ({one_line_of(e)})") from None
    try:
        remote: Any = ray.remote(num_cpus=1, max_retries=0)(_call)  # any callable, shipped by value
        refs = [remote.remote(fn, a) for a in args_list]
        index = {ref: i for i, ref in enumerate(refs)}
        results: dict[int, R] = {}
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                try:
                    value = ray.get(ref)
                except ray.exceptions.RayTaskError as e:
                    cause = e.cause  # the task's own exception, e.g. an InputError
                    raise cause if isinstance(cause, Exception) else e from None
                results[index[ref]] = value
                if on_result:
                    on_result(index[ref], value)
        return [results[i] for i in range(len(refs))]
    finally:
        if started_here:
            ray.shutdown()


PROBE_S = 5.0  # [s] to open a connection to a cluster's address before Ray is asked to join


def _probe(address: str) -> None:
    """Refuse an address nothing listens on: Ray itself retries such an address for minutes.
    ``auto`` and forms without a port are left to Ray."""
    import socket
    from urllib.parse import urlsplit

    parts = urlsplit(address if "://" in address else f"ray://{address}")
    try:
        host, port = parts.hostname, parts.port
    except ValueError:
        raise InputError(f"--ray-address {address!r}: the port is not a number") from None
    if host is None or port is None:
        return
    try:
        socket.create_connection((host, port), timeout=PROBE_S).close()
    except OSError as e:
        raise InputError(f"--ray-address {address}: cannot connect to {host}:{port} "
                         f"({e.strerror or e})") from None


def _call(fn: Callable[[A], R], a: A) -> R:
    return fn(a)


def one_line_of(e: BaseException) -> str:
    return " ".join(str(e).split()) or type(e).__name__


# Student's t, two-sided 95% (0.975 quantile), by degrees of freedom; 1.96 beyond 30.
_T975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179,
         2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
         2.060, 2.056, 2.052, 2.048, 2.045, 2.042)


def mean_ci95(values: Sequence[float], bounds: tuple[float, float] | None = None
              ) -> tuple[float, float, float]:
    """The mean and its two-sided 95% confidence interval (Student's t over the values as
    independent replicates), clipped to ``bounds`` (a ratio's 0..1); one value: an interval
    of width 0, as the spread is unknown."""
    m = statistics.fmean(values)
    if len(values) < 2:
        return m, m, m
    df = len(values) - 1
    t = _T975[df - 1] if df <= len(_T975) else 1.96
    half = t * statistics.stdev(values) / math.sqrt(len(values))
    lo, hi = m - half, m + half
    if bounds is not None:
        lo, hi = max(lo, bounds[0]), min(hi, bounds[1])
    return m, lo, hi
