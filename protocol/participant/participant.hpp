// fsi::Participant — what a solver links to take part in a coupled run (preCICE-style).
//
//   fsi::Participant p("structure", endpoint);
//   p.set_role(fsi::Role::Structure);
//   p.set_units(fsi::UnitSystem::si());
//   p.set_time_step(dt_s);  p.set_depth_m(depth);
//   p.set_mesh(nodes_m, volumes_m3);      // or leave empty and call set_mesh() after initialize()
//   p.initialize();                        // Hello -> Welcome (peer mesh, window, substeps)
//   while (p.coupling_ongoing()) {
//     if (p.requires_writing_checkpoint()) save();
//     auto b = p.read("body_force_density");
//     double dt = std::min(dt_s, p.max_time_step());
//     step(b, dt);
//     p.write("displacements", u);  p.write("velocities", v);
//     p.advance(dt);                       // at the end of a window: send, wait for the next input
//     if (p.requires_reading_checkpoint()) restore();
//   }
//   p.finalize();
// On any failure call p.abort(reason) (the destructor does it if finalize() was never reached):
// the coupler stops the other participants naming this one.
#pragma once
#include "schema/codec.hpp"
#include "transport/buffer_pool.hpp"
#include "transport/transport.hpp"

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace fsi {

// A coupling failure (peer died, protocol error, timeout, the coupler stopped the run):
// participants exit with code 4 (conventions.md).
class CouplingError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
inline constexpr int exit_code_coupling_failure = 4;

struct ParticipantOptions {
  transport::Options transport;
  double handshake_timeout_s = 120.0;  // waiting for the Welcome / the first input
  double finalize_timeout_s = 5.0;     // waiting for the coupler's FinalizeAck
  // Tests only: speak another schema version / skip the local checks of write() so that the
  // coupler's own refusals can be exercised.
  std::uint32_t schema_version = proto::schema_version;
  bool skip_local_checks = false;
};

class Participant {
 public:
  Participant(std::string name, std::string endpoint, ParticipantOptions opt = {});
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  // --- declarations (before initialize) ---
  void set_role(Role r);
  void set_units(const UnitSystem& u);
  void set_time_step(double dt);   // own time units
  void set_depth_m(double depth);  // out-of-plane depth of the 2D model
  // Interface mesh in own units (points: lengths; volumes: SI m^3, or L0^2 per unit depth when
  // nondimensional). Before initialize(): sent with the Hello (empty = "after the Welcome").
  // After initialize(), for a participant whose Hello had no mesh: its MeshUpdate (phase c).
  // Mid-run (re-meshing, e.g. a crack opened): call it at the start of a window, after
  // coupling_ongoing() and before the first advance(); it sends a MeshUpdate, the coupler verifies
  // it (a refusal throws CouplingError naming the reason), rebuilds its mapping if the mesh
  // changed, and re-sends this window's input on the new mesh, which read() then returns. The
  // peer learns the new mesh with its next input (peer_mesh_changed()). Implicit schemes: call it
  // only in a window's first iteration (the previous window is then accepted).
  void set_mesh(std::span<const Vec2> points, std::span<const double> volumes);
  unsigned mesh_updates() const { return mesh_updates_; }  // mid-run MeshUpdates sent

  void initialize();
  // Restart (docs/reliability.md "Checkpoint/restart"): after initialize() and before the first
  // input, continue at the start of window `window` (the coupler resumes there too; its first
  // input then carries that window number). The solver restores its own state.
  void resume_at(unsigned window);

  // --- after initialize ---
  const std::string& name() const { return name_; }
  const std::string& peer_name() const { return peer_name_; }
  std::span<const Vec2> peer_points() const { return peer_points_; }  // own units
  std::span<const double> peer_volumes() const { return peer_volumes_; }
  bool peer_mesh_changed();  // true once after a WindowData carried a re-meshed peer mesh
  double window_length() const { return window_length_; }  // own time units
  unsigned substeps() const { return substeps_; }
  unsigned windows() const { return windows_; }
  SchemeKind scheme() const { return scheme_; }
  const std::vector<std::string>& read_fields() const { return read_fields_; }
  const std::vector<std::string>& write_fields() const { return write_fields_; }

  bool coupling_ongoing();
  double max_time_step();                          // what is left of the window, own units
  std::span<const Vec2> read(std::string_view field);  // this window's input (valid until advance)
  // The last write of a field in a window wins; a field not written in a window keeps its
  // previous window's values. A write with a NaN/Inf throws proto::ProtocolError naming the
  // value, and the field reverts to its previous window's values (what this window wrote
  // before is dropped: the values are copied into the outgoing message as they are checked).
  void write(std::string_view field, std::span<const Vec2> values);
  void advance(double dt);
  bool requires_writing_checkpoint();
  bool requires_reading_checkpoint();
  void finalize();
  // Tell the coupler this participant failed (best effort, bounded); idempotent, never throws.
  void abort(const std::string& reason) noexcept;

  // Async-signal-safe: makes every blocking wait of every Participant in this process fail
  // promptly (call it from a SIGTERM/SIGINT handler).
  static void request_stop() noexcept;

  unsigned window() const { return window_; }      // current window (0-based)
  unsigned iteration() const { return iteration_; }
  double time() const { return window_start_ + time_in_window_; }  // own units
  double wait_time_s() const { return wait_s_; }   // blocked waiting for the coupler
  double exchange_time_s() const { return exchange_s_; }
  std::size_t mesh_size() const { return points_.size(); }

 private:
  enum class State { Declared, Initialized, Ended, Finalized, Aborted };
  void send(wire::Body type, flatbuffers::Offset<void> body, flatbuffers::FlatBufferBuilder& b);
  // Wait for the next protocol message (Pings skipped, Error thrown); `what` names the wait.
  transport::Frame receive(double timeout_s, const char* what, const wire::Message*& out);
  void ensure_input();
  void take_input(transport::Frame&& f, const wire::Message& m);
  void take_fields(const wire::WindowData& d);  // the fields (and a re-meshed peer mesh) of an input
  void remesh(std::span<const Vec2> points, std::span<const double> volumes);  // mid-run set_mesh()
  void send_mesh_update(std::span<const Vec2> points, std::span<const double> volumes);  // kept, then sent
  void complete_window();
  [[noreturn]] void fail(const std::string& what);

  std::string name_, endpoint_;
  ParticipantOptions opt_;
  zmq::context_t ctx_{1};
  std::unique_ptr<transport::Dealer> dealer_;
  State state_ = State::Declared;
  Role role_ = Role::Other;
  UnitSystem units_;
  double dt_ = 0.0, depth_m_ = 1.0;
  std::vector<Vec2> points_;
  std::vector<double> volumes_;
  bool mesh_pending_ = false;  // Hello had no mesh: set_mesh() must follow the Welcome

  std::string peer_name_;
  std::vector<Vec2> peer_points_;
  std::vector<double> peer_volumes_;
  bool peer_changed_ = false;
  double window_length_ = 0.0, window_timeout_s_ = 600.0;
  unsigned substeps_ = 1, windows_ = 0;
  SchemeKind scheme_ = SchemeKind::ExplicitSerial;
  std::vector<std::string> read_fields_, write_fields_;

  // current window input
  bool have_input_ = false;
  transport::Frame input_frame_;
  std::vector<std::pair<std::string, std::span<const Vec2>>> input_;
  wire::Checkpoint checkpoint_ = wire::Checkpoint::None;
  bool write_ckpt_pending_ = false, read_ckpt_pending_ = false;
  // Written values go straight into this window's WindowDone (a pooled builder: no copy, no
  // fresh pages per window); the last write of a field in the window wins (overwritten in place).
  // A field written in an earlier window but not in this one is sent again from `last_sent_`,
  // which shares the previous WindowDone with ZeroMQ (reference-counted, no copy).
  struct OutField {
    std::string name;
    flatbuffers::uoffset_t offset = 0;  // its vector in `out_` (when in_builder)
    std::size_t size = 0;
    bool in_builder = false, ever_written = false, sent_before = false;
  };
  std::span<Vec2> out_slot(OutField& f, std::size_t n);
  void discard_output();
  std::shared_ptr<transport::BufferPool> pool_ = transport::BufferPool::create();
  std::optional<flatbuffers::FlatBufferBuilder> out_;
  std::vector<OutField> out_fields_;  // in first-write order; kept across windows
  std::vector<flatbuffers::Offset<wire::Field>> out_offsets_;  // reused
  zmq::message_t last_sent_;

  std::uint64_t seq_out_ = 0, seq_in_ = 0;
  unsigned window_ = 0, iteration_ = 0, steps_in_window_ = 0;
  double window_start_ = 0.0, time_in_window_ = 0.0;
  double wait_s_ = 0.0, exchange_s_ = 0.0;
  bool coupler_lost_ = false;
  unsigned mesh_updates_ = 0;
};

}  // namespace fsi
