"""Registry of external reference data sets (validation only; the project never copies them).

Each data set has a relative folder, the files the cases use with their SHA-256 and a citation. The data
folder is found, in this order, from an explicit ``data_dir`` (``--set data_dir=...`` in cases that use
data), the ``TISPH_DATA`` environment variable, or ``../shared/data`` next to the checkout. A missing
folder or file, or a checksum mismatch, raises :class:`DataError` with one sentence that says where the
data come from; run.py turns it into exit status 2, tests skip with that message.
"""
from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass, field

from .errors import CaseError


class DataError(CaseError):
    pass


@dataclass(frozen=True)
class DataSet:
    name: str
    folder: str
    citation: str
    files: dict = field(default_factory=dict)   # relative path -> sha256


REGISTRY = {d.name: d for d in [
    DataSet("stanford_bunny", "stanford_bunny",
            "Stanford 3D Scanning Repository (Turk & Levoy, SIGGRAPH 1994), bunny/reconstruction",
            {"bun_zipper.ply": "e5bfa06a738e5c59e4c147c6edc17df99e09735daa3432391e841fba825a2a33",
             "bun_zipper_res2.ply": "8faa052bb08cf1625eec97b6508baceee11eec9cf28f83f6a9d4547ab15d7761",
             "bun_zipper_res3.ply": "d628625d14fbe5deecb123536b515405c522984d43488cc24f91980eb75edadc",
             "bun_zipper_res4.ply": "2ca4b1c9206eb2768f10eeb06f30d2dcf576c21f69243335660c896605d1f0ab"}),
    DataSet("lobovsky2014", "lobovsky2014_dambreak",
            "Lobovsky et al., J. Fluids Struct. 48 (2014) 407-434, doi:10.1016/j.jfluidstructs.2014.03.009",
            {"H300_pressure_percentiles/Fig31_Wemmenhove_sensor2_compared_graph.csv":
                "5b298fd8c967df479ae2b644b1f38336d3b14bf3c6ddc603a92b259a47c9f130",
             "H300_single_run_pressure/Fig18_peak_event_5_sensors_1.dat":
                "dd68fc84bbb37f7a07f92cf338e79bb73e5b549151dd528951ece3a9403bb7c3",
             "H300_single_run_pressure/Fig18_peak_event_5_sensors_2.dat":
                "3608f8d38a9b569acff8666040e46cb41896c68d62e7349b12136a9bbba1c7dd",
             "H300_single_run_pressure/Fig18_peak_event_5_sensors_3.dat":
                "93832412e00f854b4a0ad87aa7ddea03ecf908bd92b6e7768924eade92056e82",
             "H300_single_run_pressure/Fig18_peak_event_5_sensors_4.dat":
                "ad203a333f67843b74361ab1f15d6d1a50d94be1186caec93c97924722d003fc",
             "H300_single_run_pressure/Fig18_peak_event_5_sensors_5.dat":
                "e6373e9d55cce79704532d4a75e12da0f589ede21008410cbe13989ab4011b64",
             "H300_water_levels/Fig16_WaterLevels_H1_2.dat":
                "6c8f61e3e3d41ef1a7410f8b607ab26c0ec04c4567145ed53588fb862dbd5de0",
             "H300_water_levels/Fig16_WaterLevels_H2_3.dat":
                "8b1e1a1dc269ceff0ec60c1d667c345b8cf8873ca13c448b06320f3adb30d443",
             "H300_water_levels/Fig16_WaterLevels_H2_4.dat":
                "f2bbc70e121d609eee07467a00cfa5c54ee1fb602c53d028cf3cc44d73e7cefd",
             "H300_water_levels/Fig16_WaterLevels_H3_3.dat":
                "7f3483370c790b384d3a446fb4c3862650012fd7a77d214737dadfba38d760f0",
             "H300_water_levels/Fig16_WaterLevels_H3_4.dat":
                "ad484af0bf6a86b6d1c3bf27703de7ae6d4dcd426d62e5c80e9c1011e320357f",
             "H300_water_levels/Fig16_WaterLevels_H4_4.dat":
                "4a479d8f5fcf7aaa34715e628ec0aba7252376db067cc79950b64445f02ec3a3",
             "H300_water_levels/Fig16_WaterLevels_H4_5.dat":
                "9a483654e63eec4531f52152f1361d006f4f779a506892b04465703accede890"}),
    DataSet("okushiri_monai", "okushiri_monai",
            "Monai valley 1/400 benchmark (CRIEPI), Liu, Yeh & Synolakis (eds.) 2008; NTHMP BP7",
            {"Benchmark_2_Bathymetry.asc": "44181a7c2792d35b8aec6f5dd8d95d35fefeb8bffc2c3571f576d91df4d84000",
             "Benchmark_2_Bathymetry.txt": "842067732ae2085a1b25761a0a2ecb79a4ca8a5b0785f5b16b950c047c6526c9",
             "Benchmark_2_input.txt": "ef64a092f7f563ccc66ad86b2faa7d9f7f8aefd6f066af9ebc13b4f469a08499",
             "OBS_RUNUP.txt": "d2687de80d458832725e607413a81aa8bc6103b6d07db9d06dc46390c248e452",
             "output_ch5-7-9_anuga.txt": "5c7730fcb354a1fac4e0a2041ab4a3d7608d34ea04686e27e712e942dbd5c476"}),
    DataSet("nthmp_bp01", "nthmp_bp01_analytical_plane_beach",
            "NTHMP benchmark BP1, analytic solitary-wave run-up on a 1:19.85 plane beach (Synolakis 1987)",
            {"canonical_profiles.txt": "e821350199c4c7fda575e82469f72dcea51aea71cb38d256e753dad0217c87ca",
             "canonical_ts.txt": "95ddfd11987bc36a6683e572dc07b157127ba95a569c118e24d68dd2682af0df"}),
    DataSet("nthmp_bp04", "nthmp_bp04_synolakis_plane_beach",
            "Synolakis, J. Fluid Mech. 185 (1987) 523-545; NTHMP BP4",
            {"Lab_runup.txt": "3d33d6b7a3ce5398e4217fc0170c64bdb13a77738a0a6d39f85bc0c98a18f692"}),
]}


