"""ONNX Runtime reference of `cargo xtask bench perception`: a GraspNet ONNX on a batch of nine
640x480 planes (the paper's rotation search: the frame under nine rotations), CPU, with 2 and
with 1 intra-op threads. Runs from the setup venv (.venv).

    python ort_perception.py MODEL.onnx [--runs 20]

Prints one JSON line per thread count: median ms per batch.
"""

import argparse
import json
import statistics
import time

import numpy as np
import onnxruntime as ort


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("model")
    ap.add_argument("--runs", type=int, default=20)
    args = ap.parse_args()
    x = np.random.default_rng(0).standard_normal((9, 3, 480, 640)).astype(np.float32)
    for threads in (2, 1):
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = threads
        opts.inter_op_num_threads = 1
        session = ort.InferenceSession(args.model, opts, providers=["CPUExecutionProvider"])
        session.run(None, {"image": x})
        times = []
        for _ in range(args.runs):
            t = time.perf_counter()
            session.run(None, {"image": x})
            times.append((time.perf_counter() - t) * 1e3)
        print(json.dumps({"what": f"onnxruntime {ort.__version__}, 9 planes, {threads} threads",
                          "median_ms": statistics.median(times)}))


if __name__ == "__main__":
    main()
