"""Plain-numpy restatements of the optimizer kernels: what the compiled code is checked against."""
