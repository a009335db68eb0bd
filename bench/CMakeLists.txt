# Benchmarks: speed and memory figures live here, never in unit tests. See bench/README.md.
