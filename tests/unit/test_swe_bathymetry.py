"""Bathymetry readers: sign convention, layout, crop/coarsen, lon/lat projection and one-sentence errors."""
import math
import os

import numpy as np
import pytest

from tisph import data
from tisph.case import CaseError
from tisph.swe import bathymetry as bathy

pytestmark = pytest.mark.unit


def _grid():
    x = 10.0 + 0.5 * np.arange(6)
    y = -2.0 + 0.25 * np.arange(4)
    X, Y = np.meshgrid(x, y, indexing="ij")
    elev = 1.0 - 0.3 * X + 2.0 * Y            # elevation, positive up
    return x, y, elev


def _write_asc(path, x, y, elev, nodata=-9999.0, corner="xllcorner"):
    nx, ny = elev.shape
    with open(path, "w") as fh:
        fh.write(f"ncols {nx}\nnrows {ny}\n{corner} {x[0]}\nyllcorner {y[0]}\ncellsize {x[1] - x[0]}\n"
                 f"NODATA_value {nodata}\n")
        for j in range(ny - 1, -1, -1):          # first row = top
            fh.write(" ".join(f"{v:.10g}" for v in elev[:, j]) + "\n")


def test_asc_layout_and_sign(tmp_path):
    x, y, elev = _grid()
    # square cells for asc
    y = 10.0 + 0.5 * np.arange(4)
    X, Y = np.meshgrid(x, y, indexing="ij")
    elev = 1.0 - 0.3 * X + 2.0 * Y
    p = str(tmp_path / "g.asc")
    _write_asc(p, x, y, elev)
    b = bathy.read(p, z_positive="up")
    np.testing.assert_allclose(b.x, x)
    np.testing.assert_allclose(b.y, y)
    np.testing.assert_allclose(b.depth, -elev)        # elevation up -> depth = -z
    b2 = bathy.read(p, z_positive="down")
    np.testing.assert_allclose(b2.depth, elev)


def test_xyz_any_order_header_crop_coarsen(tmp_path):
    x, y, elev = _grid()
    X, Y = np.meshgrid(x, y, indexing="ij")
    rows = np.stack([X.ravel(), Y.ravel(), elev.ravel()], axis=1)
    rng = np.random.default_rng(0)
    rows = rows[rng.permutation(len(rows))]
    p = str(tmp_path / "g.xyz")
    with open(p, "w") as fh:
        fh.write("x(m) y(m) z(m)\n")
        for r in rows:
            fh.write(f"{r[0]:.6f},{r[1]:.6f},{r[2]:.10g}\n")
    b = bathy.read(p, z_positive="down")
    np.testing.assert_allclose(b.depth, elev)
    c = bathy.read(p, z_positive="down", crop=(10.5, 12.0, -1.75, -1.25), coarsen=1)
    np.testing.assert_allclose(c.x, [10.5, 11.0, 11.5, 12.0])
    np.testing.assert_allclose(c.y, [-1.75, -1.5, -1.25])
    k = bathy.read(p, z_positive="down", coarsen=2)
    np.testing.assert_allclose(k.x, x[::2])
    np.testing.assert_allclose(k.depth, elev[::2, ::2])


def test_lonlat_projection_small_area(tmp_path):
    lon = 139.40 + 0.01 * np.arange(5)
    lat = 42.00 + 0.01 * np.arange(4)
    p = str(tmp_path / "ll.xyz")
    with open(p, "w") as fh:
        for la in lat:
            for lo in lon:
                fh.write(f"{lo:.5f} {la:.5f} -10\n")
    b = bathy.read(p, z_positive="up", lonlat=True)
    R = 6371.0e3
    # 0.01 deg of latitude = R * pi/180 * 0.01 (1111.95 m); of longitude times cos(lat0)
    assert b.dy == pytest.approx(R * math.pi / 180 * 0.01, rel=1e-9)
    assert b.dx == pytest.approx(R * math.pi / 180 * 0.01 * math.cos(math.radians(42.015)), rel=1e-9)
    assert abs(b.x.mean()) < 1e-6 and abs(b.y.mean()) < 1e-6
    np.testing.assert_allclose(b.depth, 10.0)


