find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
file(GLOB ENDO_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/endo/*.cpp)
add_executable(endo ${ENDO_TOOL_SOURCES})
target_link_libraries(endo PRIVATE endo_host CLI11::CLI11 nlohmann_json::nlohmann_json)
# Put the tool at build/endo so the README's commands find it.
set_target_properties(endo PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_compile_definitions(endo PRIVATE ENDO_VERSION="${PROJECT_VERSION}")
# `endo serve` (docs/serve.md): cpp-httplib (Debian's library build) and its page, embedded.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
file(GLOB ENDO_WEB_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/endo/web/*)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
    -DDIR=${CMAKE_CURRENT_SOURCE_DIR}/endo/web -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  DEPENDS ${ENDO_WEB_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  COMMENT "embedding tools/endo/web into endo serve")
target_sources(endo PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
target_include_directories(endo PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/endo)
target_link_libraries(endo PRIVATE PkgConfig::HTTPLIB)
