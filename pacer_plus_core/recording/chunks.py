"""Batched MCAP writes for the bag recorder: rosbags' own records, a frame at a time.

rosbags' ``Writer.write`` checks each message's connection against a list of all of them and
builds each record in its own buffer, ~60 µs a message at 1,000 pedestrians; ``append_messages``
writes the same records for a frame in one write per chunk and ``close_chunk`` packs the chunk's
message index with numpy. Both keep rosbags' bookkeeping (chunk index, channel statistics, counts,
time range) as rosbags keeps it, so the file is the one rosbags writes, byte for byte
(``tests/test_recording.py``); they use rosbags' internals (the pinned version's ``McapWriter``),
and that test fails loudly if an upgrade changes them.

rosbags also writes each connection's QoS profiles and, at the end, ``metadata.yaml`` (twice: the
file and the MCAP's own copy) with ruamel's pure-Python YAML emitter: 1.7 s for the connections of
1,000 pedestrians and 3.9 s for their metadata. ``libyaml`` (PyYAML's C emitter) writes the same
text for these documents (plain mappings, lists, strings and integers) in a small part of that;
``libyaml_emitter`` lends it to rosbags' writer for such calls (the bytes are compared in
``tests/test_recording.py``).
"""

from __future__ import annotations

import contextlib
import itertools
import struct
from collections import defaultdict
from collections.abc import Iterator, Sequence
from io import BytesIO

import numpy as np
import yaml
from rosbags.rosbag2 import Writer
from rosbags.rosbag2 import writer as rosbags_writer
from rosbags.rosbag2.storage_mcap import PendingChunk

_MESSAGE_HEAD = struct.Struct("<BQHIQQ")
"""An MCAP ``Message`` record's opcode, length, channel id, sequence, log time and publish time."""
_MESSAGE_OPCODE, _MESSAGE_FIXED = 0x05, 22  # the record's bytes besides the data: 2 + 4 + 8 + 8
_RECORD_FIELDS = [("op", "u1"), ("length", "<u8"), ("cid", "<u2"), ("seq", "<u4"), ("log", "<u8"), ("pub", "<u8")]
CHUNK_BYTES = 2**20
"""A pending chunk is closed once it passes this size (rosbags' own threshold)."""


class _LibyamlSafe:
    """The part of ruamel's ``YAML(typ="safe")`` that rosbags' writer uses, on libyaml's emitter."""

    def __init__(self, typ: str = "safe") -> None:
        if typ != "safe":
            raise ValueError(f"only the safe dumper is lent to rosbags, not {typ!r}")
        self.default_flow_style: bool | None = False

    def dump(self, data, stream) -> None:
        yaml.dump(data, stream, Dumper=yaml.CSafeDumper, default_flow_style=self.default_flow_style)


@contextlib.contextmanager
def libyaml_emitter() -> Iterator[None]:
    """Within the block rosbags' ``Writer`` dumps its YAML (QoS profiles, metadata) with libyaml.

    Not re-entrant across threads: the recorder calls it from the thread that writes the bag.
    """
    if not yaml.__with_libyaml__:  # PyYAML built without libyaml: rosbags' own emitter
        yield
        return
    kept = rosbags_writer.YAML
    rosbags_writer.YAML = _LibyamlSafe
    try:
        yield
    finally:
        rosbags_writer.YAML = kept


