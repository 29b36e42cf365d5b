add_executable(vigil_bench bench_models.cpp)
target_link_libraries(vigil_bench PRIVATE vigil_core)

# The optimizer: time to the paper-GD's objective, one three-night plan, cost against horizon.
add_executable(vigil_optimizer_bench bench_optimizer.cpp)
target_link_libraries(vigil_optimizer_bench PRIVATE vigil_core)

# The search's spread: each roster planned K times with tau moved by k * 1e-12 h (mean, min, max).
# scripts/validation/ensemble-compare also builds it against an earlier revision's core.
add_executable(vigil_ensemble_bench bench_ensemble.cpp)
target_link_libraries(vigil_ensemble_bench PRIVATE vigil_core)

# The HTTP service against the same work in-process: plans/s over HTTP vs
# api::run_optimization on as many threads, GET /v1/plans/{id} latency while saturated,
# simulations/s (own Boost.Beast client, and wrk with bench/wrk/post_json.lua when installed).
# Starts the real `vigil serve`. Not a CTest test except its seconds-long smoke mode, which checks
# that every request succeeds and that the HTTP plans equal the in-process ones (no timing).
add_executable(vigil_service_bench bench_service.cpp)
target_link_libraries(vigil_service_bench PRIVATE vigil_api Boost::headers Threads::Threads)
target_compile_definitions(vigil_service_bench PRIVATE VIGIL_BINARY="$<TARGET_FILE:vigil>"
                                                       VIGIL_BENCH_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
add_dependencies(vigil_service_bench vigil)
if(VIGIL_BUILD_TESTS)
  add_test(NAME service_bench_smoke COMMAND vigil_service_bench --smoke)
  set_tests_properties(service_bench_smoke PROPERTIES TIMEOUT 120)
endif()

# Replicas on one PostgreSQL: plans per minute with 1 and 2 replicas (one plan worker each, pinned
# to separate cores) and their ratio, claim latency while idle, the store's claim() call. Starts the
# real `vigil serve` and, without --database-url, a PostgreSQL of its own
# (tests/support/postgres_server.h). CTest runs only its smoke mode (no timing; skipped, exit 77,
# without PostgreSQL 15).
add_executable(vigil_replica_bench bench_replicas.cpp)
target_link_libraries(vigil_replica_bench PRIVATE vigil_api Boost::headers Threads::Threads)
target_compile_definitions(vigil_replica_bench PRIVATE VIGIL_BINARY="$<TARGET_FILE:vigil>")
add_dependencies(vigil_replica_bench vigil)
if(VIGIL_BUILD_TESTS)
  add_test(NAME replica_bench_smoke COMMAND vigil_replica_bench --smoke)
  set_tests_properties(replica_bench_smoke PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180)
endif()

# POST /v1/assessments (issue 26): wall seconds of 1,000 workers x 28 days with "traces": false over
# real HTTP, the in-process run and the per-worker-month cost as a ratio to one simulation. Starts
# the real `vigil serve`. CTest runs only its smoke mode (the 200 and a 413 over the body limit).
add_executable(vigil_assessment_bench bench_assessment.cpp)
target_link_libraries(vigil_assessment_bench PRIVATE vigil_api Boost::headers Threads::Threads)
target_include_directories(vigil_assessment_bench PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(vigil_assessment_bench PRIVATE VIGIL_BINARY="$<TARGET_FILE:vigil>")
add_dependencies(vigil_assessment_bench vigil)
if(VIGIL_BUILD_TESTS)
  add_test(NAME assessment_bench_smoke COMMAND vigil_assessment_bench --smoke)
  set_tests_properties(assessment_bench_smoke PROPERTIES TIMEOUT 120)
endif()

# The team views of a 1,000-worker x 28-day assessment: heat map SVG and per-shift risk CSV, their
# sizes and render times (best of --repeat), as ratios to json::parse of the document.
add_executable(vigil_risk_views_bench bench_risk_views.cpp)
target_link_libraries(vigil_risk_views_bench PRIVATE vigil_api)
# A big roster through the service (issue 25): 100 workers x 90 days on one `vigil serve
# --workers 2`; wall seconds, worker plans per minute, peak memory per plan worker. Not a test.
add_executable(vigil_big_roster_bench bench_big_roster.cpp)
target_link_libraries(vigil_big_roster_bench PRIVATE vigil_api Boost::headers Threads::Threads)
target_compile_definitions(vigil_big_roster_bench PRIVATE VIGIL_BINARY="$<TARGET_FILE:vigil>")
add_dependencies(vigil_big_roster_bench vigil)
