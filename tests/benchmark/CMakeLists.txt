# Google Benchmark programs (added with the components they measure).
