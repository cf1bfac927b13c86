"""ROS domain ids reserved per run, so that runs on one machine cannot hear each other.

Tests, benchmarks and the demo start their nodes in a domain of their own; two of them
running at once (two test suites, a benchmark beside the tests) must not pick the same.
"""
from __future__ import annotations

import fcntl
import os
import tempfile
from pathlib import Path
from typing import IO

DOMAIN_IDS = range(1, 102)
"""ROS_DOMAIN_IDs handed out: ROS 2's portable range is 0-101, and 0 is everyone's default."""
DOMAIN_LOCK_DIR = Path(tempfile.gettempdir()) / 'poke_ros_domains'

_reserved: dict[int, IO[str]] = {}  # domain id -> its locked file


def reserve_domain_id() -> int:
    """A ROS_DOMAIN_ID that no other process on this machine holds, so that parallel runs
    (two test suites, a benchmark beside the tests) cannot mix their traffic.

    Each id is an exclusive lock on a file of DOMAIN_LOCK_DIR, held until
    `release_domain_id` or the end of this process (the kernel drops it even on SIGKILL).
    """
    DOMAIN_LOCK_DIR.mkdir(exist_ok=True)
    first = os.getpid() % len(DOMAIN_IDS)
    for k in range(len(DOMAIN_IDS)):
        domain = DOMAIN_IDS[(first + k) % len(DOMAIN_IDS)]
        if domain in _reserved:
            continue
        handle = open(DOMAIN_LOCK_DIR / f'{domain}.lock', 'w')
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            continue
        _reserved[domain] = handle
        return domain
    raise RuntimeError(f'every ROS domain id in {DOMAIN_IDS.start}..{DOMAIN_IDS.stop - 1} is '
                       f'held by a process of this machine (locks in {DOMAIN_LOCK_DIR})')


def release_domain_id(domain: int) -> None:
    """Give back a domain id of `reserve_domain_id` (nothing if this process does not hold it)."""
    handle = _reserved.pop(domain, None)
    if handle is not None:
        handle.close()
