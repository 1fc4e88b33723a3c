# Must fail to configure: mcpc has no component "bogus" (tests/consumer/check.cmake checks the
# message).
cmake_minimum_required(VERSION 3.22)
project(mcpc_consumer_bad_component LANGUAGES CXX)
find_package(mcpc 0.1 CONFIG REQUIRED COMPONENTS core bogus)
