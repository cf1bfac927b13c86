"""Tooling above the nodes: launcher, the one stack client, demo and benchmarks."""
