"""Results store: exact round trip, damage and truncation detected and reported."""

import sqlite3

import numpy as np
import pytest

from headopt.uq import ResultStore, StoreCorruptedError
from headopt.uq.store import evaluation_keys


def _fill(path, n=50):
    with ResultStore(path) as db:
        db.write((f"k{i}", i, "ok", None, {"y": np.sqrt(i + 0.1), "z": 1.0 / 3.0}, 0.01)
                 for i in range(n))
        db.write([("bad", n, "failed", "ValueError: boom", {"y": float("nan"), "z": 1.0}, 0.0)])


def test_round_trip_is_bit_exact(tmp_path):
    path = tmp_path / "s.sqlite"
    _fill(path)
    with ResultStore(path) as db:
        rows = db.read()
        assert len(db) == 51
    assert rows["k7"].outputs["y"] == np.sqrt(7.1)  # exact, not approx: floats by repr
    assert rows["bad"].status == "failed" and rows["bad"].reason == "ValueError: boom"
    assert np.isnan(rows["bad"].outputs["y"])


def test_existing_keys_are_not_written_twice(tmp_path):
    path = tmp_path / "s.sqlite"
    _fill(path, 5)
    with ResultStore(path) as db:
        added = db.write([("k1", 1, "ok", None, {"y": 99.0}, 0.0), ("new", 9, "ok", None,
                                                                   {"y": 1.0}, 0.0)])
        assert added == 1 and db.read(["k1"])["k1"].outputs["y"] == np.sqrt(1.1)


def test_flipped_byte_in_a_row_is_detected(tmp_path):
    path = tmp_path / "s.sqlite"
    _fill(path)
    raw = bytearray(path.read_bytes())
    target = repr(float(np.sqrt(7.1))).encode()
    at = raw.find(target)
    assert at > 0
    raw[at + 3] = ord("9") if raw[at + 3] != ord("9") else ord("8")
    path.write_bytes(bytes(raw))
    with pytest.raises(StoreCorruptedError, match="checksum"):
        with ResultStore(path) as db:
            db.read()


@pytest.mark.parametrize("keep", [0, 10, 2048, 0.5])
def test_truncated_store_is_detected(tmp_path, keep):
    path = tmp_path / "s.sqlite"
    _fill(path, 2000)
    raw = path.read_bytes()
    cut = int(len(raw) * keep) if isinstance(keep, float) else keep
    path.write_bytes(raw[:cut])
    with pytest.raises(StoreCorruptedError, match=str(path.name)):
        with ResultStore(path) as db:
            db.read()


def test_not_a_store_is_rejected(tmp_path):
    path = tmp_path / "s.sqlite"
    path.write_text("hello, I am a text file" * 10)
    with pytest.raises(StoreCorruptedError, match="not an SQLite file"):
        ResultStore(path)
    other = tmp_path / "other.sqlite"
    con = sqlite3.connect(other)
    con.execute("CREATE TABLE t (a)")
    con.commit()
    con.close()
    with pytest.raises(StoreCorruptedError, match="not a headopt store"):
        ResultStore(other)


def test_rows_removed_behind_the_stores_back_are_detected(tmp_path):
    path = tmp_path / "s.sqlite"
    _fill(path)
    con = sqlite3.connect(path)
    con.execute("DELETE FROM evaluations WHERE key='k3'")
    con.commit()
    con.close()
    with pytest.raises(StoreCorruptedError, match="rows lost"):
        ResultStore(path)


def test_keys_hash_inputs_model_and_stream():
    v = {"a": np.array([1.0, 1.0, 2.0]), "s": np.array(["x", "x", "x"], dtype=object)}
    k = evaluation_keys("m1", v, 5, np.arange(3), uses_stream=False)
    assert k[0] == k[1] != k[2]
    ks = evaluation_keys("m1", v, 5, np.arange(3), uses_stream=True)
    assert len(set(ks)) == 3                         # each sample's own stream
    assert evaluation_keys("m2", v, 5, np.arange(3), False)[0] != k[0]
    v2 = {"a": np.array([1.0 + 2e-16, 1.0, 2.0]), "s": v["s"]}
    assert evaluation_keys("m1", v2, 5, np.arange(3), False)[0] != k[0]  # bit-level
