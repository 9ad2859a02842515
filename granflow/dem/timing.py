"""LAMMPS's own timing breakdown of a run, read from its log and summed over the run's chunks.

At the end of every ``run`` that has ``post yes`` (the default) LAMMPS writes the loop time and
where it went, one row per section (``Pair``, ``Neigh``, ``Comm``, ``Output``, ``Modify``,
``Other``, and ``Bond`` or ``Kspace`` where the model has them) with its min, average and max
over the MPI ranks::

    Loop time of 0.274779 on 1 procs for 100 steps with 32000 atoms
    ...
    MPI task timing breakdown:
    Section |  min time  |  avg time  |  max time  |%varavg| %total
    ---------------------------------------------------------------
    Pair    | 0.16956    | 0.16956    | 0.16956    |   0.0 | 61.71
    ...
    Other   |            | 0.01096    |            |       |  3.99

``Other`` is the loop time less the other sections, so the average times add up to the loop
time.  A granflow run is many LAMMPS ``run`` commands (chunks); :func:`add_runs` sums their
average times into a JSON-ready mapping and :func:`summary` turns that into seconds and shares.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

_LOOP = re.compile(r"^Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms",
                   re.MULTILINE)
_CPU = re.compile(r"^(\S+)% CPU use with", re.MULTILINE)
_TABLE = "MPI task timing breakdown:"
#: The sections of LAMMPS's timing table, in its order.
SECTIONS = ("Pair", "Neigh", "Comm", "Output", "Modify", "Other")


@dataclass(frozen=True)
class RunTiming:
    """One LAMMPS ``run``: its loop time (s), steps, atoms, MPI ranks and, when LAMMPS printed
    them, the average time (s) of each section and the CPU time of a rank over the loop time in
    percent (below 100 where other processes took the cores part of the time)."""

    loop_s: float
    steps: int
    atoms: int
    procs: int
    sections: dict
    cpu_percent: float | None = None

    @property
    def atom_steps_per_cpu_s(self) -> float:
        """Atom-steps per second of CPU time of one rank, the throughput per core that other
        processes on the machine leave (nearly) unchanged; NaN without the CPU figure."""
        if not self.cpu_percent:
            return float("nan")
        return self.steps * self.atoms / (self.loop_s * self.cpu_percent / 100.0 * self.procs)


def _table(text: str) -> dict:
    """Section -> average time of the breakdown table at the start of ``text`` (empty if none).

    Raises
    ------
    ValueError
        If a row of the table has no readable average time.
    """
    lines = text.splitlines()
    if not lines or lines[0].strip() != _TABLE:
        return {}
    sections = {}
    for line in lines[3:]:  # the title, the column heads and the rule
        cells = [c.strip() for c in line.split("|")]
        if len(cells) != 6:
            break
        try:
            sections[cells[0]] = float(cells[2])
        except ValueError:
            raise ValueError(f"LAMMPS timing table: no average time in row {line!r}") from None
    return sections


def parse_runs(text: str) -> list[RunTiming]:
    """Every run that ended in a LAMMPS log ``text``, in order.

    A run's breakdown is the table that follows its loop-time line before the next run's; runs
    with ``post no`` have none (``sections`` empty).
    """
    matches = list(_LOOP.finditer(text))
    runs = []
    for k, m in enumerate(matches):
        end = matches[k + 1].start() if k + 1 < len(matches) else len(text)
        tail = text[m.end():end]
        at = tail.find(_TABLE)
        cpu = _CPU.search(tail)
        runs.append(RunTiming(loop_s=float(m.group(1)), procs=int(m.group(2)),
                              steps=int(m.group(3)), atoms=int(m.group(4)),
                              sections=_table(tail[at:]) if at >= 0 else {},
                              cpu_percent=float(cpu.group(1)) if cpu else None))
    return runs


def add_runs(totals: dict, runs: list[RunTiming]) -> dict:
    """``totals`` (as returned before, or empty) with ``runs`` added: loop seconds, CPU seconds
    of all ranks, steps, atom-steps, the number of runs and of those without a breakdown,
    seconds per section.  Runs of zero steps (the ``run 0`` before each restart file) time no
    loop and are left out."""
    out = {"loop_s": 0.0, "cpu_s": 0.0, "steps": 0, "atom_steps": 0.0, "runs": 0,
           "runs_without_table": 0, "sections_s": {}}
    out.update({k: v for k, v in totals.items() if k != "sections_s"})
    sections = dict(totals.get("sections_s", {}))
    for run in (r for r in runs if r.steps):
        out["loop_s"] += run.loop_s
        out["cpu_s"] += run.loop_s * (run.cpu_percent or 0.0) / 100.0 * run.procs
        out["steps"] += run.steps
        out["atom_steps"] += float(run.steps) * run.atoms
        out["runs"] += 1
        out["runs_without_table"] += 0 if run.sections else 1
        for name, seconds in run.sections.items():
            sections[name] = sections.get(name, 0.0) + seconds
    out["sections_s"] = sections
    return out


def summary(totals: dict) -> dict:
    """Seconds and percentages of the loop time per section, the loop time, atom-steps/s (by
    LAMMPS's loop time) and atom-steps per CPU second (per core, whatever else ran on the
    machine) of accumulated ``totals``; empty for empty totals."""
    if not totals.get("runs"):
        return {}
    loop = totals["loop_s"]
    sections = totals["sections_s"]
    return {
        "loop_s": loop,
        "steps": totals["steps"],
        "runs": totals["runs"],
        "runs_without_table": totals["runs_without_table"],
        "atom_steps_per_s": totals["atom_steps"] / loop if loop > 0 else float("nan"),
        "atom_steps_per_cpu_s": (totals["atom_steps"] / totals["cpu_s"] if totals.get("cpu_s")
                                 else float("nan")),
        "seconds": dict(sections),
        "percent": {k: 100.0 * s / loop if loop > 0 else float("nan")
                    for k, s in sections.items()},
    }


class LogTail:
    """The text appended to a log file since the previous :meth:`read`, or since this object was
    made for the first read (what the file held before is not read)."""

    def __init__(self, path):
        self.path = Path(path)
        self.offset = self.path.stat().st_size if self.path.exists() else 0

    def read(self) -> str:
        if not self.path.exists():
            return ""
        with open(self.path, "rb") as fh:
            fh.seek(self.offset)
            data = fh.read()
        self.offset += len(data)
        return data.decode(errors="replace")
