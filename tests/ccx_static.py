"""CalculiX as a peer for stress recovery: the jerkfem hex20 model as a C3D20 deck with a
*STATIC 1 G load, and the nodal stresses of its .frd file (used by tests/test_stress.py).

Deck: the mesh's nodes and C3D20 elements (full 3x3x3 integration like jerkfem's hex20;
VTK's hexahedron20 order is CalculiX's), the base's bottom face fixed, the point mass on
a DCOUP3D *DISTRIBUTING COUPLING over jerkfem's pinball nodes, and the base acceleration
of 1 G along +z as the inertial load of the relative motion: *DLOAD GRAV 9.80665 along -z
on the elements and *CLOAD -m g on the reference node (GRAV does not load a *MASS;
see benchmarks/README.md, the peers' pitfalls). *NODE FILE S writes the stresses that
CalculiX extrapolates from its integration points and averages at the nodes.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np

from fem.constants import STANDARD_GRAVITY


def ccx_available() -> bool:
    return shutil.which("ccx") is not None


def _id_lines(ids: np.ndarray, per_line: int = 16) -> list[str]:
    ids = np.asarray(ids, dtype=np.int64)
    return [",".join(str(v) for v in ids[i : i + per_line]) for i in range(0, ids.size, per_line)]


def write_static_deck(path: Path, case, model) -> None:
    """The 1 G static deck of a hex20 model with a distributing point mass."""
    mesh, pm, mat = model.mesh, model.point_mass, case.material
    if mesh.cell_type != "hexahedron20" or pm is None:
        raise ValueError("the deck is written for hex20 models with a point mass")
    nn = mesh.n_nodes
    ref = nn + 1
    lines = ["*HEADING", f"jerkfem stress peer {case.name}", "*NODE"]
    lines += [f"{i},{x:.12e},{y:.12e},{z:.12e}" for i, (x, y, z) in
              enumerate(mesh.points, start=1)]  # fmt: skip
    lines.append(f"{ref},{pm.position[0]:.12e},{pm.position[1]:.12e},{pm.position[2]:.12e}")
    lines.append("*ELEMENT,TYPE=C3D20,ELSET=EALL")
    for e, c in enumerate(mesh.cells + 1, start=1):
        lines += [
            f"{e}," + ",".join(str(v) for v in c[:15]) + ",",
            ",".join(str(v) for v in c[15:]),
        ]
    ne = mesh.n_cells
    lines += ["*ELEMENT,TYPE=DCOUP3D,ELSET=ECOUP", f"{ne + 1},{ref}"]
    lines += ["*NSET,NSET=NFIX"] + _id_lines(mesh.node_sets["fixed"] + 1)
    lines += ["*NSET,NSET=NCOUP"] + _id_lines(pm.coupled_nodes + 1)
    lines += ["*MATERIAL,NAME=STEEL", "*ELASTIC", f"{mat.youngs_modulus:.9e},{mat.poisson_ratio}",
              "*DENSITY", f"{mat.density}"]  # fmt: skip
    lines += ["*SOLID SECTION,ELSET=EALL,MATERIAL=STEEL"]
    lines += ["*SOLID SECTION,ELSET=ECOUP,MATERIAL=STEEL"]
    lines += ["*DISTRIBUTING COUPLING,ELSET=ECOUP", "NCOUP,1."]
    lines += ["*BOUNDARY", "NFIX,1,3"]
    lines += ["*STEP", "*STATIC"]
    lines += ["*DLOAD", f"EALL,GRAV,{STANDARD_GRAVITY},0.,0.,-1."]
    lines += ["*CLOAD", f"{ref},3,{-pm.mass * STANDARD_GRAVITY:.12e}"]
    lines += ["*NODE FILE", "U", "*EL FILE", "S", "*END STEP"]
    path.write_text("\n".join(lines) + "\n")


def read_frd_block(text: str, name: str, n_nodes: int, width: int) -> np.ndarray:
    """The nodal values (n_nodes, width) of the result block ``name`` (``DISP``,
    ``STRESS``) of an ASCII .frd file (records ' -1' + node (10) + values (12 each))."""
    out = np.full((n_nodes, width), np.nan)
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(" -4") and
                 line.split()[1] == name)  # fmt: skip
    for line in lines[start + 1 :]:
        if line.startswith(" -3"):
            break
        if line.startswith(" -1"):
            node = int(line[3:13])
            values = [float(line[13 + 12 * k : 25 + 12 * k]) for k in range(width)]
            if node <= n_nodes:
                out[node - 1] = values
    return out


def run_static(case, model, workdir: Path) -> tuple[np.ndarray, np.ndarray]:
    """Run the deck; nodal displacements (n, 3) and Voigt stresses (n, 6) in jerkfem's
    order (xx, yy, zz, yz, xz, xy) of the mesh nodes."""
    write_static_deck(workdir / "job.inp", case, model)
    done = subprocess.run(["ccx", "-i", "job"], cwd=workdir, capture_output=True, text=True,
                          env={"OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"})  # fmt: skip
    frd = workdir / "job.frd"
    if done.returncode != 0 or not frd.exists():
        raise RuntimeError("ccx failed: " + (done.stdout + done.stderr)[-500:])
    text = frd.read_text()
    n = model.mesh.n_nodes
    disp = read_frd_block(text, "DISP", n, 3)
    s = read_frd_block(text, "STRESS", n, 6)  # SXX SYY SZZ SXY SYZ SZX
    return disp, s[:, [0, 1, 2, 4, 5, 3]]
