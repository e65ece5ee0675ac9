# Digital twin: the unmodified firmware ELF in simavr with a modelled PCA9685 and servos.
#
# twin_model: PCA9685 and servo models, pure C++ (unit-tested without simavr).
# twin_core:  the simavr harness, pty/stdio bridge and telemetry, for endo-twin and the tests.
# endo-twin:  the program (build/endo-twin).
# twin_sketches: AVR test sketches built with scripts/avr-sketch.sh (build/twin/sketches/).

find_path(SIMAVR_INCLUDE_DIR simavr/sim_avr.h)
find_library(SIMAVR_LIBRARY simavr)
if(NOT SIMAVR_INCLUDE_DIR OR NOT SIMAVR_LIBRARY)
  message(WARNING "simavr (libsimavr-dev) not found: the digital twin is not built")
  return()
endif()
find_program(AVR_GXX avr-g++)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

add_library(twin_model STATIC src/pca9685.cpp src/servo.cpp)
target_include_directories(twin_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(twin_model PRIVATE -Wshadow)

file(GLOB TWIN_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(REMOVE_ITEM TWIN_CORE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/pca9685.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/servo.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/main.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/bench_main.cpp)
add_library(twin_core STATIC ${TWIN_CORE_SOURCES})
target_include_directories(twin_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                     SYSTEM PRIVATE ${SIMAVR_INCLUDE_DIR})
# The twin needs the robot description and the kinematics (telemetry's tip), not all of
# endo_host (cairo, hull, mechanics).
target_link_libraries(twin_core PUBLIC twin_model endo_description ${SIMAVR_LIBRARY} elf Threads::Threads)

add_executable(endo-twin src/main.cpp)
target_link_libraries(endo-twin PRIVATE twin_core CLI11::CLI11)
add_executable(endo-twin-bench src/bench_main.cpp)
target_link_libraries(endo-twin-bench PRIVATE twin_core endo_host CLI11::CLI11)  # serial client
set_target_properties(endo-twin endo-twin-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# Test sketches: each twin/test_sketches/NAME.ino becomes build/twin/sketches/NAME/NAME.elf.
set(TWIN_SKETCH_DIR ${CMAKE_CURRENT_BINARY_DIR}/sketches)
file(GLOB TWIN_SKETCHES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_sketches/*.ino)
file(GLOB_RECURSE ENDO_ARDUINO_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*)
set(TWIN_SKETCH_ELFS)
if(AVR_GXX)
  foreach(sketch ${TWIN_SKETCHES})
    get_filename_component(name ${sketch} NAME_WE)
    set(elf ${TWIN_SKETCH_DIR}/${name}/${name}.elf)
    add_custom_command(
      OUTPUT ${elf}
      COMMAND ${PROJECT_SOURCE_DIR}/scripts/avr-sketch.sh ${TWIN_SKETCH_DIR}/${name} ${sketch}
      DEPENDS ${sketch} ${PROJECT_SOURCE_DIR}/scripts/avr-sketch.sh ${ENDO_ARDUINO_SOURCES}
      COMMENT "avr-g++: twin test sketch ${name}"
      VERBATIM)
    list(APPEND TWIN_SKETCH_ELFS ${elf})
  endforeach()
  add_custom_target(twin_sketches ALL DEPENDS ${TWIN_SKETCH_ELFS})
else()
  message(WARNING "avr-g++ not found: twin test sketches (and their tests) are not built")
endif()

# Integration tests in tests/twin link twin_core and find the sketches here.
if(TARGET test_twin)
  target_compile_definitions(test_twin PRIVATE ENDO_TWIN_SKETCH_DIR="${TWIN_SKETCH_DIR}"
                                               ENDO_BINARY_DIR="${PROJECT_BINARY_DIR}")
  if(TARGET twin_sketches)
    add_dependencies(test_twin twin_sketches)
  endif()
endif()

# `endo send/run/connect` against endo-twin over a pty, exit codes included.
if(TARGET endo AND TARGET twin_sketches)
  add_test(NAME twin_cli_serial
           COMMAND ${PROJECT_SOURCE_DIR}/tests/twin/cli_serial.sh $<TARGET_FILE:endo>
                   $<TARGET_FILE:endo-twin> ${TWIN_SKETCH_DIR}/twin_probe/twin_probe.elf)
  set_tests_properties(twin_cli_serial PROPERTIES LABELS "twin;cli" TIMEOUT 120)
endif()

# An example sketch of the library, built for the twin's integration tests
# (tests/twin/test_twin_firmware.cpp): twin_example_firmware(SerialControl TARGET VAR) builds
# examples/SerialControl into build/twin/firmware/SerialControl/SerialControl.elf as the
# target TARGET and tells test_twin the path as ENDO_TWIN_<VAR>_ELF
# (empty when avr-g++ is missing: those tests then skip; the environment variable of the same
# name points them at another ELF).
function(twin_example_firmware example target var)
  set(ino ${PROJECT_SOURCE_DIR}/examples/${example}/${example}.ino)
  set(elf "")
  if(AVR_GXX AND EXISTS ${ino})
    set(out ${CMAKE_CURRENT_BINARY_DIR}/firmware/${example})
    set(elf ${out}/${example}.elf)
    file(GLOB example_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/${example}/*)
    add_custom_command(
      OUTPUT ${elf}
      COMMAND ${PROJECT_SOURCE_DIR}/scripts/avr-sketch.sh ${out} ${ino}
      DEPENDS ${example_sources} ${ENDO_ARDUINO_SOURCES} ${PROJECT_SOURCE_DIR}/scripts/avr-sketch.sh
      COMMENT "avr-g++: ${example} firmware for the twin"
      VERBATIM)
    add_custom_target(${target} ALL DEPENDS ${elf})
    if(TARGET test_twin)
      add_dependencies(test_twin ${target})
    endif()
  endif()
  if(TARGET test_twin)
    target_compile_definitions(test_twin PRIVATE ENDO_TWIN_${var}_ELF="${elf}")
  endif()
endfunction()

# The real firmware, and the v1.0-compatibility sketch (the tests check the servo pulses it
# produces against v1.0's arithmetic).
twin_example_firmware(SerialControl twin_firmware SERIALCONTROL)
twin_example_firmware(V1Compatibility twin_v1_firmware V1)

# tests/twin/test_device_workspace.cpp runs build/endo (`workspace --device`) against build/endo-twin.
if(TARGET test_twin)
  add_dependencies(test_twin endo endo-twin)
endif()
