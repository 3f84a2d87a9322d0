"""`analyze --dataset` does not lie. The content hash covers every
file of a bag (file-compressed `.mcap.zstd` and metadata.yaml included); a truncated bag is
recorded as partial with its notes, exits 3 and is analysed again; station ids map one to
one to partition values typed as strings; temporary files never follow a planted symlink;
`--workers` is validated."""
from __future__ import annotations

import gc
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from trackvib_ros.app.batch import content_hash, read_dataset, site_partition
from trackvib_ros.app.cluster import run_batch
from trackvib_ros.cli.main import main
from trackvib_ros.core.blocks import Block, Channel, Location
from trackvib_ros.io.bags import BagWriter
from trackvib_ros.io.messages import BLOCK_TYPE, block_to_rosbags
from trackvib_ros.io.typestore import typestore
from trackvib_ros.testing.synthetic import PassScenario, rail_and_sleeper

pytest.importorskip("pyarrow")

SHIPPED = Path(__file__).resolve().parents[2] / "bags" / "metro_tangent_sim"

FS, BLOCK = 12800.0, 1280
T0 = 1_767_225_600 * 10**9          # 2026-01-01
CH = (Channel("rail_seat", Location.RAIL_FOOT, offset_from_support_m=0.0,
              full_scale_m_s2=2000.0),
      Channel("sleeper", Location.SLEEPER, full_scale_m_s2=500.0))


