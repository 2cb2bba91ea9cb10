"""Bathymetry / topography grids for Level-0: readers, sign convention, cropping, coarsening, projection.

Every reader returns a :class:`Bathymetry`: node coordinates ``x`` (nx,), ``y`` (ny,) increasing, and the
still-water **depth** ``depth[i, j]`` at (x_i, y_j), positive down (land < 0). The file's sign convention is
explicit: ``z_positive="down"`` when the file stores depth (Monai xyz), ``"up"`` when it stores elevation
(ESRI ASCII of the Monai grid, GEBCO, most DEMs); depth = -z for ``"up"``.

Formats (``fmt`` or the file extension):

* ``asc``: ESRI ASCII grid (ncols, nrows, xllcorner|xllcenter, yllcorner|yllcenter, cellsize, NODATA_value);
  values are read as sitting on the nodes x = xll + i cellsize (first row = northernmost), as in the Monai file;
* ``xyz``: whitespace or comma columns ``x y z`` on a regular grid (any order; an optional header line);
* ``nc``: NetCDF through xarray (optional: ``pip install xarray netCDF4``): the first 2D variable, or ``var``;
* ``tif``: GeoTIFF through rasterio (optional: ``pip install rasterio``).

Holes (NaN or nodata), spacing that is not regular, and a grid that does not cover a requested crop are user
mistakes: :class:`BathymetryError` (a :class:`tisph.case.CaseError`, exit status 2) with one sentence.
``lonlat=True`` projects longitude/latitude degrees to local metres (equirectangular about the grid centre,
x = R cos(lat0) dlon, y = R dlat, R = 6371 km; good to about 0.1 % over tens of km).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from ..errors import CaseError

EARTH_RADIUS = 6371.0e3


class BathymetryError(CaseError):
    pass


@dataclass
class Bathymetry:
    x: np.ndarray
    y: np.ndarray
    depth: np.ndarray          # (nx, ny), positive down
    source: str = ""

    @property
    def dx(self) -> float:
        return float(self.x[1] - self.x[0])

    @property
    def dy(self) -> float:
        return float(self.y[1] - self.y[0])

    @property
    def shape(self):
        return self.depth.shape


def _regular(v: np.ndarray, what: str, source: str) -> float:
    if len(v) < 2:
        raise BathymetryError(f"{source}: the grid has fewer than 2 {what} values")
    d = np.diff(v)
    step = float(np.median(d))
    if step <= 0 or np.max(np.abs(d - step)) > 1e-6 * abs(step) + 1e-12 * max(1.0, float(np.max(np.abs(v)))):
        raise BathymetryError(f"{source}: inconsistent {what} spacing (from {d.min():g} to {d.max():g}); "
                              "the grid must be regular")
    return step


def _finish(x, y, z, z_positive, source, crop=None, coarsen=1, lonlat=False, nodata=None) -> Bathymetry:
    if z_positive not in ("down", "up"):
        raise BathymetryError(f"z_positive = {z_positive!r}; valid: down (file stores depth), up (elevation)")
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    z = np.asarray(z, dtype=np.float64)
    if x[0] > x[-1]:
        x, z = x[::-1], z[::-1, :]
    if y[0] > y[-1]:
        y, z = y[::-1], z[:, ::-1]
    _regular(x, "x", source)
    _regular(y, "y", source)
    if nodata is not None:
        z = np.where(np.isclose(z, nodata), np.nan, z)
    if lonlat:
        if np.any(np.abs(y) > 90) or np.any(np.abs(x) > 360):
            raise BathymetryError(f"{source}: lonlat=True but the coordinates are not degrees")
        lat0 = math.radians(0.5 * (y[0] + y[-1]))
        lon0 = 0.5 * (x[0] + x[-1])
        x = EARTH_RADIUS * math.cos(lat0) * np.radians(x - lon0)
        y = EARTH_RADIUS * np.radians(y - 0.5 * (y[0] + y[-1]))
    if crop is not None:
        x0, x1, y0, y1 = (float(c) for c in crop)
        tol_x, tol_y = 1e-9 * max(1.0, abs(x[-1])), 1e-9 * max(1.0, abs(y[-1]))
        if x0 < x[0] - tol_x or x1 > x[-1] + tol_x or y0 < y[0] - tol_y or y1 > y[-1] + tol_y:
            raise BathymetryError(f"{source}: the grid covers x {x[0]:g}..{x[-1]:g}, y {y[0]:g}..{y[-1]:g} and does "
                                  f"not cover the requested domain x {x0:g}..{x1:g}, y {y0:g}..{y1:g}")
        ix = (x >= x0 - tol_x) & (x <= x1 + tol_x)
        iy = (y >= y0 - tol_y) & (y <= y1 + tol_y)
        x, y, z = x[ix], y[iy], z[np.ix_(ix, iy)]
    k = int(coarsen)
    if k < 1:
        raise BathymetryError(f"coarsen = {coarsen}: must be a positive integer")
    if k > 1:
        x, y, z = x[::k], y[::k], z[::k, ::k]
    if len(x) < 2 or len(y) < 2:
        raise BathymetryError(f"{source}: fewer than 2 x 2 nodes after cropping/coarsening")
    bad = ~np.isfinite(z)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise BathymetryError(f"{source}: {int(bad.sum())} nodes have no value (NaN/nodata), the first at "
                              f"x = {x[i]:g}, y = {y[j]:g}; fill the holes or crop them out")
    depth = z if z_positive == "down" else -z
    return Bathymetry(x, y, np.ascontiguousarray(depth), source)


def read_asc(path, z_positive="up", **kw) -> Bathymetry:
    src = os.path.basename(path)
    head = {}
    with open(path) as fh:
        for _ in range(6):
            pos = fh.tell()
            line = fh.readline()
            parts = line.split()
            if len(parts) == 2 and parts[0][0].isalpha():
                head[parts[0].lower()] = float(parts[1])
            else:
                fh.seek(pos)
                break
        try:
            vals = np.array(fh.read().split(), dtype=np.float64)
        except ValueError:
            raise BathymetryError(f"{src}: ESRI ASCII values are not all numbers") from None
    need = ("ncols", "nrows", "cellsize")
    missing = [k for k in need if k not in head]
    if missing:
        raise BathymetryError(f"{src}: not an ESRI ASCII grid (header lacks {', '.join(missing)})")
    nc, nr, cs = int(head["ncols"]), int(head["nrows"]), head["cellsize"]
    if vals.size != nc * nr:
        raise BathymetryError(f"{src}: {vals.size} values for ncols x nrows = {nc} x {nr}")
    x0 = head.get("xllcorner", head.get("xllcenter", 0.0))
    y0 = head.get("yllcorner", head.get("yllcenter", 0.0))
    z = vals.reshape(nr, nc)[::-1, :].T          # first row is the top (largest y)
    x = x0 + cs * np.arange(nc)
    y = y0 + cs * np.arange(nr)
    return _finish(x, y, z, z_positive, src, nodata=head.get("nodata_value"), **kw)


def read_xyz(path, z_positive="down", nodata=None, **kw) -> Bathymetry:
    src = os.path.basename(path)
    rows = []
    with open(path) as fh:
        for ln, line in enumerate(fh):
            s = line.replace(",", " ").split()
            if not s or s[0].startswith("#"):
                continue
            try:
                rows.append([float(v) for v in s[:3]])
            except ValueError:
                if rows:
                    raise BathymetryError(f"{src}: line {ln + 1} is not three numbers") from None
                continue     # a header line
            if len(rows[-1]) < 3:
                raise BathymetryError(f"{src}: line {ln + 1} has fewer than 3 columns (x y z)")
    if not rows:
        raise BathymetryError(f"{src}: no x y z rows")
    a = np.array(rows)
    xs, ix = np.unique(np.round(a[:, 0], 9), return_inverse=True)
    ys, iy = np.unique(np.round(a[:, 1], 9), return_inverse=True)
    z = np.full((len(xs), len(ys)), np.nan)
    z[ix, iy] = a[:, 2]
    if len(a) != len(xs) * len(ys):
        raise BathymetryError(f"{src}: {len(a)} points do not form a regular {len(xs)} x {len(ys)} grid "
                              "(missing or repeated nodes)")
    return _finish(xs, ys, z, z_positive, src, nodata=nodata, **kw)


def read_netcdf(path, z_positive="up", var=None, **kw) -> Bathymetry:
    src = os.path.basename(path)
    try:
        import xarray as xr
    except ImportError:
        raise BathymetryError(f"{src}: reading NetCDF needs the optional package xarray "
                              "(pip install xarray netCDF4)") from None
    try:
        ds = xr.open_dataset(path)
    except Exception as exc:  # noqa: BLE001 - any reader failure is a bad file
        raise BathymetryError(f"{src}: cannot open as NetCDF ({exc})") from None
    names = [var] if var else [k for k, v in ds.data_vars.items() if v.ndim == 2]
    if not names or names[0] not in ds:
        raise BathymetryError(f"{src}: no 2D variable{' ' + var if var else ''} to read")
    da = ds[names[0]]
    ydim, xdim = da.dims
    x = np.asarray(ds[xdim].values, dtype=np.float64)
    y = np.asarray(ds[ydim].values, dtype=np.float64)
    z = np.asarray(da.values, dtype=np.float64).T
    return _finish(x, y, z, z_positive, src, nodata=da.attrs.get("_FillValue"), **kw)


def read_geotiff(path, z_positive="up", **kw) -> Bathymetry:
    src = os.path.basename(path)
    try:
        import rasterio
    except ImportError:
        raise BathymetryError(f"{src}: reading GeoTIFF needs the optional package rasterio "
                              "(pip install rasterio)") from None
    try:
        with rasterio.open(path) as r:
            a = r.read(1).astype(np.float64)
            tr = r.transform
            nodata = r.nodata
    except Exception as exc:  # noqa: BLE001
        raise BathymetryError(f"{src}: cannot open as GeoTIFF ({exc})") from None
    if abs(tr.b) > 0 or abs(tr.d) > 0:
        raise BathymetryError(f"{src}: rotated GeoTIFF grids are not supported")
    nr, nc = a.shape
    x = tr.c + tr.a * (np.arange(nc) + 0.5)
    y = tr.f + tr.e * (np.arange(nr) + 0.5)
    return _finish(x, y, a.T, z_positive, src, nodata=nodata, **kw)


READERS = {"asc": read_asc, "xyz": read_xyz, "txt": read_xyz, "nc": read_netcdf, "tif": read_geotiff,
           "tiff": read_geotiff}


def read(path, fmt=None, z_positive=None, **kw) -> Bathymetry:
    """Read a bathymetry grid; ``fmt`` one of asc, xyz, nc, tif (default: from the extension).

    ``z_positive`` ("down" = depth, "up" = elevation) is required: a wrong sign floods the land."""
    if not os.path.isfile(path):
        raise BathymetryError(f"bathymetry file {path!r} does not exist")
    fmt = (fmt or os.path.splitext(path)[1].lstrip(".")).lower()
    if fmt not in READERS:
        raise BathymetryError(f"unknown bathymetry format {fmt!r} for {os.path.basename(path)}; valid: asc, xyz, "
                              "nc, tif")
    if z_positive is None:
        raise BathymetryError("say which way z points in the bathymetry file: z_positive='down' (depth) or 'up' "
                              "(elevation)")
    return READERS[fmt](path, z_positive=z_positive, **kw)


def sample(b: Bathymetry, xc: np.ndarray, yc: np.ndarray) -> np.ndarray:
    """Bilinear depth at the grid points (xc[i], yc[j]); every point must lie inside the file's grid."""
    xc = np.asarray(xc, dtype=np.float64)
    yc = np.asarray(yc, dtype=np.float64)
    tol = 1e-9 * max(1.0, abs(b.x[-1]), abs(b.y[-1]))
    if xc.min() < b.x[0] - tol or xc.max() > b.x[-1] + tol or yc.min() < b.y[0] - tol or yc.max() > b.y[-1] + tol:
        raise BathymetryError(f"{b.source}: the grid covers x {b.x[0]:g}..{b.x[-1]:g}, y {b.y[0]:g}..{b.y[-1]:g} "
                              f"and does not cover the domain x {xc.min():g}..{xc.max():g}, "
                              f"y {yc.min():g}..{yc.max():g}")
    fi = np.clip((xc - b.x[0]) / b.dx, 0, len(b.x) - 1 - 1e-9)
    fj = np.clip((yc - b.y[0]) / b.dy, 0, len(b.y) - 1 - 1e-9)
    i0, j0 = np.floor(fi).astype(int), np.floor(fj).astype(int)
    i0 = np.minimum(i0, len(b.x) - 2)
    j0 = np.minimum(j0, len(b.y) - 2)
    wx, wy = fi - i0, fj - j0
    d = b.depth
    I, J = np.meshgrid(i0, j0, indexing="ij")
    WX, WY = np.meshgrid(wx, wy, indexing="ij")
    return ((1 - WX) * (1 - WY) * d[I, J] + WX * (1 - WY) * d[I + 1, J] + (1 - WX) * WY * d[I, J + 1]
            + WX * WY * d[I + 1, J + 1])
