"""analysis/campaign.py --list: each run's trajectory in runs/ and its entry in the catalog."""

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "analysis" / "campaign.py"


def load_script():
    spec = importlib.util.spec_from_file_location("analysis_campaign", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_list_shows_the_catalog_status_beside_the_trajectory(tmp_path, monkeypatch, capsys):
    """A fresh clone has no runs/ but a catalog: the runs it holds are listed as catalogued
    (once every run was shown as plain missing)."""
    campaign = load_script()
    monkeypatch.setattr(campaign, "RUNS_DIR", tmp_path)     # no trajectories, as on a clone
    first = campaign.RUNS[0][0]
    (tmp_path / f"{first}.traj.nc").touch()                 # but this one's
    assert campaign.main(["--list"]) == 0
    rows = {line.split()[2]: line.split()[:2] for line in capsys.readouterr().out.splitlines()[1:]}
    names = {e["name"] for e in json.loads((ROOT / "catalog" / "index.json").read_text())["entries"]}
    assert set(rows) == {label for label, _, _ in campaign.RUNS}
    for label, (in_runs, in_catalog) in rows.items():
        assert in_runs == ("yes" if label == first else "--"), label
        assert in_catalog == ("yes" if label in names else "--"), label
    assert any(status == "yes" for _, status in rows.values())
