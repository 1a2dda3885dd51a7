# Micro-benchmarks of the renderer's stages (Google Benchmark).
