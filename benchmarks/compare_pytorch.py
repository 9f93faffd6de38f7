"""Side by side, in one process: the locality loss with its gradient in PyTorch (CPU, autograd)
and in lol (through the Python binding), and the machine's streaming bound (c = a + b over the
same bytes). Prints a Markdown table of medians and ratios.

    PYTHONPATH=bindings/python LOL_LIBRARY=build/release/liblol.so \
        python3 benchmarks/compare_pytorch.py [--repeats N]

Two PyTorch versions of DESIGN.md's formula, both what a DIAMOND user would write:
  careful: separable Sobel by slicing, separable max_pool2d;
  literal: conv2d with the 3x3 kernels, one square max_pool2d.
Both are checked against lol's value first.
"""

import argparse
import os

import numpy as np
import torch
import torch.nn.functional as F

import lol
import lol.torch
from timing import interleaved_medians_ms, median_ms


def edges_careful(x, t=0.05, full=8.0):
    xp = F.pad(x, (1, 1, 1, 1), mode="replicate")
    s = xp[:, :, :-2, :] + 2 * xp[:, :, 1:-1, :] + xp[:, :, 2:, :]
    d = xp[:, :, 2:, :] - xp[:, :, :-2, :]
    gx = s[..., 2:] - s[..., :-2]
    gy = d[..., :-2] + 2 * d[..., 1:-1] + d[..., 2:]
    g2 = gx * gx + gy * gy
    positive = g2 > 0
    u = torch.sqrt(torch.where(positive, g2, torch.ones_like(g2))) * positive / full
    return torch.clamp((u - t) / (1 - t), 0, 1)


def dilate_careful(a, r):
    if r == 0:
        return a
    a = F.max_pool2d(a, (1, 2 * r + 1), stride=1, padding=(0, r))
    return F.max_pool2d(a, (2 * r + 1, 1), stride=1, padding=(r, 0))


_SOBEL_X = torch.tensor([[-1.0, 0, 1], [-2, 0, 2], [-1, 0, 1]]).view(1, 1, 3, 3)
_SOBEL_Y = _SOBEL_X.transpose(2, 3).contiguous()


def edges_literal(x, t=0.05, full=8.0):
    b, c, h, w = x.shape
    xp = F.pad(x.reshape(b * c, 1, h, w), (1, 1, 1, 1), mode="replicate")
    gx = F.conv2d(xp, _SOBEL_X)
    gy = F.conv2d(xp, _SOBEL_Y)
    g2 = gx * gx + gy * gy
    positive = g2 > 0
    u = torch.sqrt(torch.where(positive, g2, torch.ones_like(g2))) * positive / full
    return torch.clamp((u - t) / (1 - t), 0, 1).reshape(b, c, h, w)


def dilate_literal(a, r):
    return a if r == 0 else F.max_pool2d(a, 2 * r + 1, stride=1, padding=r)


def torch_loss(pred, prev, r, edges, dilate, lam=0.01):
    b, c, h, w = pred.shape
    e_pred, e_prev = edges(pred), edges(prev)
    emerge = (e_pred * (1 - torch.clamp(dilate(e_prev, r), max=1))).sum(dim=(1, 2, 3))
    vanish = (e_prev * (1 - torch.clamp(dilate(e_pred, r), max=1))).sum(dim=(1, 2, 3))
    return lam / b * ((emerge + vanish) / (c * h * w)).sum()


def frames(shape, shift, seed):
    g = torch.Generator().manual_seed(seed)
    b, c, h, w = shape
    x = torch.full(shape, -1.0)
    for k in range(b):
        for _ in range(6):
            top, left = [int(v) for v in torch.randint(0, h - 12, (2,), generator=g)]
            size = int(torch.randint(3, 12, (1,), generator=g))
            x[k, :, top:top + size, left + shift:left + shift + size] = torch.rand(
                c, 1, 1, generator=g) * 2 - 1
    return (x + 0.02 * torch.randn(shape, generator=g)).clamp(-1, 1)


