"""Benchmark: wall time of one building simulation per mode over the scaled El Centro record.

Run with `make bench` (records from MRPTMD_RECORDS or ../shared/records). Prints the best of several
repetitions; speed is measured here, never asserted in tests.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from mrptmd.validation import building, seismic
from mrptmd.validation.records import load_record


def main() -> int:
    folder = Path(os.environ.get("MRPTMD_RECORDS") or Path(__file__).resolve().parents[2] / "shared" / "records")
    if not folder.is_dir():
        print(f"bench: no records folder at {folder}; set MRPTMD_RECORDS", file=sys.stderr)
        return 2
    record = load_record("elcentro", folder)
    identified = building.identify()
    p = building.vector_of(identified)
    seismic.simulate(record, "semi_active", p)  # builds and caches the CasADi functions
    print(f"El Centro, {record.acceleration_g.size} samples ({record.duration * seismic.TIME_SCALE:.2f} s model time)")
    for mode in seismic.MODES:
        times = []
        for _ in range(5):
            start = time.perf_counter()
            seismic.simulate(record, mode, p)
            times.append(time.perf_counter() - start)
        print(f"  {mode:12s} best {1000 * min(times):7.1f} ms   median {1000 * sorted(times)[2]:7.1f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
