#!/usr/bin/env python3
"""Independent MCAP checker for tests: reads a log with the upstream Python `mcap`
package (not our Rust code) and reports problems as JSON.

This script is ours (the slope project); it drives the upstream `mcap` and
`mcap-protobuf-support` packages from PyPI (tools/requirements-mcap.txt), nothing vendored.
Used by tools/check_log.sh.

Checks
  * full linear pass with CRC validation (chunk CRCs + data-section CRC in DataEnd)
  * summary-section CRC from the Footer
  * Statistics record vs. what the linear pass counted
  * every ChunkIndex points at a Chunk with matching times/sizes, every MessageIndex
    entry points at a Message record (decompressed) with the same channel and log_time
  * optional: decode messages with ONLY the schemas embedded in the file
    (mcap-protobuf-support), optionally within a log-time window [start, end);
    without a window, also the frame layout of schema v2 (src/record/shuffle.rs,
    src/record/bond_set.rs): every `shuffled_fields` names float fields of its
    message and `shuffled_f32` holds a whole number of floats for them, and
    every bond frame without pairs refers to a key frame read before it whose
    bond count fits its `intact` bitmap and its number of values
  * frames stored as plain repeated floats (the default) are full: every
    particle frame holds x, y, vx, vy, omega for each particle of the scene,
    every contact frame force_n, force_t for each pair, and every bond frame
    force_n, force_t, moment for each bond it lists or marks intact; with
    --require-plain, a frame in the compact encoding (`shuffled_f32`, written
    by `slope-sim record --compact`) is a problem too. This script has no
    unshuffling code: what it reads is what any protobuf reader gets.

Install: python3 -m venv .venv && .venv/bin/pip install -r tools/requirements-mcap.txt
Usage:   check_mcap.py FILE [--decode] [--require-plain] [--window START_NS END_NS] [--topic T ...]
Exit status 0 = no problems, 1 = problems found (listed under "problems").
"""
import argparse
import io
import json
import struct
import sys
import zlib

from mcap.reader import make_reader
from mcap.records import Chunk, DataEnd, Footer, Message, MessageIndex
from mcap.stream_reader import StreamReader, breakup_chunk

MAGIC_LEN = 8
FOOTER_BODY = 8 + 8 + 4  # summary_start, summary_offset_start, summary_crc


def decompress(compression: str, data: bytes, size: int) -> bytes:
    if compression == "":
        return data
    if compression == "zstd":
        import zstandard

        return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
    if compression == "lz4":
        import lz4.frame

        return lz4.frame.decompress(data)
    raise ValueError(f"unknown chunk compression {compression!r}")


def records_at(buf: bytes, offset: int):
    """Parse the records in buf starting at offset (no magic)."""
    return StreamReader(io.BytesIO(buf[offset:]), skip_magic=True, emit_chunks=True).records


