cmake_minimum_required(VERSION 3.18)
project(hapticsim VERSION 0.1.0 LANGUAGES CXX)

# ---------------------------------------------------------------------------------------------
# Options. scikit-build-core sets SKBUILD; a plain `cmake` build gets the core and its tests.
# ---------------------------------------------------------------------------------------------
if(DEFINED SKBUILD)
  set(_hapticsim_default_python ON)
  set(_hapticsim_default_tests OFF)
else()
  set(_hapticsim_default_python OFF)
  set(_hapticsim_default_tests ON)
endif()
option(HAPTICSIM_BUILD_PYTHON "Build the pybind11 extension hapticsim._core" ${_hapticsim_default_python})
option(HAPTICSIM_BUILD_TESTS "Build the GoogleTest suite and register it with CTest" ${_hapticsim_default_tests})

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# Portable code only: no -march=native (wheels and CI machines differ from the build machine).

# Sanitizers for every target of this build (scripts/test.sh uses separate build folders):
# "address,undefined" (ASan + UBSan) or "thread" (TSan); empty for none. Errors abort (no recovery).
set(HAPTICSIM_SANITIZE "" CACHE STRING "Sanitizers: address,undefined | thread | empty")
if(HAPTICSIM_SANITIZE)
  if(NOT HAPTICSIM_SANITIZE MATCHES "^(address,undefined|undefined,address|address|undefined|thread)$")
    message(FATAL_ERROR "HAPTICSIM_SANITIZE: expected address,undefined | address | undefined | thread, "
                        "got '${HAPTICSIM_SANITIZE}'")
  endif()
  add_compile_options(-fsanitize=${HAPTICSIM_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${HAPTICSIM_SANITIZE})
endif()

# ---------------------------------------------------------------------------------------------
# Dependencies (Debian 12: libeigen3-dev libbullet-dev libbullet-extras-dev libfcl-dev libgtest-dev)
# ---------------------------------------------------------------------------------------------
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fcl REQUIRED)

# Bullet: use CMake's FindBullet module (Bullet's own config mode has broken relative paths on
# Debian). We link the double-precision ("-float64") libraries, so BT_USE_DOUBLE_PRECISION must be
# defined for every translation unit that includes a Bullet header; a mismatch segfaults at run time.
foreach(_bt_lib BulletCollision BulletDynamics LinearMath BulletSoftBody)
  string(TOUPPER "${_bt_lib}" _bt_upper)
  if(_bt_lib STREQUAL "BulletCollision")
    set(_bt_var BULLET_COLLISION_LIBRARY)
  elseif(_bt_lib STREQUAL "BulletDynamics")
    set(_bt_var BULLET_DYNAMICS_LIBRARY)
  elseif(_bt_lib STREQUAL "LinearMath")
    set(_bt_var BULLET_MATH_LIBRARY)
  else()
    set(_bt_var BULLET_SOFTBODY_LIBRARY)
  endif()
  find_library(${_bt_var} NAMES ${_bt_lib}-float64 NO_CACHE)
  set(${_bt_var} "${${_bt_var}}" CACHE FILEPATH "Bullet ${_bt_lib} (float64)")
endforeach()
find_package(Bullet REQUIRED)
if(NOT BULLET_COLLISION_LIBRARY MATCHES "float64")
  message(FATAL_ERROR "hapticsim needs Bullet's double-precision libraries (BulletCollision-float64); "
                      "found ${BULLET_COLLISION_LIBRARY}. Install libbullet-dev (Debian 12 ships both).")
endif()

