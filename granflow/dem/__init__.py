"""The LAMMPS driver: runs a scene and writes its particle trajectory Dataset."""

from granflow.dem.runner import NotSteadyError, RunError, Runner, run_scene

__all__ = ["NotSteadyError", "RunError", "Runner", "run_scene"]
