"""What a worker may use: the limits and their defaults (standard library only, so the
command line can show them without loading the grader's machinery)."""

from __future__ import annotations

MEMORY_MB = 3072  # address space of the worker
MIN_MEMORY_MB = 256  # Python with numpy and pymunk maps about 150 MB before agent code runs
FILE_MB = 64  # the largest file agent code may write
OUTPUT_CHARS = 8000  # characters of an agent's printed output kept per test
PROCESSES = 64  # processes of a root grader's worker user; design note 101 otherwise
WORKER_USER = "nobody"  # whom the worker runs as when the grader runs as root


class Limits:
    """What a worker may use. CPU time and wall-clock time are per test and come with
    each request (the CPU limit defaults to the time limit); memory is the address space
    of the worker; files, the largest file it may write; output, the characters of
    printed output kept per test; ``drop_to_user``, whom a root grader's worker becomes
    where it cannot have a user of its own (None: it stays root). (A plain class: a
    dataclass would cost ``--help`` the import of inspect.)"""

    FIELDS = ("memory_mb", "file_mb", "output_chars", "processes", "drop_to_user")

    def __init__(
        self,
        memory_mb: int = MEMORY_MB,
        file_mb: int = FILE_MB,
        output_chars: int = OUTPUT_CHARS,
        processes: int = PROCESSES,
        drop_to_user: str | None = WORKER_USER,
    ):
        self.memory_mb = memory_mb
        self.file_mb = file_mb
        self.output_chars = output_chars
        self.processes = processes
        self.drop_to_user = drop_to_user

    def settings(self) -> dict:
        """The limits as the worker receives them (JSON)."""
        return {name: getattr(self, name) for name in self.FIELDS}

    def __eq__(self, other) -> bool:
        return isinstance(other, Limits) and self.settings() == other.settings()

    def __repr__(self) -> str:
        return f"Limits({', '.join(f'{k}={v!r}' for k, v in self.settings().items())})"
