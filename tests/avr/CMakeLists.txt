# The firmware (the Arduino library at the repository root) seen from CMake, and its AVR
# checks (this folder) and benchmarks (bench/avr):
# - endo_firmware_host: src/endo/firmware/** and the v1.0 class built for the host against
#   fake Arduino headers (tests/fake_arduino), for the tests in tests/firmware;
# - CTest tests that build every example for the Uno with avr-g++ (scripts/avr-sketch.sh) and
#   print its size, check SerialControl against its budget, and compile the portable core
#   alone with avr-g++ -Werror (scripts/avr-core-size.sh).

file(GLOB ENDO_FIRMWARE_SOURCES CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/src/endo/firmware/*.cpp ${PROJECT_SOURCE_DIR}/src/*.cpp)
add_library(endo_firmware_host STATIC ${ENDO_FIRMWARE_SOURCES}
  ${PROJECT_SOURCE_DIR}/tests/fake_arduino/fake_arduino.cpp)
target_include_directories(endo_firmware_host PUBLIC
  ${PROJECT_SOURCE_DIR}/tests/fake_arduino ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(endo_firmware_host PUBLIC endo_core)

if(ENDO_AVR_CHECKS)
  find_program(ENDO_AVR_GXX avr-g++)
  if(NOT ENDO_AVR_GXX)
    message(WARNING "avr-g++ not found: the firmware's AVR build tests are skipped (scripts/bootstrap.sh)")
  else()
    file(GLOB ENDO_EXAMPLES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/*/*.ino)
    foreach(ino ${ENDO_EXAMPLES})
      get_filename_component(name ${ino} NAME_WE)
      set(out ${CMAKE_CURRENT_BINARY_DIR}/avr/${name})
      add_test(NAME avr_example_${name}
        COMMAND ${PROJECT_SOURCE_DIR}/scripts/avr-sketch.sh ${out} ${ino})
      set_tests_properties(avr_example_${name} PROPERTIES LABELS avr FIXTURES_SETUP avr_${name})
    endforeach()
    # The tests check hard limits: SerialControl must fit the Uno (32256 bytes of flash beside
    # the bootloader, and leave at least 512 of the 2048 bytes of RAM for the stack). The
    # firmware issue's targets (16 KB flash, 1 KB RAM, 2 ms per pose) are benchmarks, run by
    # hand and reported: scripts/avr-budget.sh ELF 16384 1024 and scripts/avr-bench.sh ELF 32000.
    add_test(NAME avr_fits_uno_SerialControl
      COMMAND ${PROJECT_SOURCE_DIR}/scripts/avr-budget.sh
        ${CMAKE_CURRENT_BINARY_DIR}/avr/SerialControl/SerialControl.elf 32256 1536)
    set_tests_properties(avr_fits_uno_SerialControl PROPERTIES LABELS "avr;budget" FIXTURES_REQUIRED avr_SerialControl)
    # CPU budget: parse, map and write a full 3-segment pose within 2 ms (32000 cycles at
    # 16 MHz), measured in simavr by the PoseBenchmark firmware (exact cycles from Timer1).
    find_program(ENDO_SIMAVR simavr)
    set(bench_out ${CMAKE_CURRENT_BINARY_DIR}/avr/PoseBenchmark)
    add_test(NAME avr_build_PoseBenchmark COMMAND ${PROJECT_SOURCE_DIR}/scripts/avr-sketch.sh ${bench_out}
      ${PROJECT_SOURCE_DIR}/bench/avr/PoseBenchmark/PoseBenchmark.ino)
    set_tests_properties(avr_build_PoseBenchmark PROPERTIES LABELS avr FIXTURES_SETUP avr_PoseBenchmark)
    # A variant robot's generated header (tests/CMakeLists.txt makes it with `endo
    # firmware-config` when test_firmware builds) compiles for the Uno.
    set(variant_out ${CMAKE_CURRENT_BINARY_DIR}/avr/VariantRobot)
    add_test(NAME avr_build_VariantRobot COMMAND ${PROJECT_SOURCE_DIR}/scripts/avr-sketch.sh
      ${variant_out} ${CMAKE_CURRENT_SOURCE_DIR}/VariantRobot/VariantRobot.ino
      -I${PROJECT_BINARY_DIR}/tests/generated)
    set_tests_properties(avr_build_VariantRobot PROPERTIES LABELS avr FIXTURES_SETUP avr_VariantRobot)
    # The benchmark is meant to run on a real Uno too: it must fit beside the bootloader.
    add_test(NAME avr_fits_uno_PoseBenchmark
      COMMAND ${PROJECT_SOURCE_DIR}/scripts/avr-budget.sh ${bench_out}/PoseBenchmark.elf 32256 1536)
    set_tests_properties(avr_fits_uno_PoseBenchmark PROPERTIES LABELS "avr;budget"
      FIXTURES_REQUIRED avr_PoseBenchmark)
    if(ENDO_SIMAVR)
      # The real SerialControl image boots in simavr: no crash, its start-up lines, in order
      # of importance (no board on the simulated bus, erased EEPROM).
      # The version the banner names is the library's (library.properties).
      file(STRINGS ${PROJECT_SOURCE_DIR}/library.properties ENDO_LIBRARY_VERSION REGEX "^version=")
      string(REPLACE "version=" "" ENDO_LIBRARY_VERSION "${ENDO_LIBRARY_VERSION}")
      add_test(NAME avr_boot_SerialControl COMMAND ${PROJECT_SOURCE_DIR}/scripts/avr-boot.sh
        ${CMAKE_CURRENT_BINARY_DIR}/avr/SerialControl/SerialControl.elf 3
        "warning: PCA9685 not found"
        "warning: calibration absent: using the robot file's defaults"
        "info: endo-fw ${ENDO_LIBRARY_VERSION} ready, relaxed; type help")
      set_tests_properties(avr_boot_SerialControl PROPERTIES LABELS avr FIXTURES_REQUIRED avr_SerialControl)
      # ... and so does the variant's (no PCA9685 at its address 0x41 in simavr).
      add_test(NAME avr_boot_VariantRobot COMMAND ${PROJECT_SOURCE_DIR}/scripts/avr-boot.sh
        ${variant_out}/VariantRobot.elf 3
        "warning: PCA9685 not found"
        "warning: calibration absent: using the robot file's defaults"
        "info: endo-fw ${ENDO_LIBRARY_VERSION} ready, relaxed; type help")
      set_tests_properties(avr_boot_VariantRobot PROPERTIES LABELS avr FIXTURES_REQUIRED avr_VariantRobot)
      # Hard limit: a full pose is computed within one 20 ms servo frame (320000 cycles).
      add_test(NAME avr_pose_within_frame COMMAND ${PROJECT_SOURCE_DIR}/scripts/avr-bench.sh
        ${bench_out}/PoseBenchmark.elf 320000)
      set_tests_properties(avr_pose_within_frame PROPERTIES LABELS "avr;budget"
        FIXTURES_REQUIRED avr_PoseBenchmark TIMEOUT 180)
      # The pose path's integer primitives in their AVR-only form (inline MUL assembly)
      # against the 64-bit formulas, run on the simulated chip.
      set(check_out ${CMAKE_CURRENT_BINARY_DIR}/avr/FixedPointCheck)
      add_test(NAME avr_build_FixedPointCheck COMMAND ${PROJECT_SOURCE_DIR}/scripts/avr-sketch.sh
        ${check_out} ${CMAKE_CURRENT_SOURCE_DIR}/FixedPointCheck/FixedPointCheck.ino)
      set_tests_properties(avr_build_FixedPointCheck PROPERTIES LABELS avr
        FIXTURES_SETUP avr_FixedPointCheck)
      add_test(NAME avr_fixed_point_check COMMAND ${PROJECT_SOURCE_DIR}/scripts/avr-bench.sh
        ${check_out}/FixedPointCheck.elf 0)
      set_tests_properties(avr_fixed_point_check PROPERTIES LABELS avr
        FIXTURES_REQUIRED avr_FixedPointCheck TIMEOUT 120
        PASS_REGULAR_EXPRESSION "mulShift16 mismatches: 0 of [1-9][0-9]*.*mulHigh16 mismatches: 0 of [1-9][0-9]*.*smoothstepQ16 mismatches: 0 of 65537.*ticksPerPulseQ4_q32 mismatches: 0 of [1-9]"
        FAIL_REGULAR_EXPRESSION "mismatches: [1-9]")
    endif()
    # Unit costs of soft float on the ATmega328P (docs/firmware.md, "Budgets"): kept building.
    add_test(NAME avr_build_FloatCost COMMAND ${PROJECT_SOURCE_DIR}/scripts/avr-sketch.sh
      ${CMAKE_CURRENT_BINARY_DIR}/avr/FloatCost ${PROJECT_SOURCE_DIR}/bench/avr/FloatCost/FloatCost.ino)
    set_tests_properties(avr_build_FloatCost PROPERTIES LABELS avr)
    add_test(NAME avr_core_compile COMMAND ${PROJECT_SOURCE_DIR}/scripts/avr-core-size.sh
      ${CMAKE_CURRENT_BINARY_DIR}/avr/core-alone)
    set_tests_properties(avr_core_compile PROPERTIES LABELS avr)
  endif()
endif()
