# Tests mirror native/: one binary per library.
add_library(lumitree_test_main STATIC test_main.cc)
target_link_libraries(lumitree_test_main PUBLIC GTest::gtest)

lumitree_test(util_test
  SOURCES util/atomic_file_test.cc util/check_test.cc util/float_rank_test.cc util/parallel_test.cc
          util/thread_pool_test.cc util/output_guard_test.cc
  DEPS lumitree_util)
lumitree_test(geometry_test
  SOURCES geometry/camera_test.cc geometry/direction_map_test.cc
  DEPS lumitree_geometry)
lumitree_test(io_test
  SOURCES io/dataset_test.cc io/exr_view_test.cc io/json_fields_test.cc
  DEPS lumitree_io PkgConfig::OIIO)
lumitree_test(lightfield_test
  SOURCES lightfield/octree_test.cc lightfield/direction_quadtree_test.cc lightfield/sample_test.cc
          lightfield/leaf_order_test.cc
          lightfield/leaf_normals_test.cc lightfield/leaf_surface_test.cc
          lightfield/partition_test.cc
  DEPS lumitree_lightfield)
lumitree_test(appearance_test
  SOURCES appearance/background_test.cc appearance/global_appearance_test.cc
          appearance/model_terms_test.cc appearance/normal_gradients_test.cc
          appearance/spot_cone_test.cc
  DEPS lumitree_appearance)
lumitree_test(render_test
  SOURCES render/surfel_renderer_test.cc render/surfel_lanes_test.cc
  DEPS lumitree_render)
lumitree_test(metrics_test
  SOURCES metrics/image_metrics_test.cc
  DEPS lumitree_metrics)
lumitree_test(fit_test
  SOURCES fit/phong_cost_test.cc fit/highlight_graph_test.cc fit/phong_fit_test.cc
          fit/degenerate_test.cc fit/colour_term_test.cc
  DEPS lumitree_fit)
lumitree_test(scene_test
  SOURCES scene/light_estimate_test.cc scene/light_truth_test.cc scene/materials_visibility_test.cc scene/material_fit_test.cc
          scene/light_refine_test.cc scene/global_fit_stages_test.cc
          scene/shading_light_fit_test.cc scene/shading_light_search_test.cc
          scene/environment_fit_test.cc scene/spot_light_try_test.cc scene/shadow_rays_test.cc
  DEPS lumitree_scene)
# The method registry, and every method's model file read back through it.
lumitree_test(methods_test
  SOURCES methods/registry_test.cc methods/model_file_test.cc
  DEPS lumitree_methods)
# The whole native pipeline on synthetic datasets written on the fly.
lumitree_test(pipeline_test
  SOURCES pipeline/edges_test.cc
  DEPS lumitree_fit lumitree_render PkgConfig::OIIO)
