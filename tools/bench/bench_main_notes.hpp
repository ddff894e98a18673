// lfsim_bench: one Google Benchmark executable, one bench_*.cpp file per area.
// Shared helpers for benchmark files go in headers beside this one.
#pragma once
