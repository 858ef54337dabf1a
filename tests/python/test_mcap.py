"""The recorder's ``run.mcap`` read with the Python ``mcap`` package (the reference reader)
and its ROS 2 decoder (``mcap-ros2-support``, the decoding Foxglove applies): a finished file
opens with the seeking reader with every CRC checked, its chunks are zstd, its summary counts
the messages, its CDR tick messages decode with their ``ros2msg`` schemas to the CSV's
numbers; a file cut short (a killed recorder) still streams every complete chunk.

The binary is ``$RAILCOSIM_BIN`` (default ``target/release/railcosim``).
"""

import csv
import io
import json
import os
import struct
import subprocess
import tempfile
from pathlib import Path

import pytest
from railcosim_bin import binary
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def run_dir() -> Path:
    return german_high_run(8)


def german_high_run(duration_s: float) -> Path:
    out = Path(tempfile.mkdtemp(prefix="railcosim-pymcap-")) / "run"
    subprocess.run(
        [binary(), "launch", str(REPO / "launch" / "vehicle-german-high.toml"), "--in-process", "--quiet",
         "--out", str(out), "--set", f"run.duration={duration_s}", "--set", "speed_kmh=60"],
        check=True, capture_output=True)
    return out


def test_seeking_reader_with_crcs_and_summary(run_dir):
    with open(run_dir / "run.mcap", "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        topics = sorted(c.topic for c in summary.channels.values())
        assert topics == ["/carbody", "/events", "/ride/indices", "/suspension", "/track"]
        tick_topics = {"/carbody", "/suspension", "/track"}
        for c in summary.channels.values():
            s = summary.schemas[c.schema_id]
            if c.topic in tick_topics:
                assert (c.message_encoding, s.encoding) == ("cdr", "ros2msg"), c.topic
            else:
                assert (c.message_encoding, s.encoding) == ("json", "jsonschema"), c.topic
                json.loads(s.data)
        assert {i.compression for i in summary.chunk_indexes} == {"zstd"}
        stats = summary.statistics
        by_topic = {summary.channels[i].topic: n for i, n in stats.channel_message_counts.items()}
        assert by_topic["/carbody"] == by_topic["/suspension"] == by_topic["/track"] == 8000
        # The schemas and channels in a first chunk (written at creation), then one per flush.
        assert stats.chunk_count == 1 + 8 and len(summary.chunk_indexes) == 1 + 8
        # Messages in log-time order, timestamps = simulation time.
        times = [m.log_time for _, _, m in reader.iter_messages(topics=["/carbody"])]
        assert times == sorted(times) and times[0] == 0 and times[-1] == 7_999_000_000


def test_messages_carry_the_csv(run_dir):
    rows = list(csv.DictReader(open(run_dir / "timeseries.csv")))
    with open(run_dir / "run.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        seen = 0
        for _, channel, message, doc in reader.iter_decoded_messages(topics=["/carbody", "/suspension"]):
            k = round(doc.t * 1000)
            assert message.log_time == k * 1_000_000
            if channel.topic == "/carbody":
                for p in ("cg", "front", "rear"):
                    point = getattr(doc, p)
                    assert point.ay == float(rows[k][f"ay_{p}[m/s^2]"])
                    assert point.z == float(rows[k][f"z_{p}[m]"])
            else:
                assert doc.force[2] == float(rows[k]["force_2[N]"])
                assert doc.active == rows[k]["active_controller"]
                assert doc.status == int(rows[k]["damper_status"])
            seen += 1
        assert seen == 16000
        # The sparse channels are JSON.
        events = [json.loads(m.data) for _, _, m in reader.iter_messages(topics=["/ride/indices"])]
        assert events and all("points" in e for e in events)
    # The German track excites the carbody laterally.
    assert any(float(r["ay_cg[m/s^2]"]) != 0.0 for r in rows)


def test_truncated_file_streams_up_to_the_cut(run_dir):
    dt = json.loads((run_dir / "summary.json").read_text())["dt"]
    data = (run_dir / "run.mcap").read_bytes()
    cut = data[: int(len(data) * 0.6)]
    # No footer: the seeking reader refuses it ...
    with pytest.raises(McapError):
        make_reader(io.BytesIO(cut)).get_summary()
    # ... the streaming reader reads every complete record, chunk CRCs checked.
    got, tick_channels = 0, set()
    try:
        for rec in StreamReader(io.BytesIO(cut), validate_crcs=True).records:
            kind = type(rec).__name__
            if kind == "Channel" and rec.topic in ("/carbody", "/suspension", "/track"):
                tick_channels.add(rec.id)
            elif kind == "Message" and rec.channel_id in tick_channels:
                got += 1
    except (McapError, struct.error):
        pass  # the cut record
    # Three tick messages per tick, in whole flushes of 1000 ticks (one chunk each): the
    # 60 % cut of this 8-s run keeps at least 4 s and loses at least the last flush.
    assert 3 * round(4.0 / dt) <= got < 3 * round(8.0 / dt) and got % 3000 == 0, got
