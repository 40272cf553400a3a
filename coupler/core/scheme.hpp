// Coupling schemes (preCICE-style), independent of the transport: a scheme only decides who
// receives what, when, through the Exchange the coupler implements.
//
//   explicit serial (the document's staggered scheme), per window k:
//       fluid window k -> forces to the structure -> N structure steps -> displacements back
//   explicit parallel: both advance window k on the other's window k-1 output, then swap.
//
// Seams for implicit schemes: Exchange::send() takes a WindowControl (checkpoint write/read,
// converged), and Exchange exposes the interface values as Eigen vectors so that a scheme can
// compute residuals and apply an Acceleration (coupler/core/acceleration.hpp).
#pragma once
#include "schema/codec.hpp"

#include <memory>
#include <string>

namespace fsi::coupler {

enum class Side { Fluid = 0, Structure = 1 };

struct WindowControl {
  wire::Checkpoint checkpoint = wire::Checkpoint::None;
  bool converged = false;
  bool end = false;  // the run is over after this input
};

class Exchange {
 public:
  virtual ~Exchange() = default;
  // Wait for `side`'s output of the window (iteration) whose input it was sent last.
  virtual void receive(Side side) = 0;
  // Send `side` its next input, computed from the other side's latest output (mapped and
  // converted to `side`'s units); zero before the other side produced anything.
  virtual void send(Side side, const WindowControl& control) = 0;
};

struct WindowReport {
  unsigned iterations = 1;
  bool converged = true;
};

class CouplingScheme {
 public:
  virtual ~CouplingScheme() = default;
  virtual SchemeKind kind() const = 0;
  virtual void start(Exchange& x) = 0;                                  // the first inputs
  virtual WindowReport run_window(unsigned window, bool last, Exchange& x) = 0;
};

class ExplicitSerial final : public CouplingScheme {
 public:
  SchemeKind kind() const override { return SchemeKind::ExplicitSerial; }
  void start(Exchange& x) override;
  WindowReport run_window(unsigned window, bool last, Exchange& x) override;
};

class ExplicitParallel final : public CouplingScheme {
 public:
  SchemeKind kind() const override { return SchemeKind::ExplicitParallel; }
  void start(Exchange& x) override;
  WindowReport run_window(unsigned window, bool last, Exchange& x) override;
};

// Throws std::invalid_argument for schemes not implemented yet (implicit: the FSI issue).
std::unique_ptr<CouplingScheme> make_scheme(SchemeKind kind);

}  // namespace fsi::coupler
