"""numpy in and out: Foam from arrays, arrays back, and files written and read back."""

import json
import warnings

import numpy as np
import pytest

import mwfoam


def lattice(n_side=4, spacing=2.5, radius=1.0):
    """A square lattice of n_side² bubbles, well inside its box."""
    xs = (np.arange(n_side) + 0.5) * spacing
    pos = np.array([(x, y) for y in xs for x in xs], dtype=np.float64)
    radii = np.full(len(pos), radius)
    return pos, radii, (n_side * spacing, n_side * spacing)


def test_a_foam_gives_back_exactly_the_arrays_it_was_built_from():
    pos, radii, box = lattice()
    radii = radii * np.linspace(0.9, 1.1, len(radii))
    foam = mwfoam.Foam(pos, radii, box)
    assert len(foam) == 16
    assert foam.box == box
    assert foam.positions.dtype == np.float64 and foam.positions.shape == (16, 2)
    assert np.array_equal(foam.positions, pos)
    assert np.array_equal(foam.radii, radii)
    expected_phi = 1 - np.sum(np.pi * radii**2) / (box[0] * box[1])
    assert foam.phi == pytest.approx(expected_phi, rel=1e-15)
    assert foam.seed is None
    assert all(len(v) == 0 for v in foam.contacts.values())
    assert np.array_equal(foam.net_forces(), np.zeros((16, 2)))


def test_lists_are_accepted_and_centres_outside_the_box_are_wrapped():
    foam = mwfoam.Foam([[1.0, 1.0], [11.0, -3.0]], [1.0, 1.0], (10.0, 10.0))
    assert foam.positions.tolist() == [[1.0, 1.0], [1.0, 7.0]]


def test_returned_arrays_are_copies():
    pos, radii, box = lattice()
    foam = mwfoam.Foam(pos, radii, box)
    got = foam.positions
    got[0] = [100.0, 100.0]
    assert np.array_equal(foam.positions, pos)


def test_a_diameter_column_draws_the_readers_warning():
    # Radii of 0.8 spacing: the disks cover twice the box, so the column cannot hold radii.
    pos, _, box = lattice()
    with pytest.warns(UserWarning, match="diameter"):
        foam = mwfoam.Foam(pos, np.full(16, 2.0), box)
    assert foam.phi < 0


def relaxed_foam():
    foam = mwfoam.generate(40, 0.2, 0.2, seed=5)
    result = foam.relax(phi=0.16)
    assert result.converged, result.reason
    return foam, result


def written_and_read_back(foam, path):
    """`foam` written to `path` and read back, with the same bubbles, box and seed."""
    foam.write(path)
    back = mwfoam.read(path)
    assert back.seed == foam.seed
    assert back.box == foam.box
    assert np.array_equal(back.positions, foam.positions)
    assert np.array_equal(back.radii, foam.radii)
    return back


def test_a_json_state_reads_back_bit_for_bit_with_its_contacts(tmp_path):
    foam, result = relaxed_foam()
    path = tmp_path / "state.json"
    back = written_and_read_back(foam, path)
    assert back.seed == 5
    for key, column in foam.contacts.items():
        assert np.array_equal(back.contacts[key], column), key
    assert len(foam.contacts["i"]) == result.n_contacts > 0
    # The file holds what the result says.
    state = json.loads(path.read_text())
    assert state["converged"] is True and state["iterations"] == result.iterations
    assert state["energy_per_bubble"] == result.energy_per_bubble
    assert state["z"] == result.z
    assert state["bubble_energy"] == result.energies.tolist()
    # Relaxing the state read back starts at equilibrium.
    again = back.relax()
    assert again.converged and again.iterations == 0


def test_an_xyz_file_reads_back_the_bubbles_and_the_seed(tmp_path):
    foam = mwfoam.generate(30, 0.15, 0.25, seed=9)
    assert written_and_read_back(foam, tmp_path / "start.xyz").seed == 9


def test_plain_text_needs_the_box(tmp_path):
    path = tmp_path / "bubbles.txt"
    path.write_text("1 1 1\n4 4 1.1\n")
    foam = mwfoam.read(path, box=(10.0, 10.0))
    assert foam.positions.tolist() == [[1.0, 1.0], [4.0, 4.0]]
    assert foam.radii.tolist() == [1.0, 1.1]


def test_a_result_is_a_set_of_consistent_arrays():
    foam, r = relaxed_foam()
    n = len(foam)
    assert r.energies.shape == (n,) and r.energies.dtype == np.float64
    assert r.net_forces.shape == (n, 2)
    assert r.contact_numbers.shape == (n,) and r.contact_numbers.dtype == np.int64
    assert r.rattlers.shape == (n,) and r.rattlers.dtype == np.bool_
    assert r.energy_per_bubble == pytest.approx(r.energies.mean(), rel=1e-12)
    assert r.z == pytest.approx(r.contact_numbers.sum() / n, rel=1e-15)
    assert np.max(np.hypot(*r.net_forces.T)) == pytest.approx(r.max_net_force, rel=1e-9)
    assert r.max_net_force <= 1e-4
    c = r.contacts
    assert set(c) == {"i", "j", "shift_x", "shift_y", "force", "x_ij", "x_ji"}
    assert all(len(v) == r.n_contacts for v in c.values())
    assert np.all(c["i"] < c["j"]) and np.all(c["force"] > 0)
    counts = np.bincount(np.concatenate([c["i"], c["j"]]), minlength=n)
    assert np.array_equal(counts, r.contact_numbers)
    assert r.phi == pytest.approx(0.16, abs=1e-12) and foam.phi == r.phi
    assert r.stop == "converged" and r.scheme == "fire" and not r.kept_start
