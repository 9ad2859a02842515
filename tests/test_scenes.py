"""Scene specifications: presets, derived constants and refusal of bad input."""

import subprocess
import sys

import pytest
from click.testing import CliRunner

from granflow.cli import main
from granflow.scenes import SCALES, SCENE_NAMES, SceneError, make_scene, scene_from_spec, scene_spec


@pytest.mark.parametrize("name", SCENE_NAMES)
@pytest.mark.parametrize("scale", SCALES)
def test_every_scene_and_scale_is_valid(name, scale):
    s = make_scene(name, scale)
    assert scene_from_spec(scene_spec(s)) == s
    assert s.stiffness_number >= (1e5 if scale == "paper" else 1e4)


def test_stiffness_holds_at_the_base_of_shear_under_gravity():
    """k_n by hand for the quick shear with gravity: the bottom wall carries the top wall's
    P_wall = 2 plus the weight of a 20 d gap at phi = 0.6 under G = 1, so P = 2 + 0.6 * 20 = 14
    and k_n = 1e4 * 14 * d = 1.4e5; LAMMPS gets that number."""
    s = make_scene("shear_gravity", "quick")
    assert (s.P_wall, s.H, s.phi_guess, s.G, s.theta_deg) == (2.0, 20.0, 0.6, 1.0, 0.0)
    assert s.resolved_material.k_n == pytest.approx(1.4e5, rel=1e-12)
    pair = " ".join(s.resolved_material.lammps_pair_commands())
    assert "gran/hooke/history 140000 " in pair, pair


def test_tiny_scale_stays_small():
    for name in SCENE_NAMES:
        s = make_scene(name, "tiny")
        assert s.n_particles() <= 3000
        assert s.n_particles() * s.total_steps_max() < 2e8  # well under a minute at ~1e7/s


def test_paper_scale_has_the_papers_boxes():
    chute = make_scene("inclined_chute", "paper")
    assert (chute.Lx, chute.Ly) == (120.0, 40.0)
    assert chute.n_particles() == 131566
    planar = make_scene("simple_shear", "paper")
    assert (planar.Lx, planar.Ly) == (20.0, 16.0)


def test_quick_chute_keeps_the_papers_material_per_area():
    quick, paper = make_scene("inclined_chute", "quick"), make_scene("inclined_chute", "paper")
    assert quick.particles_per_area == pytest.approx(paper.particles_per_area)
    assert quick.Ly == paper.Ly == 40.0


def test_gravity_directions():
    assert make_scene("shear_gravity", "tiny").gravity_vector == pytest.approx((0, 0, -1))
    assert make_scene("vertical_chute", "tiny").gravity_vector == pytest.approx((1, 0, 0), abs=1e-12)
    assert make_scene("tilted_chute", "tiny").gravity_vector == pytest.approx(
        (3**0.5 / 2, 0, -0.5))