def structural(path: str, problems: list) -> dict:
    with open(path, "rb") as f:
        blob = f.read()
    out = {"bytes": len(blob)}

    # 1. linear pass, CRCs validated by the reader itself
    counts, t_min, t_max, n_chunks, n_msgs = {}, None, None, 0, 0
    def count(rec):
        nonlocal n_msgs, t_min, t_max
        n_msgs += 1
        counts[rec.channel_id] = counts.get(rec.channel_id, 0) + 1
        t_min = rec.log_time if t_min is None else min(t_min, rec.log_time)
        t_max = rec.log_time if t_max is None else max(t_max, rec.log_time)

    try:
        for rec in StreamReader(io.BytesIO(blob), validate_crcs=True, emit_chunks=True).records:
            if isinstance(rec, Chunk):
                n_chunks += 1
                for inner in breakup_chunk(rec, validate_crc=True):
                    if isinstance(inner, Message):
                        count(inner)
            elif isinstance(rec, Message):
                count(rec)
            elif isinstance(rec, DataEnd):
                out["data_section_crc"] = rec.data_section_crc
    except Exception as e:  # CRCValidationError, truncated file, bad magic ...
        problems.append(f"linear pass failed: {type(e).__name__}: {e}")
    out.update(messages=n_msgs, chunks=n_chunks, log_time=[t_min, t_max])

    # 2. summary CRC (footer = opcode + u64 len + body, then magic)
    if len(blob) < 2 * MAGIC_LEN + 29 or blob[-MAGIC_LEN:] != blob[:MAGIC_LEN]:
        problems.append("no trailing magic: truncated or unfinished file (no usable summary)")
        return out
    footer_start = len(blob) - MAGIC_LEN - (1 + 8 + FOOTER_BODY)
    summary_start, _, summary_crc = struct.unpack_from("<QQI", blob, footer_start + 9)
    if summary_start == 0:
        problems.append("no summary section (was the writer finished?)")
        return out
    if summary_crc != 0:
        calc = zlib.crc32(blob[summary_start : len(blob) - MAGIC_LEN - 4])
        if calc != summary_crc:
            problems.append(f"summary crc mismatch: footer {summary_crc:#x} != {calc:#x}")

    # 3. statistics vs linear pass
    summary = make_reader(io.BytesIO(blob)).get_summary()
    st = summary.statistics
    if st is None:
        problems.append("summary has no Statistics record")
    else:
        for name, got in [
            ("message_count", n_msgs),
            ("chunk_count", n_chunks),
            ("message_start_time", t_min or 0),
            ("message_end_time", t_max or 0),
        ]:
            if getattr(st, name) != got:
                problems.append(f"statistics.{name}={getattr(st, name)} but file has {got}")
        if dict(st.channel_message_counts) != counts:
            problems.append(f"channel_message_counts {st.channel_message_counts} != {counts}")
    out["topics"] = {c.topic: counts.get(cid, 0) for cid, c in summary.channels.items()}
    out["schemas"] = sorted({(s.name, s.encoding) for s in summary.schemas.values()})

    # 4. chunk indexes and message indexes
    indexed = 0
    if len(summary.chunk_indexes) != n_chunks:
        problems.append(f"{len(summary.chunk_indexes)} chunk indexes for {n_chunks} chunks")
    for ci in summary.chunk_indexes:
        chunk = next(iter(records_at(blob, ci.chunk_start_offset)), None)
        if not isinstance(chunk, Chunk):
            problems.append(f"chunk index @{ci.chunk_start_offset} does not point at a Chunk")
            continue
        if (chunk.message_start_time, chunk.message_end_time) != (
            ci.message_start_time,
            ci.message_end_time,
        ) or len(chunk.data) != ci.compressed_size or chunk.uncompressed_size != ci.uncompressed_size:
            problems.append(f"chunk index @{ci.chunk_start_offset} disagrees with its chunk")
        data = decompress(chunk.compression, chunk.data, chunk.uncompressed_size)
        for channel_id, mi_off in ci.message_index_offsets.items():
            mi = next(iter(records_at(blob, mi_off)), None)
            if not isinstance(mi, MessageIndex) or mi.channel_id != channel_id:
                problems.append(f"message index @{mi_off} missing/wrong channel")
                continue
            for log_time, off in mi.records:
                indexed += 1
                op, _len, ch, _seq, lt = struct.unpack_from("<BQHIQ", data, off)
                if op != 0x05 or ch != channel_id or lt != log_time:
                    problems.append(f"message index entry ({log_time},{off}) in chunk @{ci.chunk_start_offset} is wrong")
                    break
    out["indexed_messages"] = indexed
    if summary.chunk_indexes and indexed != n_msgs:
        problems.append(f"message indexes cover {indexed} of {n_msgs} messages")
    out["attachments"] = len(summary.attachment_indexes)
    out["metadata"] = [m.name for m in summary.metadata_indexes]
    return out


PLAIN_FIELDS = {
    "/dem/particles": ("x", "y", "vx", "vy", "omega"),
    "/dem/contacts": ("force_n", "force_t"),
    "/dem/bonds": ("force_n", "force_t", "moment"),
}


def full_arrays(topic, obj, n_particles, keys, require_plain, problems):
    """A frame in plain floats holds every value of its fields (module doc)."""
    if topic not in PLAIN_FIELDS:
        return
    where = f"{topic} step {obj.step}"
    if len(bytes(obj.shuffled_f32)):
        if require_plain:
            problems.append(f"{where}: floats in the compact shuffled_f32 block; a default log stores plain repeated floats")
        return
    if topic == "/dem/particles":
        want = n_particles
    elif topic == "/dem/contacts":
        want = len(obj.i)
    elif len(obj.i):
        want = len(obj.i)
    else:  # schema v2 frame without pairs: the key frame's bonds, less the broken ones
        bits = bytes(getattr(obj, "intact", b""))
        n = keys.get(obj.bond_set_step)
        want = sum(bin(b).count("1") for b in bits) if bits else n
        if want is None:
            return  # frame_layout reports the missing key frame
    for name in PLAIN_FIELDS[topic]:
        got = len(getattr(obj, name))
        if got != want:
            problems.append(f"{where}: {got} values of {name}, expected {want}")


