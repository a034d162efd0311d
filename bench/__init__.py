"""Benchmarks: each prints its figures as ratios against a baseline measured in the same
run, because absolute times drift between machines. Run with `make bench`."""
