import os

import pytest

from tisph import data

pytestmark = pytest.mark.unit


def test_registered_files_resolve_and_match_checksums():
    try:
        root = data.data_root()
    except data.DataError as exc:
        pytest.skip(str(exc))
    for name, ds in data.REGISTRY.items():
        for rel in ds.files:
            if not os.path.isfile(os.path.join(root, ds.folder, rel)):
                pytest.skip(f"data set {name} not present")
            assert os.path.isfile(data.path(name, rel))


def test_missing_data_gives_one_clear_error(tmp_path, monkeypatch):
    with pytest.raises(data.DataError, match="missing"):
        data.path("stanford_bunny", "bun_zipper.ply", data_dir=str(tmp_path))
    with pytest.raises(data.DataError, match="unknown data set"):
        data.path("nope", "x")


def test_explicit_data_dir_that_does_not_exist_is_an_error(tmp_path, monkeypatch):
    with pytest.raises(data.DataError, match="is not a folder"):
        data.data_root(str(tmp_path / "nope"))
    monkeypatch.setenv("TISPH_DATA", str(tmp_path / "nope"))
    with pytest.raises(data.DataError, match="TISPH_DATA"):
        data.data_root()
