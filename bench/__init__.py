"""Benchmarks (not tests): each module has ``main() -> dict`` and writes bench/results/*.json."""
