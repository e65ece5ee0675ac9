find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
file(GLOB ENDO_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/endo/*.cpp)
add_executable(endo ${ENDO_TOOL_SOURCES})
target_link_libraries(endo PRIVATE endo_host CLI11::CLI11 nlohmann_json::nlohmann_json)
# Put the tool at build/endo so the README's commands find it.
set_target_properties(endo PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_compile_definitions(endo PRIVATE ENDO_VERSION="${PROJECT_VERSION}")
