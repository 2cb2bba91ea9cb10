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
