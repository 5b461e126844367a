# Trained policies at race time: the actor network's forward pass with Eigen.
add_library(pitwall_policy STATIC mlp.cpp observation.cpp driver.cpp)
target_compile_options(pitwall_policy PRIVATE ${PITWALL_WARNINGS})
target_link_libraries(pitwall_policy PUBLIC pitwall_parts pitwall_common)
