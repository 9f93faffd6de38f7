"""lol for PyTorch: the locality loss as a differentiable function of the prediction.

    import lol.torch
    L = lol.torch.locality_loss(pred, prev, radius, sigma=sigma, mask=mask)   # 0-dim tensor
    (edm_loss + L).backward()                                                 # dL/dpred flows

Inputs are float32 CPU tensors shaped (B, C, H, W), or (B, H, W, C) with ``layout="nhwc"``;
non-contiguous ones are made contiguous. A ``torch.channels_last`` tensor keeps its (B, C, H, W)
shape: pass it with the default layout (``layout="nhwc"`` refuses it). When pred and prev are
both channels_last, the library reads their memory as NHWC without a copy, and the gradient is
channels_last too (the same values, bit for bit). ``radius`` is an int or a per-sample integer
tensor, ``sigma`` a float or a per-sample tensor (the noise level of each sample, for the gate),
``mask`` an (H, W) tensor in [0, 1]. Options are DESIGN.md's names (``lam`` for lambda). The
library computes the value and the gradient in one call; backward returns that gradient times the
incoming one.

With PyTorch on several threads, start Python with OMP_WAIT_POLICY=PASSIVE: PyTorch's OpenMP
threads otherwise spin after each of its operations on the cores lol's threads need
(docs/loss.md).
"""

import numpy as np
import torch

import lol as _lol

__all__ = ["locality_loss", "light_cone_radius", "MaskEstimator", "RadiusHistogram"]

MaskEstimator = _lol.MaskEstimator
RadiusHistogram = _lol.RadiusHistogram


def _frames(tensor, name, ndim=4):
    if not isinstance(tensor, torch.Tensor):
        raise TypeError(f"{name} must be a torch.Tensor, not {type(tensor).__name__}")
    if tensor.dtype != torch.float32:
        raise TypeError(f"{name} must be float32, not {tensor.dtype}")
    if tensor.device.type != "cpu":
        raise TypeError(f"{name} must be on the CPU, not {tensor.device} (lol runs on the CPU; "
                        f"move it with .cpu())")
    if tensor.dim() != ndim:
        raise ValueError(f"{name} must have {ndim} dimensions, not {tensor.dim()} (shape "
                         f"{tuple(tensor.shape)})")
    return tensor.detach().contiguous().numpy()


def _per_sample(value, name):
    if isinstance(value, torch.Tensor):
        if value.device.type != "cpu":
            raise TypeError(f"{name} must be on the CPU, not {value.device}")
        return value.detach().contiguous().numpy()
    return value


def _channels_last(tensor):
    """A 4-d tensor whose memory is NHWC but not NCHW (a torch.channels_last one)."""
    return (isinstance(tensor, torch.Tensor) and tensor.dim() == 4 and not tensor.is_contiguous()
            and tensor.is_contiguous(memory_format=torch.channels_last))


def _refuse_channels_last_as_nhwc(tensor, name, layout):
    """layout="nhwc" reads the dimensions as (B, H, W, C): a channels_last tensor, whose shape is
    still (B, C, H, W), would be read as the wrong planes without any error."""
    if layout == "nhwc" and _channels_last(tensor):
        raise ValueError(f"{name} is a channels_last tensor of shape {tuple(tensor.shape)}, which "
                         f"is (B, C, H, W); layout='nhwc' means a tensor shaped (B, H, W, C): "
                         f"pass channels_last tensors with the default layout='nchw'")


