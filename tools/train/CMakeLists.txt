# Training of the MARL low-level policies.
#   pitwall_train  the headless training environment (many RaceSim copies,
#                  the agents' observation, the appendix's rewards), POCA's
#                  returns and the training curves: no libtorch.
#   pitwall_poca   MA-POCA on libtorch (networks, trainer) and pitwall-train:
#                  built only when libtorch is found (Debian: libtorch-dev).
add_library(pitwall_train STATIC racing_env.cpp rewards.cpp curves.cpp poca/returns.cpp)
target_compile_options(pitwall_train PRIVATE ${PITWALL_WARNINGS})
target_link_libraries(pitwall_train PUBLIC pitwall_sim pitwall_agents pitwall_policy pitwall_common)

if(Torch_FOUND)
  message(STATUS "libtorch ${Torch_VERSION} found: building pitwall-train")
  add_library(pitwall_poca STATIC poca/networks.cpp poca/trainer.cpp)
  target_compile_options(pitwall_poca PRIVATE ${PITWALL_WARNINGS})
  target_link_libraries(pitwall_poca PUBLIC pitwall_train ${TORCH_LIBRARIES})
  add_executable(pitwall-train main.cpp)
  target_compile_options(pitwall-train PRIVATE ${PITWALL_WARNINGS})
  target_compile_definitions(pitwall-train PRIVATE PITWALL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(pitwall-train PRIVATE pitwall_poca CLI11::CLI11)
else()
  message(STATUS "libtorch not found: pitwall-train is not built (racing needs no libtorch)")
endif()
