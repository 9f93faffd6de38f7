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
    """The median wall time of each of fns over `repeats` rounds, in milliseconds. Every round
    runs each function twice, the order rotating round to round, and times the second run: the
    machine's drifts (it is shared) fall on all of them alike, and none is timed straight after
    another has evicted its data from the caches or left its threads spinning on the cores.
    A function with a `setup` attribute has it called, untimed, before each of its runs.
    """
    times = [[] for _ in fns]
    for round_ in range(repeats):
        for k in range(len(fns)):
            index = (k + round_) % len(fns)
            setup = getattr(fns[index], "setup", lambda: None)
            setup()
            fns[index]()
            setup()
            start = time.perf_counter()
            fns[index]()
            times[index].append((time.perf_counter() - start) * 1e3)
    return [statistics.median(t) for t in times]
