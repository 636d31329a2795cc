kestrel_add_module(kestrel_algo_features LAYER algo SOURCES feature_tracker.cpp
                   DEPS Eigen3::Eigen opencv_core)
# `#pragma omp simd` reductions in the LK inner loops (no OpenMP runtime: -fopenmp-simd only
# honours the simd pragmas): SIMD sums instead of one serial float chain.
target_compile_options(kestrel_algo_features PRIVATE -fopenmp-simd)
# sqrt in the Shi-Tomasi response loop vectorizes only without errno (never read; results are
# the same IEEE square roots).
target_compile_options(kestrel_algo_features PRIVATE -fno-math-errno)
