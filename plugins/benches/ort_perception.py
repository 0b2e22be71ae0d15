"""ONNX Runtime reference of `cargo xtask bench perception`: a GraspNet ONNX on a batch of nine
640x480 planes (the paper's rotation search: the frame under nine rotations), CPU, with 2 and
with 1 intra-op threads. Runs from the setup venv (.venv).

    python ort_perception.py MODEL.onnx [--runs 20]
    python ort_perception.py MODEL.onnx --serve

Prints one JSON line per thread count: median ms per batch. With --serve (2 threads): after
one warm-up batch prints "ready", then runs one batch per line read from stdin and prints its
ms, so that the Rust side can time each of its samples beside one of these, under the same
load (this machine is shared, and its speed drifts within seconds).
"""

import argparse
import json
import statistics
import sys
import time

import numpy as np
import onnxruntime as ort


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("model")
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--serve", action="store_true")
    args = ap.parse_args()
    x = np.random.default_rng(0).standard_normal((9, 3, 480, 640)).astype(np.float32)
    if args.serve:
        serve(session_of(args.model, 2), x)
        return
    for threads in (2, 1):
        session = session_of(args.model, threads)
        session.run(None, {"image": x})
        times = []
        for _ in range(args.runs):
            t = time.perf_counter()
            session.run(None, {"image": x})
            times.append((time.perf_counter() - t) * 1e3)
        print(json.dumps({"what": f"onnxruntime {ort.__version__}, 9 planes, {threads} threads",
                          "median_ms": statistics.median(times)}))


def session_of(model: str, threads: int) -> ort.InferenceSession:
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = threads
    opts.inter_op_num_threads = 1
    return ort.InferenceSession(model, opts, providers=["CPUExecutionProvider"])


def serve(session: ort.InferenceSession, x: np.ndarray) -> None:
    session.run(None, {"image": x})
    print("ready", flush=True)
    for _ in sys.stdin:
        t = time.perf_counter()
        session.run(None, {"image": x})
        print((time.perf_counter() - t) * 1e3, flush=True)


if __name__ == "__main__":
    main()
