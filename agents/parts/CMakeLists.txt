# Controller parts that are not trackers or planners themselves: the
# parameter tables every part declares, the plan reader, the target sources, the lane guard. Used by the controllers, the training
# environment and the tournament's metrics.
add_library(pitwall_parts STATIC follow_guard.cpp lane_guard.cpp params.cpp plan_reader.cpp targets.cpp)
target_compile_options(pitwall_parts PRIVATE ${PITWALL_WARNINGS})
target_link_libraries(pitwall_parts PUBLIC pitwall_common)
