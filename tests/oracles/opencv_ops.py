"""OpenCV oracle for tests/tests/image_opencv.rs and the image benchmark.

Reads a job file (JSON) of cases, runs each case's OpenCV call on the raw input images and
writes the raw outputs plus a results file (JSON). Debian 12's python3-opencv (OpenCV 4.6)
and python3-numpy are the expected versions.

Usage: python3 opencv_ops.py JOB.json RESULTS.json

A case: {"id": str, "op": str, "params": {...}, "inputs": [{"file", "shape": [h, w, c],
"dtype": "u8" | "f32"}], "out": path prefix}. Each output array is written to
"<out>.<k>.bin" and described in the results as {"file", "shape", "dtype"}; scalars go to
"extra". With "repeat": n the call runs n times and "seconds" (the median) is reported (the
benchmark's OpenCV column, after cv2.setNumThreads(threads)).
"""
import json
import sys
import time

import cv2
import numpy as np

DTYPES = {"u8": np.uint8, "f32": np.float32, "i32": np.int32, "f64": np.float64}
NAMES = {np.dtype(v): k for k, v in DTYPES.items()}
BORDERS = {
    "reflect101": cv2.BORDER_REFLECT_101,
    "reflect": cv2.BORDER_REFLECT,
    "replicate": cv2.BORDER_REPLICATE,
    "constant": cv2.BORDER_CONSTANT,
}
THRESH = {
    "binary": cv2.THRESH_BINARY,
    "binary_inv": cv2.THRESH_BINARY_INV,
    "trunc": cv2.THRESH_TRUNC,
    "tozero": cv2.THRESH_TOZERO,
    "tozero_inv": cv2.THRESH_TOZERO_INV,
}
SHAPES = {"rect": cv2.MORPH_RECT, "cross": cv2.MORPH_CROSS, "ellipse": cv2.MORPH_ELLIPSE}
MORPH = {"open": cv2.MORPH_OPEN, "close": cv2.MORPH_CLOSE}


def load(spec):
    h, w, c = spec["shape"]
    a = np.fromfile(spec["file"], dtype=DTYPES[spec["dtype"]])
    a = a.reshape(h, w, c)
    return a[:, :, 0].copy() if c == 1 else a


def border(p):
    return BORDERS[p.get("border", "reflect101")]


