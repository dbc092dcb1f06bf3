"""Python side of apm-engine: kernel sources for pyopencl tests, and tools."""
