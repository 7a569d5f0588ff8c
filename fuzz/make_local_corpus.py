#!/usr/bin/env python3
"""Seeds the long libFuzzer campaign: writes fuzz/corpus-local/<target>/ (git-ignored) from
every recording under datasets/ (real/, adl/, synthetic/) and ../shared/datasets/ (real/,
adl/) when it exists. Large files are trimmed to heads so an execution stays fast:
- C3D: the header and parameter section whole, then the first 8 frames of the data section
  (the frame size from the header's point count, analog words per frame and scale sign);
- text (Nexus CSV, TRC, Motive CSV, QTM TSV): the first 40 lines, and for a Nexus CSV also
  the first 30 lines of every later section (`Devices`, `Model Outputs`, …).
Each seed goes to the targets whose reader it exercises (by content, as `sniff` detects) plus
`sniff` and `detect`. Files are named after their source path, so a rerun overwrites them;
what libFuzzer adds to the same folders stays. Nothing here is committed: several sources
are GPL, CC-BY or c3d.org files (see the PROVENANCE.md files).
Usage: python3 fuzz/make_local_corpus.py"""
import os
import struct
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
WS = os.path.dirname(HERE)
OUT = os.path.join(HERE, "corpus-local")
ROOTS = [
    os.path.join(WS, "datasets", d) for d in ("real", "adl", "synthetic")
] + [os.path.join(WS, "..", "shared", "datasets", d) for d in ("real", "adl")]
NEXUS_SECTIONS = ("Trajectories", "Devices", "Model Outputs", "Joints", "Segments")
C3D_FRAMES = 8
TEXT_LINES = 40
SECTION_LINES = 30


def c3d_head(b):
    """Header + parameters + the first frames; the whole file when the header is odd."""
    if len(b) < 512:
        return b
    n_points, analog_words = struct.unpack_from("<HH", b, 2)
    scale = struct.unpack_from("<f", b, 12)[0]
    data_block = struct.unpack_from("<H", b, 16)[0]
    elem = 4 if scale < 0 else 2
    frame = (4 * n_points + analog_words) * elem
    if data_block < 2:
        return b[:65536]
    return b[: (data_block - 1) * 512 + C3D_FRAMES * frame]


def text_head(b):
    lines = b.splitlines(keepends=True)
    keep = set(range(min(TEXT_LINES, len(lines))))
    for i, line in enumerate(lines):
        cell = line.decode("utf-8", "replace").lstrip("\ufeff").strip().rstrip(",").strip()
        if i >= TEXT_LINES and cell in NEXUS_SECTIONS:
            keep.update(range(i, min(i + SECTION_LINES, len(lines))))
    return b"".join(lines[i] for i in sorted(keep))


def target_of(b):
    """The reader target of a file, by content (the rules of io/src/sniff.rs)."""
    body = b[3:] if b.startswith(b"\xef\xbb\xbf") else b
    first = next((l.strip() for l in body[:4096].decode("utf-8", "replace").splitlines() if l.strip()), "")
    if len(b) >= 2 and b[1] == 0x50 and not all(c in b"\t\n\r" or 0x20 <= c <= 0x7E for c in b[:16]):
        return "c3d"
    if first.startswith("PathFileType"):
        return "trc"
    if first.startswith("Format Version,"):
        return "motive"
    if first.startswith("NO_OF_FRAMES") or first.startswith("FILE_VERSION"):
        return "qtm"
    if first.rstrip(",").strip() in NEXUS_SECTIONS:
        return "nexus_csv"
    return None


def main():
    counts = {}
    for root in ROOTS:
        if not os.path.isdir(root):
            print(f"{root}: absent, skipped", file=sys.stderr)
            continue
        for dirpath, _, files in sorted(os.walk(root)):
            for f in sorted(files):
                src = os.path.join(dirpath, f)
                b = open(src, "rb").read()
                target = target_of(b)
                if target is None:
                    continue
                seed = c3d_head(b) if target == "c3d" else text_head(b)
                rel = os.path.relpath(src, os.path.join(WS, ".."))
                name = rel.replace(os.sep, "__").replace("..", "up")
                for t in (target, "sniff", "detect"):
                    d = os.path.join(OUT, t)
                    os.makedirs(d, exist_ok=True)
                    with open(os.path.join(d, name), "wb") as fh:
                        fh.write(seed)
                    n, size = counts.get(t, (0, 0))
                    counts[t] = (n + 1, size + len(seed))
    for t, (n, size) in sorted(counts.items()):
        print(f"{t}: {n} seeds, {size} bytes")


if __name__ == "__main__":
    main()