@pytest.mark.parametrize("name, overrides, culprit", [
    ("nonsense", {}, "unknown scene"),
    ("simple_shear", {"bogus": "1"}, "bogus"),
    ("simple_shear", {"P_wall": "-1"}, "P_wall"),
    ("simple_shear", {"H": "0"}, "H"),
    ("simple_shear", {"Lx": "1.0"}, "Lx"),
    ("simple_shear", {"H": "3"}, "H = 3"),
    ("simple_shear", {"wall_thickness": "0.5"}, "wall_thickness"),
    ("simple_shear", {"stiffness_number": "5000"}, "stiffness_number"),
    ("simple_shear", {"n_frames": "0"}, "n_frames"),
    ("simple_shear", {"P_wall": "abc"}, "P_wall"),
    ("concave", {"G_concave": "1.0"}, "G_concave"),
    ("inclined_chute", {"tan_theta": "0"}, "tan_theta"),
    ("inclined_chute", {"tan_theta": "inf"}, "tan_theta"),
    ("inclined_chute", {"particles_per_area": "2"}, "particles_per_area"),
    ("tilted_chute", {"theta_deg": "120"}, "theta_deg"),
    ("simple_shear", {"fields": "velocity,pressure"}, "pressure"),
    ("simple_shear", {"material.restitution": "2"}, "restitution"),
    ("inclined_chute", {"tan_theta": "1.5"}, "tan_theta = 1.5 is steeper than any steady flow"),
    ("inclined_chute", {"tan_theta": "1.0"}, "tan_theta"),
    ("simple_shear", {"V_wall": "1e9"}, "V_wall = 1e\\+09 .* inertial number"),
    ("concave", {"V_wall": "inf"}, "V_wall"),
    ("simple_shear", {"seed": "-1"}, "seed must be .* positive"),
    ("simple_shear", {"seed": "0"}, "seed"),
    ("simple_shear", {"t_settle": "abc"}, "t_settle"),
    ("simple_shear", {"insertion": "grid"}, "insertion must be one of"),
])
def test_bad_input_is_refused_naming_the_culprit(name, overrides, culprit):
    with pytest.raises(SceneError, match=culprit):
        make_scene(name, "tiny", **overrides)


def test_optional_fields_read_numbers_and_none():
    assert make_scene("simple_shear", "tiny", t_settle="30").t_settle == 30.0
    assert make_scene("simple_shear", "tiny", t_settle="none").t_settle is None


@pytest.mark.parametrize("args, culprit", [
    (["simple_shear", "--np", "0"], "--np"),
    (["simple_shear", "--np", "-3"], "--np"),
    (["simple_shear", "--omp", "0"], "--omp"),
    (["simple_shear", "--checkpoint-every", "-5"], "--checkpoint-every"),
    (["simple_shear", "--checkpoint-every", "nan"], "--checkpoint-every"),
    (["simple_shear", "--set", "V_wall=1e9"], "V_wall"),
    (["simple_shear", "--set", "seed=-1"], "seed"),
    (["inclined_chute", "--set", "tan_theta=1.5"], "tan_theta"),
])
def test_run_refuses_bad_options_before_lammps_starts(tmp_path, monkeypatch, args, culprit):
    import granflow.dem.runner

    def no_lammps():
        raise AssertionError("LAMMPS started")

    monkeypatch.setattr(granflow.dem.runner, "lammps_module", no_lammps)
    out = tmp_path / "t.nc"
    result = CliRunner().invoke(main, ["run", *args, "--scale", "tiny", "--out", str(out)])
    assert result.exit_code == 2, result.output
    assert result.stderr.startswith("error:") and culprit in result.stderr
    assert not out.exists() and not out.with_name(out.name + ".work").exists()


def test_cli_refuses_bad_input_before_lammps_and_writes_nothing(tmp_path):
    out = tmp_path / "sub" / "t.nc"
    for args in (["inclined_chute", "--set", "tan_theta=-0.5"],
                 ["simple_shear", "--set", "stiffness_number=10"],
                 ["simple_shear", "--set", "nope=1"]):
        proc = subprocess.run([sys.executable, "-m", "granflow", "run", *args, "--scale", "tiny",
                               "--out", str(out)], capture_output=True, text=True)
        assert proc.returncode != 0
        assert "error:" in proc.stderr
        assert not out.exists() and not out.parent.exists()
    proc = subprocess.run([sys.executable, "-m", "granflow", "run", "simple_shear", "--scale",
                           "tiny", "--out", "/proc/granflow/t.nc"], capture_output=True, text=True)
    assert proc.returncode != 0 and "not writable" in proc.stderr


def test_scenes_command_lists_every_scene_and_scale():
    proc = subprocess.run([sys.executable, "-m", "granflow", "scenes"], capture_output=True,
                          text=True, check=True)
    for name in SCENE_NAMES:
        assert sum(line.startswith(name + " ") for line in proc.stdout.splitlines()) == 3
