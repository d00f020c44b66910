# shgrain MeshLab filter plugin (GPL-3.0-or-later, see LICENSE).
#
# Configure once per host:
#   cmake -S meshlab-filter -B build -DSHG_HOST=2025 -DMESHLAB_SRC=<meshlab 2025.07 source>
#         -DMESHLAB_COMMON_DIR=<pymeshlab>/lib -DSHGRAIN_INCLUDE=<repo>/include
#         -DSHGRAIN_LIB_DIR=<dir holding libshgrain.so>
#   cmake -S meshlab-filter -B build -DSHG_HOST=2020 -DMESHLAB_SRC=<meshlab 2020.09 source>
#         -DMESHLAB_COMMON_DIR=/usr/lib/x86_64-linux-gnu/meshlab ...
# The MeshLab sources are used for their headers only (.ci/install-meshlab.sh unpacks them
# from Debian's source packages into /opt/shgrain-cache/meshlab).
cmake_minimum_required(VERSION 3.16)
project(filter_shgrain CXX)

set(SHG_HOST "2025" CACHE STRING "2025 (pymeshlab 2025.07, double) or 2020 (desktop MeshLab 2020.09, float)")
set(MESHLAB_SRC "" CACHE PATH "unpacked MeshLab source tree of the host's version")
set(MESHLAB_COMMON_DIR "" CACHE PATH "folder holding the host's libmeshlab-common.so")
set(SHGRAIN_INCLUDE "" CACHE PATH "folders holding shgrain.h and shgrain.hpp (;-separated)")
set(SHGRAIN_LIB_DIR "" CACHE PATH "folder holding libshgrain.so")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_AUTOMOC ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Qt5 REQUIRED COMPONENTS Core Gui Widgets OpenGL Xml)
find_package(Eigen3 REQUIRED NO_MODULE)

add_library(filter_shgrain MODULE filter_shgrain.cpp shgrain_host.cpp shgrain_host.h)
target_compile_definitions(filter_shgrain PRIVATE SHG_HOST=${SHG_HOST})
if(SHG_HOST STREQUAL "2025")
  target_compile_definitions(filter_shgrain PRIVATE MESHLAB_SCALAR=double MESHLAB_VERSION=2025.07)
  set(VCG_DIR ${MESHLAB_SRC}/src/vcglib)
elseif(SHG_HOST STREQUAL "2020")
  target_compile_definitions(filter_shgrain PRIVATE MESHLAB_SCALAR=float)
  set(VCG_DIR ${MESHLAB_SRC}/vcglib)
else()
  message(FATAL_ERROR "SHG_HOST must be 2025 or 2020")
endif()
# MeshLab/vcglib headers as SYSTEM: their own warnings are not ours.
target_include_directories(filter_shgrain SYSTEM PRIVATE ${MESHLAB_SRC}/src ${VCG_DIR})
target_include_directories(filter_shgrain PRIVATE ${SHGRAIN_INCLUDE} ${CMAKE_CURRENT_SOURCE_DIR})
# -ffp-contract=off: no fused multiply-adds, so the few sums done here (toWorld) round as the
# library's do.
target_compile_options(filter_shgrain PRIVATE -Wall -Wextra -ffp-contract=off)
target_link_directories(filter_shgrain PRIVATE ${MESHLAB_COMMON_DIR} ${SHGRAIN_LIB_DIR})
# -lshgrain (not the full path): a Rust cdylib has no SONAME, so linking it by path would
# record that path; by name the plugin needs "libshgrain.so", found through the run path
# beside the plugin ($ORIGIN, pymeshlab) or one folder up ($ORIGIN/.., MeshLab 2020.09, whose
# plugins/ folder must hold plugins only).
target_link_libraries(filter_shgrain PRIVATE meshlab-common shgrain
  Qt5::Core Qt5::Gui Qt5::Widgets Qt5::OpenGL Qt5::Xml Eigen3::Eigen)
set_target_properties(filter_shgrain PROPERTIES
  PREFIX "lib" OUTPUT_NAME "filter_shgrain"
  BUILD_RPATH "\$ORIGIN;\$ORIGIN/.." INSTALL_RPATH "\$ORIGIN;\$ORIGIN/.."
  BUILD_WITH_INSTALL_RPATH ON SKIP_BUILD_RPATH OFF)
target_link_options(filter_shgrain PRIVATE -Wl,--no-undefined)
