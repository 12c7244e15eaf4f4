"""Bad input raises Python exceptions carrying the library's message."""

import numpy as np
import pytest

import mwfoam


def two(pos=((1.0, 1.0), (5.0, 5.0)), radii=(1.0, 1.0), box=(10.0, 10.0)):
    return mwfoam.Foam(np.array(pos), np.array(radii), box)


def test_a_foam_needs_an_n_by_2_array():
    with pytest.raises(ValueError, match=r"shape \(N, 2\), got \(2, 3\)"):
        mwfoam.Foam(np.zeros((2, 3)), [1.0, 1.0], (10.0, 10.0))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(radii=(1.0,)), "1 radii"),
        (dict(pos=((1.0, 1.0),), radii=(1.0,)), "at least 2 bubbles, got 1"),
        (dict(radii=(1.0, float("nan"))), "bubble 1: radius NaN is not finite and positive"),
        (dict(radii=(1.0, -2.0)), "bubble 1: radius -2 is not finite and positive"),
        (dict(pos=((1.0, float("inf")), (5.0, 5.0))), "bubble 0: position"),
        (dict(box=(10.0, 0.0)), "box sides must be finite and positive"),
        (dict(radii=(1.0, 2.6)), "bubble 1 has diameter 5.2 but the shorter box side is 10"),
        (dict(pos=((1.0, 1.0), (11.0, 1.0))), "coincident centres"),
    ],
)
def test_bad_bubbles_are_refused_with_the_library_s_reason(kwargs, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        two(**kwargs)


def test_bad_relax_arguments():
    foam = two()
    with pytest.raises(ValueError, match="unknown scheme 'magic' \\(choose paper, fire, newton or lbfgs\\)"):
        foam.relax(scheme="magic")
    with pytest.raises(ValueError, match="tolerance -1"):
        foam.relax(tolerance=-1.0)
    with pytest.raises(ValueError, match="cannot set the liquid fraction to 1.5: liquid fraction 1.5 is outside"):
        foam.relax(phi=1.5)
    with pytest.raises(ValueError, match="threads = 0"):
        foam.relax(threads=0)
    with pytest.raises(OverflowError):
        foam.relax(max_iterations=-1)
    with pytest.raises(OverflowError):
        foam.relax(fire_regions=-1)


def test_files_that_cannot_be_read_name_the_file_and_line(tmp_path):
    missing = tmp_path / "missing.json"
    with pytest.raises(FileNotFoundError, match="missing.json"):
        mwfoam.read(missing)
    bad = tmp_path / "bad.txt"
    bad.write_text("1 1 1\n2 2 x\n")
    with pytest.raises(ValueError, match=r"bad.txt.*line 2"):
        mwfoam.read(bad, box=(10.0, 10.0))
    with pytest.raises(ValueError, match="does not carry the box"):
        mwfoam.read(bad)
    broken = tmp_path / "broken.json"
    broken.write_text('{"box": [10, 10], "radii": [1, 1]')
    with pytest.raises(ValueError, match="broken.json"):
        mwfoam.read(broken)


def test_writing_needs_a_known_format_and_a_writable_place(tmp_path):
    foam = two()
    with pytest.raises(ValueError, match="unknown format"):
        foam.write(tmp_path / "foam.csv")
    with pytest.raises(OSError, match="nowhere"):
        foam.write(tmp_path / "nowhere" / "foam.json")


def test_generate_names_what_it_cannot_do():
    with pytest.raises(ValueError, match="polydispersity 1.5 is out of range"):
        mwfoam.generate(10, 1.5, 0.2, seed=1)
    with pytest.raises(ValueError, match="aspect ratio"):
        mwfoam.generate(10, 0.2, 0.2, seed=1, aspect=100.0)
    with pytest.raises(ValueError, match="at least 2 bubbles"):
        mwfoam.generate(1, 0.2, 0.2, seed=1)
