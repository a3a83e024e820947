"""The project's own structure-aware fuzzer (issue 16): nets, worlds, sweep specs, theories."""
