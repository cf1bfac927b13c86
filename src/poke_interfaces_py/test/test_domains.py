"""ROS domain ids are reserved per run: two processes never hold the same one."""
import subprocess
import sys

import pytest

from poke_interfaces_py.domains import DOMAIN_IDS, release_domain_id, reserve_domain_id

pytestmark = pytest.mark.unit

HOLD = ('import sys\n'
        'from poke_interfaces_py.domains import reserve_domain_id\n'
        'print(reserve_domain_id(), flush=True)\n'
        'sys.stdin.readline()\n')


def test_two_processes_are_never_given_the_same_domain():
    holders = [subprocess.Popen([sys.executable, '-c', HOLD], stdin=subprocess.PIPE,
                                stdout=subprocess.PIPE, text=True) for _ in range(3)]
    try:
        theirs = [int(holder.stdout.readline()) for holder in holders]
        mine = reserve_domain_id()
        assert len({*theirs, mine}) == 4
        assert all(domain in DOMAIN_IDS for domain in (*theirs, mine))
        release_domain_id(mine)
    finally:
        for holder in holders:
            holder.communicate('\n', timeout=10)


def test_a_released_domain_can_be_reserved_again_and_one_process_gets_distinct_ones():
    first, second = reserve_domain_id(), reserve_domain_id()
    assert first != second
    release_domain_id(first)
    release_domain_id(second)
    release_domain_id(second)  # giving back twice is harmless
    again = {reserve_domain_id() for _ in range(2)}
    assert first in again or second in again
    for domain in again:
        release_domain_id(domain)
