cmake_minimum_required(VERSION 3.16)
project(liggghts_attrition CXX)

# Debian's LIGGGHTS-PUBLIC 3.8 (packages liggghts, libliggghts-dev, libopenmpi-dev).
set(LIGGGHTS_INCLUDE_DIR /usr/include/liggghts CACHE PATH "LIGGGHTS headers")
find_package(MPI REQUIRED COMPONENTS CXX)
find_library(LIGGGHTS_LIBRARY NAMES liggghts REQUIRED)

# Trap 2: Debian's fix_insert_stream_predefined.h is broken and is included with
# quotes from the header folder itself, so -I cannot override it. Copy the
# folder into the build tree and replace that one file with our stub.
set(ADDON_HEADERS ${CMAKE_BINARY_DIR}/liggghts-include)
file(COPY ${LIGGGHTS_INCLUDE_DIR}/ DESTINATION ${ADDON_HEADERS})
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/src/stub/fix_insert_stream_predefined.h
               ${ADDON_HEADERS}/fix_insert_stream_predefined.h COPYONLY)

add_executable(liggghts-attrition src/main.cpp)
set_target_properties(liggghts-attrition PROPERTIES CXX_STANDARD 11 CXX_STANDARD_REQUIRED ON)
# Trap 1: the generated style_*_model.h are not shipped; src/styles provides them.
target_include_directories(liggghts-attrition PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/src
  ${CMAKE_CURRENT_SOURCE_DIR}/src/styles
  ${ADDON_HEADERS})
target_compile_definitions(liggghts-attrition PRIVATE LAMMPS_GZIP)
target_link_libraries(liggghts-attrition PRIVATE ${LIGGGHTS_LIBRARY} MPI::MPI_CXX)
