"""The package computes what the command line computes, bit for bit."""

import json

import pytest

import mwfoam


@pytest.mark.parametrize("scheme", ["fire", "newton", "lbfgs"])
def test_a_relaxation_writes_the_state_the_cli_writes(tmp_path, cli, scheme):
    cli("generate", "--n", 80, "--polydispersity", 0.2, "--phi", 0.2, "--seed", 3,
        "-o", "start.json", cwd=tmp_path)
    cli("relax", "start.json", "--phi", 0.15, "--scheme", scheme, "--tolerance", 1e-6,
        "-o", "cli.json", cwd=tmp_path)

    foam = mwfoam.read(tmp_path / "start.json")
    result = foam.relax(phi=0.15, scheme=scheme, tolerance=1e-6)
    foam.write(tmp_path / "py.json")

    from_cli = json.loads((tmp_path / "cli.json").read_text())
    from_py = json.loads((tmp_path / "py.json").read_text())
    assert from_cli.pop("command").startswith("mwfoam relax")
    assert from_py.pop("command") is None
    assert from_py == from_cli  # every number, parsed back to the same float64
    # and the files' text too, but for the command line
    cli_text = (tmp_path / "cli.json").read_text().splitlines()
    py_text = (tmp_path / "py.json").read_text().splitlines()
    differ = [(a, b) for a, b in zip(cli_text, py_text) if a != b]
    assert len(cli_text) == len(py_text)
    assert len(differ) == 1 and '"command"' in differ[0][0], differ[:3]
    assert result.converged and from_cli["converged"] is True
    assert result.iterations == from_cli["iterations"] > 0
    assert result.energy_per_bubble == from_cli["energy_per_bubble"]
    assert result.energies.tolist() == from_cli["bubble_energy"]

    # The relaxed foam is the state it wrote: relaxing it on is `mwfoam relax` of that file.
    cli("relax", "cli.json", "--phi", 0.14, "--scheme", scheme, "--tolerance", 1e-6,
        "-o", "cli2.json", cwd=tmp_path)
    foam.relax(phi=0.14, scheme=scheme, tolerance=1e-6)
    foam.write(tmp_path / "py2.json")
    again_cli = json.loads((tmp_path / "cli2.json").read_text())
    again_py = json.loads((tmp_path / "py2.json").read_text())
    again_cli.pop("command"), again_py.pop("command")
    assert again_py == again_cli


@pytest.mark.parametrize("start, route", [
    # one affine step from 0.25 to 0.12 exceeds the validity limit: steps of 0.01 in φ
    (["--n", 60, "--polydispersity", 0.2, "--phi", 0.25, "--seed", 1],
     "one affine step exceeded the validity limit; continued through φ = 0.24"),
    # a packing past the limit at its own φ (tests/cli.rs): relaxed at 0.13 first
    (["--n", 200, "--polydispersity", 0.2, "--phi", 0.12, "--packed", "--seed", 2],
     "relaxed at φ = 0.13 first"),
])
def test_a_relaxation_by_continuation_writes_the_state_the_cli_writes(tmp_path, cli, start,
                                                                      route):
    cli("generate", *start, "-o", "start.json", cwd=tmp_path)
    log = cli("relax", "start.json", "--phi", 0.12, "-o", "cli.json", cwd=tmp_path).stderr
    assert route in log, log
    foam = mwfoam.read(tmp_path / "start.json")
    relaxed = foam.relax(phi=0.12)
    foam.write(tmp_path / "py.json")
    from_cli = json.loads((tmp_path / "cli.json").read_text())
    from_py = json.loads((tmp_path / "py.json").read_text())
    from_cli.pop("command"), from_py.pop("command")
    assert from_py == from_cli
    assert relaxed.converged and relaxed.phi == pytest.approx(0.12, abs=1e-12)
    assert relaxed.iterations == from_cli["iterations"]


def test_fire_regions_are_the_cli_s_fire_regions(tmp_path, cli):
    cli("generate", "--n", 80, "--polydispersity", 0.2, "--phi", 0.2, "--seed", 3,
        "-o", "start.json", cwd=tmp_path)
    cli("relax", "start.json", "--phi", 0.15, "--fire-regions", 20, "--tolerance", 1e-6,
        "-o", "cli.json", cwd=tmp_path)

    foam = mwfoam.read(tmp_path / "start.json")
    whole = foam.copy()
    in_regions = foam.relax(phi=0.15, fire_regions=20, tolerance=1e-6)
    one_region = whole.relax(phi=0.15, tolerance=1e-6)
    foam.write(tmp_path / "py.json")

    from_cli = json.loads((tmp_path / "cli.json").read_text())
    from_py = json.loads((tmp_path / "py.json").read_text())
    from_cli.pop("command"), from_py.pop("command")
    assert from_py == from_cli
    assert from_py["parameters"]["fire"]["region_bubbles"] == 20
    # Four regions of 20 bubbles take their own path to an equilibrium.
    assert in_regions.converged and one_region.converged
    assert in_regions.iterations != one_region.iterations


def test_generate_makes_the_cli_s_configuration(tmp_path, cli):
    cli("generate", "--n", 50, "--polydispersity", 0.25, "--phi", 0.22, "--seed", 11,
        "--aspect", 1.5, "-o", "start.json", cwd=tmp_path)
    cli("generate", "--n", 50, "--polydispersity", 0.25, "--phi", 0.14, "--seed", 11,
        "--packed", "-o", "packed.json", cwd=tmp_path)
    for name, foam in [
        ("start.json", mwfoam.generate(50, 0.25, 0.22, seed=11, aspect=1.5)),
        ("packed.json", mwfoam.generate(50, 0.25, 0.14, seed=11, packed=True)),
    ]:
        state = json.loads((tmp_path / name).read_text())
        assert list(foam.box) == state["box"], name
        assert foam.radii.tolist() == state["radii"], name
        assert foam.positions.tolist() == state["positions"], name
        assert foam.seed == state["seed"] == 11
