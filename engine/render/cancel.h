// Cancelling a render: a Progress callback (integrator.h) throws Interrupted to stop
// the render at that progress point. Every progress point is on the rendering thread,
// outside any TBB parallel region and after a blocking read of the OpenCL queue, so
// no host task or kernel is in flight while the exception unwinds.
#pragma once

#include <stdexcept>

namespace apm {

class Interrupted : public std::runtime_error {
  public:
    Interrupted() : std::runtime_error("interrupted") {}
};

}  // namespace apm
