"""ROS 1 / ROS 2 bag import: topics to modalities on a common clock, EP markers, validation, skipping."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rosbags")

from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_typestore

from hapticlearn.io import ImportValidationError, import_rosbag

T0 = 1_700_000_000 * 10**9  # bag start, ns

TOPICS = {
    "/ft": {"modality": "ft", "fields": ["wrench.force.x", "wrench.force.z"], "units": ["N", "N"]},
    "/pac": {"modality": "biotac0_pac", "fields": ["data"], "clock": "bag"},
}


def write_bag(
    path: Path,
    *,
    ros1: bool,
    n_ft: int = 20,
    n_pac: int = 40,
    pac_delay_ns: int = 0,
    ft_values=None,
    drop_ft: int | None = None,
    extra_topic: bool = False,
    mcap: bool = False,
) -> None:
    """/ft WrenchStamped at 100 Hz, /pac Float64MultiArray (3 values) at 200 Hz, /ep markers squeeze→hold."""
    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    ser = store.serialize_ros1 if ros1 else store.serialize_cdr
    ty = store.types
    wrench, header, stamp = (
        ty["geometry_msgs/msg/WrenchStamped"],
        ty["std_msgs/msg/Header"],
        ty["builtin_interfaces/msg/Time"],
    )
    vec, wr = ty["geometry_msgs/msg/Vector3"], ty["geometry_msgs/msg/Wrench"]
    arr, layout, string = (
        ty["std_msgs/msg/Float64MultiArray"],
        ty["std_msgs/msg/MultiArrayLayout"],
        ty["std_msgs/msg/String"],
    )
    extra = {"seq": 0} if ros1 else {}
    plugin = StoragePlugin.MCAP if mcap else StoragePlugin.SQLITE3
    with Writer1(path) if ros1 else Writer2(path, version=9, storage_plugin=plugin) as w:
        c_ft = w.add_connection("/ft", wrench.__msgtype__, typestore=store)
        c_pac = w.add_connection("/pac", arr.__msgtype__, typestore=store)
        c_ep = w.add_connection("/ep", string.__msgtype__, typestore=store)
        if extra_topic:
            c_x = w.add_connection("/camera", string.__msgtype__, typestore=store)
            w.write(c_x, T0, ser(string(data="frame"), string.__msgtype__))
        w.write(c_ep, T0, ser(string(data="squeeze"), string.__msgtype__))
        w.write(c_ep, T0 + 10**8, ser(string(data="hold"), string.__msgtype__))
        for i in range(n_ft):
            if i == drop_ft:
                continue
            ns = T0 + i * 10**7
            fx = float(i) if ft_values is None else ft_values[i]
            msg = wrench(
                header=header(**extra, stamp=stamp(sec=ns // 10**9, nanosec=ns % 10**9), frame_id="ft"),
                wrench=wr(force=vec(x=fx, y=0.0, z=-float(i)), torque=vec(x=0.0, y=0.0, z=0.0)),
            )
            w.write(c_ft, ns + 2_000_000, ser(msg, wrench.__msgtype__))  # received 2 ms after the stamp
        for i in range(n_pac):
            ns = T0 + pac_delay_ns + i * 5 * 10**6
            msg = arr(layout=layout(dim=[], data_offset=0), data=np.arange(3.0) + i)
            w.write(c_pac, ns, ser(msg, arr.__msgtype__))


@pytest.fixture
def bags(tmp_path: Path) -> Path:
    folder = tmp_path / "bags"
    folder.mkdir()
    write_bag(folder / "cork_1.bag", ros1=True)
    write_bag(folder / "steel_1", ros1=False)
    (folder / "labels.csv").write_text("object_id,material\ncork,cork\nsteel,metal\n")
    return folder


KW = {"topics": TOPICS, "ep_topic": "/ep", "pattern": r"(?P<object>[a-z]+)_(?P<run>\d)(\.bag)?"}


def test_ros1_and_ros2_bags_end_to_end(bags):
    trials, report = import_rosbag(bags, labels=bags / "labels.csv", **KW)
    assert report.n_files == 2 and report.skipped == []
    assert list(trials.trial_ids) == ["cork_1", "steel_1"] and trials.eps == ["squeeze", "hold"]
    assert trials.objects["material"].tolist() == ["cork", "metal"]
    for t in trials:
        ft = t.signal("hold", "ft")
        assert ft.sfreq == 100.0 and ft.ch_names == ("wrench.force.x", "wrench.force.z") and ft.units == ("N", "N")
        np.testing.assert_array_equal(ft.data, [np.arange(10, 20.0), -np.arange(10, 20.0)])
        pac = t.signal("squeeze", "biotac0_pac")
        assert pac.sfreq == 200.0 and pac.ch_names == ("data[0]", "data[1]", "data[2]")
        np.testing.assert_array_equal(pac.data, np.arange(20.0) + np.arange(3.0)[:, None])
        assert t.meta["run"] == 1 and t.meta["t0"] == T0 / 1e9
        assert t.meta["tstart__squeeze__ft"] == 0.0 and t.meta["tstart__hold__biotac0_pac"] == 0.0


def test_ros2_mcap_bag(tmp_path):
    write_bag(tmp_path / "mug_1", ros1=False, mcap=True)
    trials, _ = import_rosbag(tmp_path / "mug_1", **KW)
    assert trials.groups.tolist() == ["mug"] and trials[0].signal("hold", "ft").n_samples == 10


def test_alignment_on_the_common_clock(tmp_path):
    write_bag(tmp_path / "b.bag", ros1=True, pac_delay_ns=30_000_000, n_pac=34)
    trials, _ = import_rosbag(tmp_path / "b.bag", **{**KW, "pattern": None}, object="box")
    t = trials[0]
    assert t.meta["tstart__squeeze__biotac0_pac"] == pytest.approx(0.03)
    assert t.signal("squeeze", "biotac0_pac").n_samples == 14  # 30..95 ms
    assert t.signal("hold", "biotac0_pac").n_samples == 20
    # with the bag clock /ft arrives 2 ms late: same samples, offset kept
    trials, _ = import_rosbag(tmp_path / "b.bag", **{**KW, "pattern": None}, object="box", clock="bag")
    assert trials[0].meta["tstart__squeeze__ft"] == pytest.approx(0.002)


def test_mapping_file_and_single_ep(tmp_path):
    write_bag(tmp_path / "b.bag", ros1=True)
    mapping = tmp_path / "bag.yaml"
    mapping.write_text(
        "topics:\n  /ft: {modality: ft, fields: [wrench.force.x]}\nep: grasp\nobject: mug\nignore: [/pac, /ep]\n"
    )
    trials, _ = import_rosbag(tmp_path / "b.bag", mapping)
    assert trials.eps == ["grasp"] and trials[0].signal("grasp", "ft").n_samples == 20


@pytest.mark.parametrize(
    ("bag_kw", "import_kw", "row", "fld", "reason"),
    [
        ({"extra_topic": True}, {}, None, "/camera", "unknown topic"),
        ({}, {"topics": {**TOPICS, "/missing": "m"}}, None, "/missing", "missing channel"),
        ({}, {"topics": {"/ft": TOPICS["/ft"], "/pac": {"modality": "p"}}}, 0, "/pac", "has no header"),
        ({"drop_ft": 4}, {}, 4, "/ft", "irregular timestamps"),
        ({"ft_values": [0.0] * 12 + [np.nan] * 8}, {}, 12, "/ft[0]", "run of 8"),
        ({"n_pac": 10}, {}, None, "/pac", "no messages during EP 'hold'"),
        (
            {},
            {"topics": {"/ft": {"modality": "ft", "fields": ["wrench.nope"]}, "/pac": TOPICS["/pac"]}},
            0,
            "/ft.wrench.nope",
            "no such message field",
        ),
    ],
)
def test_validation_errors(tmp_path, bag_kw, import_kw, row, fld, reason):
    write_bag(tmp_path / "cork_1.bag", ros1=True, **bag_kw)
    with pytest.raises(ImportValidationError) as info:
        import_rosbag(tmp_path / "cork_1.bag", **{**KW, **import_kw})
    err = info.value
    assert (err.row, err.field) == (row, fld), err
    assert reason in err.reason, err


def test_skip_a_broken_bag(bags):
    (bags / "glass_1.bag").write_bytes(b"#ROSBAG V2.0\n garbage")
    with open(bags / "labels.csv", "a") as f:
        f.write("glass,glass\n")
    trials, report = import_rosbag(bags, labels=bags / "labels.csv", on_error="skip", **KW)
    assert list(trials.trial_ids) == ["cork_1", "steel_1"]
    frame = report.to_frame()
    assert frame["trial_id"].tolist() == ["glass_1", ""]
    assert "not a readable ROS bag" in frame["reason"][0] and frame["object_id"][1] == "glass"


def test_topics_take_ch_names_and_sensor_profiles(bags):
    topics = {
        "/ft": {**TOPICS["/ft"], "ch_names": ["fx", "fz"]},
        "/pac": {**TOPICS["/pac"], "ch_names": ["PAC", "pac_b", "pac_c"], "sensor": "biotac"},
    }
    trials, _ = import_rosbag(bags, **{**KW, "topics": topics})
    assert trials[0].signal("hold", "ft").ch_names == ("fx", "fz")
    pac = trials[0].signal("hold", "biotac0_pac")
    assert pac.ch_names == ("PAC", "pac_b", "pac_c") and pac.units == ("counts", "", "") and pac.sensor == "biotac"
    topics["/pac"] = {**TOPICS["/pac"], "sensor": "biotac"}  # 3 values per message, the PAC stream has 1
    with pytest.raises(ImportValidationError, match=r"3 channels where sensor 'biotac' \(1 channels: PAC\)") as info:
        import_rosbag(bags, **{**KW, "topics": topics})
    assert info.value.field == "/pac"
