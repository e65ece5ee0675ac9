cmake_minimum_required(VERSION 3.18)
project(endo_toolkit VERSION 1.2.0 LANGUAGES C CXX)

# ENDO toolkit: one portable core (src/endo/core, also compiled by avr-g++ for the firmware),
# the host library (host/), the command-line tool (tools/), the digital twin (twin/), tests and
# benchmarks. See README.md.

# One version for the toolkit and the Arduino library: `endo --version` prints this one, and the
# library's metadata must agree with it.
foreach(metadata library.properties library.json)
  file(READ ${CMAKE_CURRENT_SOURCE_DIR}/${metadata} metadata_text)
  if(NOT metadata_text MATCHES "version\"?[ :=\"]+${PROJECT_VERSION}[\"\n]")
    message(FATAL_ERROR "${metadata}: version differs from project(VERSION ${PROJECT_VERSION})")
  endif()
endforeach()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(ENDO_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ENDO_BUILD_BENCHMARKS "Build the Google Benchmark programs in bench/" ON)
option(ENDO_AVR_CHECKS "Compile the core and firmware with avr-g++ as tests" ON)
# Python bindings (python/, `import endo`): on when pybind11 and Debian's Python are found,
# off in sanitizer builds (the ASan runtime cannot be loaded into an unsanitized python3).
if(ENDO_SANITIZE)
  set(ENDO_PYTHON_DEFAULT OFF)
else()
  set(ENDO_PYTHON_DEFAULT ON)
endif()
option(ENDO_PYTHON "Build the Python module endo (pybind11) in build/python" ${ENDO_PYTHON_DEFAULT})

add_compile_options(-Wall -Wextra -Werror)
if(ENDO_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Portable core: the same sources the firmware compiles (Arduino library at the repo root).
file(GLOB ENDO_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/endo/core/*.cpp)
add_library(endo_core STATIC ${ENDO_CORE_SOURCES})
target_include_directories(endo_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(endo_core PRIVATE -Wconversion -Wshadow -Wdouble-promotion)
set_target_properties(endo_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

enable_testing()
add_subdirectory(host)
add_subdirectory(tools)
add_subdirectory(tests)
if(ENDO_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
foreach(optional twin)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${optional}/CMakeLists.txt)
    add_subdirectory(${optional})
  endif()
endforeach()
# After the twin: the module's tests and its Twin context manager use build/endo-twin.
if(ENDO_PYTHON)
  add_subdirectory(python)
endif()