def append_messages(writer: Writer, conn_ids: Sequence[int], timestamp: int,
                    datas: Sequence[bytes] | np.ndarray) -> None:  # fmt: skip
    """Append messages of one ``timestamp`` to ``writer``'s pending MCAP chunk, in one write per chunk.

    ``datas``: each message's bytes, or a ``(N, L)`` uint8 array of N messages of L bytes each (a
    frame's joint states), whose records are then made in one numpy pass.

    The records are those rosbags' ``McapWriter.write`` makes (sequence 0, log time = publish time),
    a chunk is closed after the message that takes it past ``CHUNK_BYTES`` as rosbags closes it, and
    the chunk's message index, the channel statistics and the writer's counts and time range are kept
    as rosbags keeps them: the file is the one rosbags writes (tested), and closing, flushing and
    ``metadata.yaml`` see every message.
    """
    storage = writer.storage
    pack, stats, counts = _MESSAGE_HEAD.pack, storage.channel_stats, writer.counts
    writer.min_timestamp = min(timestamp, writer.min_timestamp)
    writer.max_timestamp = max(timestamp, writer.max_timestamp)
    storage.message_start_time = min(timestamp, storage.message_start_time)
    storage.message_end_time = max(timestamp, storage.message_end_time)
    block = isinstance(datas, np.ndarray)
    if block:
        size = datas.shape[1]
        record = _MESSAGE_HEAD.size + size
        dtype = np.dtype([*_RECORD_FIELDS, ("data", "u1", (size,))])  # packed: the record's bytes as MCAP lays them
    k, n = 0, len(datas)
    while k < n:
        chunk = storage.chunk
        chunk.message_start_time = min(timestamp, chunk.message_start_time)
        chunk.message_end_time = max(timestamp, chunk.message_end_time)
        pos, index = chunk.bio.tell(), chunk.msgs
        if block:  # the messages that start at or before CHUNK_BYTES go into this chunk
            m = min(n - k, max((CHUNK_BYTES - pos) // record + 1, 0))
            ids = conn_ids[k : k + m]
            recs = np.empty(m, dtype)
            recs["op"], recs["length"], recs["cid"], recs["seq"] = _MESSAGE_OPCODE, _MESSAGE_FIXED + size, ids, 0
            recs["log"] = recs["pub"] = timestamp
            recs["data"] = datas[k : k + m]
            for cid, start in zip(ids, range(pos, pos + m * record, record), strict=True):
                index[cid].append((timestamp, start))
                stats[cid] += 1
                counts[cid] += 1
            chunk.bio.write(recs.tobytes())
            pos, k = pos + m * record, k + m
        else:
            parts = []
            while k < n and pos <= CHUNK_BYTES:
                cid, data = conn_ids[k], datas[k]
                index[cid].append((timestamp, pos))
                parts.append(pack(_MESSAGE_OPCODE, _MESSAGE_FIXED + len(data), cid, 0, timestamp, timestamp))
                parts.append(data)
                pos += _MESSAGE_HEAD.size + len(data)
                stats[cid] += 1
                counts[cid] += 1
                k += 1
            chunk.bio.write(b"".join(parts))
        if pos > CHUNK_BYTES:
            close_chunk(storage)


def close_chunk(storage) -> None:
    """Rosbags' ``McapWriter.close_chunk`` with the message indexes packed by numpy (byte-exact, tested).

    rosbags writes every index entry with two Python calls and every channel's index record with a
    few more; at 1,000 pedestrians a frame's chunks hold ~1,000 channels' records.
    """
    chunk = storage.chunk
    if not chunk.bio.tell() and not chunk.msgs:
        return
    u64, u32 = struct.Struct("<Q").pack, struct.Struct("<I").pack
    comp = storage.compression.encode()
    compressed = storage.compressor(chunk.bio.getvalue())
    body = b"".join((u64(chunk.message_start_time), u64(chunk.message_end_time), u64(chunk.bio.tell()), u32(0),
                     u32(len(comp)), comp, u64(len(compressed)), compressed))  # fmt: skip
    out = storage.bio
    chunk_start = out.tell()
    out.write(b"\x06" + u64(len(body)) + body)
    chunk_end = out.tell()
    records, index = _message_indexes(chunk.msgs, chunk_end)
    out.write(records)
    info = BytesIO()  # rosbags writes the summary's chunk index from these, up to their position
    info.write(b"".join((
        u64(chunk.message_start_time), u64(chunk.message_end_time), u64(chunk_start), u64(chunk_end - chunk_start),
        u32(len(index)), index, u64(out.tell() - chunk_end), u32(len(comp)), comp, u64(len(compressed)),
        u64(chunk.bio.tell()))))  # fmt: skip
    storage.chunks.append(info)
    storage.chunk = PendingChunk(2**63 - 1, 0, BytesIO(), defaultdict(list))


def _message_indexes(msgs: dict[int, list[tuple[int, int]]], start: int) -> tuple[bytes, bytes]:
    """A chunk's ``MessageIndex`` records and its chunk-index pairs, every channel in one numpy pass.

    Returns the records (one per channel, in ``msgs``' order, written at file offset ``start``) and
    the ``(channel id u16, record offset u64)`` pairs of the summary's chunk index.
    """
    cids = np.fromiter(msgs, dtype="<u2", count=len(msgs))
    counts = np.fromiter((len(m) for m in msgs.values()), dtype=np.int64, count=len(msgs))
    entries = np.fromiter(itertools.chain.from_iterable(itertools.chain.from_iterable(msgs.values())), dtype="<u8",
                          count=2 * int(counts.sum()))  # fmt: skip
    head = 15  # opcode 0x07, record length u64, channel id u16, entries' length u32
    sizes = head + 16 * counts
    starts = np.concatenate(([0], np.cumsum(sizes)[:-1]))
    buf = np.empty(int(sizes.sum()), dtype=np.uint8)
    heads = np.zeros(len(cids), dtype=[("op", "u1"), ("length", "<u8"), ("cid", "<u2"), ("nbytes", "<u4")])
    heads["op"], heads["length"], heads["cid"], heads["nbytes"] = 0x07, 6 + 16 * counts, cids, 16 * counts
    at = (starts[:, None] + np.arange(head)).ravel()
    body = np.ones(len(buf), dtype=bool)
    body[at] = False
    buf[at] = heads.view(np.uint8)
    buf[body] = entries.view(np.uint8)  # every record's entries follow its head, in order
    index = np.zeros(len(cids), dtype=[("cid", "<u2"), ("offset", "<u8")])
    index["cid"], index["offset"] = cids, start + starts
    return buf.tobytes(), index.tobytes()
