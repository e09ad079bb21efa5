"""What this machine gives a render: memory, cores and the compiled-kernel cache.

Takes a job's size; gives what it may use: the memory estimate and its refusal (``memory``), the usable
cores (``cores``), numba's decorator with a cache that cannot go stale (``jit``) and where that cache
lives (``cache``, which needs no numba).
"""
