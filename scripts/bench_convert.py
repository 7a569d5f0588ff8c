#!/usr/bin/env python3
"""Reference conversion for the `freexo convert` benchmark: ezc3d + pyarrow.

Does the same job as `freexo convert` on one or more files: read the bytes and hash them
(sha256), read the recording (C3D with ezc3d; Vicon Nexus CSV and TRC with pyarrow's
multi-threaded CSV reader), convert to metres, build the long table with numpy (frame u32,
time_s f64, marker dictionary, x_m/y_m/z_m f64 with nulls for gaps, residual f32), write it
as zstd level 3 Parquet with the same key-value metadata and the same encoding choices as
freexo (dictionary on frame, time_s and marker only; no statistics on the label columns), and, when the C3D has analog channels, the long analog
table (`.analog.parquet`) likewise; each file through a temporary name and a rename, no
fsync (freexo's default).

Prints one JSON line: {"files", "frames", "seconds", "ok": [paths], "stages": {...}}, where
seconds covers the conversions only (imports and interpreter start-up excluded) and stages
splits it into read+sha256, parse (ezc3d / CSV), table (numpy + Arrow arrays) and write
(Parquet encode, zstd, file).

    .venv/bin/python scripts/bench_convert.py -o OUT FILE...
"""

import argparse
import hashlib
import json
import sys
import time
from pathlib import Path

import ezc3d
import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

PER_METRE = {"mm": 1000.0, "cm": 100.0, "m": 1.0}


# The same encoding choices as freexo (io/src/parquet_io.rs): a dictionary only on the
# low-cardinality columns, no min/max statistics on the label columns.
DICTIONARY = ["frame", "time_s", "marker", "sample", "channel", "unit"]
NO_STATISTICS = ["marker", "channel", "unit"]


def read_c3d(path):
    c = ezc3d.c3d(str(path))
    p = c["parameters"]["POINT"]
    labels = [l.split(":")[-1] for l in p["LABELS"]["value"]]
    units = p.get("UNITS", {}).get("value", ["mm"])
    units = units[0] if units else "mm"
    pts = c["data"]["points"][:3] / PER_METRE.get(units, 1000.0)  # 3 x M x F, NaN = invalid
    res = c["data"]["meta_points"]["residuals"][0]  # M x F
    rate = float(p["RATE"]["value"][0])
    first = int(c["header"]["points"]["first_frame"]) + 1
    xyz = np.transpose(pts, (2, 1, 0))  # F x M x 3
    analog = None
    a = c["parameters"].get("ANALOG", {})
    n_ch = len(a.get("LABELS", {}).get("value", []))
    if n_ch and c["data"]["analogs"].size:
        au = list(a.get("UNITS", {}).get("value", []))
        au += [""] * (n_ch - len(au))
        analog = (a["LABELS"]["value"], au[:n_ch], float(c["header"]["analogs"]["frame_rate"]), c["data"]["analogs"][0])
    return labels, xyz, np.transpose(res, (1, 0)).astype(np.float32), rate, first, units, analog


def read_nexus_csv(path):
    raw = path.read_bytes()
    text = raw.decode("utf-8-sig")
    lines = text.splitlines()
    start = next(i for i, l in enumerate(lines) if l.split(",")[0].strip() == "Trajectories")
    rate = float(lines[start + 1].split(",")[0])
    names = lines[start + 2].split(",")
    axes = lines[start + 3].split(",")
    units = lines[start + 4].split(",")
    cols, labels = [], []
    c = 0
    while c + 2 < len(axes):
        if axes[c : c + 3] == ["X", "Y", "Z"] and names[c].strip():
            cols.append(c)
            labels.append(names[c].split(":")[-1])
            c += 3
        else:
            c += 1
    body = "\n".join(lines[start + 5 :]).split("\n\n")[0]
    tbl = pacsv.read_csv(
        pa.py_buffer(body.encode()),
        read_options=pacsv.ReadOptions(autogenerate_column_names=True),
        parse_options=pacsv.ParseOptions(delimiter=","),
        convert_options=pacsv.ConvertOptions(column_types={f"f{i}": pa.float64() for i in range(len(axes))}),
    )
    frames = tbl.column(0).to_numpy()
    data = np.stack([tbl.column(c + k).to_numpy(zero_copy_only=False) for c in cols for k in range(3)], axis=1)
    unit = units[cols[0]].strip() or "mm"
    xyz = data.reshape(len(frames), len(cols), 3) / PER_METRE[unit]
    return labels, xyz, None, rate, int(frames[0]), unit, None


