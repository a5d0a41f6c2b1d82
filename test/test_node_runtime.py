"""node_common.runtime ends the spin on the primary's `finished` (exit 0), a node's `failed`
(exit 1), a callback that raises (exit 1, logged) and SIGINT (exit 0), while events keep coming
(a 1 kHz timer), and runs the stop hooks with the reason."""

import re
import signal

import pytest

from conftest import REPO

SCRIPT = REPO / "test" / "runtime_node.py"
ENDINGS = {  # ending -> (exit status, the stop hook's reason)
    "finish": (0, "finished"),
    "fail": (1, "failed"),
    "raise": (1, "callback failed"),
}


def start(group, ending):
    group.env["PYTHONPATH"] = str(REPO)  # node_common from this checkout
    return group.python(str(SCRIPT), ending, cwd=str(REPO))


def stopped(out):
    match = re.search(r"stopped: (.+) after (\d+) ticks", out)
    assert match, out
    return match.group(1), int(match.group(2))


@pytest.mark.parametrize("ending", sorted(ENDINGS))
def test_the_spin_ends_on_finish_failure_or_a_raising_callback(ros_processes, ending):
    process = start(ros_processes, ending)
    out, err = process.communicate(timeout=120.0)  # it ends by itself
    expected_status, expected_reason = ENDINGS[ending]
    assert process.returncode == expected_status, out + err
    reason, ticks = stopped(out)
    assert reason == expected_reason
    # a raising callback ends the spin at once; finished and failed within the periodic check
    assert ticks == 200 if ending == "raise" else ticks >= 200, out
    if ending == "raise":
        assert "a callback failed, stopping every node" in err and "tick 200 raised" in err


def test_sigint_ends_the_spin_with_status_0(ros_processes):
    process = start(ros_processes, "spin")
    assert process.stdout.readline().strip() == "ticked 200"
    status, out, err = ros_processes.stop(process, sig=signal.SIGINT, timeout=60.0)
    assert status == 0, out + err
    assert stopped(out)[0] == "SIGINT"
