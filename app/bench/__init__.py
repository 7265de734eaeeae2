"""Speed against error: `shadelab bench` (the entry point is app/bench/main.py: bench_main)."""
