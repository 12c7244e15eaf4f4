"""scripts/tile-xyz: K x K periodic copies of a foam are the same foam, K^2 times larger."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

TILE = Path(__file__).resolve().parents[2] / "scripts" / "tile-xyz"


def test_a_tiled_foam_relaxes_to_the_copies_of_the_foam(tmp_path, cli):
    cli("generate", "--n", 30, "--polydispersity", 0.2, "--phi", 0.14, "--packed",
        "--seed", 1, "-o", "one.xyz", cwd=tmp_path)
    subprocess.run([sys.executable, str(TILE), "one.xyz", "2",
                    "four.xyz"], cwd=tmp_path, check=True)
    cli("relax", "one.xyz", "--phi", 0.14, "-o", "one.json", cwd=tmp_path)
    cli("relax", "four.xyz", "--phi", 0.14, "-o", "four.json", cwd=tmp_path)
    one = json.loads((tmp_path / "one.json").read_text())
    four = json.loads((tmp_path / "four.json").read_text())

    assert four["n_bubbles"] == 4 * one["n_bubbles"] == 120
    assert four["n_contacts"] == 4 * one["n_contacts"] > 0
    assert four["phi"] == pytest.approx(one["phi"], rel=1e-14)  # the box area rounds anew
    # Periodic images: the same trajectory, the same equilibrium per bubble (sums over four
    # times as many terms round differently in the last bits).
    assert four["converged"] and one["converged"]
    assert four["iterations"] == one["iterations"]
    assert four["energy_per_bubble"] == pytest.approx(one["energy_per_bubble"], rel=1e-12)
    assert four["radii"] == one["radii"] * 4
    header = (tmp_path / "four.xyz").read_text().splitlines()[1]
    assert "tiled=2x2" in header and "n_bubbles=120" in header


def test_tiling_refuses_what_it_cannot_tile(tmp_path):
    (tmp_path / "open.xyz").write_text("1\nProperties=species:S:1:pos:R:3\nX 0 0 0\n")
    run = subprocess.run([sys.executable, str(TILE), "open.xyz", "2",
                          "out.xyz"], cwd=tmp_path, capture_output=True, text=True)
    assert run.returncode != 0 and "no Lattice=" in run.stderr
    assert not (tmp_path / "out.xyz").exists()
