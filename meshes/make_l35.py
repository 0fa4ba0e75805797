"""Mesh the L-35 strip and its clamping base with the gmsh Python API.

Writes, next to this script (or into ``--out``), coordinates in millimetres:

- ``l35-hex20.msh`` (``--hex``): transfinite, recombined 20-node serendipity hexahedra
  with the divisions of jerkfem's generated L-35 mesh (``mesh.size: 1 mm``,
  ``thickness_layers: 1``), so the two meshes are the same node for node;
- ``l35-hex20.inp`` (``--hex``): the same mesh as an Abaqus input file (C3D20 elements,
  ``*NSET``/``*ELSET`` named like the physical groups);
- ``l35-tet10.msh`` (``--tet``): 10-node tetrahedra of CAD-style unstructured meshing.

Without ``--hex`` or ``--tet`` it writes all three. Geometry (sensor frame, mm): strip
x in [0, 35], |y| <= 10, z in [-0.25, 0.25]; base x in [-5, 0], |y| <= 10,
z in [-9.75, 0.25]. The base is two boxes (below the strip and beside it) so every volume
is a six-sided box for the transfinite hexahedral mesh; all three are fragmented so they
share the nodes of their interfaces.

Physical groups (gmsh) / sets (Abaqus): ``FIXED`` (base bottom face, z = -9.75),
``TOP`` (strip top face, z = 0.25, x >= 0), ``TIP`` (strip end face, x = 35),
``STRIP`` (strip volume), ``BASE`` (base volumes).

Run: ``.venv/bin/python meshes/make_l35.py`` (about ten seconds).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import gmsh
import meshio

from fem.mesh.read import read_mesh

HERE = Path(__file__).resolve().parent

# L-35 dimensions in mm (cases/l35.yaml)
L, W, T = 35.0, 20.0, 0.5
LB, WB, HB = 5.0, 20.0, 10.0


def _divisions(length: float, size: float) -> int:
    """Elements on an edge, as jerkfem's structured mesher counts them."""
    return max(1, math.ceil(length / size - 1e-9))


def _geometry() -> dict[str, list[int]]:
    """Build and fragment the three boxes; return volume tags by part."""
    occ = gmsh.model.occ
    strip = occ.addBox(0.0, -W / 2, -T / 2, L, W, T)
    beside = occ.addBox(-LB, -WB / 2, -T / 2, LB, WB, T)
    below = occ.addBox(-LB, -WB / 2, T / 2 - HB, LB, WB, HB - T)
    occ.fragment([(3, strip)], [(3, beside), (3, below)])
    occ.synchronize()
    parts: dict[str, list[int]] = {"STRIP": [], "BASE": []}
    for _, tag in gmsh.model.getEntities(3):
        xmin = gmsh.model.getBoundingBox(3, tag)[0]
        parts["STRIP" if xmin > -1e-3 else "BASE"].append(tag)
    return parts


def _faces(parts: dict[str, list[int]]) -> dict[str, list[int]]:
    """Surface tags of the FIXED, TOP and TIP groups, found by their bounding boxes."""
    eps = 1e-4
    out: dict[str, list[int]] = {"FIXED": [], "TOP": [], "TIP": []}
    for _, tag in gmsh.model.getEntities(2):
        x0, y0, z0, x1, y1, z1 = gmsh.model.getBoundingBox(2, tag)
        if abs(z0 - (T / 2 - HB)) < eps and abs(z1 - (T / 2 - HB)) < eps:
            out["FIXED"].append(tag)
        elif abs(z0 - T / 2) < eps and abs(z1 - T / 2) < eps and x0 > -eps:
            out["TOP"].append(tag)
        elif abs(x0 - L) < eps and abs(x1 - L) < eps:
            out["TIP"].append(tag)
    return out


def _physical_groups(parts: dict[str, list[int]]) -> None:
    for name, tags in parts.items():
        gmsh.model.addPhysicalGroup(3, tags, name=name)
    for name, tags in _faces(parts).items():
        if not tags:
            raise RuntimeError(f"no surface found for {name}")
        gmsh.model.addPhysicalGroup(2, tags, name=name)


def _transfinite(size: float, layers: int) -> None:
    """Uniform divisions on every curve, as the structured mesher would make them."""
    for _, tag in gmsh.model.getEntities(1):
        x0, y0, z0, x1, y1, z1 = gmsh.model.getBoundingBox(1, tag)  # padded by 1e-7
        length = gmsh.model.occ.getMass(1, tag)  # the exact curve length
        along_z = (z1 - z0) > max(x1 - x0, y1 - y0)
        n = layers if along_z and abs(length - T) < 1e-6 else _divisions(length, size)
        gmsh.model.mesh.setTransfiniteCurve(tag, n + 1)
    for _, tag in gmsh.model.getEntities(2):
        gmsh.model.mesh.setTransfiniteSurface(tag)
        gmsh.model.mesh.setRecombine(2, tag)
    for _, tag in gmsh.model.getEntities(3):
        gmsh.model.mesh.setTransfiniteVolume(tag)
        gmsh.model.mesh.setRecombine(3, tag)