@pytest.mark.parametrize("mutate, words", [
    ("hole", "no value"),
    ("spacing", "inconsistent x spacing"),
    ("crop", "does not cover"),
])
def test_errors_are_one_sentence(tmp_path, mutate, words):
    x, y, elev = _grid()
    y = 10.0 + 0.5 * np.arange(4)
    X, Y = np.meshgrid(x, y, indexing="ij")
    elev = 1.0 - 0.3 * X + 2.0 * Y
    kw = {}
    if mutate == "hole":
        elev = elev.copy()
        elev[2, 1] = -9999.0
    if mutate == "spacing":
        p = str(tmp_path / "g.xyz")
        xs = np.array([0.0, 1.0, 2.5, 3.0])
        with open(p, "w") as fh:
            for a in xs:
                for b in (0.0, 1.0):
                    fh.write(f"{a} {b} 1\n")
    else:
        p = str(tmp_path / "g.asc")
        _write_asc(p, x, y, elev)
    if mutate == "crop":
        kw["crop"] = (0.0, 100.0, 10.0, 11.0)
    with pytest.raises(CaseError) as ei:
        bathy.read(p, z_positive="up", **kw)
    msg = str(ei.value)
    assert words in msg and "\n" not in msg


def test_format_and_sign_mistakes(tmp_path):
    p = tmp_path / "g.grd"
    p.write_text("1 2 3\n")
    with pytest.raises(CaseError, match="unknown bathymetry format"):
        bathy.read(str(p), z_positive="up")
    q = tmp_path / "g.xyz"
    q.write_text("0 0 1\n1 0 1\n0 1 1\n1 1 1\n")
    with pytest.raises(CaseError, match="z_positive"):
        bathy.read(str(q))
    with pytest.raises(CaseError, match="does not exist"):
        bathy.read(str(tmp_path / "none.asc"), z_positive="up")
    r = tmp_path / "bad.xyz"
    r.write_text("0 0 1\n1 0 1\n0 1 1\n")          # 3 of a 2 x 2 grid
    with pytest.raises(CaseError, match="regular"):
        bathy.read(str(r), z_positive="up")


@pytest.mark.parametrize("ext, pkg", [("nc", "xarray"), ("tif", "rasterio")])
def test_optional_readers_say_what_to_install(tmp_path, ext, pkg):
    try:
        __import__(pkg)
        pytest.skip(f"{pkg} is installed")
    except ImportError:
        pass
    p = tmp_path / f"g.{ext}"
    p.write_bytes(b"\0")
    with pytest.raises(CaseError, match=f"optional package {pkg}"):
        bathy.read(str(p), z_positive="up")


def test_sample_bilinear_and_coverage():
    x = np.arange(5.0)
    y = np.arange(4.0)
    X, Y = np.meshgrid(x, y, indexing="ij")
    b = bathy.Bathymetry(x, y, 2.0 * X - Y + 3.0, "lin")
    xc, yc = np.array([0.25, 1.5, 3.9]), np.array([0.5, 2.75])
    XC, YC = np.meshgrid(xc, yc, indexing="ij")
    np.testing.assert_allclose(bathy.sample(b, xc, yc), 2.0 * XC - YC + 3.0, atol=1e-12)
    with pytest.raises(CaseError, match="does not cover"):
        bathy.sample(b, np.array([0.0, 4.5]), yc)


def test_monai_asc_equals_xyz():
    """The two Monai files hold the same grid with opposite sign conventions (shared/data/README)."""
    try:
        pa = data.path("okushiri_monai", "Benchmark_2_Bathymetry.asc")
        px = data.path("okushiri_monai", "Benchmark_2_Bathymetry.txt")
    except data.DataError as exc:
        pytest.skip(str(exc))
    a = bathy.read(pa, z_positive="up")
    b = bathy.read(px, z_positive="down")
    assert a.shape == (393, 244) and a.dx == pytest.approx(0.014)
    np.testing.assert_allclose(a.x, b.x, atol=1e-9)
    np.testing.assert_allclose(a.depth, b.depth, atol=1e-9)
    assert a.depth[0, 0] == pytest.approx(0.13535)
