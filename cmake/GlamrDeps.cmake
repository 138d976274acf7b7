# Finds every dependency; a missing one stops configuration with the Debian package to install.
# `bash scripts/install-deps.sh` installs them all.

macro(glamr_require pkg debian)
  find_package(${pkg} ${ARGN} QUIET)
  if(NOT ${pkg}_FOUND)
    message(FATAL_ERROR "GLAMR-Bench needs ${pkg}: install the Debian package '${debian}' "
                        "(sudo apt-get install ${debian}), or run scripts/install-deps.sh")
  endif()
endmacro()

find_package(PkgConfig QUIET)
if(NOT PKG_CONFIG_FOUND)
  message(FATAL_ERROR "GLAMR-Bench needs pkg-config: install the Debian package 'pkg-config'")
endif()
macro(glamr_require_pc var module debian)
  pkg_check_modules(${var} QUIET IMPORTED_TARGET ${module})
  if(NOT ${var}_FOUND)
    message(FATAL_ERROR "GLAMR-Bench needs ${module}: install the Debian package '${debian}' "
                        "(sudo apt-get install ${debian}), or run scripts/install-deps.sh")
  endif()
endmacro()

glamr_require(Eigen3 libeigen3-dev 3.3 NO_MODULE)
glamr_require(ZLIB zlib1g-dev)

glamr_require(yaml-cpp libyaml-cpp-dev)
glamr_require(nlohmann_json nlohmann-json3-dev)
glamr_require(CLI11 libcli11-dev)
glamr_require(GTest libgtest-dev)
glamr_require(OpenCV libopencv-dev)
glamr_require(Ceres libceres-dev)
glamr_require(TinyGLTF libtinygltf-dev)
glamr_require(embree libembree-dev 3)
glamr_require(Torch libtorch-dev)
glamr_require_pc(LIBZIP libzip libzip-dev)
glamr_require_pc(STB stb libstb-dev)
glamr_require_pc(OSMESA osmesa libosmesa6-dev)
glamr_require_pc(EGL egl libegl-dev)
