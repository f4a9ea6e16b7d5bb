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


MCL_CURRENT, MCL_FUTURE, MCL_ONFAULT = 1, 2, 4  # <sys/mman.h> on Linux


def lock_memory(who: str) -> Callable[[], None] | None:
    """Keep the process's memory resident while a real-time loop runs (``mlockall``, Linux).

    Pages the process has touched, and those it touches later, are locked as they are faulted in
    (MCL_ONFAULT: the mapped but unused parts of large libraries are not read in). Without it the kernel may
    reclaim a cold page of the loop's code or data (memory pressure, or a proactive reclaimer such as DAMON)
    and the next tick then waits on a major page fault for tens of milliseconds. Needs CAP_IPC_LOCK or
    an unlimited RLIMIT_MEMLOCK; otherwise logged, naming ``who``, and the loop runs unlocked. Returns the
    call that unlocks (``munlockall``), or None when refused.
    """
    import ctypes
    import ctypes.util
    import resource

    soft, _ = resource.getrlimit(resource.RLIMIT_MEMLOCK)
    if soft != resource.RLIM_INFINITY and os.geteuid() != 0:
        # with a finite limit, MCL_FUTURE would make later allocations (a thread stack, an array) fail mid-loop
        log.warning("%s: not locking memory (RLIMIT_MEMLOCK is %d bytes; raise it to unlimited, e.g. "
                    "`ulimit -l unlimited`, or grant CAP_IPC_LOCK)", who, soft)
        return None
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        if libc.mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) != 0:
            raise OSError(ctypes.get_errno(), os.strerror(ctypes.get_errno()))
    except (OSError, AttributeError) as exc:
        log.warning("%s: cannot lock memory (mlockall: %s); page faults may delay it", who, exc)
        return None
    return lambda: libc.munlockall()