def make_bag(path, site, seed=1, compression_mode="none", seconds=6.0):
    """One simulated pass at ``site`` (a real MCAP bag folder)."""
    s = PassScenario(sample_rate_hz=FS, duration_s=seconds, first_axle_time_s=2.0,
                     corrugation_wavelength_m=0.0, seed=seed)
    data = np.vstack(rail_and_sleeper(s)).astype(np.float32)
    ts = typestore()
    with BagWriter(path, compression_mode=compression_mode) as w:
        w.add_topic("/trackvib/x/accel", BLOCK_TYPE)
        for k in range(data.shape[1] // BLOCK):
            b = Block(site, k, T0 + round(k * BLOCK * 1e9 / FS), FS, CH,
                      data[:, k * BLOCK:(k + 1) * BLOCK])
            w.write("/trackvib/x/accel", b.stamp_ns,
                    bytes(ts.serialize_cdr(block_to_rosbags(b), BLOCK_TYPE)))
    return path


@pytest.fixture(scope="module")
def one_bag(tmp_path_factory):
    return make_bag(tmp_path_factory.mktemp("bags") / "plain", "km12")


def test_hash_covers_compressed_files_and_metadata(tmp_path):
    """Two different file-compressed bags have different hashes (before: both the hash of
    nothing, and the second was 'skipped'); editing metadata.yaml changes the hash."""
    a = make_bag(tmp_path / "a", "km12", seed=1, compression_mode="file", seconds=1.0)
    b = make_bag(tmp_path / "b", "km12", seed=2, compression_mode="file", seconds=1.0)
    assert any(p.name.endswith(".mcap.zstd") for p in a.iterdir())
    assert content_hash(a) != content_hash(b)
    before = content_hash(a)
    meta = a / "metadata.yaml"
    meta.write_text(meta.read_text() + "\n# edited\n")
    assert content_hash(a) != before
    res = run_batch([a, b], tmp_path / "ds").bags
    assert [r["status"] for r in res] == ["analysed", "analysed"], res


def test_truncated_bag_is_partial_exit_3_and_analysed_again(tmp_path, capsys):
    """A shipped bag cut at 35 % (plain analyze: exit 3, partial): before, `--dataset` said
    'analysed', exit 0, and marked it done."""
    bag = tmp_path / "cut"
    bag.mkdir()
    (src,) = SHIPPED.glob("*.mcap")
    raw = src.read_bytes()
    (bag / src.name).write_bytes(raw[:int(len(raw) * 0.35)])
    shutil.copy(SHIPPED / "metadata.yaml", bag / "metadata.yaml")
    ds, out = tmp_path / "ds", tmp_path / "out"
    for run in range(2):
        code = main(["analyze", str(bag), "--out", str(out / str(run)), "--dataset", str(ds),
                     "--workers", "0", "--no-progress", "--track", "none"])
        err = capsys.readouterr().err
        assert code == 3, err
        assert "partial (analysed again next run)" in err
        (rec,) = json.loads((out / str(run) / "results.json").read_text())["bags"]
        assert rec["status"] == "partial" and rec["notes"]
    assert not list((ds / "_done").glob("*.json"))
    (note,) = (ds / "_partial").glob("*.json")
    assert json.loads(note.read_text())["notes"]


def test_site_ids_map_one_to_one_and_stay_strings(tmp_path, capsys):
    """'km 12' and 'km/12' are two sites (before: both site=km_12); '007' stays '007' and
    `trend --site 007` reads it (before: an int32 partition and exit 70)."""
    ids = ["km 12", "km/12", "007", "..", "a%20b", "st\x1bation"]
    assert len({site_partition(i) for i in ids}) == len(ids)
    assert all("/" not in site_partition(i) and not site_partition(i).startswith(".")
               for i in ids)
    bags = [make_bag(tmp_path / f"b{k}", site, seed=k) for k, site in enumerate(ids[:3])]
    res = run_batch(bags, tmp_path / "ds", with_model=False).bags
    assert [r["status"] for r in res] == ["analysed"] * 3, res
    rows = read_dataset(tmp_path / "ds")
    assert {r["site"] for r in rows} == set(ids[:3])
    assert all(isinstance(r["date"], str) for r in rows)
    assert {r["site"] for r in read_dataset(tmp_path / "ds", "007")} == {"007"}
    table = {json.loads(p.read_text())["station_id"]
             for p in (tmp_path / "ds" / "_sites").glob("*.json")}
    assert table == set(ids[:3])
    code = main(["trend", str(tmp_path / "ds"), "--site", "007", "--json"])
    assert code in (0, 1)
    assert "007" in capsys.readouterr().out


def test_planted_symlinks_are_never_followed(tmp_path, one_bag):
    """A symlink at the final file's name is replaced, not written through; a symlinked
    site folder is refused; the files outside stay as they were."""
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    ds = tmp_path / "ds"
    h = content_hash(one_bag)
    day = "2026-01-01"
    final = ds / "passes" / f"site={site_partition('km12')}" / f"date={day}" / f"{h}.parquet"
    final.parent.mkdir(parents=True)
    final.symlink_to(victim)
    for pid in range(1, 40000, 997):       # the old predictable temporary names too
        (final.parent / f".{final.name}.{pid}.tmp").symlink_to(victim)
    (res,) = run_batch([one_bag], ds, with_model=False).bags
    assert res["status"] == "analysed", res
    assert victim.read_text() == "precious"
    assert final.is_file() and not final.is_symlink()

    outside = tmp_path / "outside"
    outside.mkdir()
    ds2 = tmp_path / "ds2"
    (ds2 / "passes").mkdir(parents=True)
    (ds2 / "passes" / f"site={site_partition('km12')}").symlink_to(outside)
    (res,) = run_batch([one_bag], ds2, with_model=False).bags
    assert res["status"] == "failed" and "symlink" in res["error"]
    assert not list(outside.iterdir())


@pytest.mark.parametrize("workers", ["-1", "100000"])
def test_workers_is_validated(tmp_path, one_bag, workers, capsys):
    code = main(["analyze", str(one_bag), "--out", str(tmp_path / "o"), "--dataset",
                 str(tmp_path / "ds"), "--workers", workers, "--no-progress"])
    assert code == 2
    assert "--workers must be an integer from 0" in capsys.readouterr().err


@pytest.mark.slow
def test_local_cluster_takes_work_only_from_its_own_identity(tmp_path, one_bag):
    """`--workers N`: the scheduler speaks TLS with a throw-away identity of this run; a
    client without it (plain TCP, TLS without the key, another throw-away identity) cannot
    connect, so no other local process can run code in the workers."""
    pytest.importorskip("dask.distributed")
    from dask.distributed import Client

    from trackvib_ros.app.cluster import local_security

    tried = {}

    def intrude(result, client):
        addr = client.scheduler.address
        tried["address"] = addr
        for name, target, kw in (("tcp", addr.replace("tls://", "tcp://"), {}),
                                 ("tls without a key", addr, {}),
                                 ("another identity", addr, {"security": local_security()})):
            try:
                with Client(target, timeout=1, **kw) as c:
                    tried[name] = c.submit(sum, [1, 2]).result(timeout=3)
            except Exception as exc:  # noqa: BLE001 - any refusal will do
                tried[name] = f"refused: {type(exc).__name__}"
            # the refused client, half made, is in a reference cycle with its traceback:
            # collected here, not by a garbage collection that happens to run inside the
            # next Client's loop-thread start, where its __del__ (Client.close ->
            # LoopRunner.stop) waits for the LoopRunner lock that start holds: a deadlock
            # seen once in a whole run (py-spy: Client.__del__ in Thread._bootstrap_inner)
            gc.collect()

    (res,) = run_batch([one_bag], tmp_path / "ds", workers=1, with_model=False,
                       on_result=intrude).bags
    assert res["status"] == "analysed", res
    assert tried.pop("address").startswith("tls://127.0.0.1:")
    assert all(str(v).startswith("refused") for v in tried.values()), tried
