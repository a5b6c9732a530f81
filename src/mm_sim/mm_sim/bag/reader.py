"""Read rosbag2 bag directories (MCAP storage) without ros2cli: info, message iteration, recovery.

Errors on bad input are :class:`BagError` with a one-line message naming the bag (the CLI prints it and exits
with status 2): not a directory, no MCAP file, a file that is not MCAP, a truncated or corrupt file (``info``
and ``play`` need a complete file; ``recover`` is for the others).

``recover`` reads an MCAP file front to back as a stream and keeps every chunk that is complete and whose
CRC checks (what a killed recorder leaves: all chunks before the one being written), then writes a new
complete bag (MCAP + metadata.yaml) with those messages, their schemas, channels and offered QoS.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk

MAGIC = b"\x89MCAP0\r\n"


class BagError(ValueError):
    """A bag that cannot be read as asked (one line, naming the bag)."""


@dataclass
class TopicInfo:
    name: str
    type: str
    count: int
    qos: str            # offered QoS profiles (YAML text) as recorded


@dataclass
class BagInfo:
    path: Path
    mcap: Path
    size: int                   # bytes of the MCAP file
    start_ns: int
    end_ns: int
    count: int
    compression: str
    chunks: int
    topics: list[TopicInfo]

    def lines(self) -> list[str]:
        dur = (self.end_ns - self.start_ns) * 1e-9 if self.count else 0.0
        out = [f"bag: {self.path}", f"  file: {self.mcap.name} ({self.size / 1e6:.3f} MB, {self.chunks} chunks, "
               f"compression {self.compression or 'none'})",
               f"  duration: {dur:.3f} s, start {self.start_ns * 1e-9:.3f} s, end {self.end_ns * 1e-9:.3f} s "
               "(sim time)", f"  messages: {self.count}", "  topics:"]
        width = max((len(t.name) for t in self.topics), default=0)
        out += [f"    {t.name:<{width}}  {t.count:>8}  {t.type}" for t in self.topics]
        return out


def mcap_file(bag: Path | str) -> Path:
    """The bag's MCAP file (the one metadata.yaml names, else the only ``*.mcap``)."""
    bag = Path(bag)
    if not bag.is_dir():
        raise BagError(f"{bag}: not a bag directory")
    meta = bag / "metadata.yaml"
    if meta.exists():
        try:
            files = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]["relative_file_paths"]
            return bag / files[0]
        except (yaml.YAMLError, KeyError, TypeError, IndexError):
            raise BagError(f"{meta}: not a rosbag2 metadata file (rosbag2_bagfile_information.relative_file_paths)") from None
    found = sorted(bag.glob("*.mcap"))
    if len(found) != 1:
        raise BagError(f"{bag}: expected one .mcap file, found {len(found)}")
    return found[0]


def _check_magic(path: Path) -> None:
    if not path.is_file():
        raise BagError(f"{path}: missing")
    with open(path, "rb") as fh:
        head = fh.read(len(MAGIC))
    if head != MAGIC:
        raise BagError(f"{path}: not an MCAP file (bad magic)")


def bag_info(bag: Path | str) -> BagInfo:
    """Summary of a complete bag (BagError for a truncated or corrupt one: run ``mm bag recover``)."""
    path = mcap_file(bag)
    _check_magic(path)
    with open(path, "rb") as fh:
        fh.seek(-len(MAGIC), io.SEEK_END)
        if fh.read() != MAGIC:
            raise BagError(f"{path}: truncated MCAP (no closing magic; a killed recorder? try mm bag recover)")
        fh.seek(0)
        try:
            summary = make_reader(fh).get_summary()
        except (McapError, ValueError, EOFError) as err:
            raise BagError(f"{path}: corrupt MCAP ({err}); try mm bag recover") from None
    if summary is None or summary.statistics is None:
        raise BagError(f"{path}: MCAP without a summary; try mm bag recover")
    st = summary.statistics
    topics = []
    for cid, ch in sorted(summary.channels.items(), key=lambda kv: kv[1].topic):
        schema = summary.schemas.get(ch.schema_id)
        topics.append(TopicInfo(ch.topic, schema.name if schema else "?", st.channel_message_counts.get(cid, 0),
                                ch.metadata.get("offered_qos_profiles", "")))
    comp = sorted({c.compression for c in summary.chunk_indexes})
    return BagInfo(Path(bag), path, path.stat().st_size, st.message_start_time, st.message_end_time,
                   st.message_count, ",".join(comp), len(summary.chunk_indexes), topics)


