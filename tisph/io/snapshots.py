"""Particle snapshots ParaView opens: one VTU per output (meshio) plus a .pvd time collection."""
from __future__ import annotations

import os
from xml.sax.saxutils import quoteattr

import meshio
import numpy as np


class SnapshotWriter:
    def __init__(self, folder: str):
        self.folder = folder
        os.makedirs(folder, exist_ok=True)
        self.entries = []

    def write(self, t: float, cols: dict, n: int):
        x = cols["x"][:n]
        point_data = {
            "velocity": cols["v"][:n],
            "pressure": cols["p"][:n],
            "density": cols["rho"][:n],
            "kind": cols["kind"][:n].astype(np.int32),
            "surface": cols["surface"][:n].astype(np.int32),
            "pid": cols["pid"][:n].astype(np.int32),
        }
        name = f"particles_{len(self.entries):05d}.vtu"
        mesh = meshio.Mesh(points=x, cells=[("vertex", np.arange(n, dtype=np.int64).reshape(-1, 1))],
                           point_data=point_data)
        mesh.write(os.path.join(self.folder, name), binary=True)
        self.entries.append((t, name))
        self._write_pvd()

    def _write_pvd(self):
        lines = ['<?xml version="1.0"?>',
                 '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">', "  <Collection>"]
        for t, name in self.entries:
            lines.append(f'    <DataSet timestep="{t:.9g}" group="" part="0" file={quoteattr(name)}/>')
        lines += ["  </Collection>", "</VTKFile>", ""]
        with open(os.path.join(self.folder, "particles.pvd"), "w") as fh:
            fh.write("\n".join(lines))


def write_surface(path, V, F):
    """A triangle surface (a terrain, a solid's boundary) as a VTU file, to show with the particles."""
    meshio.Mesh(points=np.asarray(V, float), cells=[("triangle", np.asarray(F, np.int64))]).write(path, binary=True)
