#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace lumitree {

// One light-field sample (the thesis, §2.3): the colour a train view saw at a surface point and the
// unit direction from that point towards the camera, in the world frame.
struct LightFieldSample {
  Eigen::Vector3f rgb;            // linear radiance
  Eigen::Vector3f dir_to_camera;  // unit, world frame
  uint32_t view;                  // index into the dataset's frames
  // Where on the leaf's surfel the sample was seen: its offset from the leaf's mean point in the
  // leaf's tangent basis (lightfield/leaf_surface.h), metres. Zero until the leaf is built.
  Eigen::Vector2f uv_m = Eigen::Vector2f::Zero();
};

}  // namespace lumitree