def custom_data(bag: Path | str) -> dict[str, str]:
    """The bag's rosbag2 ``custom_data`` (metadata.yaml; {} when there is none, e.g. a recovered bag)."""
    meta = Path(bag) / "metadata.yaml"
    if not meta.exists():
        return {}
    try:
        data = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"].get("custom_data") or {}
    except (yaml.YAMLError, KeyError, TypeError, AttributeError):
        raise BagError(f"{meta}: not a rosbag2 metadata file") from None
    return {str(k): str(v) for k, v in data.items()} if isinstance(data, dict) else {}


def decoded_messages(bag: Path | str, topics: list[str]) -> dict[str, list[tuple[float, object]]]:
    """{topic: [(log time [s], decoded message), …]} of the given topics of a complete bag (mcap_ros2's
    decoder: messages as objects with the .msg field names)."""
    from mcap_ros2.decoder import DecoderFactory

    info = bag_info(bag)
    out: dict[str, list] = {t: [] for t in topics}
    with open(info.mcap, "rb") as fh:
        try:
            reader = make_reader(fh, decoder_factories=[DecoderFactory()])
            for _, channel, message, decoded in reader.iter_decoded_messages(topics=topics, log_time_order=True):
                out[channel.topic].append((message.log_time * 1e-9, decoded))
        except (McapError, ValueError, EOFError) as err:
            raise BagError(f"{info.mcap}: corrupt MCAP ({err}); try mm bag recover") from None
    return out


def iter_messages(bag: Path | str, topics: list[str] | None = None,
                  start_ns: int | None = None) -> Iterator[tuple[str, str, int, bytes]]:
    """(topic, type, log time ns, CDR bytes) of a complete bag, in log-time order; only ``topics`` (default
    all), only from log time ``start_ns`` on (default the start)."""
    info = bag_info(bag)   # validates: complete, not corrupt
    with open(info.mcap, "rb") as fh:
        try:
            for schema, channel, message in make_reader(fh).iter_messages(topics=topics, start_time=start_ns,
                                                                           log_time_order=True):
                yield channel.topic, schema.name, message.log_time, message.data
        except (McapError, ValueError, EOFError) as err:
            raise BagError(f"{info.mcap}: corrupt MCAP ({err}); try mm bag recover") from None


def recover(bag: Path | str, output: Path | str) -> tuple[int, int]:
    """Write the messages of every complete, CRC-valid chunk of ``bag`` into a new bag ``output``.
    Returns (chunks kept, messages kept)."""
    from .writer import BagWriter

    path = mcap_file(bag)
    _check_magic(path)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    kept: list[Message] = []
    chunks = 0
    with open(path, "rb") as fh:
        reader = StreamReader(fh, emit_chunks=True, validate_crcs=True)
        try:
            for rec in reader.records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                elif isinstance(rec, Chunk):
                    inner = breakup_chunk(rec, validate_crc=True)   # raises on a corrupt chunk
                    for r in inner:
                        if isinstance(r, Schema):
                            schemas[r.id] = r
                        elif isinstance(r, Channel):
                            channels[r.id] = r
                    kept.extend(r for r in inner if isinstance(r, Message))
                    chunks += 1
                elif isinstance(rec, Message):
                    kept.append(rec)
        except Exception:  # noqa: BLE001 — whatever the damaged tail raises ends the stream there
            pass
    if not kept:
        raise BagError(f"{path}: no complete chunk to recover")
    out = BagWriter(output)
    try:
        for ch in channels.values():
            if ch.schema_id not in schemas:
                continue
            qos = yaml.safe_load(ch.metadata.get("offered_qos_profiles", "") or "null")
            out.add_topic(ch.topic, schemas[ch.schema_id].name,
                          qos=qos[0] if isinstance(qos, list) and qos else "reliable")
        for m in sorted(kept, key=lambda m: (m.log_time, m.channel_id, m.sequence)):
            ch = channels.get(m.channel_id)
            if ch is not None and ch.topic in out.topics:
                out.write_raw(ch.topic, m.data, m.log_time)
    finally:
        out.close()
    return chunks, len(kept)


