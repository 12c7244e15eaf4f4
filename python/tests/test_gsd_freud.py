"""The GSD file of a relaxed foam read with gsd and freud, as a freud user would: the box
is the foam's 2D box, every position lies in it, freud's minimum image of every bond is the
contact vector of the JSON state (the bond list and the image convention agree), a freud
neighbour query finds every bond, and the freud recipe of docs/formats.md runs as printed."""

import json
import re
from pathlib import Path

import numpy as np
import pytest

import mwfoam

freud = pytest.importorskip("freud")
gsd_hoomd = pytest.importorskip("gsd.hoomd")

FORMATS = Path(__file__).resolve().parents[2] / "docs" / "formats.md"


@pytest.fixture(scope="module")
def relaxed(tmp_path_factory):
    """A relaxed foam written as JSON and as GSD: (directory, JSON state, GSD frame)."""
    d = tmp_path_factory.mktemp("freud")
    foam = mwfoam.generate(60, 0.2, 0.2, seed=4)
    result = foam.relax(phi=0.14)
    assert result.converged, result.reason
    foam.write(d / "relaxed.json")
    foam.write(d / "relaxed.gsd")
    state = json.loads((d / "relaxed.json").read_text())
    with gsd_hoomd.open(d / "relaxed.gsd", "r") as trajectory:
        frame = trajectory[0]
    return d, state, frame


def ulp(length):
    """One unit in the last place of single precision at `length`."""
    return float(np.spacing(np.float32(length)))


# Rounding bounds, a component, in ulp(L) of the longer side L. The file's positions are
# x − L/2 rounded once to single precision (a quarter ulp(L) at |x| < L/2; one moved across
# the edge by −L also carries the rounding of L) and a difference of two rounds once more:
# within 1.5 ulp(L) of the exact vector. freud's wrap goes through fractional coordinates
# in single precision ((u − lo)/L reduced into [0, 1), then ·L + lo): four roundings at
# magnitudes up to 1.5 L, at most 3 ulp(L) more.
FILE_ROUNDING = 1.5
FREUD_WRAP = 3.0


def contact_vectors(state):
    """(i, j, v): every contact of the JSON state and the vector x_j + shift·L − x_i from
    bubble i to the image of j it touches (float64)."""
    c = state["contact_details"]
    i = np.array([e["i"] for e in c])
    j = np.array([e["j"] for e in c])
    shift = np.array([e["shift"] for e in c], dtype=float)
    x = np.array(state["positions"])
    return i, j, x[j] + shift * state["box"] - x[i]


def test_freud_takes_the_gsd_box_as_the_foams_2d_box(relaxed):
    _, state, frame = relaxed
    box = freud.box.Box.from_box(frame.configuration.box)
    assert frame.configuration.dimensions == 2
    assert box.is2D and box.dimensions == 2
    lx, ly = state["box"]
    assert (box.Lx, box.Ly) == (np.float32(lx), np.float32(ly))
    assert (box.Lz, box.xy, box.xz, box.yz) == (0, 0, 0, 0)


def test_every_position_lies_in_the_centred_box(relaxed):
    _, state, frame = relaxed
    box = freud.box.Box.from_box(frame.configuration.box)
    p = frame.particles.position
    assert len(p) == len(state["radii"])
    assert box.contains(p).all()
    # freud's wrap leaves every position where it is, to its own rounding: no point is
    # moved to another image.
    moved = box.wrap(p).astype(np.float64) - p
    assert np.max(np.abs(moved)) <= FREUD_WRAP * ulp(max(state["box"]))


def test_freuds_minimum_image_of_every_bond_is_the_states_contact_vector(relaxed):
    _, state, frame = relaxed
    box = freud.box.Box.from_box(frame.configuration.box)
    i, j, v = contact_vectors(state)
    assert len(i) == frame.bonds.N == state["n_contacts"] > 0
    assert np.array_equal(frame.bonds.group, np.c_[i, j])
    p = frame.particles.position.astype(np.float64)
    u = p[j] - p[i]
    wrapped = box.wrap(u)[:, :2].astype(np.float64)
    # The image freud picks for every bond is the state's shift, exactly.
    image = np.round((wrapped - u[:, :2]) / state["box"]).astype(int)
    shift = np.array([e["shift"] for e in state["contact_details"]])
    assert np.array_equal(image, shift)
    # Its vector is the state's x_j + shift·L − x_i to the rounding of the file and of freud,
    tol = (FILE_ROUNDING + FREUD_WRAP) * ulp(max(state["box"]))
    assert np.max(np.abs(wrapped - v)) <= tol
    # and its length the contact distance d = |x_j + shift·L − x_i| to √2 times that.
    assert np.max(np.abs(np.hypot(*wrapped.T) - np.hypot(*v.T))) <= np.sqrt(2) * tol


