"""Entry point of one MPI rank for ``granflow run --np N``.

``mpiexec -n N python -m granflow.dem.worker SPEC.json`` runs the same :class:`Runner` on every
rank; LAMMPS splits the box with ``processors * * 1`` (never along z), ``gather`` collects frames
in id order and rank 0 writes every file.  :func:`~granflow.dem.mpi.run_scene_mpi` has checked
the output and the checkpoint before (and cleared what ``--overwrite`` clears), so a rank that
starts afresh accepts an existing output.
"""

from __future__ import annotations

import json
import os
import sys

from granflow.dem.runner import RunError, Runner
from granflow.scenes import scene_from_spec


def main(argv: list[str]) -> int:
    spec = json.loads(open(argv[0]).read())
    scene = scene_from_spec(spec["scene"])
    try:
        Runner(scene, spec["out"], resume=spec["resume"], overwrite=not spec["resume"],
               checkpoint_every=spec["checkpoint_every"], progress=spec["progress"],
               halt_after_checkpoint=spec.get("halt_after_checkpoint")).run()
    except RunError as exc:
        if os.environ.get("PMI_RANK", "0") == "0":
            print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
