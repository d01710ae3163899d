
"""Task files -> hybrid automata: schema and loader, restricted expressions, detectors,
compiler, static checks, executor, and the same statechart as a `transitions`
HierarchicalMachine (machine.py), the reference the executor is checked against.

    task = load_task("tasks/peg_in_hole.yaml")          # raises TaskError (file:line:col)
    ex = Executor(compile_task(task), task.axes)
    ex.start(signals, pose); behaviour = ex.tick(signals, pose)
"""

from .compiler import Program, compile_task
from .errors import TaskError
from .executor import Event, Executor
from .loader import load_task, load_task_text
from .schema import Task
from .signals import signal_names
from .validate import validate

__all__ = ["load_task", "load_task_text", "compile_task", "Executor", "Event", "Program", "Task", "TaskError",
           "validate", "signal_names"]
