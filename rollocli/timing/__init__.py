"""One deterministic scheduler on simulated time."""

from rollocli.timing.scheduler import Scheduler, Task

__all__ = ["Scheduler", "Task"]
