#!/usr/bin/env python3
"""Stitch K*K relaxed periodic foams (extended XYZ, as `mwfoam relax -o tile.xyz` writes them)
into one foam of K*K times the bubbles: every tile is scaled affinely to the mean tile box,
placed on a K x K grid, and written as an extended XYZ start (centres and radii) for
`mwfoam relax`. The bubbles of neighbouring tiles meet at the seams as they happen to lie.

    for s in $(seq 101 109); do
      mwfoam generate --n 1000 --polydispersity 0.2 --phi 0.14 --packed --seed $s -o t$s.xyz
      mwfoam relax t$s.xyz --phi 0.14 --threads 1 -o t${s}r.xyz
    done
    python3 docs/experiments/stitch_tiles.py 3 stitched.xyz t10{1..9}r.xyz
    mwfoam relax stitched.xyz --phi 0.14 --threads 1 -o stitched.json

BENCHMARKS.md, "Large jammed foams", has what it measured. Needs only the standard library.
"""

import re
import sys


def main():
    k, out, files = int(sys.argv[1]), sys.argv[2], sys.argv[3:]
    if len(files) != k * k:
        sys.exit(f"stitch_tiles: {k} x {k} tiles need {k * k} files, got {len(files)}")
    tiles = []
    for name in files:
        lines = open(name).read().splitlines()
        n = int(lines[0])
        cell = [float(x) for x in re.search(r'Lattice="([^"]*)"', lines[1]).group(1).split()]
        bubbles = []
        for line in lines[2 : 2 + n]:
            cols = line.split()
            bubbles.append((float(cols[1]), float(cols[2]), float(cols[4])))
        tiles.append((cell[0], cell[4], bubbles))
    lx = sum(t[0] for t in tiles) / len(tiles)
    ly = sum(t[1] for t in tiles) / len(tiles)
    rows = []
    for index, (tx, ty, bubbles) in enumerate(tiles):
        a, b = index % k, index // k
        for x, y, r in bubbles:
            x, y = (x % tx) * lx / tx + a * lx, (y % ty) * ly / ty + b * ly
            rows.append(f"X {x!r} {y!r} 0 {r!r}")
    with open(out, "w") as f:
        f.write(f"{len(rows)}\n")
        f.write(f'Lattice="{k * lx!r} 0 0 0 {k * ly!r} 0 0 0 1" Origin="0 0 0" '
                'Properties=species:S:1:pos:R:3:radius:R:1 pbc="T T F"\n')
        f.write("\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
