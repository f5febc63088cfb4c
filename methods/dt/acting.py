"""What both DT policies share when they act (the one-by-one DTPolicy, methods/dt/policy.py, and
the batched DTEpisodes, methods/dt/batched_policy.py): acting runs on one intra-op thread."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import torch


@contextmanager
def one_intra_op_thread() -> Iterator[None]:
    """A single-step forward is far too small for intra-op threads: on a busy 2-core machine two
    threads make it 10-50x slower (OpenMP waits), so acting runs on one and restores the count."""
    threads = torch.get_num_threads()
    if threads > 1:
        torch.set_num_threads(1)
    try:
        yield
    finally:
        if threads > 1:
            torch.set_num_threads(threads)
