"""Imports every workload module so that each registers itself in :data:`benchmarks.harness.WORKLOADS`."""

from . import curves, gpu, process, queries, surfaces  # noqa: F401