def _flatten(prefix: str, value, out: dict) -> None:
    if hasattr(value, "__slots__") and not isinstance(value, (bytes, str)):
        for name in value.__slots__:
            _flatten(f"{prefix}.{name}" if prefix else name, getattr(value, name), out)
    elif isinstance(value, (list, tuple)) or (hasattr(value, "__len__") and hasattr(value, "dtype")):
        for i, v in enumerate(value):
            _flatten(f"{prefix}[{i}]", v, out)
    else:
        out[prefix] = value


def layout_columns(dims: list[tuple[str, int]], n: int) -> list[str]:
    """Column names of a std_msgs/*MultiArray's ``data`` (n values) from its layout's (label, size) dims, as
    the project labels them (one dim per segment of a flat vector):

    - ``name`` of size 1 → ``name``; of size k → ``name[0]`` … ``name[k-1]``;
    - ``name:a,b,c`` of size 3 → ``name.a``, ``name.b``, ``name.c``;
    - ``a,b`` of size 2 → ``a``, ``b``; ``step,p(3),R(9)`` of size 13 → ``step``, ``p[0]`` … ``R[8]``.

    Data beyond the dims (or a layout that does not add up) gets ``data[i]``."""
    import re

    cols: list[str] = []
    for label, size in dims:
        label = label.strip() or "data"
        head, _, names = label.partition(":")
        parts = [x.strip() for x in names.split(",")] if names else []
        items = [re.fullmatch(r"(.+?)(?:\((\d+)\))?", x.strip()) for x in label.split(",")]
        if names and len(parts) == size:
            cols += [f"{head}.{x}" for x in parts]
        elif not names and "," in label and all(items) and \
                sum(int(m.group(2) or 1) for m in items) == size:
            for m in items:
                k = int(m.group(2) or 1)
                cols += [m.group(1)] if m.group(2) is None else [f"{m.group(1)}[{i}]" for i in range(k)]
        elif size == 1:
            cols.append(label)
        else:
            cols += [f"{label}[{i}]" for i in range(size)]
    if len(cols) > n or len(set(cols)) != len(cols):
        cols = []
    return cols + [f"data[{i}]" for i in range(len(cols), n)]


def _multiarray_row(decoded, row: dict) -> None:
    """The data of a *MultiArray message as columns named by its layout (the layout itself not repeated)."""
    dims = [(d.label, int(d.size)) for d in decoded.layout.dim]
    data = list(decoded.data)
    for name, v in zip(layout_columns(dims, len(data)), data):
        row[name] = v


def export_csv(bag: Path | str, topic: str, csv_path: Path | str) -> int:
    """One CSV row per message of ``topic``: log time [s] and every field flattened (``a.b[2].c``); a
    std_msgs/*MultiArray's data named by its layout labels (``layout_columns``); returns the number of rows.
    Messages of varying length (e.g. joint names) get the union of columns."""
    import csv

    from mcap_ros2.decoder import DecoderFactory

    info = bag_info(bag)
    names = {t.name: t.type for t in info.topics}
    if topic not in names:
        raise BagError(f"{info.path}: --topic {topic}: not in the bag (topics: {', '.join(sorted(names))})")
    multiarray = names[topic].startswith("std_msgs/msg/") and names[topic].endswith("MultiArray")
    factory = DecoderFactory()
    rows, columns = [], {"log_time_s": None}
    with open(info.mcap, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[factory])
        for _, _, message, decoded in reader.iter_decoded_messages(topics=[topic], log_time_order=True):
            row = {"log_time_s": message.log_time * 1e-9}
            if multiarray:
                _multiarray_row(decoded, row)
            else:
                _flatten("", decoded, row)
            for k in row:
                columns.setdefault(k, None)
            rows.append(row)
    with open(csv_path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(columns))
        w.writeheader()
        w.writerows(rows)
    return len(rows)