def data_root(data_dir: str | None = None) -> str:
    # an explicit choice that does not exist is a mistake to report, never a silent fall-back
    for given, what in ((data_dir, "data_dir"), (os.environ.get("TISPH_DATA"), "TISPH_DATA")):
        if given:
            if not os.path.isdir(given):
                raise DataError(f"{what} = {given!r} is not a folder; point it to the folder that holds the "
                                "data sets of shared/data/README.md")
            return os.path.abspath(given)
    cands = []
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    cands.append(os.path.join(os.path.dirname(here), "shared", "data"))
    for c in cands:
        if os.path.isdir(c):
            return os.path.abspath(c)
    raise DataError("reference data folder not found (looked in: " + ", ".join(cands) +
                    "); set TISPH_DATA to the folder that holds the data sets of shared/data/README.md")


_verified = set()


def path(dataset: str, relpath: str, data_dir: str | None = None, verify: bool = True) -> str:
    """Absolute path of one registered file, checked against its SHA-256 once per process."""
    if dataset not in REGISTRY:
        raise DataError(f"unknown data set {dataset!r}; known: {', '.join(sorted(REGISTRY))}")
    ds = REGISTRY[dataset]
    p = os.path.join(data_root(data_dir), ds.folder, relpath)
    if not os.path.isfile(p):
        raise DataError(f"data file {ds.folder}/{relpath} is missing under {data_root(data_dir)} "
                        f"(data set: {ds.citation})")
    want = ds.files.get(relpath)
    if verify and want and p not in _verified:
        h = hashlib.sha256()
        with open(p, "rb") as fh:
            for chunk in iter(lambda: fh.read(1 << 20), b""):
                h.update(chunk)
        if h.hexdigest() != want:
            raise DataError(f"data file {ds.folder}/{relpath} does not match its registered checksum; "
                            f"get an unmodified copy ({ds.citation})")
        _verified.add(p)
    return p