def length_tolerance(state):
    """How far a distance freud computes from the file may be from the state's."""
    return np.sqrt(2) * (FILE_ROUNDING + FREUD_WRAP) * ulp(max(state["box"]))


def bond_cutoff(state):
    """Just above the largest contact distance of eq. (11), R_i + R_j − x_ij − x_ji, by
    twice the rounding of a distance freud computes."""
    r = np.array(state["radii"])
    d = [r[e["i"]] + r[e["j"]] - e["x_ij"] - e["x_ji"] for e in state["contact_details"]]
    return max(d) + 2 * length_tolerance(state)


def neighbours(box, p, r_max):
    """freud's neighbour list of the points p within r_max of each other."""
    query = freud.locality.AABBQuery(box, p)
    return query.query(p, dict(r_max=r_max, exclude_ii=True)).toNeighborList()


def test_a_freud_neighbour_query_finds_every_bond(relaxed):
    _, state, frame = relaxed
    box = freud.box.Box.from_box(frame.configuration.box)
    p = frame.particles.position
    i, j, v = contact_vectors(state)
    nlist = neighbours(box, p, bond_cutoff(state))
    found = {
        (a, b): dist
        for a, b, dist in zip(nlist.query_point_indices, nlist.point_indices, nlist.distances)
    }
    missing = [(a, b) for a, b in zip(i, j) if (a, b) not in found or (b, a) not in found]
    assert not missing
    # freud's distance of each bond pair is the contact distance of the state.
    dist = np.array([found[(a, b)] for a, b in zip(i, j)], dtype=np.float64)
    assert np.max(np.abs(dist - np.hypot(*v.T))) <= length_tolerance(state)


def recipe():
    """The Python block of docs/formats.md, "Recipe: to freud and HOOMD (centred box)"."""
    text = FORMATS.read_text()
    section = text[text.index("## Recipe: to freud and HOOMD") :]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_freud_recipe_of_the_formats_doc_runs_as_printed(relaxed, tmp_path, monkeypatch):
    d, state, frame = relaxed
    (tmp_path / "relaxed.json").write_text((d / "relaxed.json").read_text())
    monkeypatch.chdir(tmp_path)
    scope = {}
    exec(recipe(), scope)
    box, p = scope["box"], scope["p"]
    assert box.is2D and (box.Lx, box.Ly) == tuple(np.float32(state["box"]))
    assert box.contains(p).all()
    # The recipe's positions are the package's GSD positions, but for freud's wrap.
    gap = np.max(np.abs(p.astype(np.float64) - frame.particles.position))
    assert gap <= (FILE_ROUNDING + FREUD_WRAP) * ulp(max(state["box"]))
    with gsd_hoomd.open("relaxed.gsd", "r") as trajectory:
        f = trajectory[0]
    assert f.configuration.dimensions == 2
    assert np.array_equal(f.configuration.box, frame.configuration.box)
    assert np.array_equal(f.particles.position, p)
    assert np.array_equal(f.particles.diameter, frame.particles.diameter)
    assert f.particles.types == frame.particles.types and f.bonds.types == frame.bonds.types
    assert np.array_equal(f.particles.typeid, frame.particles.typeid)
    assert np.array_equal(f.bonds.typeid, frame.bonds.typeid)
    assert np.array_equal(f.bonds.group, frame.bonds.group)
    assert np.array_equal(f.log["bonds/force"], frame.log["bonds/force"])
    # The query the recipe suggests finds every bond pair.
    i, j, _ = contact_vectors(state)
    nlist = neighbours(box, p, bond_cutoff(state))
    pairs = set(zip(nlist.query_point_indices, nlist.point_indices))
    assert all((a, b) in pairs for a, b in zip(i, j))
