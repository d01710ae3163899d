
"""Task files -> hybrid automata: schema and loader, restricted expressions, detectors,
compiler to a transitions HierarchicalMachine, static checks, executor.

    task = load_task("tasks/peg_in_hole.yaml")          # raises TaskError (file:line:col)
    ex = Executor(compile_task(task), task.axes)
    ex.start(signals, pose); behaviour = ex.tick(signals, pose)
"""

from .compiler import Program, compile_task
from .errors import TaskError
from .executor import Event, Executor
from .loader import load_task
from .schema import Task
from .signals import ROBOT_AXES, SignalBuilder, signal_names
from .validate import validate

__all__ = ["load_task", "compile_task", "Executor", "Event", "Program", "Task", "TaskError",
           "validate", "signal_names", "SignalBuilder", "ROBOT_AXES"]
