# Libraries, each linked only to those above it in this list:
#   util -> geometry -> io -> lightfield -> appearance -> fit -> scene -> methods (the method
#   registry); render, metrics beside fit; then app -> lumitree
# Only io touches image files: EXR through OpenEXR, PNG through libpng, and Yee's metric (for
# metrics) through the OpenImageIO module it loads on first use;
# fit and scene touch Ceres.
lumitree_library(util
  SOURCES util/allocator.cc util/atomic_file.cc util/checksum.cc util/output_guard.cc
          util/scratch_file.cc
          util/progress.cc util/thread_pool.cc util/read_file.cc
  DEPS Eigen3::Eigen Threads::Threads)
lumitree_library(geometry
  SOURCES geometry/camera.cc geometry/direction_map.cc
  DEPS lumitree_util)
lumitree_library(io
  SOURCES io/dataset.cc io/dataset_merge.cc io/json_fields.cc io/exr_view.cc io/image_write.cc
          io/ply_writer.cc io/oiio_loader.cc
  DEPS lumitree_geometry nlohmann_json::nlohmann_json
  PRIVATE_DEPS PkgConfig::OPENEXR PkgConfig::PNG ${CMAKE_DL_LIBS})
# OpenImageIO (Yee's metric) as a module loaded on first use: Debian's brings a few
# hundred libraries, whose loading every command would otherwise pay (native/README.md,
# "Libraries").
add_library(lumitree_oiio MODULE io/oiio_module.cc)
target_link_libraries(lumitree_oiio PRIVATE PkgConfig::OIIO)
set_target_properties(lumitree_oiio PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib
                                               CXX_VISIBILITY_PRESET hidden)
target_compile_definitions(lumitree_io PRIVATE
  LUMITREE_OIIO_MODULE_NAME="$<TARGET_FILE_NAME:lumitree_oiio>"
  LUMITREE_OIIO_MODULE_PATH="$<TARGET_FILE:lumitree_oiio>")
add_dependencies(lumitree_io lumitree_oiio)
lumitree_library(lightfield
  SOURCES lightfield/octree.cc lightfield/direction_quadtree.cc lightfield/leaf_order.cc
          lightfield/light_field.cc lightfield/unproject.cc lightfield/leaf_build.cc
          lightfield/sample_buckets.cc lightfield/bucketed_build.cc
          lightfield/leaf_surface.cc
          lightfield/leaf_normals.cc lightfield/partition.cc lightfield/part_samples.cc
  DEPS lumitree_io)
lumitree_library(appearance
  SOURCES appearance/background.cc appearance/raw_appearance.cc appearance/model_parts.cc
          appearance/diffuse_appearance.cc appearance/lobe_appearance.cc
          appearance/intuitive_appearance.cc appearance/sh_appearance.cc
          appearance/global_appearance.cc appearance/normal_gradients.cc
          appearance/environment_term.cc
          appearance/model_file.cc appearance/model_terms.cc appearance/surfels.cc
  DEPS lumitree_lightfield)
lumitree_library(fit
  SOURCES fit/observations.cc fit/highlight_graph.cc fit/phong_fit.cc fit/intuitive_fit.cc
          fit/sh_fit.cc fit/leaf_fitter.cc fit/fit_model.cc fit/colour_term.cc fit/terms.cc
  DEPS lumitree_appearance Ceres::ceres nlohmann_json::nlohmann_json)
lumitree_library(scene
  SOURCES scene/light_rays.cc scene/light_estimate.cc scene/materials.cc scene/visibility.cc
          scene/material_fit.cc scene/light_refine.cc scene/light_worth.cc scene/lobe_choice.cc
          scene/environment_fit.cc scene/shading_light_fit.cc scene/shading_light_search.cc
          scene/area_light_try.cc
          scene/spot_light_try.cc
          scene/shadow_rays.cc
          scene/penumbra_size.cc scene/material_join.cc
          scene/global_fit_stages.cc
          scene/global_fit.cc scene/light_truth.cc
  DEPS lumitree_fit lumitree_lightfield Ceres::ceres)
lumitree_library(methods
  SOURCES methods/registry.cc methods/model_reader.cc
  DEPS lumitree_scene nlohmann_json::nlohmann_json)
lumitree_library(render
  SOURCES render/surfel_renderer.cc render/surfel_lanes.cc
  DEPS lumitree_appearance)
# The cast's per-lane loops select between computed floats; GCC keeps such selects as branches
# (and the loops scalar) while floating-point traps are observable. Nothing here reads the FP
# status flags, and the flag changes no result.
# ProjectBlock's AVX2 clone must give the baseline's bits, so no multiply-add is fused.
target_compile_options(lumitree_render PRIVATE -fno-trapping-math -ffp-contract=off)
lumitree_library(metrics
  SOURCES metrics/image_metrics.cc metrics/yee.cc
  DEPS lumitree_io)
lumitree_library(app
  SOURCES app/reconstruct_command.cc app/render_command.cc app/compare_command.cc
          app/part_commands.cc
          app/export_command.cc app/info_command.cc app/normals_command.cc app/methods_command.cc
          app/dataset_command.cc
  DEPS lumitree_methods lumitree_render lumitree_metrics)

add_executable(lumitree app/main.cc)
target_link_libraries(lumitree PRIVATE lumitree_app CLI11::CLI11)

add_executable(lumitree_bench bench/kernels_bench.cc)
target_link_libraries(lumitree_bench PRIVATE lumitree_scene lumitree_render benchmark::benchmark)

add_executable(lumitree_bench_core bench/core_bench.cc)
target_link_libraries(lumitree_bench_core PRIVATE lumitree_methods lumitree_render nlohmann_json::nlohmann_json)
