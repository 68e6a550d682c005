"""The BLAS thread policy: one thread in a Jupyter kernel (or as VESICLEKIT_BLAS_THREADS says),
the library's own choice elsewhere, and the runs' own limit inside them."""
import json
import os
import subprocess
import sys

import pytest

from vesiclekit.config import blas_threads, interactive_blas_threads


@pytest.mark.parametrize("environ, modules, expected", [
    ({}, {"ipykernel": object()}, 1),            # a Jupyter kernel: one thread
    ({}, {}, None),                              # a script: the library's own choice
    ({"VESICLEKIT_BLAS_THREADS": "2"}, {"ipykernel": object()}, 2),
    ({"VESICLEKIT_BLAS_THREADS": "0"}, {"ipykernel": object()}, None),
    ({"VESICLEKIT_BLAS_THREADS": "1"}, {}, 1),
    ({"VESICLEKIT_BLAS_THREADS": ""}, {}, None),
])
def test_the_policy_reads_the_environment_and_the_kernel(environ, modules, expected):
    assert interactive_blas_threads(environ, modules) == expected


_PROBE = """
import json, numpy, scipy.linalg
import vesiclekit.config
from threadpoolctl import threadpool_info
print(json.dumps(sorted({i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"})))
"""


def _blas_threads_seen(env):
    out = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True,
                         text=True, check=True, timeout=120)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_the_process_limit_applies_to_numpy_and_scipy_blas():
    env = dict(os.environ, VESICLEKIT_BLAS_THREADS="1", OPENBLAS_NUM_THREADS="2",
               PYTHONPATH=os.pathsep.join(sys.path))
    assert _blas_threads_seen(env) == [1]
    env["VESICLEKIT_BLAS_THREADS"] = "0"
    assert _blas_threads_seen(env) == [2]        # the library's own (here: the env's) count


def test_a_run_limit_is_restored_after_it():
    from threadpoolctl import threadpool_info
    before = [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]
    with blas_threads(1):
        inside = {i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}
    after = [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]
    assert inside == {1} and after == before
