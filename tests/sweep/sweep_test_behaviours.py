"""A behaviour for the sweep's tests: a mission whose process dies (imported by name from a tree)."""

import os
import signal

from py_trees.common import Status

from skills.base import Skill


class KillSelf(Skill):
    """Prints a line, then kills its own process with SIGKILL (the OOM killer's way) on its first tick."""

    PORTS = ()

    def update(self) -> Status:
        print("KillSelf: about to die", flush=True)
        os.kill(os.getpid(), signal.SIGKILL)
        return Status.RUNNING
