"""lol.edges and lol.dilate (the NumPy entry points) against NumPy versions of DESIGN.md's
operators, written here in float64."""

import numpy as np
import pytest

import lol


def reference_edges(x, threshold=0.05, lo=-1.0, hi=1.0, central=False):
    """E(x) of an NCHW array: Sobel (or central differences) on the replicate-padded planes."""
    p = np.pad(x.astype(np.float64), ((0, 0), (0, 0), (1, 1), (1, 1)), mode="edge")
    up, mid, down = p[:, :, :-2, :], p[:, :, 1:-1, :], p[:, :, 2:, :]
    if central:
        gx = (mid[..., 2:] - mid[..., :-2]) / 2.0
        gy = (down[..., 1:-1] - up[..., 1:-1]) / 2.0
        full = (hi - lo) / 2.0
    else:
        s = up + 2.0 * mid + down
        d = down - up
        gx = s[..., 2:] - s[..., :-2]
        gy = d[..., :-2] + 2.0 * d[..., 1:-1] + d[..., 2:]
        full = 4.0 * (hi - lo)
    u = np.sqrt(gx * gx + gy * gy) / full
    return np.clip((u - threshold) / (1.0 - threshold), 0.0, 1.0)


def reference_dilate(a, r):
    """Dilate_r of an NCHW array: the maximum over the (2r + 1)^2 window, clipped to the plane."""
    h, w = a.shape[2:]
    r = min(r, max(h, w))  # a window reaching past the plane on every side sees all of it
    padded = np.pad(a, ((0, 0), (0, 0), (r, r), (r, r)), constant_values=-np.inf)
    out = np.full(a.shape, -np.inf, np.float32)
    for di in range(2 * r + 1):
        for dj in range(2 * r + 1):
            out = np.maximum(out, padded[:, :, di:di + h, dj:dj + w])
    return out


def sprite_frames(rng, shape):
    """Frames on a 1/64 grid (like 8-bit data), so that the Sobel sums are exact in float32. Not
    test_torch's sprite_frames: these sprites reach full contrast, so that E = 1 occurs (with
    those, the edge test's frames have none), and they need no torch."""
    b, c, h, w = shape
    x = np.full(shape, -1.0, np.float32)
    for k in range(b):
        for _ in range(4):
            top, left = rng.integers(0, h - 3), rng.integers(0, w - 3)
            size = rng.integers(2, max(3, h // 2))
            x[k, :, top:top + size, left:left + size] = rng.integers(-48, 64, (c, 1, 1)) / 64.0
    x += rng.integers(-3, 4, shape) / 64.0
    return np.clip(x, -1.0, 1.0).astype(np.float32)


@pytest.mark.parametrize("options", [{}, dict(gradient_operator="central"),
                                     dict(edge_threshold=0.2, value_lo=0.0, value_hi=1.0)],
                         ids=["sobel", "central", "threshold and range"])
def test_edges_match_a_numpy_reference(options):
    rng = np.random.default_rng(1)
    x = sprite_frames(rng, (2, 3, 13, 21))
    if "value_lo" in options:
        x = (x + 1.0) / 2.0
    got = lol.edges(x, **options)
    want = reference_edges(x, threshold=options.get("edge_threshold", 0.05),
                           lo=options.get("value_lo", -1.0), hi=options.get("value_hi", 1.0),
                           central=options.get("gradient_operator") == "central")
    assert got.dtype == np.float32 and got.shape == x.shape
    assert (want > 0).any() and (want == 0).any() and (want == 1).any()
    np.testing.assert_allclose(got, want, rtol=0, atol=2e-6)
    # The dead zone is exact: where the reference is 0 well inside it, so is E.
    assert (got[want == 0] == 0).mean() > 0.99


@pytest.mark.parametrize("radius", [0, 1, 2, 3, 5, 9, 40])
def test_dilate_matches_a_numpy_reference_exactly(radius):
    rng = np.random.default_rng(radius)
    a = rng.standard_normal((2, 3, 13, 17)).astype(np.float32)
    a[0, 1, 4:7, 5:9] = 0.5  # ties: every maximum is a value of the input, whichever wins
    np.testing.assert_array_equal(lol.dilate(a, radius), reference_dilate(a, radius))


def test_nhwc_and_non_contiguous_inputs_give_the_nchw_results():
    rng = np.random.default_rng(7)
    x = sprite_frames(rng, (2, 3, 12, 10))
    nhwc = np.ascontiguousarray(x.transpose(0, 2, 3, 1))
    np.testing.assert_array_equal(lol.edges(nhwc, layout="nhwc").transpose(0, 3, 1, 2),
                                  lol.edges(x))
    np.testing.assert_array_equal(lol.dilate(nhwc, 2, layout="nhwc").transpose(0, 3, 1, 2),
                                  lol.dilate(x, 2))
    view = x.transpose(0, 1, 3, 2)  # (2, 3, 10, 12), not contiguous
    assert not view.flags.c_contiguous
    np.testing.assert_array_equal(lol.edges(view), lol.edges(np.ascontiguousarray(view)))
    np.testing.assert_array_equal(lol.dilate(view, 3), lol.dilate(np.ascontiguousarray(view), 3))


def test_options_reach_the_library_on_every_call():
    x = sprite_frames(np.random.default_rng(3), (1, 2, 9, 9))
    first = lol.edges(x, edge_threshold=0.3)
    assert not np.array_equal(first, lol.edges(x))  # a second set of options is not the first's
    np.testing.assert_array_equal(lol.edges(x, edge_threshold=0.3), first)


def test_bad_inputs_raise_errors_that_name_the_argument():
    x = np.zeros((1, 1, 4, 4), np.float32)
    with pytest.raises(TypeError, match="x must be float32, not float64"):
        lol.edges(x.astype(np.float64))
    with pytest.raises(TypeError, match="a must be a numpy.ndarray"):
        lol.dilate(x.tolist(), 1)
    with pytest.raises(ValueError, match="x must have 4 dimensions, not 3"):
        lol.edges(x[0])
    with pytest.raises(ValueError, match="layout must be 'nchw' or 'nhwc', not 'hwc'"):
        lol.dilate(x, 1, layout="hwc")
    with pytest.raises(TypeError, match="unknown option 'kappa'"):
        lol.edges(x, kappa=0.5)
    with pytest.raises(lol.LolError, match="edge_threshold = 1") as info:
        lol.edges(x, edge_threshold=1.0)
    assert info.value.status == 1
    with pytest.raises(lol.LolError, match="radius = -1") as info:
        lol.dilate(x, -1)
    assert info.value.status == 1
    nan = x.copy()
    nan[0, 0, 2, 1] = np.nan
    with pytest.raises(lol.LolError, match=r"x\[9\] = nan"):
        lol.edges(nan)
    with pytest.raises(lol.LolError, match="shape"):
        lol.dilate(np.zeros((1, 1, 0, 4), np.float32), 1)
