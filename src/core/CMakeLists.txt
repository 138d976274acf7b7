glamr_module(glamr_core
  SOURCES rotation.cc ndarray.cc npy.cc fs.cc progress.cc config.cc
  DEPS Eigen3::Eigen nlohmann_json::nlohmann_json yaml-cpp
  PRIVATE_DEPS PkgConfig::LIBZIP ZLIB::ZLIB)