def compare_radius(repeats):
    """The exact radius of one (1, 3, S, S) transition: E in PyTorch (careful), then per channel
    OpenCV's chessboard distance transform (DIST_C) from supp E(prev) and its maximum over
    supp E(next) -- what a PyTorch user would assemble -- against lol.light_cone_radius."""
    import cv2
    cv2.setNumThreads(1)
    torch.set_num_threads(1)
    rows = []
    for size in (64, 256):
        prev = frames((1, 3, size, size), 0, 5)
        nxt = frames((1, 3, size, size), 2, 5)

        def torch_opencv():
            with torch.no_grad():
                e_prev, e_next = edges_careful(prev), edges_careful(nxt)
            radius = 0
            for c in range(3):
                source = (e_prev[0, c] <= 0).numpy().astype(np.uint8)  # 0 on edge pixels
                distance = cv2.distanceTransform(source, cv2.DIST_C, 3)
                targets = (e_next[0, c] > 0).numpy()
                if targets.any():
                    radius = max(radius, int(distance[targets].max()))
            return radius

        def lol_radius():
            return int(lol.torch.light_cone_radius(prev, nxt, num_threads=1)[0])

        assert torch_opencv() == lol_radius(), (torch_opencv(), lol_radius())
        rows.append((size, median_ms(torch_opencv, repeats), median_ms(lol_radius, repeats)))
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--json", help="also write the rows to this JSON file")
    args = parser.parse_args()
    shape = (32, 3, 64, 64)
    # A trainer's every step brings new frames, just written by the model and the data loader.
    # lol's scatter of the vanish seeds once branched on them, and the CPU learnt those branches
    # when one batch came again and again (benchmarks/performance_notes.md): so before each call
    # (untimed) the next of eight batches is copied into the inputs, in cache but new to the
    # branch predictor. Timed on one batch repeated too, in the same rounds (the table's last
    # column), as earlier stops timed it.
    batches = [(frames(shape, 2, seed), frames(shape, 0, seed)) for seed in range(1, 9)]
    pred0, prev = batches[0]
    pred_in, prev_in = pred0.clone(), prev.clone()
    rows = []
    for threads in (1, 2):
        torch.set_num_threads(threads)
        # The streaming bound: read pred and prev, write the gradient (3 x 1.57 MB).
        a, b2, c = prev.numpy().copy(), pred0.numpy().copy(), np.empty_like(prev.numpy())
        stream = median_ms(lambda: np.add(a, b2, out=c), args.repeats * 4)
        for r in (1, 2, 4, 8):
            # Each call's prediction is a fresh leaf on its input's storage (detach, no copy): what
            # is timed is the loss's forward and backward. The harness of earlier stops cloned
            # pred0 instead, 1.57 MB copied inside the timed call; lol is also timed that way,
            # in the same rounds, for comparison with those figures.
            def new_frames(body):
                calls = iter(range(10**9))

                def go():
                    body(pred_in.detach().requires_grad_(True), prev_in)

                def setup():
                    pred, prev_frames = batches[next(calls) % len(batches)]
                    pred_in.copy_(pred)
                    prev_in.copy_(prev_frames)
                go.setup = setup
                return go

            def lol_loss(p, prev_frames):
                lol.torch.locality_loss(p, prev_frames, r, num_threads=threads).backward()

            def run_lol_repeated():
                lol_loss(pred0.detach().requires_grad_(True), prev)

            def run_lol_cloned():
                lol_loss(pred0.clone().requires_grad_(True), prev)

            def run_torch(edges, dilate):
                return new_frames(lambda p, prev_frames: torch_loss(
                    p, prev_frames, r, edges, dilate).backward())

            # Same numbers first.
            expect = float(lol.torch.locality_loss(pred0, prev, r))
            for edges, dilate in ((edges_careful, dilate_careful), (edges_literal, dilate_literal)):
                got = float(torch_loss(pred0, prev, r, edges, dilate))
                assert abs(got - expect) <= 1e-5 * abs(expect), (got, expect)
            t_lol, t_careful, t_cloned, t_repeated = interleaved_medians_ms(
                [new_frames(lol_loss), run_torch(edges_careful, dilate_careful), run_lol_cloned,
                 run_lol_repeated], args.repeats)
            t_literal = median_ms(run_torch(edges_literal, dilate_literal), max(3, args.repeats // 3))
            rows.append((threads, r, t_careful, t_literal, t_lol, stream, t_cloned, t_repeated))
    radius_rows = compare_radius(args.repeats * 5)
    print("| threads | r | PyTorch careful (ms) | PyTorch literal (ms) | lol (ms) | careful / lol | "
          "literal / lol | streaming bound (ms) | lol / bound | lol with pred.clone() (ms) | "
          "lol, one batch repeated (ms) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for threads, r, careful, literal, mine, stream, cloned, repeated in rows:
        print(f"| {threads} | {r} | {careful:.2f} | {literal:.2f} | {mine:.3f} | "
              f"{careful / mine:.1f}x | {literal / mine:.1f}x | {stream:.3f} | "
              f"{mine / stream:.1f}x | {cloned:.3f} | {repeated:.3f} |")
    print(f"\nbatch {shape}, loss value and gradient, medians of {args.repeats} runs (lol, the "
          f"careful version, lol after a clone of pred and lol on one batch repeated interleaved, "
          f"each timed on its second call in a row; before each call of lol and of the careful "
          f"version, the next of eight batches copied into their inputs, untimed; the last two "
          f"columns batch 0 every time; the leaf "
          f"made by detach, the clone's copy of 1.57 MB in its column only, the way earlier "
          f"stops timed it); lol {lol.version()} "
          f"({lol.simd_target()}), torch {torch.__version__}, OMP_WAIT_POLICY="
          f"{os.environ.get('OMP_WAIT_POLICY', '(unset)')}")
    print("\n| transition | PyTorch edges + OpenCV distance transform (ms) | lol.light_cone_radius "
          "(ms) | ratio |\n|---|---|---|---|")
    for size, t_cv, t_lol in radius_rows:
        print(f"| (1, 3, {size}, {size}) | {t_cv:.3f} | {t_lol:.3f} | {t_cv / t_lol:.1f}x |")
    print("\nthe radius on one thread (torch.set_num_threads(1), cv2.setNumThreads(1)), edges "
          "included, checked equal first")
    if args.json:
        import json
        with open(args.json, "w") as f:
            json.dump({"loss": [dict(threads=t, r=r, careful_ms=c, literal_ms=l, lol_ms=m,
                                     stream_ms=s, lol_cloned_ms=k, lol_repeated_ms=q)
                                for t, r, c, l, m, s, k, q in rows],
                       "radius": [dict(size=z, torch_opencv_ms=a, lol_ms=b)
                                  for z, a, b in radius_rows]}, f, indent=1)


if __name__ == "__main__":
    main()
