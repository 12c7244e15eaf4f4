"""Relaxed foams leave mwfoam: GSD with the contact network as bonds (read back with gsd),
extended XYZ read by ASE."""

import numpy as np
import pytest

import mwfoam

gsd_hoomd = pytest.importorskip("gsd.hoomd")


@pytest.fixture(scope="module")
def relaxed():
    foam = mwfoam.generate(60, 0.2, 0.2, seed=4)
    result = foam.relax(phi=0.14)
    assert result.converged, result.reason
    return foam, result


def read_frame(path):
    with gsd_hoomd.open(path, "r") as trajectory:
        assert len(trajectory) == 1
        return trajectory[0]


def test_a_gsd_file_holds_the_foam_centred_in_a_2d_box(tmp_path, relaxed):
    foam, result = relaxed
    foam.write(tmp_path / "relaxed.gsd")
    assert not (tmp_path / "relaxed.gsd.tmp").exists()
    f = read_frame(tmp_path / "relaxed.gsd")
    lx, ly = foam.box
    assert f.configuration.dimensions == 2
    assert np.array_equal(f.configuration.box, np.float32([lx, ly, 0, 0, 0, 0]))
    p = f.particles.position
    assert f.particles.N == len(foam) and p.shape == (len(foam), 3) and np.all(p[:, 2] == 0)
    half = np.float32([lx / 2, ly / 2])
    assert np.all(p[:, :2] >= -half) and np.all(p[:, :2] < half)
    # our [0, L) shifted by −L/2, to single precision
    expected = (foam.positions - [lx / 2, ly / 2]).astype(np.float32)
    assert np.array_equal(p[:, :2], expected)
    assert np.array_equal(f.particles.diameter, (2 * foam.radii).astype(np.float32))
    assert f.particles.types == ["bubble"] and np.all(f.particles.typeid == 0)
    assert f.log["phi"][0] == result.phi == foam.phi
    assert f.log["energy_per_bubble"][0] == result.energy_per_bubble
    assert f.log["max_net_force"][0] == result.max_net_force
    assert f.log["z"][0] == result.z and f.log["z_isostatic"][0] == result.z_isostatic
    assert f.log["converged"][0] == 1 and f.log["iterations"][0] == result.iterations


def test_the_contacts_are_bonds_with_their_forces_and_deformations(tmp_path, relaxed):
    foam, result = relaxed
    foam.write(tmp_path / "relaxed.gsd")
    f = read_frame(tmp_path / "relaxed.gsd")
    c = result.contacts
    assert f.bonds.N == result.n_contacts > 0 and f.bonds.types == ["contact"]
    assert np.array_equal(f.bonds.group, np.c_[c["i"], c["j"]])
    for key in ("force", "x_ij", "x_ji"):
        assert f.log[f"bonds/{key}"].dtype == np.float64
        assert np.array_equal(f.log[f"bonds/{key}"], c[key]), key
    # A bond's minimum-image length is the contact distance of eq. (11),
    # d_ij = R_i + R_j − x_ij − x_ji, to the single precision of the positions.
    box = f.configuration.box[:2].astype(np.float64)
    p = f.particles.position[:, :2].astype(np.float64)
    i, j = f.bonds.group.T
    d = p[j] - p[i]
    d -= box * np.round(d / box)
    r = foam.radii
    eq11 = r[i] + r[j] - c["x_ij"] - c["x_ji"]
    assert np.max(np.abs(np.hypot(*d.T) - eq11)) < 2e-5


def test_per_bubble_data_is_logged_in_double_precision(tmp_path, relaxed):
    foam, result = relaxed
    foam.write(tmp_path / "relaxed.gsd")
    f = read_frame(tmp_path / "relaxed.gsd")
    assert np.array_equal(f.log["particles/bubble_energy"], result.energies)
    net = f.log["particles/net_force"]
    assert net.shape == (len(foam), 3) and np.all(net[:, 2] == 0)
    assert np.array_equal(net[:, :2], result.net_forces)
    assert np.array_equal(f.log["particles/coordination"], result.contact_numbers)
    assert np.array_equal(f.log["particles/rattler"].astype(bool), result.rattlers)


def test_an_unrelaxed_foam_has_no_bonds_and_no_converged_entry(tmp_path):
    foam = mwfoam.generate(20, 0.1, 0.25, seed=2)
    foam.write(tmp_path / "start.gsd")
    f = read_frame(tmp_path / "start.gsd")
    assert f.particles.N == 20 and f.bonds.N == 0
    assert "converged" not in f.log and "iterations" not in f.log
    assert np.all(f.log["particles/rattler"] == 1)


