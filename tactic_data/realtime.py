"""Real-time scheduling for the threads that must keep a rate (the control loop, the skin driver)."""

from __future__ import annotations

import logging
import os
from collections.abc import Callable

log = logging.getLogger(__name__)


def realtime_thread(priority: int, who: str) -> Callable[[], None] | None:
    """Run the calling thread SCHED_FIFO at ``priority`` (Linux, needs CAP_SYS_NICE).

    Returns the call that restores the thread's previous policy, or None when ``priority`` <= 0 or the
    system refuses (logged, naming ``who``; the thread then keeps normal scheduling). Threads and processes
    the thread starts meanwhile inherit the policy.
    """
    if priority <= 0:
        return None
    try:
        before = os.sched_getscheduler(0), os.sched_getparam(0)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (PermissionError, OSError, AttributeError) as exc:
        log.warning("%s: SCHED_FIFO %d refused (%s); running at normal scheduling priority", who, priority, exc)
        return None
    return lambda: os.sched_setscheduler(0, *before)
