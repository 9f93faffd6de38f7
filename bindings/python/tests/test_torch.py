"""lol.torch against a pure-PyTorch autograd implementation of DESIGN.md's loss, written here."""

import numpy as np
import pytest
import torch
import torch.nn.functional as F

import lol
import lol.torch


def reference_loss(pred, prev, radius, sigma=None, mask=None, kappa=1.0, lam=0.01,
                   reduction="mean", threshold=0.05, lo=-1.0, hi=1.0, central=False,
                   sigma_gate=1.0):
    """DESIGN.md's formula with torch ops and autograd (replicate padding, max_pool2d windows)."""
    b, c, h, w = pred.shape
    t = torch.tensor(threshold, dtype=torch.float32)

    def edges(x):
        if central:
            kx = torch.tensor([[0.0, 0.0, 0.0], [-0.5, 0.0, 0.5], [0.0, 0.0, 0.0]])
            full = (hi - lo) / 2.0
        else:
            kx = torch.tensor([[-1.0, 0.0, 1.0], [-2.0, 0.0, 2.0], [-1.0, 0.0, 1.0]])
            full = 4.0 * (hi - lo)
        ky = kx.t().contiguous()
        xp = F.pad(x.reshape(b * c, 1, h, w), (1, 1, 1, 1), mode="replicate")
        gx = F.conv2d(xp, kx.view(1, 1, 3, 3))
        gy = F.conv2d(xp, ky.view(1, 1, 3, 3))
        g2 = gx * gx + gy * gy
        positive = g2 > 0
        norm = torch.sqrt(torch.where(positive, g2, torch.ones_like(g2))) * positive
        u = norm / full
        e = torch.clamp((u - t) / (1.0 - t), 0.0, 1.0)
        return e.reshape(b, c, h, w)

    def dilate(a, r):
        if r == 0:
            return a
        return F.max_pool2d(a, kernel_size=2 * r + 1, stride=1, padding=r)

    def presence(v):
        return torch.clamp(v / kappa, max=1.0)

    e_pred, e_prev = edges(pred), edges(prev).detach()
    m = torch.ones(h, w) if mask is None else mask
    n = 1.0 / (c * h * w) if reduction == "mean" else 1.0
    total = pred.new_zeros(())
    emerges, vanishes = [], []
    for k in range(b):
        r = int(radius[k])
        dq = dilate(e_prev[k:k + 1], r)
        dp = dilate(e_pred[k:k + 1], r)
        emerge = n * (e_pred[k:k + 1] * m * (1 - presence(dq))).sum()
        vanish = n * (e_prev[k:k + 1] * m * (1 - presence(dp))).sum()
        weight = 1.0 if sigma is None else max(0.0, 1.0 - float(sigma[k]) / sigma_gate)
        total = total + weight * (emerge + vanish)
        emerges.append(float(emerge))
        vanishes.append(float(vanish))
    return lam / b * total, emerges, vanishes


