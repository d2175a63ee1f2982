"""The registry, the data home, missing-dataset errors, checksum verification and conversion."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from hapticlearn.datasets import (
    DATA_HOME_ENV,
    DatasetNotFoundError,
    convert_dataset,
    dataset_path,
    get_data_home,
    get_dataset_info,
    list_datasets,
    load_dataset,
    load_pr2_biotac_hold,
    verify_dataset,
)

NAMES = ["biotac-slide-20mat", "phac2-penn-bolt-features", "pr2-biotac-hold-6obj", "vt60-visuotactile"]
PR2 = "pr2-biotac-hold-6obj"


def _mirror(shared: Path, name: str, home: Path, *, skip: tuple[str, ...] = ()) -> Path:
    """A data home whose dataset folder links to the shared files (except ``skip``)."""
    for rel in get_dataset_info(name).files:
        if rel in skip:
            continue
        dest = home / name / rel
        dest.parent.mkdir(parents=True, exist_ok=True)
        dest.symlink_to(shared / name / rel)
    return home


def test_registry_names_equal_the_folder_names():
    assert list_datasets() == NAMES


@pytest.mark.parametrize("name", NAMES)
def test_registry_entry_is_complete(name):
    info = get_dataset_info(name).to_dict()
    for key in ("description", "citation", "licence", "source", "title", "loader"):
        assert info[key], key
    assert info["name"] == name
    assert "none stated" in info["licence"]
    assert "github" in info["source"].lower()
    assert info["kind"] == ("features" if name.startswith("phac2") else "trialset")
    assert callable(get_dataset_info(name).loader)


@pytest.mark.parametrize("name", NAMES)
def test_shipped_checksums_cover_every_shared_file(shared_datasets, name):
    files = get_dataset_info(name).files
    on_disk = {
        p.relative_to(shared_datasets / name).as_posix()
        for p in (shared_datasets / name).rglob("*")
        if p.is_file() and p.name not in ("PROVENANCE.md", "SHA256SUMS")
    }
    assert set(files) == on_disk
    assert all(len(d) == 64 and int(d, 16) >= 0 for d in files.values())
    sums = shared_datasets / name / "SHA256SUMS"
    if sums.exists():  # the dataset's own list, where it has one
        theirs = dict(reversed(line.split()) for line in sums.read_text().splitlines() if line.strip())
        theirs.pop("PROVENANCE.md", None)
        assert theirs == files


def test_registry_counts():
    counts = {n: len(get_dataset_info(n).files) for n in NAMES}
    assert counts == {
        "biotac-slide-20mat": 1042,
        "phac2-penn-bolt-features": 109,
        "pr2-biotac-hold-6obj": 62,
        "vt60-visuotactile": 1262,
    }
    # hashes from the PROVENANCE tables
    pr2 = get_dataset_info(PR2).files
    assert pr2["mat/acrylic_211_01_HOLD.mat"].startswith("3704de00")
    assert pr2["phac_object_adjectives_24.csv"] == "912794b2fa75270e23d5c015cb5bf8f3ed042fbcc1504ad442bbe2fc5c151faa"


def test_unknown_dataset_lists_the_registered_names():
    with pytest.raises(KeyError, match="registered datasets:.*vt60-visuotactile"):
        get_dataset_info("phac3")


def test_data_home_precedence(tmp_path, monkeypatch):
    explicit, env = tmp_path / "explicit", tmp_path / "env"
    monkeypatch.setenv(DATA_HOME_ENV, str(env))
    assert get_data_home(explicit) == explicit.resolve() and explicit.is_dir()
    assert get_data_home() == env.resolve() and env.is_dir()
    monkeypatch.delenv(DATA_HOME_ENV)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert get_data_home() == (tmp_path / "home" / "hapticlearn_data").resolve()
    assert get_data_home("~/elsewhere") == (tmp_path / "home" / "elsewhere").resolve()
    with pytest.raises(TypeError, match="data_home must be a path"):
        get_data_home(3)


def test_dataset_path_is_data_home_slash_name(tmp_path):
    assert dataset_path(PR2, data_home=tmp_path, check=False) == tmp_path.resolve() / PR2


@pytest.mark.parametrize("name", NAMES)
def test_missing_dataset_error_says_what_goes_where(tmp_path, name):
    info = get_dataset_info(name)
    with pytest.raises(DatasetNotFoundError) as err:
        load_dataset(name, data_home=tmp_path)
    msg = str(err.value)
    folder = tmp_path.resolve() / name
    assert f"none of its {len(info.files)} files is in {folder}" in msg
    assert str(folder / next(iter(info.files))) in msg  # names expected files by full path
    assert info.source in msg  # where the original is published
    assert f"hapticlearn datasets info {name} --files" in msg
    assert "the data_home argument" in msg
    assert isinstance(err.value, FileNotFoundError)


def test_missing_message_names_the_environment_variable(tmp_path, monkeypatch):
    monkeypatch.setenv(DATA_HOME_ENV, str(tmp_path))
    with pytest.raises(DatasetNotFoundError, match=f"from the {DATA_HOME_ENV} environment variable"):
        load_pr2_biotac_hold()
    with pytest.raises(DatasetNotFoundError, match=r"Expected layout of .*: manifest.csv; mat/ \(60 files\)"):
        load_pr2_biotac_hold()


def test_incomplete_dataset_names_the_missing_file(shared_datasets, tmp_path):
    home = _mirror(shared_datasets, PR2, tmp_path, skip=("mat/steel_vase_702_07_HOLD.mat",))
    with pytest.raises(DatasetNotFoundError) as err:
        load_pr2_biotac_hold(home)
    msg = str(err.value)
    assert "1 of its 62 files are missing" in msg
    assert str(home.resolve() / PR2 / "mat/steel_vase_702_07_HOLD.mat") in msg
    assert "acrylic_211_01" not in msg


def test_verify_reports_missing_and_changed_files(shared_datasets, tmp_path):
    changed = "mat/acrylic_211_02_HOLD.mat"
    home = _mirror(shared_datasets, PR2, tmp_path, skip=(changed, "manifest.csv"))
    data = bytearray((shared_datasets / PR2 / changed).read_bytes())
    data[-1] ^= 0xFF
    (home / PR2 / changed).write_bytes(bytes(data))
    report = verify_dataset(PR2, data_home=home)
    assert not report.ok
    assert report.missing == ["manifest.csv"]
    assert report.mismatched == [changed]
    assert report.n_ok == 60 and report.n_files == 62
    assert "checksum differs: mat/acrylic_211_02_HOLD.mat" in str(report)
    assert report.to_dict()["ok"] is False


@pytest.mark.parametrize("name", NAMES)
def test_verify_accepts_the_published_files(shared_datasets, name):
    report = verify_dataset(name, data_home=shared_datasets)
    assert report.ok, str(report)
    assert report.n_ok == len(get_dataset_info(name).files)


def test_load_dataset_dispatches_to_the_loader(shared_datasets):
    assert load_dataset(PR2, data_home=shared_datasets) == load_pr2_biotac_hold(shared_datasets)


def test_convert_refuses_feature_datasets_and_existing_files(shared_datasets, tmp_path):
    with pytest.raises(ValueError, match="not recorded signals"):
        convert_dataset("phac2-penn-bolt-features", tmp_path / "x.h5", data_home=shared_datasets)
    existing = tmp_path / "exists.h5"
    existing.write_bytes(b"")
    with pytest.raises(FileExistsError, match="overwrite=True"):
        convert_dataset(PR2, existing, data_home=shared_datasets)


def test_convert_round_trips(shared_datasets, tmp_path):
    from hapticlearn import read_trialset

    path = convert_dataset(PR2, tmp_path / "pr2.h5", data_home=shared_datasets, compression="lzf")
    assert read_trialset(path) == load_pr2_biotac_hold(shared_datasets)
    assert os.path.getsize(path) > 0