def test_an_unknown_extension_names_the_three_formats(tmp_path, relaxed):
    foam, _ = relaxed
    with pytest.raises(ValueError, match=r"\.json.*\.xyz.*\.gsd"):
        foam.write(tmp_path / "relaxed.pdb")


def test_ase_reads_the_relaxed_xyz_as_intended(tmp_path, relaxed):
    ase_io = pytest.importorskip("ase.io")
    from ase.calculators.calculator import PropertyNotImplementedError

    foam, result = relaxed
    foam.write(tmp_path / "relaxed.xyz")
    a = ase_io.read(tmp_path / "relaxed.xyz", format="extxyz")
    assert len(a) == len(foam) and set(a.numbers) == {0}  # X, the dummy element
    assert list(a.pbc) == [True, True, False]
    assert np.array_equal(a.cell.array, np.diag([*foam.box, 1.0]))
    assert np.array_equal(a.positions[:, :2], foam.positions)
    assert np.array_equal(a.arrays["radius"], foam.radii)
    assert np.array_equal(a.arrays["bubble_energy"], result.energies)
    assert np.array_equal(a.arrays["coordination"], result.contact_numbers)
    assert np.array_equal(a.arrays["rattler"], result.rattlers)
    assert np.array_equal(a.get_forces()[:, :2], result.net_forces)
    assert a.info["converged"] is True and a.info["stop"] == "converged"
    assert a.info["iterations"] == result.iterations and a.info["phi"] == result.phi
    assert a.info["energy_per_bubble"] == result.energy_per_bubble
    with pytest.raises(PropertyNotImplementedError):
        a.get_potential_energy()  # ε_i is not taken as a total energy


def test_ase_reads_the_xyz_that_mwfoam_relax_writes(tmp_path, cli):
    ase_io = pytest.importorskip("ase.io")
    cli("generate", "--n", 40, "--polydispersity", 0.2, "--phi", 0.2, "--seed", 6,
        "-o", "start.xyz", cwd=tmp_path)
    cli("relax", "start.xyz", "--phi", 0.15, "-o", "relaxed.xyz", cwd=tmp_path)
    a = ase_io.read(tmp_path / "relaxed.xyz", format="extxyz")
    ours = mwfoam.read(tmp_path / "relaxed.xyz")
    assert a.info["converged"] is True and a.info["seed"] == 6
    assert a.info["command"].startswith("mwfoam relax")
    assert np.array_equal(a.positions[:, :2], ours.positions)
    assert np.array_equal(a.arrays["radius"], ours.radii)
    assert np.isclose(a.arrays["bubble_energy"].mean(), a.info["energy_per_bubble"], rtol=1e-12)
    assert np.abs(a.get_forces()).max() <= a.info["max_net_force"]


def test_ovito_reads_the_gsd_as_2d_with_the_bonds_and_their_data(tmp_path, relaxed):
    # Not in scripts/test (the ovito wheel is 600 MB); docs/formats.md has the command.
    ovito_io = pytest.importorskip("ovito.io")
    from ovito.modifiers import ComputePropertyModifier

    foam, result = relaxed
    foam.write(tmp_path / "relaxed.gsd")
    pipeline = ovito_io.import_file(str(tmp_path / "relaxed.gsd"))
    pipeline.modifiers.append(ComputePropertyModifier(
        operate_on="bonds", expressions=["BondLength"], output_property="Length"))
    d = pipeline.compute()
    p, b, c = d.particles, d.particles.bonds, result.contacts
    assert d.cell.is2D and p.count == len(foam) and b.count == result.n_contacts
    assert np.array_equal(b["Topology"], np.c_[c["i"], c["j"]])
    for key in ("force", "x_ij", "x_ji"):
        assert np.array_equal(b[key], c[key]), key
    assert np.array_equal(p["bubble_energy"], result.energies)
    assert np.array_equal(p["coordination"], result.contact_numbers)
    assert np.allclose(p["Radius"], foam.radii, rtol=1e-7, atol=0)
    assert d.attributes["converged"] == 1 and d.attributes["phi"] == result.phi
    r = foam.radii
    eq11 = r[c["i"]] + r[c["j"]] - c["x_ij"] - c["x_ji"]
    assert np.max(np.abs(b["Length"] - eq11)) < 2e-5