def sprite_frames(generator, b, c, h, w, shift):
    """Quantized sprite frames (multiples of 1/64, like 8-bit data): every edge value is computed
    exactly by both implementations, so ties in the windows are ties in both."""
    x = torch.full((b, c, h, w), -1.0)
    for k in range(b):
        for _ in range(3):
            top = int(torch.randint(0, h - 4, (1,), generator=generator))
            left = int(torch.randint(0, w - 4, (1,), generator=generator))
            size = int(torch.randint(3, max(4, h // 3), (1,), generator=generator))
            value = torch.randint(-40, 64, (c, 1, 1), generator=generator).float() / 64.0
            x[k, :, top:top + size, left + shift:left + shift + size] = value
    noise = torch.randint(-2, 3, x.shape, generator=generator).float() / 64.0
    return (x + noise).clamp(-1.0, 1.0)


CASES = [
    dict(shape=(2, 3, 16, 17), radius=[1, 2]),
    dict(shape=(3, 2, 13, 11), radius=[0, 4, 20], kappa=0.3),
    dict(shape=(2, 1, 12, 15), radius=[2, 3], reduction="sum", central=True),
    dict(shape=(4, 2, 14, 9), radius=[1, 2, 5, 2], masked=True, sigma=[0.0, 0.3, 1.5, 0.9]),
    dict(shape=(1, 3, 24, 24), radius=[3], kappa=0.05, threshold=0.1),
    dict(shape=(2, 3, 20, 21), radius=[1, 6], lam=1.0, reduction="sum"),
]


@pytest.mark.parametrize("case", CASES, ids=lambda c: str(c["shape"]) + str(c["radius"]))
def test_value_and_gradient_match_a_pytorch_autograd_reference(case):
    generator = torch.Generator().manual_seed(7)
    b, c, h, w = case["shape"]
    prev = sprite_frames(generator, b, c, h, w, 0)
    pred = sprite_frames(generator, b, c, h, w, 2).requires_grad_(True)
    mask = None
    if case.get("masked"):
        mask = torch.randint(0, 65, (h, w), generator=generator).float() / 64.0
    options = dict(kappa=case.get("kappa", 1.0), lam=case.get("lam", 0.01),
                   reduction=case.get("reduction", "mean"), threshold=case.get("threshold", 0.05),
                   central=case.get("central", False))
    sigma = case.get("sigma")
    expect, emerge, vanish = reference_loss(pred, prev, case["radius"], sigma=sigma, mask=mask,
                                            **options)
    (expect_grad,) = torch.autograd.grad(expect, pred)

    pred2 = pred.detach().clone().requires_grad_(True)
    got = lol.torch.locality_loss(
        pred2, prev, torch.tensor(case["radius"], dtype=torch.int32),
        sigma=None if sigma is None else torch.tensor(sigma), mask=mask,
        cone_sharpness=options["kappa"], lam=options["lam"], reduction=options["reduction"],
        edge_threshold=options["threshold"],
        gradient_operator="central" if options["central"] else "sobel")
    assert got.dim() == 0 and got.dtype == torch.float32 and got.requires_grad
    got.backward()
    assert float(got) == pytest.approx(float(expect), rel=1e-5, abs=1e-12)
    scale = float(expect_grad.abs().max())
    assert scale > 0
    assert torch.allclose(pred2.grad, expect_grad, rtol=0, atol=1e-5 * scale)

    # The numpy entry point gives the same numbers, and the per-sample terms.
    value, e, v, g = lol.loss(pred.detach().numpy(), prev.numpy(), np.array(case["radius"]),
                              sigma=sigma, mask=None if mask is None else mask.numpy(),
                              cone_sharpness=options["kappa"], lam=options["lam"],
                              reduction=options["reduction"], edge_threshold=options["threshold"],
                              gradient_operator="central" if options["central"] else "sobel")
    assert type(value) is float and value == float(got)
    np.testing.assert_allclose(e, emerge, rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(v, vanish, rtol=1e-5, atol=1e-9)
    np.testing.assert_array_equal(g, pred2.grad.numpy())


def test_incoming_gradient_scales_and_int_radius_and_nhwc():
    generator = torch.Generator().manual_seed(3)
    prev = sprite_frames(generator, 2, 3, 12, 12, 0)
    pred = sprite_frames(generator, 2, 3, 12, 12, 1).requires_grad_(True)
    (3.0 * lol.torch.locality_loss(pred, prev, 1)).backward()
    once = pred.grad.clone()
    pred.grad = None
    lol.torch.locality_loss(pred, prev, torch.tensor([1, 1])).backward()
    assert torch.allclose(once, 3.0 * pred.grad)
    # Channels-last tensors: the same value through layout="nhwc", and non-contiguous inputs.
    nhwc_pred = pred.detach().permute(0, 2, 3, 1)  # a non-contiguous view
    value = lol.torch.locality_loss(nhwc_pred, prev.permute(0, 2, 3, 1), 1, layout="nhwc")
    assert float(value) == float(lol.torch.locality_loss(pred.detach(), prev, 1))


def test_non_contiguous_views_give_the_contiguous_copies_value_and_gradient():
    # The library reads each tensor through its address: a view whose memory is not its
    # (B, C, H, W) order must be copied first, pred, prev and mask alike.
    generator = torch.Generator().manual_seed(5)
    prev = sprite_frames(generator, 2, 3, 12, 10, 0)
    pred = sprite_frames(generator, 2, 3, 12, 10, 1)
    mask = torch.rand(12, 10, generator=generator)
    leaf = pred.transpose(2, 3).contiguous().requires_grad_(True)
    expect = lol.torch.locality_loss(leaf, prev.transpose(2, 3).contiguous(), 2,
                                     mask=mask.t().contiguous())
    expect.backward()
    viewed_leaf = pred.clone().requires_grad_(True)
    view = viewed_leaf.transpose(2, 3)
    mask_view = mask.t()
    assert not view.is_contiguous() and not mask_view.is_contiguous()
    got = lol.torch.locality_loss(view, prev.transpose(2, 3), 2, mask=mask_view)
    got.backward()
    assert float(expect) > 0 and float(got) == float(expect)
    assert torch.equal(viewed_leaf.grad.transpose(2, 3), leaf.grad)


def test_unit_incoming_gradient_is_the_saved_one_and_survives_retain_graph():
    # With an incoming gradient of exactly 1, backward hands autograd the library's gradient
    # itself: accumulating into pred.grad must not change what a second backward returns.
    generator = torch.Generator().manual_seed(4)
    prev = sprite_frames(generator, 2, 3, 12, 12, 0)
    pred = sprite_frames(generator, 2, 3, 12, 12, 1).requires_grad_(True)
    loss = lol.torch.locality_loss(pred, prev, 1)
    loss.backward(retain_graph=True)
    once = pred.grad.clone()
    assert once.abs().max() > 0
    loss.backward(retain_graph=True)
    loss.backward()
    assert torch.equal(pred.grad, once + once + once)
    (expect,) = torch.autograd.grad(lol.torch.locality_loss(pred, prev, 1), pred)
    assert torch.equal(expect, once)


def test_a_tiny_conv_model_reduces_the_loss():
    torch.manual_seed(0)
    generator = torch.Generator().manual_seed(1)
    prev = sprite_frames(generator, 4, 3, 16, 16, 0)
    noise = torch.randn(4, 3, 16, 16, generator=generator)
    model = torch.nn.Sequential(torch.nn.Conv2d(6, 16, 3, padding=1), torch.nn.SiLU(),
                                torch.nn.Conv2d(16, 3, 3, padding=1))
    optimizer = torch.optim.Adam(model.parameters(), lr=3e-3)
    losses = []
    for _ in range(40):
        pred = torch.tanh(model(torch.cat([prev, noise], dim=1)))
        loss = lol.torch.locality_loss(pred, prev, 1, lam=1.0, reduction="sum")
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        losses.append(float(loss))
    assert losses[-1] < 0.7 * losses[0], losses


def test_bad_inputs_raise_errors_that_name_the_argument():
    prev = torch.zeros(2, 3, 8, 8)
    pred = torch.zeros(2, 3, 8, 8, requires_grad=True)
    with pytest.raises(TypeError, match="pred must be float32"):
        lol.torch.locality_loss(pred.double(), prev, 1)
    with pytest.raises(TypeError, match="prev must be a torch.Tensor"):
        lol.torch.locality_loss(pred, prev.numpy(), 1)
    with pytest.raises(ValueError, match="pred must have 4 dimensions"):
        lol.torch.locality_loss(pred[0], prev[0], 1)
    with pytest.raises(ValueError, match=r"radius must have shape \(2,\)"):
        lol.torch.locality_loss(pred, prev, torch.tensor([1, 2, 3]))
    with pytest.raises(TypeError, match="radius must hold integers"):
        lol.torch.locality_loss(pred, prev, torch.tensor([1.5, 2.0]))
    with pytest.raises(ValueError, match=r"mask must have shape \(H, W\) = \(8, 8\)"):
        lol.torch.locality_loss(pred, prev, 1, mask=torch.ones(8, 9))
    with pytest.raises(TypeError, match="unknown option 'kappa'"):
        lol.torch.locality_loss(pred, prev, 1, kappa=0.5)
    with pytest.raises(ValueError, match="reduction must be 'mean' or 'sum'"):
        lol.torch.locality_loss(pred, prev, 1, reduction="max")
    with pytest.raises(lol.LolError, match="cone_sharpness = 2") as info:
        lol.torch.locality_loss(pred, prev, 1, cone_sharpness=2.0)
    assert info.value.status == 1
    with pytest.raises(lol.LolError, match=r"radius\[1\] = -1"):
        lol.torch.locality_loss(pred, prev, torch.tensor([1, -1]))
    nan = prev.clone()
    nan[1, 2, 3, 4] = float("nan")
    with pytest.raises(lol.LolError, match="prev"):
        lol.torch.locality_loss(pred, nan, 1)
    huge = pred.detach().clone()
    huge[0, 1, 2, 3] = 1e38  # finite, but its Sobel sums overflow float: refused, not NaN
    with pytest.raises(lol.LolError, match=r"pred\[83\] = 9.99999968e\+37: frames must lie within"):
        lol.torch.locality_loss(huge.requires_grad_(), prev, 1)


def test_integers_that_do_not_fit_their_c_field_are_refused_not_wrapped():
    pred = torch.zeros(1, 1, 8, 8)
    prev = torch.zeros(1, 1, 8, 8)
    a = np.zeros((1, 1, 3, 3), np.float32)
    # ctypes and numpy would turn 2**32 + 1 into 1 and -2**32 + 1 into 1 without a word.
    with pytest.raises(ValueError, match=r"radius = 4294967297 does not fit in int32"):
        lol.torch.locality_loss(pred, prev, 2**32 + 1)
    with pytest.raises(ValueError, match=r"radius = 2147483648 does not fit in int32"):
        lol.loss(pred.numpy(), prev.numpy(), 2**31)
    with pytest.raises(ValueError, match=r"radius = -4294967295 does not fit in int32"):
        lol.dilate(a, -2**32 + 1)
    with pytest.raises(ValueError, match=r"num_threads = -4294967295 does not fit"):
        lol.torch.locality_loss(pred, prev, 1, num_threads=-2**32 + 1)
    with pytest.raises(ValueError, match=r"max_radius = 4294967296 does not fit"):
        lol.torch.light_cone_radius(prev, prev, max_radius=2**32)
    with pytest.raises(ValueError, match=r"reference_radius = 4294967299 does not fit"):
        lol.MaskEstimator(8, 8, reference_radius=2**32 + 3)
    with pytest.raises(ValueError, match=r"min_count = 18446744073709551621 does not fit in int64"):
        lol.MaskEstimator(8, 8, min_count=2**64 + 5)
    with pytest.raises(TypeError, match="height must be an int"):
        lol.MaskEstimator(8.9, 8)
    histogram = lol.RadiusHistogram()
    with pytest.raises(TypeError, match="radii must hold integers"):
        histogram.add([1.7, 2.9])
    with pytest.raises(ValueError, match="radii entries must fit in int32"):
        histogram.add(np.array([2**32 + 5]))
    assert histogram.total == 0
    histogram.add(np.array([3, 5], np.int64))
    histogram.add([])
    assert histogram.total == 2 and histogram.quantile(1.0) == 5


def test_a_channels_last_tensor_is_not_read_as_nhwc():
    torch.manual_seed(0)
    pred = torch.rand(2, 3, 12, 12) * 2 - 1
    prev = torch.rand(2, 3, 12, 12) * 2 - 1
    expected = lol.torch.locality_loss(pred, prev, 2, lam=1.0)
    cl_pred = pred.to(memory_format=torch.channels_last)
    cl_prev = prev.to(memory_format=torch.channels_last)
    with pytest.raises(ValueError, match="pred is a channels_last tensor"):
        lol.torch.locality_loss(cl_pred, cl_prev, 2, layout="nhwc", lam=1.0)
    with pytest.raises(ValueError, match="prev is a channels_last tensor"):
        lol.torch.light_cone_radius(cl_prev, cl_prev, layout="nhwc")
    # With the default layout it is the same loss and gradient, bit for bit (read as NHWC without
    # a copy; the gradient is channels_last too).
    leaf = pred.clone().requires_grad_(True)
    lol.torch.locality_loss(leaf, prev, 2, lam=1.0).backward()
    cl_leaf = cl_pred.clone().requires_grad_(True)
    value = lol.torch.locality_loss(cl_leaf, cl_prev, 2, lam=1.0)
    assert value.item() == expected.item()
    value.backward()
    assert cl_leaf.grad.is_contiguous(memory_format=torch.channels_last)
    assert torch.equal(cl_leaf.grad, leaf.grad)
    # One channels_last, one not: the copy, the same numbers.
    mixed = pred.clone().requires_grad_(True)
    lol.torch.locality_loss(mixed, cl_prev, 2, lam=1.0).backward()
    assert torch.equal(mixed.grad, leaf.grad)
    # A tensor really shaped (B, H, W, C) is what layout="nhwc" reads.
    nhwc = lol.torch.locality_loss(pred.permute(0, 2, 3, 1).contiguous(),
                                   prev.permute(0, 2, 3, 1).contiguous(), 2, layout="nhwc",
                                   lam=1.0)
    assert nhwc.item() == expected.item()


def test_estimators_from_python():
    generator = torch.Generator().manual_seed(5)
    prev = sprite_frames(generator, 6, 3, 20, 20, 0)
    nxt = torch.roll(prev, shifts=2, dims=3)
    r = lol.torch.light_cone_radius(prev, nxt)
    assert r.dtype == torch.int32 and r.shape == (6,)
    assert r.max() <= 20

    estimator = lol.torch.MaskEstimator(20, 20)
    estimator.add(prev.numpy(), nxt.numpy())
    shard = lol.MaskEstimator(20, 20)
    shard.add(nxt.numpy(), prev.numpy())
    estimator.merge(shard)
    data = estimator.save()
    loaded = lol.MaskEstimator.load(data)
    assert loaded.save() == data
    mask, reference = loaded.finalize()
    assert mask.shape == (20, 20) and mask.dtype == np.float32
    np.testing.assert_array_equal(mask, estimator.finalize()[0])
    with pytest.raises(lol.LolError, match="checksum"):
        lol.MaskEstimator.load(data[:-9] + bytes([data[-9] ^ 1]) + data[-8:])

    histogram = lol.RadiusHistogram()
    histogram.add(np.array([1, 2, 2, 3, 9]))
    assert histogram.total == 5
    assert histogram.quantile(0.5) == 2
    assert histogram.quantile(1.0) == 9


def test_library_is_found_and_reports_itself():
    assert lol.version().count(".") == 2
    assert lol.simd_target() in ("scalar", "sse2", "avx2", "avx512")


def test_radius_fast_path_keeps_every_check():
    """light_cone_radius reads contiguous float32 tensors in place and reuses its option structs:
    the same radii as the NumPy entry point for every kind of tensor, and the same errors."""
    generator = torch.Generator().manual_seed(8)
    prev = sprite_frames(generator, 4, 3, 24, 20, 0)
    nxt = sprite_frames(generator, 4, 3, 24, 20, 2)
    mask = torch.rand((24, 20), generator=generator)
    expect = lol.light_cone_radius(prev.numpy(), nxt.numpy(), mask=mask.numpy(), quantile=0.9)
    for p, n, m in ((prev, nxt, mask),
                    (prev.requires_grad_(True), nxt, mask),  # read in place, no graph
                    (prev.detach().transpose(2, 3).contiguous().transpose(2, 3), nxt, mask.t().t()),
                    (prev.detach()[:, :, :, :], nxt.detach().clone(), mask.clone())):
        got = lol.torch.light_cone_radius(p, n, mask=m, quantile=0.9)
        assert got.dtype == torch.int32 and got.shape == (4,)
        np.testing.assert_array_equal(got.numpy(), expect)
    prev = prev.detach()
    # A non-contiguous view is copied, not misread.
    wide = torch.cat([prev, prev], dim=3)[:, :, :, ::2]
    np.testing.assert_array_equal(lol.torch.light_cone_radius(wide, nxt).numpy(),
                                  lol.light_cone_radius(wide.contiguous().numpy(), nxt.numpy()))
    nhwc = prev.permute(0, 2, 3, 1)
    np.testing.assert_array_equal(
        lol.torch.light_cone_radius(nhwc, nxt.permute(0, 2, 3, 1), layout="nhwc").numpy(),
        lol.light_cone_radius(prev.numpy(), nxt.numpy()))
    # The errors, also right after the same call succeeded with valid values (cached structs).
    lol.torch.light_cone_radius(prev, nxt, num_threads=1, edge_threshold=0.1)
    with pytest.raises(TypeError, match="num_threads must be an int"):
        lol.torch.light_cone_radius(prev, nxt, num_threads=True)
    with pytest.raises(TypeError, match="num_threads must be an int"):
        lol.torch.light_cone_radius(prev, nxt, num_threads=1.0)
    with pytest.raises(TypeError, match="unknown option 'nope'"):
        lol.torch.light_cone_radius(prev, nxt, nope=1)
    with pytest.raises(TypeError, match="must be a number"):
        lol.torch.light_cone_radius(prev, nxt, edge_threshold=[0.1])
    with pytest.raises(lol.LolError, match="quantile"):
        lol.torch.light_cone_radius(prev, nxt, quantile=0.0)
    lol.torch.light_cone_radius(prev, nxt, quantile=1.0)
    with pytest.raises(lol.LolError, match="quantile"):
        lol.torch.light_cone_radius(prev, nxt, quantile=float("nan"))
    with pytest.raises(TypeError, match="prev must be float32"):
        lol.torch.light_cone_radius(prev.double(), nxt)
    with pytest.raises(TypeError, match="next must be a torch.Tensor"):
        lol.torch.light_cone_radius(prev, nxt.numpy())
    with pytest.raises(ValueError, match="prev must have 4 dimensions"):
        lol.torch.light_cone_radius(prev[0], nxt)
    with pytest.raises(ValueError, match=r"next must have prev's shape \(4, 3, 24, 20\), not "
                                         r"\(4, 3, 24, 19\)"):
        lol.torch.light_cone_radius(prev, nxt[..., 1:])
    with pytest.raises(ValueError, match=r"mask must have shape \(H, W\) = \(24, 20\), not "
                                         r"\(20, 24\)"):
        lol.torch.light_cone_radius(prev, nxt, mask=mask.t())
    with pytest.raises(ValueError, match="layout must be"):
        lol.torch.light_cone_radius(prev, nxt, layout="chwn")
    with pytest.raises(lol.LolError, match="mask"):
        lol.torch.light_cone_radius(prev, nxt, mask=mask + 1.0)
    nan = prev.clone()
    nan[1, 2, 3, 4] = float("nan")
    with pytest.raises(lol.LolError, match=r"prev\[") as info:
        lol.torch.light_cone_radius(nan, nxt)
    assert info.value.status == 3
    assert lol.torch.light_cone_radius(nan, nxt, check_finite=False).shape == (4,)