def make_hex(out: Path, size: float = 1.0, layers: int = 1) -> Path:
    """The 20-node hexahedral mesh (``l35-hex20.msh``)."""
    gmsh.model.add("l35-hex20")
    parts = _geometry()
    _physical_groups(parts)
    _transfinite(size, layers)
    gmsh.option.setNumber("Mesh.ElementOrder", 2)
    gmsh.option.setNumber("Mesh.SecondOrderIncomplete", 1)  # 20-node serendipity
    gmsh.model.mesh.generate(3)
    path = out / "l35-hex20.msh"
    gmsh.write(str(path))
    gmsh.model.remove()
    return path


def make_tet(out: Path, strip_size: float = 1.0, base_size: float = 2.5) -> Path:
    """The 10-node tetrahedral mesh (``l35-tet10.msh``): ``strip_size`` on the strip,
    ``base_size`` in the base (a Box field grades between them)."""
    gmsh.model.add("l35-tet10")
    parts = _geometry()
    _physical_groups(parts)
    field = gmsh.model.mesh.field
    box = field.add("Box")
    field.setNumber(box, "VIn", strip_size)
    field.setNumber(box, "VOut", base_size)
    for k, v in {"XMin": -1.0, "XMax": L + 1, "YMin": -W, "YMax": W}.items():
        field.setNumber(box, k, v)
    field.setNumber(box, "ZMin", -T / 2 - 1.0)
    field.setNumber(box, "ZMax", T / 2 + 1.0)
    field.setNumber(box, "Thickness", 3.0)
    field.setAsBackgroundMesh(box)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.option.setNumber("Mesh.Algorithm3D", 1)  # Delaunay
    gmsh.option.setNumber("Mesh.Optimize", 1)
    gmsh.option.setNumber("Mesh.ElementOrder", 2)
    gmsh.option.setNumber("Mesh.HighOrderOptimize", 0)  # straight edges (flat faces)
    gmsh.model.mesh.generate(3)
    path = out / "l35-tet10.msh"
    gmsh.write(str(path))
    gmsh.model.remove()
    return path


def msh_to_inp(msh: Path, inp: Path, element: str = "hex20") -> Path:
    """Write the volume cells of ``msh`` as Abaqus, physical groups as NSET/ELSET.

    The mesh is read as jerkfem reads it (:func:`fem.mesh.read.read_mesh`): surface
    groups become node sets (their facets' nodes), volume groups element sets, and only
    the nodes the volume cells use are kept.
    """
    mesh = read_mesh(msh, element)  # coordinates stay in mm
    out = meshio.Mesh(
        mesh.points,
        [(mesh.cell_type, mesh.cells)],
        point_sets=mesh.node_sets,
        cell_sets={name: [cells] for name, cells in mesh.cell_sets.items()},
    )
    meshio.write(inp, out, file_format="abaqus", float_fmt=".10g")
    # meshio names 20-node bricks C3D20RH (reduced, hybrid); write the plain element
    abaqus_type = {"hexahedron20": "C3D20", "tetra10": "C3D10", "hexahedron": "C3D8"}
    text = inp.read_text()
    head, sep, rest = text.partition("*ELEMENT, TYPE=")
    rest = rest.split("\n", 1)[1]
    inp.write_text(f"{head}{sep}{abaqus_type[mesh.cell_type]}\n{rest}")
    return inp


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--hex", action="store_true", help="write l35-hex20.msh and .inp")
    parser.add_argument("--tet", action="store_true", help="write l35-tet10.msh")
    parser.add_argument("--size", type=float, default=1.0, help="hex element size, mm")
    parser.add_argument("--layers", type=int, default=1, help="hex layers through the strip")
    parser.add_argument("--tet-size", type=float, default=1.0, help="tet size on the strip, mm")
    parser.add_argument("--tet-base-size", type=float, default=2.5, help="tet size, base, mm")
    parser.add_argument("--out", type=Path, default=HERE, help="output directory")
    args = parser.parse_args(argv)
    both = not (args.hex or args.tet)
    args.out.mkdir(parents=True, exist_ok=True)
    gmsh.initialize(["make_l35", "-nopopup"], readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.option.setNumber("Mesh.Binary", 0)
        if args.hex or both:
            msh = make_hex(args.out, args.size, args.layers)
            print(f"wrote {msh}")
            print(f"wrote {msh_to_inp(msh, msh.with_suffix('.inp'))}")
        if args.tet or both:
            print(f"wrote {make_tet(args.out, args.tet_size, args.tet_base_size)}")
    finally:
        gmsh.finalize()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
