# Two libraries: glamr_nn_infer runs the networks without LibTorch (weights_reader.cc reads the
# weights files, eigen_layers.cc computes the layers in Eigen, infiller.cc and trajpred.cc hold
# the inference); glamr_nn adds everything that needs LibTorch (the torch networks, training,
# Save and random initialisation, ConvAE, `glamr model checksum`). Programs that only run the
# networks (glamr-run) link glamr_nn_infer alone and so never load libtorch.
set(nn_infer_sources nn_common.cc weights_reader.cc eigen_layers.cc infiller.cc trajpred.cc)
list(TRANSFORM nn_infer_sources PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
add_library(glamr_nn_infer STATIC ${nn_infer_sources})
target_include_directories(glamr_nn_infer PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(glamr_nn_infer PUBLIC glamr_motion PRIVATE PkgConfig::LIBZIP nlohmann_json::nlohmann_json)
glamr_warnings(glamr_nn_infer)

file(GLOB nn_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM nn_sources ${nn_infer_sources})
add_library(glamr_nn STATIC ${nn_sources})
target_include_directories(glamr_nn PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(glamr_nn PUBLIC glamr_nn_infer glamr_motion PRIVATE ${TORCH_LIBRARIES} nlohmann_json::nlohmann_json)
glamr_warnings(glamr_nn)
