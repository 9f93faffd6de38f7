"""Side by side, in one process: the exact light-cone radius of one transition through SciPy's
chessboard distance transform and through lol (the Python binding), both on one thread. Prints a
Markdown table of medians and ratios.

    PYTHONPATH=bindings/python LOL_LIBRARY=build-cv/liblol.so \
        /usr/bin/python3 benchmarks/compare_scipy.py [--repeats N]

The SciPy path is what a NumPy user would write: both edge maps from lol.edges (so E is the same),
then per channel scipy.ndimage.distance_transform_cdt(metric="chessboard") of the complement of
supp E(prev) (every pixel's distance to the nearest edge pixel) and its maximum over supp E(next).
Its result is checked against lol.light_cone_radius first. A transition whose supp E(prev) is empty
in some channel is skipped (lol gives the cap there; the transform has nothing to measure from).
"""

import argparse

import numpy as np
import scipy
from scipy import ndimage

import lol
from timing import median_ms

MAX_RADIUS = 100000  # larger than any distance: the exact maximum, never the cap


def frames(size, seed, shift, channels=3):
    """Sprite-like (1, C, S, S) frames: six rectangles on a background plus a little noise;
    `shift` moves every rectangle right."""
    rng = np.random.default_rng(seed)
    x = np.full((1, channels, size, size), -1.0, np.float32)
    for _ in range(6):
        top, left = (int(v) for v in rng.integers(0, size - size // 8, 2))
        h, w = (int(v) for v in rng.integers(3, size // 5 + 1, 2))
        x[0, :, top:top + h, left + shift:left + shift + w] = rng.uniform(-1, 1, (channels, 1, 1))
    return (x + rng.normal(0, 0.02, x.shape)).astype(np.float32)


def transition(size):
    for seed in range(1, 101):
        prev, nxt = frames(size, seed, 0), frames(size, seed, 2)
        if all((lol.edges(prev, num_threads=1)[0, c] > 0).any() for c in range(prev.shape[1])):
            return prev, nxt
    raise RuntimeError("no seed in 1..100 gives a non-empty supp E(prev) in every channel")


def edge_maps(prev, nxt):
    return lol.edges(prev, num_threads=1)[0], lol.edges(nxt, num_threads=1)[0]


def radius_scipy(prev, nxt):
    e_prev, e_next = edge_maps(prev, nxt)
    r = 0
    for c in range(e_prev.shape[0]):
        # Nonzero off the support: each such pixel gets its distance to the nearest edge pixel.
        distance = ndimage.distance_transform_cdt(e_prev[c] <= 0, metric="chessboard")
        target = e_next[c] > 0
        if target.any():  # an empty target gives 0, as in lol
            r = max(r, int(distance[target].max()))
    return r


def radius_lol(prev, nxt):
    return int(lol.light_cone_radius(prev, nxt, max_radius=MAX_RADIUS, num_threads=1)[0])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    args = parser.parse_args()
    rows = []
    for size in (64, 256):
        prev, nxt = transition(size)
        want, got = radius_lol(prev, nxt), radius_scipy(prev, nxt)
        assert got == want, f"({prev.shape[1]}, {size}, {size}): SciPy gives {got}, lol {want}"
        repeats = args.repeats if size <= 64 else max(5, args.repeats // 4)
        t_scipy = median_ms(lambda: radius_scipy(prev, nxt), repeats)
        t_edges = median_ms(lambda: edge_maps(prev, nxt), repeats)
        t_lol = median_ms(lambda: radius_lol(prev, nxt), repeats)
        rows.append((prev.shape[1:], want, t_scipy, t_edges, t_lol, repeats))
    print("| transition | radius | SciPy cdt + lol.edges (ms) | of which lol.edges (ms) | "
          "lol.light_cone_radius (ms) | SciPy / lol |")
    print("|---|---|---|---|---|---|")
    for shape, r, t_scipy, t_edges, t_lol, _ in rows:
        print(f"| {tuple(shape)} | {r} | {t_scipy:.3f} | {t_edges:.3f} | {t_lol:.3f} | "
              f"{t_scipy / t_lol:.1f}x |")
    print(f"\nmedians of {', '.join(str(row[-1]) for row in rows)} runs, one thread; lol "
          f"{lol.version()} ({lol.simd_target()}), SciPy {scipy.__version__}, NumPy "
          f"{np.__version__}")


if __name__ == "__main__":
    main()
