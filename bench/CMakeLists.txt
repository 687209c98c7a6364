# benchmarks: Google Benchmark programs, JSON output (see bench/README.md)
