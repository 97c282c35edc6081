"""Store size and write time per Parquet encoding, over a study's own run tables.

Every run-table file of a study is decoded once and written again (to memory) under each
candidate option set; the bytes and the write time are summed per table, and each rewritten
file is read back and its content digest compared with the original's, so an encoding that
changed a value would be reported as a failure.  The store's choice is ``store`` (what
``pipeline.store.write_parquet`` writes).  First it prints the study's size on disk per table
(what ``du`` counts: whole filesystem blocks) against issue 27's target for the paper store.

    python benchmarks/bench_store.py results/paper
"""

from __future__ import annotations

import io
import os
import sys
import time
from pathlib import Path

from pipeline import store
from pipeline.tasks import RUN_TABLES

PLAIN = {"compression": "zstd", "compression_level": 3, "use_dictionary": False,
         "write_statistics": True}  # the store's options before the encodings were chosen
ZSTD3 = {"compression": "zstd", "compression_level": 3, "write_statistics": True,
         "data_page_version": "2.0"}  # the store's options before issue 15 chose LZ4
LZ4 = {**ZSTD3, "compression": "lz4"}  # issue 15's choice, before issue 27
TARGET_MB = 40.0  # issue 27: the paper store on disk


def disk_bytes(path: Path) -> int:
    """Bytes ``path`` (a file or a folder) takes on disk: the allocated blocks of it and of
    everything under it, as ``du`` counts (MB here are 10^6 bytes)."""
    entries = [path, *path.rglob("*")] if path.is_dir() else [path]
    return sum(os.lstat(p).st_blocks * 512 for p in entries)


def on_disk(root: Path) -> int:
    """Print the study folder's size on disk per table and in all, against :data:`TARGET_MB`;
    returns the total in bytes."""
    tables = sorted(p for p in (root / "tables").iterdir() if p.is_dir())
    total = disk_bytes(root)
    print(f"{root} on disk: " + ", ".join(f"{p.name} {disk_bytes(p) / 1e6:.1f}" for p in tables)
          + f"; in all {total / 1e6:.1f} MB (target <= {TARGET_MB:g} MB: "
          + ("met" if total <= TARGET_MB * 1e6 else "MISSED") + ")")
    return total


def candidates(table) -> dict[str, dict | None]:
    enc = store.column_encodings(table.schema)
    floats = {k: v for k, v in enc.items() if v == "BYTE_STREAM_SPLIT"}
    rest = [n for n in table.column_names if n not in enc]
    return {
        "snappy, dictionary (pyarrow default)": {},
        "zstd 3, plain (before)": PLAIN,
        "zstd 3, byte-stream-split floats": {**PLAIN, "use_dictionary": rest,
                                             "column_encoding": floats},
        "lz4, bss floats, delta ints, v2 pages (issue 15)": {
            **LZ4, "column_encoding": enc, "use_dictionary": rest},
        "zstd 3, bss floats, delta ints, v2 pages": {**ZSTD3, "column_encoding": enc,
                                                     "use_dictionary": rest},
        "store: the same, no statistics, no Arrow schema": None,
        "zstd 9, bss floats, delta ints, v2 pages": {
            **ZSTD3, "compression_level": 9, "column_encoding": enc, "use_dictionary": rest},
        "zstd 1, bss floats, delta ints, v2 pages": {
            **ZSTD3, "compression_level": 1, "column_encoding": enc, "use_dictionary": rest},
    }


def main(root: Path) -> int:
    on_disk(root)
    files = store.run_files(root)
    # with their stamps: the key-value metadata is a part of each file's bytes
    tables = [(p.parts[-4], store.read_file(p)) for p in files]
    names = list(candidates(tables[0][1]))
    size = {n: dict.fromkeys(RUN_TABLES, 0) for n in names}
    spent = {n: 0.0 for n in names}
    read = {n: 0.0 for n in names}
    bad = {n: 0 for n in names}
    for kind, table in tables:
        digest = store.table_digest(table)
        for name, options in candidates(table).items():
            buf = io.BytesIO()
            t0 = time.perf_counter()
            store.write_parquet(table, buf, options)
            spent[name] += time.perf_counter() - t0
            size[name][kind] += buf.tell()
            buf.seek(0)
            t0 = time.process_time()
            back = store.read_file(buf)
            read[name] += time.process_time() - t0
            bad[name] += store.table_digest(back) != digest
    print(f"{len(files)} run-table files of {root}; MB per table, write and read time "
          "(seconds, summed; the read is CPU time, one thread), files whose values changed")
    print(f"| encoding | {' | '.join(RUN_TABLES)} | total MB | write s | read s | changed |")
    print("|---" * (len(RUN_TABLES) + 5) + "|")
    for name in names:
        mb = [size[name][t] / 1e6 for t in RUN_TABLES]
        print(f"| {name} | {' | '.join(f'{m:.1f}' for m in mb)} | {sum(mb):.1f} | "
              f"{spent[name]:.2f} | {read[name]:.2f} | {bad[name]} |")
    return 1 if any(bad.values()) else 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1] if len(sys.argv) > 1 else "results/paper")))
