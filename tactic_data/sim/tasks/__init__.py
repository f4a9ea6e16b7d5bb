"""The seed's three tasks; importing this package registers them in :data:`TASKS`."""

from tactic_data.sim.tasks.base import TASKS, Policy, Task, register_task
from tactic_data.sim.tasks import limb_repositioning, maze, side_rollover  # noqa: F401  (registers)

__all__ = ["TASKS", "Policy", "Task", "register_task"]
