"""Entry point of one MPI rank for ``granflow run --np N``.

``mpiexec -n N python -m granflow.dem.worker SPEC.json`` runs the same :class:`Runner` on every
rank; LAMMPS splits the box with ``processors * * 1`` (never along z), ``gather`` collects frames
in id order and rank 0 writes every file.
"""

from __future__ import annotations

import json
import sys

from granflow.dem.runner import Runner
from granflow.scenes import scene_from_spec


def main(argv: list[str]) -> int:
    spec = json.loads(open(argv[0]).read())
    scene = scene_from_spec(spec["scene"])
    Runner(scene, spec["out"], resume=spec["resume"], checkpoint_every=spec["checkpoint_every"],
           progress=spec["progress"]).run()
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
