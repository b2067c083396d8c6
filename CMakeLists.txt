# npoint's compiled core: one nanobind extension, npoint._core (C++17, Eigen). Built by
# scikit-build-core from pyproject.toml: `pip install .` or `make` (editable).
cmake_minimum_required(VERSION 3.18)
project(npoint_core LANGUAGES NONE)

include(CheckLanguage)
check_language(CXX)
if(NOT CMAKE_CXX_COMPILER)
  message(FATAL_ERROR
    "npoint: no C++ compiler found. The compiled core needs a C++17 compiler (GCC >= 8 or "
    "Clang >= 7): on Debian/Ubuntu `apt-get install g++`, on macOS `xcode-select --install`.")
endif()
enable_language(CXX)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# NumPy's headers: output arrays are made with its C API (src/bindings_common.hpp). Built
# against NumPy >= 2 (a build requirement) for the API of NumPy 1.23 (NPY_TARGET_VERSION
# below), the extension runs with the NumPy >= 1.24 the package requires (checked with 1.26.4).
find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module NumPy)

execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)

# Eigen: the pinned header-only copy of the build requirement cmeel-eigen (PyPI), found in the
# build environment's site-packages; a system Eigen (libeigen3-dev) is used if that is absent.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
    "import os, sys; print(';'.join(os.path.join(p, 'cmeel.prefix') for p in sys.path if os.path.isdir(os.path.join(p, 'cmeel.prefix'))))"
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE NPOINT_CMEEL_PREFIX)
list(APPEND CMAKE_PREFIX_PATH ${NPOINT_CMEEL_PREFIX})
find_package(Eigen3 3.3 NO_MODULE)
if(NOT Eigen3_FOUND)
  message(FATAL_ERROR
    "npoint: Eigen 3 not found. It is a build requirement (cmeel-eigen from PyPI); "
    "`pip install .` installs it in the build environment. Without build isolation run "
    "`pip install cmeel-eigen`, or install the system package (apt-get install libeigen3-dev).")
endif()

nanobind_add_module(_core NB_STATIC src/bindings.cpp src/bindings_kernels.cpp src/bindings_robust.cpp
  src/linalg.cpp)
target_include_directories(_core PRIVATE src)
target_link_libraries(_core PRIVATE Eigen3::Eigen Python::NumPy)
target_compile_features(_core PRIVATE cxx_std_17)
# The error analysis of the verdict (docs/notes/rigour.md) assumes IEEE-754 binary64 with
# rounding to nearest and no reassociation: no fast-math, no contraction into FMA (which would
# also make results depend on the machine). -O3 (not -O2): 26 % faster solves, same IEEE semantics.
target_compile_options(_core PRIVATE -O3 -ffp-contract=off -fno-fast-math -Wall)
# All our matrices are small (≤ 15 × 15 fixed, ≤ 23 dynamic): coefficient-based products for
# them, not Eigen's blocked GEMM (whose packing dominated the 9×9 × 9×5 products of the
# Newton step and the canonical-frame transforms: 10–15 % of a solve).
target_compile_definitions(_core PRIVATE EIGEN_GEMM_TO_COEFFBASED_THRESHOLD=48
  NPY_TARGET_VERSION=NPY_1_23_API_VERSION)
find_package(Threads REQUIRED)
target_link_libraries(_core PRIVATE Threads::Threads)

install(TARGETS _core LIBRARY DESTINATION npoint)
