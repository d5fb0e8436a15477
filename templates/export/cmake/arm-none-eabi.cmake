# arm-none-eabi.cmake: a CMake toolchain file for bare-metal Cortex-M with the GNU Arm toolchain and
# newlib (Debian: gcc-arm-none-eabi libnewlib-arm-none-eabi). Part of a `hybridgen export`.
#   cmake -S . -B build/cmake-an500 -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi.cmake -DHG_BOARD=mps2-an500
# HG_BOARD picks the CPU: mps2-an386 (default) Cortex-M4F with its single-precision FPU, mps2-an500
# Cortex-M7 with a double-precision FPU. Set HG_CROSS for a toolchain not on PATH (a prefix such as
# /opt/arm/bin/arm-none-eabi-).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)
if(NOT DEFINED HG_CROSS)
  set(HG_CROSS arm-none-eabi-)
endif()
set(CMAKE_C_COMPILER ${HG_CROSS}gcc)
set(CMAKE_AR ${HG_CROSS}ar)
set(CMAKE_RANLIB ${HG_CROSS}ranlib)
# No executable can run while CMake probes the compiler: probe with a static library.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES HG_BOARD HG_CROSS)

if(NOT DEFINED HG_BOARD)
  set(HG_BOARD mps2-an386)
endif()
if(HG_BOARD STREQUAL "mps2-an386")
  set(HG_CPU_FLAGS "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard")
elseif(HG_BOARD STREQUAL "mps2-an500")
  set(HG_CPU_FLAGS "-mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard")
else()
  message(FATAL_ERROR "arm-none-eabi.cmake: HG_BOARD must be mps2-an386 or mps2-an500, not '${HG_BOARD}'")
endif()
set(CMAKE_C_FLAGS_INIT "${HG_CPU_FLAGS} -ffunction-sections -fdata-sections")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${HG_CPU_FLAGS}")

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
