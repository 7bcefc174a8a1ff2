"""Damage a Parquet file the way a disk or a bad copy does, so that a reader without checksums does not notice."""

from __future__ import annotations

from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq


def silent_flip(path: Path, column: str, n: int = 16) -> None:
    """Flip n bytes of the column's pages where a read *without* checksum verification still succeeds and returns
    other values (what issue 13 saw: a metric 0.34 -> 1.6e181, counted a success)."""
    good = pq.read_table(path).column(column).to_pylist()
    rg = pq.ParquetFile(path).metadata.row_group(0)
    col = next(rg.column(i) for i in range(rg.num_columns) if rg.column(i).path_in_schema == column)
    begin = col.dictionary_page_offset or col.data_page_offset
    orig = path.read_bytes()
    for at in range(begin + col.total_compressed_size - n, begin, -1):
        b = bytearray(orig)
        for i in range(at, at + n):
            b[i] ^= 0x55
        path.write_bytes(bytes(b))
        try:
            got = pq.read_table(path).column(column).to_pylist()
        except (OSError, pa.ArrowException):
            continue
        if got != good:
            return
    path.write_bytes(orig)
    raise AssertionError(f"no flip of {path} that a plain read misses")
