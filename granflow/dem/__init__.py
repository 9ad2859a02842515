"""The LAMMPS driver: runs a scene and writes its particle trajectory Dataset."""

from granflow.dem.checkpoint import RunComplete, RunError
from granflow.dem.runner import JammedError, NotSteadyError, RunInterrupted, Runner, run_scene

__all__ = ["JammedError", "NotSteadyError", "RunComplete", "RunError", "RunInterrupted", "Runner", "run_scene"]
