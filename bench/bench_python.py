#!/usr/bin/env python3
"""Python-side budgets (timings, never pass/fail):
  - `import strabo` (fresh interpreter), budget 0.5 s;
  - Model.fixate(gaze=(15, -10)) against the C++ call (build/bench/strabo_bench_api,
    BM_FixateJson: solveFixation + the JSON), budget within 10 %;
  - strabo view of a 20 deg saccade (0.35 s simulated): page size, budget 5 MB.
Run from the repository root:
    PYTHONPATH=build/python /usr/bin/python3 bench/bench_python.py [--cpp build/bench/strabo_bench_api]
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

cpp = sys.argv[sys.argv.index("--cpp") + 1] if "--cpp" in sys.argv else "build/bench/strabo_bench_api"
exe = os.environ.get("STRABO_EXE", "build/strabo")

imports = []
for _ in range(5):
    r = subprocess.run([sys.executable, "-c", "import time; t=time.perf_counter(); import strabo; "
                        "print(time.perf_counter()-t)"], capture_output=True, text=True, check=True)
    imports.append(float(r.stdout))
print(f"import strabo: median {statistics.median(imports) * 1000:.1f} ms over 5 fresh interpreters (budget 500 ms)")

import strabo  # noqa: E402

m = strabo.load_model("models/normal_idealized.urdf")
m.fixate(gaze=(15, -10))
times = []
for _ in range(30):
    t = time.perf_counter()
    m.fixate(gaze=(15, -10))
    times.append(time.perf_counter() - t)
py_ms = statistics.median(times) * 1000
print(f"Model.fixate(gaze=(15, -10)): median {py_ms:.2f} ms over 30 calls")
if os.path.exists(cpp):
    r = subprocess.run([cpp, "--benchmark_format=json", "--benchmark_repetitions=5",
                        "--benchmark_report_aggregates_only=true"], capture_output=True, text=True, check=True)
    med = [b for b in json.loads(r.stdout)["benchmarks"] if b["name"].endswith("_median")][0]
    cpp_ms = med["real_time"]
    print(f"C++ BM_FixateJson: median {cpp_ms:.2f} ms; Python / C++ = {py_ms / cpp_ms:.3f} (budget 1.10)")
else:
    print(f"({cpp} not built: no C++ comparison)")

with tempfile.TemporaryDirectory() as d:
    csv, html = os.path.join(d, "sac.csv"), os.path.join(d, "sac.html")
    subprocess.run([exe, "saccade", "models/normal_idealized.urdf", "--to", "20,0", "--out", csv,
                    "--summary", os.path.join(d, "s.json")], check=True)
    t = time.perf_counter()
    subprocess.run([exe, "view", "models/normal_idealized.urdf", "--trajectory", csv, "--out", html], check=True)
    dt = time.perf_counter() - t
    with open(csv) as f:
        rows = sum(1 for _ in f) - 1
    print(f"strabo view, 20 deg saccade ({rows} frames): {os.path.getsize(html) / 1e6:.2f} MB (budget 5 MB), "
          f"written in {dt:.2f} s")
