"""Reads a run's traces.parquet with pandas and polars (one line each) and
checks that its rows are the sum of trials.csv's cycles column."""
import csv
import sys

import pandas as pd
import polars as pl

run = sys.argv[1]
by_pandas = pd.read_parquet(f"{run}/traces.parquet")
by_polars = pl.read_parquet(f"{run}/traces.parquet")
with open(f"{run}/trials.csv", newline="") as f:
    cycles = sum(int(r["cycles"]) for r in csv.DictReader(f))
if not (len(by_pandas) == by_polars.height == cycles > 0):
    sys.exit(f"traces.parquet: pandas {len(by_pandas)} rows, polars "
             f"{by_polars.height}, trials.csv's cycles sum to {cycles}")
print(f"traces.parquet: {cycles} rows, as trials.csv's cycles")
