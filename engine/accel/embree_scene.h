// The same primitives as an Embree scene (rtcIntersect/rtcOccluded): the independent
// oracle against which the tests check the OpenCL traversal, and the reference rate
// of the benchmark. One Embree geometry per primitive, so geomID = input index.
#pragma once

#include <embree3/rtcore.h>

#include <vector>

#include "apm/abi.h"

namespace apm {

class EmbreeScene {
  public:
    explicit EmbreeScene(const std::vector<abi::Prim>& prims);
    ~EmbreeScene();
    EmbreeScene(const EmbreeScene&) = delete;
    EmbreeScene& operator=(const EmbreeScene&) = delete;
    RTCScene scene() const { return scene_; }

  private:
    RTCDevice device_;
    RTCScene scene_;
};

}  // namespace apm
