// A two-joint BVH (hips with position channels, one leg joint, two frames at 120 fps) shared
// by the motion tests.
#pragma once

namespace glamr::test {

inline constexpr const char* kTinyBvh = R"(HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation
  JOINT Leg
  {
    OFFSET 0 -10 0
    CHANNELS 3 Xrotation Zrotation Yrotation
    End Site
    {
      OFFSET 0 -5 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0083333
1 2 3 0 0 0 0 0 0
0 90 0 90 0 0 90 0 0
)";

}  // namespace glamr::test
