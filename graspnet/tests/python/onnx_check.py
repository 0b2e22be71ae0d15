"""Checks an exported GraspNet with the reference ONNX tools.

onnx.checker must accept the model; ONNX Runtime runs it on the inputs given (raw little-endian
float32 files, [1, 3, H, W]) and writes its maps next to them (.ort.f32), for the Rust test to
compare with tract's.

    python onnx_check.py model.onnx input1.f32 H W [input2.f32 H W ...]
"""

import json
import sys

import numpy as np
import onnx
import onnxruntime as ort


def main() -> int:
    path, rest = sys.argv[1], sys.argv[2:]
    model = onnx.load(path)
    onnx.checker.check_model(model, full_check=True)
    meta = {p.key: p.value for p in model.metadata_props}
    opset = max(o.version for o in model.opset_import if o.domain in ("", "ai.onnx"))
    session = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
    outputs = []
    for i in range(0, len(rest), 3):
        raw, h, w = rest[i], int(rest[i + 1]), int(rest[i + 2])
        x = np.fromfile(raw, dtype="<f4").reshape(1, 3, h, w)
        (y,) = session.run(["activation"], {"image": x})
        y.astype("<f4").tofile(raw + ".ort.f32")
        outputs.append(list(y.shape))
    print(json.dumps({"opset": opset, "inputs": [i.name for i in model.graph.input],
                      "outputs": outputs, "metadata": meta}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
