"""trajectories.parquet against trajectories.csv: file sizes and the time pandas, polars and
pyarrow take to read each (best of --repeat), for a finished run's results folder.

    uavsim convert RESULTS --to parquet      # first, if trajectories.parquet is missing
    python python/bench/bench_parquet.py RESULTS [--repeat 5]

Needs pandas and pyarrow (polars is timed when installed)."""

import argparse
import time
from pathlib import Path


def best_of(repeat, read):
    best = float("inf")
    rows = 0
    for _ in range(repeat):
        start = time.perf_counter()
        rows = read()
        best = min(best, time.perf_counter() - start)
    return best, rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    csv = args.results / "trajectories.csv"
    parquet = args.results / "trajectories.parquet"
    import pandas as pd
    import pyarrow.csv
    import pyarrow.parquet

    readers = [
        ("pandas", lambda: len(pd.read_csv(csv)), lambda: len(pd.read_parquet(parquet))),
        (
            "pyarrow",
            lambda: pyarrow.csv.read_csv(csv).num_rows,
            lambda: pyarrow.parquet.read_table(parquet).num_rows,
        ),
    ]
    try:
        import polars as pl

        readers.append(
            ("polars", lambda: pl.read_csv(csv).height, lambda: pl.read_parquet(parquet).height)
        )
    except ImportError:
        pass
    csv_mb, parquet_mb = csv.stat().st_size / 1e6, parquet.stat().st_size / 1e6
    print(f"{args.results}: CSV {csv_mb:.1f} MB, Parquet {parquet_mb:.1f} MB ({csv_mb / parquet_mb:.1f}x smaller)")
    print(f"{'reader':>8} {'CSV s':>8} {'Parquet s':>10} {'faster':>7} {'rows':>10}")
    for name, read_csv, read_parquet in readers:
        t_csv, rows_csv = best_of(args.repeat, read_csv)
        t_pq, rows_pq = best_of(args.repeat, read_parquet)
        assert rows_csv == rows_pq, (rows_csv, rows_pq)
        print(f"{name:>8} {t_csv:>8.3f} {t_pq:>10.3f} {t_csv / t_pq:>6.1f}x {rows_pq:>10}")


if __name__ == "__main__":
    main()
