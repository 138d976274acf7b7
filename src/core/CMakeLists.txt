glamr_module(glamr_core
  DEPS Eigen3::Eigen nlohmann_json::nlohmann_json yaml-cpp
  PRIVATE_DEPS PkgConfig::LIBZIP ZLIB::ZLIB)
