"""Tests of fracpin.simulation.result: the SimulationResult record and its .npz file format."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest

from fracpin.errors import ResultFileError
from fracpin.simulation.result import FORMAT_VERSION, SimulationResult


def make_result(n: int = 50, nq: int = 2, nv: int = 2, p: int = 4, m: int = 3, seed: int = 0):
    rng = np.random.default_rng(seed)
    return SimulationResult(
        t=np.arange(n) * 1e-3,
        q=rng.normal(size=(n, nq)),
        v=rng.normal(size=(n, nv)),
        q_d=rng.normal(size=(n, nq)),
        v_d=rng.normal(size=(n, nv)),
        tau=rng.normal(size=(n, nv)),
        theta=rng.normal(size=(n, p)),
        e_i=rng.normal(size=(n, nv)),
        s=rng.normal(size=(n, nv)),
        alpha=np.full(n, 0.7),
        pe=rng.uniform(size=(n, m)),
        V=np.where(np.arange(n) % 7 == 0, np.nan, rng.uniform(size=n)),
        metadata={"robot": "planar_2link", "dt": 1e-3, "gains": {"KD": [300.0, 300.0]}},
        complete=False,
        theta_true=rng.normal(size=p),
        e=rng.normal(size=(n, nv)),
        extras={"theta_error": rng.normal(size=(n,))},
    )


def raw_arrays(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as archive:
        return {key: archive[key] for key in archive.files}


def assert_same(a: SimulationResult, b: SimulationResult) -> None:
    for name in ("t", "q", "v", "q_d", "v_d", "tau", "theta", "e_i", "s", "alpha", "pe", "V"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    np.testing.assert_array_equal(a.theta_true, b.theta_true)
    np.testing.assert_array_equal(a.e, b.e)
    assert a.extras.keys() == b.extras.keys()
    for key in a.extras:
        np.testing.assert_array_equal(a.extras[key], b.extras[key])
    assert a.metadata == b.metadata
    assert a.complete == b.complete


def test_round_trip_identical(tmp_path):
    """Save then load gives back every array bit for bit, the metadata and the flag."""
    result = make_result()
    path = result.save(tmp_path / "run.npz")
    again = SimulationResult.load(path)
    assert_same(result, again)
    assert again.complete is False


def test_round_trip_without_optional_fields(tmp_path):
    """A result with no theta_true, e or extras and zero-column theta/pe round-trips."""
    full = make_result(p=0, m=0)
    result = SimulationResult(
        **{k: getattr(full, k) for k in ("t", "q", "v", "q_d", "v_d", "tau", "theta")},
        e_i=full.e_i, s=full.s, alpha=full.alpha, pe=full.pe, V=full.V,
    )  # fmt: skip
    again = SimulationResult.load(result.save(tmp_path / "r.npz"))
    assert again.theta_true is None
    assert again.e is None
    assert again.extras == {}
    assert again.theta.shape == (50, 0)
    assert again.pe.shape == (50, 0)
    np.testing.assert_array_equal(again.tracking_error, result.q - result.q_d)


def test_save_leaves_no_temporary_file(tmp_path):
    """After save the folder holds exactly the target file."""
    make_result().save(tmp_path / "run.npz")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.npz"]


def test_interrupted_save_keeps_old_file(tmp_path, monkeypatch):
    """A Ctrl-C in the middle of a save leaves the previous file intact and no temp file."""
    path = make_result(seed=1).save(tmp_path / "run.npz")
    before = path.read_bytes()

    def explode(file, **arrays):
        file.write(b"PK partial")
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez_compressed", explode)
    with pytest.raises(KeyboardInterrupt):
        make_result(seed=2).save(path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["run.npz"]


def test_save_into_missing_folder_is_a_result_file_error(tmp_path):
    """Saving into a folder that does not exist raises ResultFileError naming the path."""
    with pytest.raises(ResultFileError, match="cannot write"):
        make_result().save(tmp_path / "nope" / "run.npz")


def test_missing_file(tmp_path):
    """Loading a file that does not exist raises ResultFileError."""
    with pytest.raises(ResultFileError, match="no such file") as info:
        SimulationResult.load(tmp_path / "absent.npz")
    assert info.value.path.endswith("absent.npz")


@pytest.mark.parametrize("keep", [0, 10, 100, 0.5, 0.9, -1])
def test_truncated_file(tmp_path, keep):
    """A file cut anywhere (or empty) raises ResultFileError, never another exception."""
    path = make_result().save(tmp_path / "run.npz")
    data = path.read_bytes()
    cut = int(len(data) * keep) if isinstance(keep, float) else keep
    path.write_bytes(data[:cut])
    with pytest.raises(ResultFileError):
        SimulationResult.load(path)


def test_garbage_and_plain_npy(tmp_path):
    """Random bytes and a bare .npy array are refused with ResultFileError."""
    junk = tmp_path / "junk.npz"
    junk.write_bytes(np.random.default_rng(3).bytes(4096))
    with pytest.raises(ResultFileError):
        SimulationResult.load(junk)
    npy = tmp_path / "array.npy"
    np.save(npy, np.zeros(3))
    with pytest.raises(ResultFileError, match=r"not an \.npz"):
        SimulationResult.load(npy)


def rewrite(tmp_path: Path, **changes) -> Path:
    """A valid file with some arrays replaced (value None: removed)."""
    path = make_result().save(tmp_path / "ok.npz")
    arrays = raw_arrays(path)
    for key, value in changes.items():
        if value is None:
            arrays.pop(key)
        else:
            arrays[key] = value
    out = tmp_path / "bad.npz"
    with out.open("wb") as handle:
        np.savez(handle, **arrays)
    return out


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"__format__": np.array(FORMAT_VERSION + 1)}, "format version"),
        ({"__format__": None}, "no format version"),
        ({"__kind__": np.array("something.else")}, "not a fracpin result"),
        ({"__metadata__": np.array("{not json")}, "not valid JSON"),
        ({"__metadata__": np.array("[1, 2]")}, "not a JSON object"),
        ({"complete": None}, "complete"),
        ({"theta": None}, "'theta' is missing"),
        ({"surprise": np.zeros(3)}, "unexpected arrays"),
        ({"q": np.zeros((49, 2))}, "rows"),
        ({"tau": np.zeros((50, 3))}, "columns"),
        ({"q_d": np.zeros((50, 3))}, "q_d has shape"),
        ({"t": np.zeros(50)}, "increasing"),
        ({"V": np.zeros((50, 2))}, "dimensions"),
        ({"v": np.zeros((50, 2), dtype=np.float32)}, "dtype"),
        ({"theta_true": np.zeros(5)}, "theta_true"),
    ],
)
def test_wrong_arrays(tmp_path, changes, message):
    """Each defect of a well-formed archive raises ResultFileError saying what is wrong."""
    with pytest.raises(ResultFileError, match=message):
        SimulationResult.load(rewrite(tmp_path, **changes))


class _Trap:
    """Unpickling this object would create a marker file."""

    marker: Path

    def __reduce__(self):
        return (Path.touch, (self.marker,))


def test_pickle_inside_is_refused_never_unpickled(tmp_path):
    """An object array (pickle) in the archive raises ResultFileError and runs no code."""
    trap = _Trap()
    trap.marker = tmp_path / "unpickled"
    payload = np.empty(1, dtype=object)
    payload[0] = trap
    assert pickle.dumps(trap)  # the trap is a real pickle payload
    for key in ("theta", "extra__evil", "__metadata__"):
        path = rewrite(tmp_path, **{key: payload})
        with pytest.raises(ResultFileError, match="pickle"):
            SimulationResult.load(path)
    raw = tmp_path / "raw.npz"  # a bare pickle stream under a result's name
    raw.write_bytes(pickle.dumps(trap))
    with pytest.raises(ResultFileError, match="pickle"):
        SimulationResult.load(raw)
    assert not trap.marker.exists()


def test_inconsistent_construction_is_refused():
    """Building a SimulationResult with mismatched row counts raises ResultFileError."""
    good = make_result()
    with pytest.raises(ResultFileError, match="rows"):
        SimulationResult(**{**vars(good), "tau": good.tau[:-1]})


def test_summary_and_errors():
    """summary() reports the final parameter error in % and the tracking RMS after 1 s."""
    n = 3001
    t = np.arange(n) * 1e-3
    q_d = np.zeros((n, 1))
    q = np.where(t[:, None] >= 1.0, 0.01, 1.0)
    theta = np.tile([2.2, -1.0], (n, 1))
    result = SimulationResult(
        t=t, q=q, v=np.zeros((n, 1)), q_d=q_d, v_d=np.zeros((n, 1)), tau=np.ones((n, 1)),
        theta=theta, e_i=np.zeros((n, 1)), s=np.zeros((n, 1)), alpha=np.ones(n),
        pe=np.zeros((n, 0)), V=np.zeros(n), theta_true=np.array([2.0, 0.0]),
    )  # fmt: skip
    summary = result.summary(after=1.0)
    np.testing.assert_allclose(summary["theta_error_percent"], [10.0, 100.0])
    np.testing.assert_allclose(summary["tracking_rms"], [0.01])
    assert result.duration == pytest.approx(3.0)


@pytest.mark.parametrize(
    ("content", "reason"),
    [
        (b"t,q_j1\n0,0.1\n", "is a text file"),
        (b"", "is empty"),
        (b"\x93NUMPY\x01\x00v\x00", "single .npy array"),
        (pickle.dumps({"t": 1}), "pickled object"),
        (bytes(range(200, 256)), "is not an .npz archive"),
    ],
)
def test_a_file_that_is_not_an_archive_is_named_for_what_it_is(tmp_path: Path, content, reason):
    """A text file (or empty, .npy, pickle, binary) passed as .npz says what it is."""
    path = tmp_path / "run.npz"
    path.write_bytes(content)
    with pytest.raises(ResultFileError, match=reason):
        SimulationResult.load(path)
