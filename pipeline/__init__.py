import planner.kernel_cache  # noqa: F401  (first: the kernel cache before any kernel)