# ---------------------------------------------------------------------------------------------
# hapticsim_core: the Python-free engine.
# ---------------------------------------------------------------------------------------------
file(GLOB_RECURSE HAPTICSIM_CORE_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/*.cpp)
list(FILTER HAPTICSIM_CORE_SOURCES EXCLUDE REGEX ".*/cpp/src/bindings/.*")
add_library(hapticsim_core STATIC ${HAPTICSIM_CORE_SOURCES})
target_include_directories(hapticsim_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include)
target_include_directories(hapticsim_core SYSTEM PUBLIC ${BULLET_INCLUDE_DIRS})
target_compile_definitions(hapticsim_core PUBLIC BT_USE_DOUBLE_PRECISION)
target_link_libraries(hapticsim_core PUBLIC Eigen3::Eigen fcl ${BULLET_COLLISION_LIBRARY} ${BULLET_MATH_LIBRARY})
# Panda kinematics (robot/panda.cpp): Bullet's Featherstone btMultiBody, in BulletDynamics-float64.
target_link_libraries(hapticsim_core PUBLIC ${BULLET_DYNAMICS_LIBRARY})
target_compile_options(hapticsim_core PRIVATE -Wall -Wextra)

# ---------------------------------------------------------------------------------------------
# Tests: one GoogleTest binary, every test registered with CTest.
# ---------------------------------------------------------------------------------------------
if(HAPTICSIM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB_RECURSE HAPTICSIM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/cpp/*.cpp)
  # Only the test sources whose paths match this regular expression (empty: all). scripts/test.sh builds
  # the TSan binary from the threaded tests' sources only, instead of compiling every test under TSan.
  set(HAPTICSIM_TEST_SOURCES_REGEX "" CACHE STRING "Test sources to build (regular expression; empty: all)")
  if(HAPTICSIM_TEST_SOURCES_REGEX)
    list(FILTER HAPTICSIM_TEST_SOURCES INCLUDE REGEX "${HAPTICSIM_TEST_SOURCES_REGEX}")
    if(NOT HAPTICSIM_TEST_SOURCES)
      message(FATAL_ERROR "HAPTICSIM_TEST_SOURCES_REGEX: no file under tests/cpp matches "
                          "'${HAPTICSIM_TEST_SOURCES_REGEX}'")
    endif()
  endif()
  add_executable(hapticsim_tests ${HAPTICSIM_TEST_SOURCES})
  target_include_directories(hapticsim_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests/cpp)
  target_link_libraries(hapticsim_tests PRIVATE hapticsim_core GTest::gtest GTest::gtest_main)
  target_compile_options(hapticsim_tests PRIVATE -Wall -Wextra)
  if(HAPTICSIM_SANITIZE)
    # Long loops (ticks, random poses) run fewer iterations under sanitizers (SoakCount in
    # tests/cpp/test_util.hpp), where one costs 10-50x more; a build without sanitizers runs them all.
    target_compile_definitions(hapticsim_tests PRIVATE HAPTICSIM_SANITIZER_BUILD=1)
  endif()
  include(GoogleTest)
  # Tests whose suite name contains "WallClock" assert on wall-clock time: they get the label
  # `wallclock` and run serially, so `ctest -LE wallclock -j N` stays free of timing and
  # `ctest -L wallclock` runs them alone (scripts/test.sh does both).
  gtest_discover_tests(hapticsim_tests TEST_FILTER "-*WallClock*" DISCOVERY_TIMEOUT 120)
  gtest_discover_tests(hapticsim_tests TEST_FILTER "*WallClock*" DISCOVERY_TIMEOUT 120
                       PROPERTIES LABELS wallclock RUN_SERIAL TRUE)
endif()

# Panda kinematics benchmark (Bullet model vs the hand-written reference chain), built only when asked.
option(HAPTICSIM_BUILD_BENCHMARKS "Build benchmarks/bench_robot (C++ Panda kinematics benchmark)" OFF)
if(HAPTICSIM_BUILD_BENCHMARKS)
  add_executable(bench_robot benchmarks/bench_robot.cpp tests/cpp/robot/panda_reference.cpp)
  target_include_directories(bench_robot PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests/cpp)
  target_link_libraries(bench_robot PRIVATE hapticsim_core)
  target_compile_options(bench_robot PRIVATE -Wall -Wextra)
endif()

# ---------------------------------------------------------------------------------------------
# Python extension hapticsim._core (thin bindings only).
# ---------------------------------------------------------------------------------------------
if(HAPTICSIM_BUILD_PYTHON)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.12 CONFIG REQUIRED)
  file(GLOB HAPTICSIM_BINDING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/bindings/*.cpp)
  pybind11_add_module(_core ${HAPTICSIM_BINDING_SOURCES})
  target_link_libraries(_core PRIVATE hapticsim_core)
  target_compile_options(_core PRIVATE -Wall -Wextra)
  target_compile_definitions(_core PRIVATE HAPTICSIM_VERSION="${PROJECT_VERSION}")
  install(TARGETS _core LIBRARY DESTINATION hapticsim)
endif()