def run(op, p, ins):
    a = ins[0] if ins else None
    if op == "cvt":
        return [cv2.cvtColor(a, getattr(cv2, p["code"]))], {}
    if op in ("add", "sub", "mul", "div"):
        b = ins[1] if len(ins) > 1 else float(p["value"])
        f = {"add": cv2.add, "sub": cv2.subtract, "mul": cv2.multiply, "div": cv2.divide}[op]
        if op in ("mul", "div"):
            return [f(a, b, scale=float(p.get("scale", 1.0)))], {}
        return [f(a, b)], {}
    if op == "add_weighted":
        return [cv2.addWeighted(a, p["alpha"], ins[1], p["beta"], p["gamma"])], {}
    if op in ("and", "or", "xor"):
        f = {"and": cv2.bitwise_and, "or": cv2.bitwise_or, "xor": cv2.bitwise_xor}[op]
        return [f(a, ins[1])], {}
    if op == "not":
        return [cv2.bitwise_not(a)], {}
    if op == "gaussian":
        k = int(p["ksize"])
        return [cv2.GaussianBlur(a, (k, k), p["sigma"], sigmaY=p["sigma"], borderType=border(p))], {}
    if op == "box":
        k = int(p["ksize"])
        return [cv2.blur(a, (k, k), borderType=border(p))], {}
    if op == "median":
        return [cv2.medianBlur(a, int(p["ksize"]))], {}
    if op == "sobel":
        depth = cv2.CV_32F
        dx = cv2.Sobel(a, depth, 1, 0, ksize=3, borderType=border(p))
        dy = cv2.Sobel(a, depth, 0, 1, ksize=3, borderType=border(p))
        mag = cv2.magnitude(dx, dy)
        phase = cv2.phase(dx, dy, angleInDegrees=True)
        return [dx, dy, mag, phase, cv2.convertScaleAbs(dx), cv2.convertScaleAbs(mag)], {}
    if op == "laplacian":
        if int(p["neighbours"]) == 4:
            lap = cv2.Laplacian(a, cv2.CV_32F, ksize=1, borderType=border(p))
        else:
            k = np.array([[1, 1, 1], [1, -8, 1], [1, 1, 1]], np.float32)
            lap = cv2.filter2D(a, cv2.CV_32F, k, borderType=border(p))
        return [lap, cv2.convertScaleAbs(lap)], {}
    if op == "canny":
        return [cv2.Canny(a, p["low"], p["high"], L2gradient=bool(p["l2"]))], {}
    if op == "threshold":
        t, out = cv2.threshold(a, p["thresh"], p["maxval"], THRESH[p["type"]])
        return [out], {"threshold": t}
    if op == "otsu":
        kind = cv2.THRESH_BINARY_INV if p.get("invert") else cv2.THRESH_BINARY
        t, out = cv2.threshold(a, 0, p["maxval"], kind | cv2.THRESH_OTSU)
        return [out], {"threshold": t}
    if op == "adaptive":
        method = cv2.ADAPTIVE_THRESH_GAUSSIAN_C if p["method"] == "gaussian" else cv2.ADAPTIVE_THRESH_MEAN_C
        kind = cv2.THRESH_BINARY_INV if p["invert"] else cv2.THRESH_BINARY
        return [cv2.adaptiveThreshold(a, p["maxval"], method, kind, int(p["block"]), p["c"])], {}
    if op == "normalize":
        dtype = {"u8": cv2.CV_8U, "f32": cv2.CV_32F}[p["depth"]]
        return [cv2.normalize(a, None, p["alpha"], p["beta"], cv2.NORM_MINMAX, dtype=dtype)], {}
    if op == "equalize":
        return [cv2.equalizeHist(a)], {}
    if op in ("erode", "dilate", "open", "close"):
        k = int(p["ksize"])
        e = cv2.getStructuringElement(SHAPES[p["shape"]], (k, k))
        if op == "erode":
            return [cv2.erode(a, e)], {}
        if op == "dilate":
            return [cv2.dilate(a, e)], {}
        return [cv2.morphologyEx(a, MORPH[op], e)], {}
    if op == "element":
        k = int(p["ksize"])
        return [cv2.getStructuringElement(SHAPES[p["shape"]], (k, k))], {}
    if op == "label":
        n, labels, stats, centroids = cv2.connectedComponentsWithStats(
            a, connectivity=int(p["connectivity"]), ltype=cv2.CV_32S
        )
        return [labels, stats.astype(np.int32), centroids.astype(np.float64)], {"count": int(n)}
    if op == "kernel":
        return [cv2.getGaussianKernel(int(p["ksize"]), p["sigma"], cv2.CV_64F).ravel()], {}
    raise ValueError("unknown oracle op " + op)


def main():
    job = json.load(open(sys.argv[1]))
    cv2.setNumThreads(int(job.get("threads", 2)))
    results = []
    for case in job["cases"]:
        ins = [load(s) for s in case["inputs"]]
        repeat = int(case.get("repeat", 0))
        if repeat > 0:
            run(case["op"], case["params"], ins)
            times = []
            for _ in range(repeat):
                t0 = time.perf_counter()
                run(case["op"], case["params"], ins)
                times.append(time.perf_counter() - t0)
            times.sort()
            results.append({"id": case["id"], "seconds": times[len(times) // 2], "outputs": [], "extra": {}})
            continue
        outs, extra = run(case["op"], case["params"], ins)
        described = []
        for k, o in enumerate(outs):
            o = np.ascontiguousarray(o)
            if o.dtype not in NAMES:
                o = o.astype(np.int32)
            shape = list(o.shape) + [1] * (3 - o.ndim)
            f = "%s.%d.bin" % (case["out"], k)
            o.tofile(f)
            described.append({"file": f, "shape": shape, "dtype": NAMES[o.dtype]})
        results.append({"id": case["id"], "outputs": described, "extra": extra})
    json.dump({"opencv": cv2.__version__, "results": results}, open(sys.argv[2], "w"))


if __name__ == "__main__":
    main()
