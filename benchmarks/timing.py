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


def interleaved_medians_ms(fns, repeats):
    """The median wall time of each of fns over `repeats` rounds, in milliseconds, after one
    warm-up each. Every round calls each function once, the order rotating round to round, so
    that the machine's drifts (it is shared) fall on all of them alike and their ratios stay fair.
    """
    for fn in fns:
        fn()
    times = [[] for _ in fns]
    for round_ in range(repeats):
        for k in range(len(fns)):
            index = (k + round_) % len(fns)
            start = time.perf_counter()
            fns[index]()
            times[index].append((time.perf_counter() - start) * 1e3)
    return [statistics.median(t) for t in times]
