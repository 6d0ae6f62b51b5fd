"""Start-up cost: ``import compliant`` and the first use of the two-port, in fresh processes.

Run: ``.venv/bin/python bench/bench_import.py`` (or ``make bench``).
"""

from __future__ import annotations

import statistics
import subprocess
import sys

RUNS = 7
CASES = {
    "import compliant": "import compliant",
    "from compliant import TwoPort": "from compliant import TwoPort",
    "import numpy (floor)": "import numpy",
}


def _seconds(code: str) -> float:
    timed = f"import time; t = time.perf_counter(); {code}; print(time.perf_counter() - t)"
    out = subprocess.run([sys.executable, "-c", timed], capture_output=True, text=True, check=True)
    return float(out.stdout)


def main() -> None:
    for label, code in CASES.items():
        times = [_seconds(code) for _ in range(RUNS)]
        print(f"{label}: median {statistics.median(times):.3f} s (min {min(times):.3f} s)")


if __name__ == "__main__":
    main()
