"""Benchmarks run by ``mapfocus bench``: the code and its baselines side by side."""
