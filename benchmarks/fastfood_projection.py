"""
Would a Walsh-Hadamard (Fastfood) projection pay off once compiled (issue "fast by default")? One thread, one new
720-beam scan at the default D: the projection step of the default decision (the permuted pivots' one product,
``(kappa, C) @ (C, D / kappa)`` in numpy's BLAS, after the compiled pivot weights) against a compiled Fastfood
projection of the same scan to the same D (Le, Sarlos & Smola 2013: ``S H G Pi H B x`` per block of ``d = 1024``
components, the scan zero-padded to ``d``, ``D / d`` blocks; two in-place fast Walsh-Hadamard transforms per block),
both on the same scans, alternating rounds, best round each. It measures the step only: a Fastfood encoder would be
a different encoding (an RFF kernel, not the paper's circular pivots), whose quality is a separate question.

    python -m benchmarks.fastfood_projection [--repeats 2000]
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy loads its BLAS

import argparse  # noqa: E402
import math  # noqa: E402

import numpy as np  # noqa: E402

from benchmarks.common import lidar_env, save_result  # noqa: E402
from benchmarks.latency import best_of_alternating_rounds, recorded_scans  # noqa: E402
from sb3_hdc import HDCQ  # noqa: E402
from sb3_hdc.compiled import available, compiled  # noqa: E402
from sb3_hdc.deploy import kernels  # noqa: E402
from sb3_hdc.encoders.registry import numpy_encoder  # noqa: E402

BLOCK = 1024  # the smallest power of two that holds a 720-beam scan


def _fastfood(scan: np.ndarray, signs: np.ndarray, permutation: np.ndarray, gaussian: np.ndarray, scale: np.ndarray,
              work: np.ndarray, out: np.ndarray) -> None:  # fmt: skip
    """``out[b * d : (b + 1) * d] = S_b H G_b Pi_b H B_b x`` for each block ``b`` (``H`` unnormalised)."""
    d = work.shape[1]
    for block in range(signs.shape[0]):
        row = work[0]
        for i in range(d):
            row[i] = signs[block, i] * scan[i] if i < scan.shape[0] else 0.0
        for _ in range(2):
            half = 1
            while half < d:  # the fast Walsh-Hadamard transform, in place
                for start in range(0, d, 2 * half):
                    for i in range(start, start + half):
                        a, b = row[i], row[i + half]
                        row[i], row[i + half] = a + b, a - b
                half *= 2
            if _ == 0:
                shuffled = work[1]
                for i in range(d):
                    shuffled[i] = row[permutation[block, i]] * gaussian[block, i]
                row[:] = shuffled
        for i in range(d):
            out[block * d + i] = row[i] * scale[block, i]


def measure(repeats: int = 2000) -> dict:
    if not available():
        raise RuntimeError("this measurement compiles its Fastfood kernel with numba: pip install sb3-hdc[fast]")
    env = lidar_env()
    _, scans = recorded_scans(env)
    twin = numpy_encoder(HDCQ("HDCPolicy", env, seed=0).policy.encoder)
    arrays, per_block = twin.kernel_arrays(), np.zeros((twin.kappa, twin.n_pivots), dtype=np.float32)
    n_blocks = math.ceil(twin.dim / BLOCK)
    rng = np.random.default_rng(0)
    signs = rng.choice([-1.0, 1.0], (n_blocks, BLOCK)).astype(np.float32)
    permutation = np.stack([rng.permutation(BLOCK) for _ in range(n_blocks)])
    gaussian = rng.standard_normal((n_blocks, BLOCK)).astype(np.float32)
    scale = rng.standard_normal((n_blocks, BLOCK)).astype(np.float32)
    work, out = np.zeros((2, BLOCK), dtype=np.float32), np.zeros(n_blocks * BLOCK, dtype=np.float32)
    fastfood = compiled(_fastfood)
    stream = iter(scans * 1_000_000)

    def pivots_product() -> object:  # the default decision's projection step, as the actor runs it
        kernels.scan_weights(next(stream), *arrays, per_block)
        return twin.project_blocks(per_block)

    def pivot_weights() -> object:  # the compiled step before it, timed alone to take it out
        return kernels.scan_weights(next(stream), *arrays, per_block)

    def fastfood_projection() -> object:
        fastfood(next(stream), signs, permutation, gaussian, scale, work, out)
        return out

    wall, cpu = best_of_alternating_rounds(
        {"pivots": pivots_product, "weights": pivot_weights, "fastfood": fastfood_projection}, repeats
    )
    product = wall["pivots"] - wall["weights"]
    return {
        "dim": twin.dim,
        "fastfood_dim": n_blocks * BLOCK,
        "pivot_weights_and_product_us": wall["pivots"] * 1e6,
        "pivot_product_us": product * 1e6,
        "fastfood_us": wall["fastfood"] * 1e6,
        "fastfood_over_product": wall["fastfood"] / product,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=2000)
    args = parser.parse_args()
    result = measure(args.repeats)
    print(f"projection of one 720-beam scan to D={result['dim']}, one thread (best of alternating rounds)")
    print(f"  permuted pivots, weights + BLAS product: {result['pivot_weights_and_product_us']:6.1f} us")
    print(f"    of which the product:                  {result['pivot_product_us']:6.1f} us")
    print(f"  compiled Fastfood (D={result['fastfood_dim']}):          {result['fastfood_us']:6.1f} us")
    pays = "pays off" if result["fastfood_over_product"] < 1 else "does not pay off"
    print(f"  Fastfood / pivots' product = {result['fastfood_over_product']:.2f}x: {pays} at this D")
    print(f"  written to {save_result('fastfood_projection', result)}")


if __name__ == "__main__":
    main()
