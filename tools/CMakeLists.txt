add_executable(mcpc-gains mcpc_gains.cpp)
target_link_libraries(mcpc-gains PRIVATE mcpc::mcpc mcpc_warnings)
install(TARGETS mcpc-gains RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
