"""Run ``vgp.cli.main.main(argv)`` in a forked child: stdout and stderr captured, a wall timeout
and an address-space limit, so a hang or a memory blow-up is caught and counted, not suffered.

The parent imports vgp (and the planner's heavy modules) once; a fork then costs milliseconds
instead of the 2-3 s start-up of a ``vgp`` process. Shared by tests/fuzz and bench/fuzz_campaign.
"""

from __future__ import annotations

import contextlib
import os
import resource
import select
import signal
import sys
import tempfile
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

# Exit codes the child uses for what the CLI must never do.
EXIT_TRACEBACK = 97  # an exception escaped main()
EXIT_MEMORY = 98  # MemoryError escaped main() (the address-space limit was hit)

# bytes of address space per case beyond what the warm parent maps already (a pytest worker
# that imported MuJoCo and matplotlib maps more than 2 GB): /dev/zero reads stop well before
MEMORY_LIMIT = 2 << 30
# Kernel wait channels of a process blocked opening or reading a FIFO: seen there, a child is
# stuck for good (nothing writes), whatever the machine's speed.
FIFO_WAITS = frozenset({"wait_for_partner", "fifo_open", "pipe_read", "pipe_wait"})


@dataclass(frozen=True)
class Outcome:
    code: int | None  # None: killed at the timeout
    stdout: str
    stderr: str
    seconds: float
    hang: bool = False
    cpu: float = 0.0  # the child's CPU seconds: a hang with little CPU was blocked, not busy
    fifo: bool = False  # the hang: seen blocked opening or reading a FIFO

    @property
    def traceback(self) -> bool:
        return self.code == EXIT_TRACEBACK or "Traceback (most recent call last)" in self.stderr

    @property
    def memory_out(self) -> bool:
        return self.code == EXIT_MEMORY or "MemoryError" in self.stderr

    def problems(self) -> list[str]:
        """What breaks the fuzz property: exit 0/1/2, no traceback, one stderr line for 2."""
        found = []
        if self.hang:
            where = "blocked on a FIFO" if self.fifo else "no answer"
            found.append(f"hang: {where} in {self.seconds:.1f} s ({self.cpu:.1f} s CPU)")
        elif self.memory_out:
            found.append("memory-out")
        elif self.traceback:
            found.append("traceback")
        elif self.code not in (0, 1, 2):
            found.append(f"exit {self.code}")
        if self.code == 2 and len(self.stderr.splitlines()) != 1:
            found.append(f"exit 2 with {len(self.stderr.splitlines())} stderr lines")
        return found


def preload() -> None:
    """Import what commands load lazily, once, so forked children start warm."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    import vgp.cli.main
    import vgp.planning
    import vgp.rules
    import vgp.up_engine  # noqa: F401
    from vgp.pddl import parse_domain, quiet_up

    quiet_up()  # unified-planning's environment and engine factory, built once
    root = Path(__file__).resolve().parent.parent.parent
    for domain in sorted(root.glob("domains/*.pddl")):  # cached by path for the children
        parse_domain(domain)


def _mapped() -> int:
    """Bytes of address space this process maps (``VmSize``)."""
    with open("/proc/self/status", encoding="ascii") as f:
        for line in f:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    return 0


def _child(argv: list[str], out: int, err: int, cwd: str, memory: int, cpu: int) -> None:
    try:
        os.setpgid(0, 0)
        os.chdir(cwd)
        limit = _mapped() + memory
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu + 5))  # SIGXCPU, then SIGKILL
        os.dup2(out, 1)
        os.dup2(err, 2)
        sys.stdin = open(os.devnull, encoding="utf-8")  # noqa: SIM115
        sys.stdout = open(1, "w", encoding="utf-8", errors="backslashreplace", closefd=False)  # noqa: SIM115
        sys.stderr = open(2, "w", encoding="utf-8", errors="backslashreplace", closefd=False)  # noqa: SIM115
        from vgp.cli.main import main

        try:
            code = main(argv)
        except SystemExit as e:  # argparse: --help, usage errors
            code = e.code if isinstance(e.code, int) else (0 if e.code is None else 2)
        except MemoryError:
            code = EXIT_MEMORY
            sys.stderr.write("MemoryError\n")
        except BaseException:
            code = EXIT_TRACEBACK
            traceback.print_exc()
        sys.stdout.flush()
        sys.stderr.flush()
    except BaseException:  # the capture itself failed: say so, never return into the parent
        code = EXIT_TRACEBACK
        try:
            traceback.print_exc()
        finally:
            os._exit(code)
    os._exit(code)


def _wchan(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/wchan").read_text()
    except OSError:
        return ""


def run(
    argv: list[str], timeout: float, cwd: str | Path = ".", memory: int = MEMORY_LIMIT,
    cpu: float | None = None, watch_fifo: bool = False,
) -> Outcome:
    """``main(argv)`` in a forked child killed (with its process group) after ``timeout`` s of
    wall time or ``cpu`` s of CPU time (default: ``timeout``), or once it is seen blocked on a
    FIFO when ``watch_fifo``: a hang either way."""
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        sys.stdout.flush()
        sys.stderr.flush()
        start = time.monotonic()
        pid = os.fork()
        if pid == 0:  # pragma: no cover - the child
            _child(argv, out.fileno(), err.fileno(), str(cwd), memory,
                   int(timeout if cpu is None else cpu) + 1)
        hang, status, blocked = False, 0, 0
        deadline = start + timeout
        while True:
            done, status, usage = os.wait4(pid, os.WNOHANG)
            if done:
                if os.WIFSIGNALED(status) and os.WTERMSIG(status) in (signal.SIGXCPU,
                                                                       signal.SIGKILL):
                    hang = True  # the CPU limit
                break
            blocked = blocked + 1 if watch_fifo and _wchan(pid) in FIFO_WAITS else 0
            if time.monotonic() > deadline or blocked >= 20:
                hang = True
                for target in (-pid, pid):
                    with contextlib.suppress(ProcessLookupError):
                        os.kill(target, signal.SIGKILL)
                _, status, usage = os.wait4(pid, 0)
                break
            select.select([], [], [], 0.005)
        seconds = time.monotonic() - start
        code = None if hang else os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        return Outcome(
            code,
            out.read().decode("utf-8", "backslashreplace"),
            err.read().decode("utf-8", "backslashreplace"),
            seconds,
            hang,
            usage.ru_utime + usage.ru_stime,
            hang and blocked >= 20,
        )