def frame_layout(topic, obj, keys, problems):
    """Schema-v2 layout checks of one /dem frame (see the module doc)."""
    if not hasattr(obj, "shuffled_f32"):
        return
    # Schema v1 logs embed schemas without the v2 fields.
    blk, nums = bytes(obj.shuffled_f32), list(getattr(obj, "shuffled_fields", []))
    where = f"{topic} step {obj.step}"
    by_number = obj.DESCRIPTOR.fields_by_number
    for k in nums:
        fd = by_number.get(k)
        if fd is None or fd.type != fd.TYPE_FLOAT:
            problems.append(f"{where}: shuffled_fields names {k}, not a float field")
            return
    if nums and len(blk) % (4 * len(nums)):
        problems.append(f"{where}: shuffled_f32 of {len(blk)} bytes for {len(nums)} fields")
        return
    if topic != "/dem/bonds":
        return
    if nums:
        values = len(blk) // (4 * len(nums))
    elif blk:  # schema v1: 3 or 5 fields of len(i) floats
        values = len(obj.i) if len(blk) in (12 * len(obj.i), 20 * len(obj.i)) else -1
    else:
        values = len(obj.force_n)
    if len(obj.i):
        if getattr(obj, "bond_set_step", None) == obj.step and obj.bond_set_time == obj.time:
            keys[obj.step] = len(obj.i)
        if values != len(obj.i):
            problems.append(f"{where}: {values} values for {len(obj.i)} pairs")
        return
    bits = bytes(getattr(obj, "intact", b""))
    if not values and not bits:
        return
    if obj.bond_set_step not in keys:
        problems.append(f"{where}: refers to key frame {obj.bond_set_step}, not read before it")
        return
    n = keys[obj.bond_set_step]
    intact = sum(bin(b).count("1") for b in bits) if bits else n
    if (bits and len(bits) != (n + 7) // 8) or intact != values:
        problems.append(f"{where}: {len(bits)}-byte bitmap, {intact} intact of {n}, {values} values")


class JsonDecoderFactory:
    """Decodes `json` messages whose schema is a JSON Schema, checking each
    against the schema's required keys and property types. JSON has no NaN
    or infinity, so those tokens are problems, not numbers."""

    TYPES = {"number": (int, float), "integer": (int,), "string": (str,), "boolean": (bool,),
             "object": (dict,), "array": (list,)}

    def __init__(self, problems):
        self.problems = problems

    def decoder_for(self, message_encoding, schema):
        if message_encoding != "json" or schema is None or schema.encoding != "jsonschema":
            return None
        spec = json.loads(schema.data)

        def refuse(token):
            raise ValueError(f"{schema.name}: {token} is not a JSON number")

        def decode(data):
            obj = json.loads(data, parse_constant=refuse)
            for key in spec.get("required", []):
                if key not in obj:
                    self.problems.append(f"{schema.name}: required key {key!r} missing")
            for key, v in obj.items():
                want = self.TYPES.get(spec.get("properties", {}).get(key, {}).get("type"))
                if want and (not isinstance(v, want) or (isinstance(v, bool) and bool not in want)):
                    self.problems.append(f"{schema.name}: {key} = {v!r} is not {spec['properties'][key]['type']}")
            return obj

        return decode


def fields_of(obj):
    """A decoded message's fields: a protobuf message's set fields, or a JSON object."""
    return dict(obj) if isinstance(obj, dict) else {fd.name: v for fd, v in obj.ListFields()}


def decode(path, topics, window, require_plain, problems) -> dict:
    from mcap_protobuf.decoder import DecoderFactory

    first, n, keys, n_particles = {}, 0, {}, None
    kw = {}
    if window:
        kw = dict(starting_at=window[0], ending_before=window[1])
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory(), JsonDecoderFactory(problems)])
        try:
            for schema, channel, msg, obj in reader.iter_decoded_messages(topics=topics or None, **kw):
                n += 1
                if window and not (window[0] <= msg.log_time < window[1]):
                    problems.append(f"message at {msg.log_time} outside window")
                if channel.topic == "/dem/scene":
                    n_particles = len(obj.radius)
                if not window and channel.topic.startswith("/dem/"):
                    frame_layout(channel.topic, obj, keys, problems)
                    if n_particles is not None:
                        full_arrays(channel.topic, obj, n_particles, keys, require_plain, problems)
                if channel.topic not in first:
                    fields = fields_of(obj)
                    short = {
                        k: (f"<{len(v)} items>" if hasattr(v, "__len__") and not isinstance(v, str) else v)
                        for k, v in fields.items()
                    }
                    first[channel.topic] = {"schema": schema.name, "log_time": msg.log_time, "fields": repr(short)[:300]}
        except Exception as e:
            problems.append(f"decode failed: {type(e).__name__}: {e}")
    return {"decoded_messages": n, "first_per_topic": first}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("file")
    ap.add_argument("--decode", action="store_true")
    ap.add_argument("--require-plain", action="store_true", help="frames in the compact encoding are problems")
    ap.add_argument("--window", nargs=2, type=int, metavar=("START_NS", "END_NS"))
    ap.add_argument("--topic", action="append")
    a = ap.parse_args()
    problems: list = []
    report = {"file": a.file, "structure": structural(a.file, problems)}
    if a.decode or a.window:
        report["decode"] = decode(a.file, a.topic, a.window, a.require_plain, problems)
    report["problems"] = problems
    print(json.dumps(report, indent=1, default=str))
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
