"""The GPU core: GL contexts and their limits, packing of control data into the storage layout, tessellation
levels, the GPU evaluators (compute and captured tessellation) and the CPU-versus-GPU consistency checks.

It knows curves and patches only as packed Bezier data; scenes and pipelines sit above it.
"""