class _LocalityLoss(torch.autograd.Function):
    @staticmethod
    def forward(ctx, pred, prev, radius, sigma, mask, layout, options):
        _refuse_channels_last_as_nhwc(pred, "pred", layout)
        _refuse_channels_last_as_nhwc(prev, "prev", layout)
        # Both channels_last: their (B, H, W, C) views are contiguous, read as NHWC, no copy.
        nhwc_views = layout == "nchw" and _channels_last(pred) and _channels_last(prev)
        if nhwc_views:
            pred_in, prev_in, layout = pred.permute(0, 2, 3, 1), prev.permute(0, 2, 3, 1), "nhwc"
        else:
            pred_in, prev_in = pred, prev
        p = _contiguous(pred_in, "pred")
        q = _contiguous(prev_in, "prev")
        m = None if mask is None else _contiguous(mask, "mask", ndim=2)
        # The library writes L straight into the 0-dim result: a PyTorch operation after the call
        # costs tens of microseconds, its code and data cold after the loss's passes.
        value = torch.empty((), dtype=torch.float32)
        _, _, grad = _lol._loss(
            tuple(p.shape), _address(p), tuple(q.shape), _address(q),
            None if m is None else tuple(m.shape), None if m is None else _address(m),
            _per_sample(radius, "radius"), None if sigma is None else _per_sample(sigma, "sigma"),
            layout, options, value.data_ptr(), _new_gradient if pred.requires_grad else None,
            False)
        if grad is not None:
            ctx.save_for_backward(grad.permute(0, 3, 1, 2) if nhwc_views else grad)
        ctx.has_grad = grad is not None
        return value

    @staticmethod
    def backward(ctx, grad_output):
        if not ctx.has_grad:
            return (None,) * 7
        (grad,) = ctx.saved_tensors
        # The usual upstream gradient is exactly 1 (L.backward(), or L added to the EDM loss):
        # grad * 1 is grad bit for bit, so the product (a pass over B x C x H x W) is skipped.
        if grad_output.numel() == 1 and grad_output.item() == 1:
            return grad, None, None, None, None, None, None
        return grad * grad_output, None, None, None, None, None, None


def locality_loss(pred, prev, radius, sigma=None, mask=None, layout="nchw", **options):
    """L as a 0-dim tensor, differentiable with respect to ``pred``."""
    if prev is not None and isinstance(prev, torch.Tensor) and prev.requires_grad:
        prev = prev.detach()  # data: the loss has no gradient with respect to it
    return _LocalityLoss.apply(pred, prev, radius, sigma, mask, layout, options)


def _contiguous(tensor, name, ndim=4):
    """_frames' checks, then the tensor itself when it is contiguous (else a contiguous copy):
    what the library reads through its address."""
    if not isinstance(tensor, torch.Tensor) or tensor.layout != torch.strided:
        return _frames(tensor, name, ndim)  # raises, or an ndarray for the general path
    if tensor.dtype != torch.float32 or tensor.device.type != "cpu" or tensor.dim() != ndim:
        return _frames(tensor, name, ndim)  # raises with the message
    return tensor if tensor.is_contiguous() else tensor.detach().contiguous()


def _address(array):
    return array.data_ptr() if isinstance(array, torch.Tensor) else array.ctypes.data


def _new_gradient(dims):
    out = torch.empty(dims, dtype=torch.float32)
    return out, out.data_ptr()


def _new_radii(batch):
    out = np.empty(batch, np.int32)  # with from_numpy, cheaper than torch.empty
    return torch.from_numpy(out), out.ctypes.data


def light_cone_radius(prev, next, mask=None, layout="nchw", quantile=1.0, mask_threshold=0.5,
                      symmetric=False, max_radius=-1, **options):
    """r_t per transition, as an int32 tensor of B entries."""
    _refuse_channels_last_as_nhwc(prev, "prev", layout)
    _refuse_channels_last_as_nhwc(next, "next", layout)
    p = _contiguous(prev, "prev")
    n = _contiguous(next, "next")
    m = None if mask is None else _contiguous(mask, "mask", ndim=2)
    return _lol._light_cone_radius(tuple(p.shape), _address(p), tuple(n.shape), _address(n),
                                   None if m is None else tuple(m.shape),
                                   None if m is None else _address(m), layout, _new_radii,
                                   quantile, mask_threshold, symmetric, max_radius, options)
