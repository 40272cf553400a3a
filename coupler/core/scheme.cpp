#include "core/scheme.hpp"

#include <stdexcept>

namespace fsi::coupler {

void ExplicitSerial::start(Exchange& x) {
  x.send(Side::Fluid, {});  // window 0: the structure at rest (zero displacement and velocity)
}

WindowReport ExplicitSerial::run_window(unsigned, bool last, Exchange& x) {
  x.receive(Side::Fluid);                     // fluid advanced window k: marker forces
  x.send(Side::Structure, {.end = false});    // forces of window k -> structure, N sub-steps
  x.receive(Side::Structure);                 // displacements and velocities at t_{k+1}
  x.send(Side::Fluid, {.end = last});         // -> fluid, input of window k+1
  if (last) x.send(Side::Structure, {.end = true});
  return {};
}

void ExplicitParallel::start(Exchange& x) {
  x.send(Side::Fluid, {});
  x.send(Side::Structure, {});
}

WindowReport ExplicitParallel::run_window(unsigned, bool last, Exchange& x) {
  x.receive(Side::Fluid);      // both advance window k concurrently on window k-1 data
  x.receive(Side::Structure);
  x.send(Side::Fluid, {.end = last});
  x.send(Side::Structure, {.end = last});
  return {};
}

std::unique_ptr<CouplingScheme> make_scheme(SchemeKind kind) {
  switch (kind) {
    case SchemeKind::ExplicitSerial: return std::make_unique<ExplicitSerial>();
    case SchemeKind::ExplicitParallel: return std::make_unique<ExplicitParallel>();
    default:
      throw std::invalid_argument(std::string("coupling scheme '") + scheme_name(kind) +
                                  "' is not implemented yet; accepted: explicit-serial, explicit-parallel");
  }
}

}  // namespace fsi::coupler
