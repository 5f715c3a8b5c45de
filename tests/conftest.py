"""Test-session settings.

BLAS runs on one thread in the tests: the matrices here are small, and two
OpenBLAS threads on a busy 2-core machine were measured 11-150x slower than one
(a test that took 8 s took 85 s). Benchmarks (benchmarks/) set their own threads.
"""
import pytest
from threadpoolctl import threadpool_limits


@pytest.fixture(autouse=True, scope="session")
def _one_blas_thread():
    with threadpool_limits(limits=1):
        yield
