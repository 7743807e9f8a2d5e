cmake_minimum_required(VERSION 3.16)
project(explore)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-Wall -Wextra)

# The venv that the env hook puts on PATH (set by `make build`).
set(EXPLORE_VENV_DIR "${CMAKE_CURRENT_SOURCE_DIR}/.venv" CACHE PATH "Python venv of the project")

find_package(catkin REQUIRED COMPONENTS
  roscpp rospy std_msgs std_srvs geometry_msgs sensor_msgs nav_msgs rosgraph_msgs
  tf2_ros tf2_msgs visualization_msgs actionlib actionlib_msgs move_base_msgs
  message_generation)

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet)
find_package(Ceres REQUIRED)
find_package(ompl REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(PNG REQUIRED)
set(PYBIND11_PYTHON_VERSION ${PYTHON_VERSION})
# pybind11 >= 2.12 (the venv's, see requirements.txt): older ones break on NumPy 2.
find_package(pybind11 2.12 CONFIG REQUIRED)

catkin_python_setup()

add_message_files(FILES Bumper.msg Odometer.msg)
add_service_files(FILES ResetSim.srv LoadWorld.srv)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

catkin_add_env_hooks(50.explore_venv SHELLS sh DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/cmake/env-hooks)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES explore_core
  CATKIN_DEPENDS message_runtime roscpp rospy std_msgs std_srvs geometry_msgs sensor_msgs
                 nav_msgs rosgraph_msgs tf2_ros visualization_msgs actionlib actionlib_msgs
                 move_base_msgs)

# ROS-free C++ core: every src/<subsystem>/*.cpp except the tests beside them.
set(EXPLORE_SUBSYSTEMS grid sim slam nav env)
set(EXPLORE_CORE_SOURCES)
set(EXPLORE_GTEST_SOURCES)
foreach(SUB ${EXPLORE_SUBSYSTEMS})
  file(GLOB SUB_SOURCES CONFIGURE_DEPENDS src/${SUB}/*.cpp)
  file(GLOB SUB_TESTS CONFIGURE_DEPENDS src/${SUB}/*_test.cpp)
  list(FILTER SUB_SOURCES EXCLUDE REGEX "_test\\.cpp$")
  list(APPEND EXPLORE_CORE_SOURCES ${SUB_SOURCES})
  list(APPEND EXPLORE_GTEST_SOURCES ${SUB_TESTS})
endforeach()
add_library(explore_core ${EXPLORE_CORE_SOURCES})
target_include_directories(explore_core PUBLIC include ${OMPL_INCLUDE_DIRS})
target_link_libraries(explore_core PUBLIC Eigen3::Eigen Ceres::ceres PkgConfig::BULLET yaml-cpp
  PNG::PNG ${OMPL_LIBRARIES})

# Thin ROS nodes.
include_directories(${catkin_INCLUDE_DIRS})
add_executable(explore_sim src/nodes/sim_node.cpp)
target_link_libraries(explore_sim explore_core ${catkin_LIBRARIES})
add_dependencies(explore_sim ${PROJECT_NAME}_generate_messages_cpp)
add_executable(explore_slam src/nodes/slam_node.cpp)
target_link_libraries(explore_slam explore_core ${catkin_LIBRARIES})
add_executable(explore_nav src/nodes/nav_node.cpp)
target_link_libraries(explore_nav explore_core ${catkin_LIBRARIES})
add_dependencies(explore_nav ${PROJECT_NAME}_generate_messages_cpp)
add_executable(explore_safety src/nodes/safety_node.cpp)
target_link_libraries(explore_safety explore_core ${catkin_LIBRARIES})

# Python bindings: explore._core
# One bindings file per subsystem (src/bindings/<subsystem>_bindings.cpp), joined in module.cpp.
set(EXPLORE_BINDING_SOURCES src/bindings/module.cpp src/bindings/nav_bindings.cpp
  src/bindings/slam_bindings.cpp src/bindings/env_bindings.cpp)
pybind11_add_module(_core NO_EXTRAS ${EXPLORE_BINDING_SOURCES})
target_link_libraries(_core PRIVATE explore_core)
set_target_properties(_core PROPERTIES LIBRARY_OUTPUT_DIRECTORY
  ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_PYTHON_DESTINATION})

# Scripts run from the source tree (`#!/usr/bin/env python3`, the venv on PATH through the env
# hook); catkin_install_python would add devel relays that rosrun sees as duplicates.
file(GLOB EXPLORE_SCRIPTS scripts/*)
install(PROGRAMS ${EXPLORE_SCRIPTS} DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(TARGETS explore_core explore_sim explore_slam explore_nav explore_safety
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(TARGETS _core LIBRARY DESTINATION ${CATKIN_PACKAGE_PYTHON_DESTINATION})
install(DIRECTORY include/ DESTINATION ${CATKIN_GLOBAL_INCLUDE_DESTINATION})
install(DIRECTORY launch urdf worlds config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # gtests live beside the code they test (src/<subsystem>/foo_test.cpp).
  catkin_add_gtest(explore_core_test ${EXPLORE_GTEST_SOURCES})
  target_link_libraries(explore_core_test explore_core gtest_main)
  target_compile_definitions(explore_core_test PRIVATE
    EXPLORE_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

  catkin_run_tests_target(pytest explore_pytest explore_pytest.xml
    COMMAND "${PYTHON_EXECUTABLE} -m pytest ${CMAKE_CURRENT_SOURCE_DIR}/test -q -p no:cacheprovider --junitxml=${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/explore_pytest.xml"
    DEPENDENCIES _core ${PROJECT_NAME}_generate_messages)

  find_package(rostest REQUIRED)
  file(GLOB EXPLORE_ROSTESTS CONFIGURE_DEPENDS test/*.test)
  foreach(T ${EXPLORE_ROSTESTS})
    add_rostest(${T} DEPENDENCIES explore_sim explore_slam explore_nav explore_safety _core)
  endforeach()
endif()
