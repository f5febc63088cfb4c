"""Task adapters; importing this package registers every task."""
import tasks.maniskill_tasks  # noqa: F401
import tasks.real_tasks  # noqa: F401
import tasks.robosuite_tasks  # noqa: F401
import tasks.twin_tasks  # noqa: F401
