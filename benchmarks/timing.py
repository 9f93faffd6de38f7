"""The timing helper the comparison scripts share."""

import statistics
import time


def median_ms(fn, repeats):
    """The median wall time of fn() over `repeats` calls, in milliseconds, after one warm-up."""
    fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append((time.perf_counter() - start) * 1e3)
    return statistics.median(times)