def read_trc(path):
    lines = path.read_text().splitlines()
    sep = "\t" if "\t" in lines[1] else ","
    keys = [k.strip() for k in lines[1].split(sep)]
    vals = [v.strip() for v in lines[2].split(sep)]
    hdr = dict(zip(keys, vals))
    names = [n.strip() for n in lines[3].split(sep)[2:] if n.strip()]
    ncol = 2 + 3 * len(names)
    body = "\n".join(sep.join(l.split(sep)[:ncol]) for l in lines[5:] if l.strip(sep + " \r"))
    tbl = pacsv.read_csv(
        pa.py_buffer(body.encode()),
        read_options=pacsv.ReadOptions(column_names=[f"c{i}" for i in range(ncol)]),
        parse_options=pacsv.ParseOptions(delimiter=sep),
        convert_options=pacsv.ConvertOptions(include_columns=[f"c{i}" for i in range(ncol)]),
    )
    frames = tbl.column(0).to_numpy()
    data = np.stack([tbl.column(i).to_numpy(zero_copy_only=False).astype(float) for i in range(2, ncol)], axis=1)
    unit = hdr.get("Units", "mm")
    xyz = data.reshape(len(frames), len(names), 3) / PER_METRE[unit]
    return names, xyz, None, float(hdr["DataRate"]), int(frames[0]), unit, None


def write(table, out):
    tmp = out.with_name(out.name + ".part")
    cols = table.column_names
    pq.write_table(
        table,
        tmp,
        compression="zstd",
        compression_level=3,
        use_dictionary=[c for c in DICTIONARY if c in cols],
        write_statistics=[c for c in cols if c not in NO_STATISTICS],
    )
    tmp.rename(out)


def convert(path, out_dir, stages):
    t0 = time.perf_counter()
    raw = path.read_bytes()
    sha = hashlib.sha256(raw).hexdigest()
    t1 = time.perf_counter()
    if raw[1:2] == b"\x50":
        labels, xyz, res, rate, first, unit, analog, fmt = *read_c3d(path), "c3d"
    elif raw.lstrip(b"\xef\xbb\xbf").startswith(b"PathFileType"):
        labels, xyz, res, rate, first, unit, analog, fmt = *read_trc(path), "trc"
    else:
        labels, xyz, res, rate, first, unit, analog, fmt = *read_nexus_csv(path), "nexus_csv"
    t2 = time.perf_counter()
    n_frames, n_markers = xyz.shape[0], xyz.shape[1]
    frame = np.repeat(np.arange(first, first + n_frames, dtype=np.uint32), n_markers)
    time_s = (frame - first) / rate
    keys = np.tile(np.arange(n_markers, dtype=np.int32), n_frames)
    flat = xyz.reshape(-1, 3)
    gap = ~np.isfinite(flat).all(axis=1)
    cols = {
        "frame": pa.array(frame, pa.uint32()),
        "time_s": pa.array(time_s, pa.float64()),
        "marker": pa.DictionaryArray.from_arrays(pa.array(keys), pa.array(labels, pa.string())),
    }
    for k, name in enumerate(["x_m", "y_m", "z_m"]):
        cols[name] = pa.array(flat[:, k], pa.float64(), mask=gap)
    if res is None:
        cols["residual"] = pa.nulls(len(frame), pa.float32())
    else:
        r = res.reshape(-1)
        cols["residual"] = pa.array(r, pa.float32(), mask=gap | ~np.isfinite(r))
    meta = {
        "freexo.source_path": str(path),
        "freexo.source_sha256": sha,
        "freexo.format": fmt,
        "freexo.original_units": unit,
        "freexo.rate_hz": str(rate),
        "freexo.first_frame": str(first),
        "freexo.n_frames": str(n_frames),
        "freexo.marker_labels": json.dumps(labels),
        "freexo.reader_version": "bench_convert.py",
    }
    table = pa.table(cols).replace_schema_metadata(meta)
    atable = None
    if analog is not None:
        ch, au, arate, values = analog  # values: channels x samples, already scaled by ezc3d
        n_ch, n_s = values.shape
        sample = np.repeat(np.arange(n_s, dtype=np.uint32), n_ch)
        akeys = pa.array(np.tile(np.arange(n_ch, dtype=np.int32), n_s))
        v = values.T.reshape(-1)
        atable = pa.table(
            {
                "sample": pa.array(sample, pa.uint32()),
                "time_s": pa.array(sample / arate, pa.float64()),
                "channel": pa.DictionaryArray.from_arrays(akeys, pa.array(ch, pa.string())),
                "value": pa.array(v, pa.float64(), mask=~np.isfinite(v)),
                "unit": pa.DictionaryArray.from_arrays(akeys, pa.array(au, pa.string())),
            }
        ).replace_schema_metadata({**meta, "freexo.analog_rate_hz": str(arate)})
    t3 = time.perf_counter()
    if atable is not None:
        write(atable, out_dir / (path.name + ".analog.parquet"))
    write(table, out_dir / (path.name + ".parquet"))
    t4 = time.perf_counter()
    for k, dt in zip(["read_sha256", "parse", "table", "write"], [t1 - t0, t2 - t1, t3 - t2, t4 - t3]):
        stages[k] = stages.get(k, 0.0) + dt
    return n_frames


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--out", required=True, type=Path)
    ap.add_argument("files", nargs="+", type=Path)
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    frames = 0
    ok = []
    stages = {}
    for f in a.files:
        try:
            frames += convert(f, a.out, stages)
            ok.append(str(f))
        except Exception as e:  # one bad file never stops the batch (like freexo)
            print(f"{f}: {e}", file=sys.stderr)
    seconds = time.perf_counter() - t0
    print(json.dumps({"files": len(ok), "frames": frames, "seconds": seconds, "ok": ok, "stages": stages}))


if __name__ == "__main__":
    main()
