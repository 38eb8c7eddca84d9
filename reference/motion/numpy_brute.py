"""Brute-force nearest-feature search in numpy: the anchor `rigkit bench motion` times.

Usage: python numpy_brute.py FEATURES.f32 QUERIES.f32 DIMS ROUNDS
Reads row-major float32 arrays (frames x dims, queries x dims), times one query at a time
(`((F - q) ** 2).sum(1).argmin()`), and prints JSON: the median microseconds per query over
ROUNDS passes, and the best frame of each query (for the caller to compare with its own).
"""

import json
import sys
import time

import numpy as np


def main():
    features_path, queries_path, dims, rounds = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    f = np.fromfile(features_path, dtype="<f4").reshape(-1, dims)
    q = np.fromfile(queries_path, dtype="<f4").reshape(-1, dims)
    per_query = []
    best = []
    for r in range(rounds):
        start = time.perf_counter()
        out = [int(((f - x) ** 2).sum(1).argmin()) for x in q]
        per_query.append((time.perf_counter() - start) / len(q) * 1e6)
        best = out
    per_query.sort()
    print(json.dumps({"median_us": per_query[len(per_query) // 2], "best": best}))


if __name__ == "__main__":
    main()
