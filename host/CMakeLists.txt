# Host library: robot description, kinematics, mechanics, workspace, plots, serial client.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
find_package(nlohmann_json 3 REQUIRED)
find_package(tomlplusplus REQUIRED)
# Calibration: nonlinear least squares (host/src/calibration).
find_package(Ceres REQUIRED)
find_package(Qhull REQUIRED)  # reentrant libqhull_r: the workspace's convex hull

# The robot description and the kinematics on their own: all the digital twin needs (no
# cairo, hull or mechanics). endo_host includes them.
set(ENDO_DESCRIPTION_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/robot_description.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/kinematics.cpp)
add_library(endo_description STATIC ${ENDO_DESCRIPTION_SOURCES})
target_include_directories(endo_description PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(endo_description PUBLIC endo_core Eigen3::Eigen PRIVATE tomlplusplus::tomlplusplus)
target_compile_definitions(endo_description PRIVATE ENDO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

file(GLOB_RECURSE ENDO_HOST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(REMOVE_ITEM ENDO_HOST_SOURCES ${ENDO_DESCRIPTION_SOURCES})
add_library(endo_host STATIC ${ENDO_HOST_SOURCES})
target_include_directories(endo_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# nlohmann-json is public: the calibration summary (calibration/evaluation.hpp) is JSON.
target_link_libraries(endo_host PUBLIC endo_description endo_core Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::CAIRO tomlplusplus::tomlplusplus Qhull::qhull_r Ceres::ceres)
target_compile_definitions(endo_host PRIVATE ENDO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The Cosserat shooting integration runs on dual numbers (ceres::Jet) for its exact Jacobian:
# at -O2 GCC leaves the Jet operators out of line, which costs a factor of about 2 there.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/mechanics/cosserat_shooting.cpp
  PROPERTIES COMPILE_OPTIONS "$<$<NOT:$<CONFIG:Debug>>:-O3>")
