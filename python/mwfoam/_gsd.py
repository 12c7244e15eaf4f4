"""GSD files (HOOMD-blue's format) of a foam, written through the ``gsd`` package.

``Foam.write("x.gsd")`` calls :func:`write` with the foam's arrays. One frame:

- ``configuration``: ``dimensions = 2``, ``box = [Lx, Ly, 0, 0, 0, 0]`` (a 2D box), step 0.
- ``particles``: type ``bubble``; ``position`` centred as HOOMD and freud expect,
  [−L/2, L/2) (mwfoam's [0, L) shifted by −L/2), z = 0; ``diameter`` = 2 R_i.
- ``bonds``: type ``contact``; ``group`` = [i, j] (i < j) for every contact. GSD has no bond
  image: the contact is the minimum image, as every contact is (diameters < L/2).
- ``log/particles/…`` (OVITO: particle properties): ``bubble_energy`` ε_i (eq. 18 per bubble,
  dimensionless), ``net_force`` (N, 3) (eq. 13, γ; z = 0), ``coordination`` (contacts of
  the bubble), ``rattler`` (1 for a rattler).
- ``log/bonds/…`` (OVITO: bond properties): ``force`` F_ij (γ), ``x_ij`` and ``x_ji`` (the
  deformations of i and of j at the contact, eq. 10, R0).
- ``log/…`` (OVITO: global attributes): ``phi``, ``energy_per_bubble``, ``max_net_force``,
  ``z``, ``z_nonrattler``, ``z_isostatic``, and, when the foam was relaxed, ``converged``
  (1 or 0) and ``iterations``.

The chunks of the frame proper are single precision (GSD's schema); the ``log`` chunks keep
float64. Lengths in R0, forces in γ.
"""

import os

import numpy as np


def _centred(positions, box):
    """Positions in [0, L) shifted into HOOMD's [−L/2, L/2), as float32 strictly inside."""
    half = np.asarray(box, dtype=np.float64) / 2
    p = (positions - half).astype(np.float32)
    side = np.asarray(box, dtype=np.float32)
    # x just below L/2 can round up to L/2 in single precision: that is −L/2.
    p = np.where(p >= side / 2, p - side, p)
    return np.c_[p, np.zeros(len(p), dtype=np.float32)]


def write(path, data):
    """Write the GSD frame of ``data`` (a dict from ``Foam.write``) to ``path``, atomically
    (``<path>.tmp``, then renamed)."""
    try:
        import gsd.hoomd
    except ImportError as e:
        raise ImportError(
            "writing .gsd needs the gsd package: pip install gsd (or pip install 'mwfoam[gsd]')"
        ) from e
    lx, ly = data["box"]
    n = len(data["radii"])
    c = data["contacts"]
    frame = gsd.hoomd.Frame()
    frame.configuration.step = 0
    frame.configuration.dimensions = 2
    frame.configuration.box = [lx, ly, 0.0, 0.0, 0.0, 0.0]
    frame.particles.N = n
    frame.particles.types = ["bubble"]
    frame.particles.typeid = np.zeros(n, dtype=np.uint32)
    frame.particles.position = _centred(np.asarray(data["positions"]), (lx, ly))
    frame.particles.diameter = (2 * np.asarray(data["radii"])).astype(np.float32)
    frame.bonds.N = len(c["i"])
    frame.bonds.types = ["contact"]
    frame.bonds.typeid = np.zeros(len(c["i"]), dtype=np.uint32)
    frame.bonds.group = np.c_[c["i"], c["j"]].astype(np.uint32).reshape(-1, 2)
    net = np.asarray(data["net_forces"], dtype=np.float64)
    log = {
        "particles/bubble_energy": np.asarray(data["energies"], dtype=np.float64),
        "particles/net_force": np.c_[net, np.zeros(n)],
        "particles/coordination": np.asarray(data["contact_numbers"], dtype=np.int32),
        "particles/rattler": np.asarray(data["rattlers"], dtype=np.uint8),
        "bonds/force": np.asarray(c["force"], dtype=np.float64),
        "bonds/x_ij": np.asarray(c["x_ij"], dtype=np.float64),
        "bonds/x_ji": np.asarray(c["x_ji"], dtype=np.float64),
    }
    for key in ("phi", "energy_per_bubble", "max_net_force", "z", "z_nonrattler", "z_isostatic"):
        log[key] = np.array([data[key]], dtype=np.float64)
    if data.get("converged") is not None:
        log["converged"] = np.array([data["converged"]], dtype=np.uint8)
        log["iterations"] = np.array([data["iterations"]], dtype=np.int64)
    frame.log = log
    path = os.fspath(path)
    tmp = path + ".tmp"
    with gsd.hoomd.open(name=tmp, mode="w") as trajectory:
        trajectory.append(frame)
    os.replace(tmp, path)
