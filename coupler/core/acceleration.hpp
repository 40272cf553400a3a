// The acceleration seam for implicit coupling (fixed-point iterations on the interface values).
// coupler/acceleration/ (another room) provides constant under-relaxation, Aitken and IQN-ILS
// behind this interface; the implicit schemes call it once per iteration.
#pragma once
#include <Eigen/Core>
#include <string>

namespace fsi::coupler {

class Acceleration {
 public:
  virtual ~Acceleration() = default;
  virtual std::string name() const = 0;
  // A new window starts (keep or drop the history as the method wants).
  virtual void new_window() = 0;
  // x_in: the input of the iteration just done; x_out: the fixed-point operator's output H(x_in).
  // Returns the next input (e.g. x_in + omega (x_out - x_in)).
  virtual Eigen::VectorXd next_input(const Eigen::VectorXd& x_in, const Eigen::VectorXd& x_out) = 0;
};

}  // namespace fsi::coupler
