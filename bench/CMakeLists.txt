add_executable(vigil_bench bench_models.cpp)
target_link_libraries(vigil_bench PRIVATE vigil_core)

# The optimiser: time to the paper-GD's objective, one three-night plan, cost against horizon.
add_executable(vigil_optimizer_bench bench_optimizer.cpp)
target_link_libraries(vigil_optimizer_bench PRIVATE vigil_core)
