#include "participant.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <sstream>

#include "transport/trace.hpp"

namespace fsi {

using Clock = std::chrono::steady_clock;
static double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

namespace {
std::atomic<bool> g_stop{false};
}
void Participant::request_stop() noexcept { g_stop = true; }

// A relative tolerance on "the window is complete": N sub-steps of dt summed in floating point.
static constexpr double window_tolerance = 1e-9;

Participant::Participant(std::string name, std::string endpoint, ParticipantOptions opt)
    : name_(std::move(name)), endpoint_(std::move(endpoint)), opt_(opt) {
  if (name_.empty()) throw std::invalid_argument("fsi::Participant: empty participant name");
  // A unique routing id: the coupler learns the name from the Hello, so two processes claiming
  // the same name are both heard (and the second refused as a duplicate) instead of one being
  // silently dropped by ZeroMQ.
  std::random_device rd;
  const std::string identity = name_ + "/" + std::to_string(::getpid()) + "/" + std::to_string(rd());
  dealer_ = std::make_unique<transport::Dealer>(ctx_, endpoint_, identity, opt_.transport);
  trace::set_process(name_);
}

Participant::~Participant() {
  if (state_ == State::Declared || state_ == State::Initialized || state_ == State::Ended)
    abort("participant '" + name_ + "' was destroyed before finalize() (the solver stopped early)");
}

void Participant::fail(const std::string& what) { throw CouplingError("participant '" + name_ + "': " + what); }

void Participant::set_role(Role r) {
  if (state_ != State::Declared) fail("set_role() after initialize()");
  role_ = r;
}
void Participant::set_units(const UnitSystem& u) {
  if (state_ != State::Declared) fail("set_units() after initialize()");
  if (u.kind == UnitSystem::Kind::Nondimensional &&
      !(u.length_m > 0 && u.velocity_m_s > 0 && u.density_kg_m3 > 0 && std::isfinite(u.length_m) &&
        std::isfinite(u.velocity_m_s) && std::isfinite(u.density_kg_m3)))
    fail("nondimensional units need positive finite L0, U0 and rho, got " + u.describe());
  units_ = u;
}
void Participant::set_time_step(double dt) {
  if (state_ != State::Declared) fail("set_time_step() after initialize()");
  if (!(dt > 0) || !std::isfinite(dt)) fail("time step must be positive and finite, got " + std::to_string(dt));
  dt_ = dt;
}
void Participant::set_depth_m(double depth) {
  if (!(depth > 0) || !std::isfinite(depth)) fail("depth must be positive and finite, got " + std::to_string(depth));
  depth_m_ = depth;
}

void Participant::set_mesh(std::span<const Vec2> points, std::span<const double> volumes) {
  if (points.size() != volumes.size())
    fail("set_mesh(): " + std::to_string(points.size()) + " points but " + std::to_string(volumes.size()) +
         " volumes (one volume per point)");
  if (!opt_.skip_local_checks) {
    proto::require_finite(points, name_, "mesh points");
    proto::require_finite(volumes, name_, "mesh volumes");
    for (std::size_t i = 0; i < volumes.size(); ++i)
      if (!(volumes[i] > 0)) fail("set_mesh(): volume[" + std::to_string(i) + "] = " + std::to_string(volumes[i]) + " must be > 0");
  }
  if (state_ == State::Declared) {
    points_.assign(points.begin(), points.end());
    volumes_.assign(volumes.begin(), volumes.end());
    return;
  }
  if (state_ != State::Initialized) fail("set_mesh() after the end of the coupling");
  if (points.empty() && !opt_.skip_local_checks) fail("set_mesh() after initialize() needs a non-empty mesh");
  if (!mesh_pending_) return remesh(points, volumes);
  send_mesh_update(points, volumes);
  mesh_pending_ = false;
  // the written values no longer match the mesh: the solver must write again
  discard_output();
}

// The mesh kept and sent as a MeshUpdate (after the Welcome, or mid-run).
void Participant::send_mesh_update(std::span<const Vec2> points, std::span<const double> volumes) {
  points_.assign(points.begin(), points.end());
  volumes_.assign(volumes.begin(), volumes.end());
  flatbuffers::FlatBufferBuilder b(points_.size() * 24 + 256);
  auto p = proto::vec2s(b, points_);
  auto v = b.CreateVector(volumes_);
  auto body = wire::CreateMeshUpdate(b, p, v);
  send(wire::Body::MeshUpdate, body.Union(), b);
}

void Participant::discard_output() {
  out_.reset();
  out_fields_.clear();
  last_sent_.rebuild();
}

// Re-meshing mid-run: MeshUpdate at the start of a window, then this window's input
// again, mapped by the coupler onto the new mesh.
void Participant::remesh(std::span<const Vec2> points, std::span<const double> volumes) {
  ensure_input();
  if (state_ != State::Initialized) fail("set_mesh(): the coupling ended with this window's input");
  if (steps_in_window_ != 0 || time_in_window_ != 0)
    fail("set_mesh() mid-run must come at the start of a window, before advance(); window " + std::to_string(window_) +
         " has already advanced " + std::to_string(steps_in_window_) + " step(s)");
  send_mesh_update(points, volumes);
  ++mesh_updates_;
  discard_output();  // whatever was written belongs to the old mesh
  const auto t0 = Clock::now();
  const wire::Message* m = nullptr;
  transport::Frame f = receive(2 * window_timeout_s_ + 5.0, "this window's input on the new mesh (after a MeshUpdate)", m);
  wait_s_ += seconds_since(t0);
  if (m->body_type() != wire::Body::WindowData)
    fail(std::string("expected this window's input again after a MeshUpdate, got ") + proto::body_name(m->body_type()));
  if (m->window() != window_ || m->iteration() != iteration_)
    fail("out-of-order message from the coupler: after a MeshUpdate in window " + std::to_string(window_) + " (iteration " +
         std::to_string(iteration_) + ") its input came for window " + std::to_string(m->window()) + " (iteration " +
         std::to_string(m->iteration()) + ")");
  // the checkpoint flags of the window stay as the first copy of its input set them
  take_fields(*m->body_as_WindowData());
  input_frame_ = std::move(f);
}

void Participant::send(wire::Body type, flatbuffers::Offset<void> body, flatbuffers::FlatBufferBuilder& b) {
  proto::Header h{name_, ++seq_out_, window_, iteration_, opt_.schema_version};
  zmq::message_t msg = transport::zero_copy(proto::finish(b, h, type, body), pool_);
  if (type == wire::Body::WindowDone) last_sent_.copy(msg);  // shares the buffer (refcount), no copy
  dealer_->send(std::move(msg));
}

transport::Frame Participant::receive(double timeout_s, const char* what, const wire::Message*& out) {
  const auto t0 = Clock::now();
  for (;;) {
    if (g_stop) fail(std::string("stopped by a signal while waiting for ") + what);
    const double left = timeout_s - seconds_since(t0);
    if (left <= 0) {
      std::ostringstream s;
      s << "no message from the coupler at " << endpoint_ << " for " << timeout_s << " s while waiting for "
        << what << " (coupler hung or unreachable)";
      fail(s.str());
    }
    auto slice = std::chrono::milliseconds(coupler_lost_ ? 200 : std::min<long>(100, long(left * 1000) + 1));
    auto r = dealer_->wait(slice);
    if (r.message) trace::mark("p.wake", window_, iteration_, r.message->frame.size());
    if (r.disconnected) coupler_lost_ = true;
    if (!r.message) {
      if (coupler_lost_)
        fail("lost the connection to the coupler at " + endpoint_ + " while waiting for " + what +
             " (the coupler died or was killed)");
      continue;
    }
    transport::Frame f = std::move(r.message->frame);
    const wire::Message* m = nullptr;
    try {
      m = &proto::decode(f.bytes(), std::size_t(opt_.transport.max_message_bytes), "coupler");
    } catch (const proto::ProtocolError& e) {
      fail(e.what());
    }
    if (m->seq() != seq_in_ + 1)
      fail("out-of-order message from the coupler: sequence number " + std::to_string(m->seq()) + " after " +
           std::to_string(seq_in_));
    seq_in_ = m->seq();
    if (m->body_type() == wire::Body::Ping) continue;
    if (m->body_type() == wire::Body::Error) {
      const auto* e = m->body_as_Error();
      std::string culprit = e->culprit() ? e->culprit()->str() : "";
      std::string reason = e->reason() ? e->reason()->str() : "(no reason given)";
      state_ = State::Aborted;  // the coupler already knows: no Error back
      if (culprit.empty() || culprit == "coupler") fail("the coupler stopped the run: " + reason);
      if (culprit == name_) fail("the coupler refused this participant: " + reason);
      fail("the coupler stopped the run because participant '" + culprit + "' failed: " + reason);
    }
    trace::mark("p.decoded", m->window(), m->iteration(), f.size());
    out = m;
    return f;
  }
}

void Participant::initialize() {
  if (state_ != State::Declared) fail("initialize() called twice");
  if (!(dt_ > 0)) fail("set_time_step() must be called before initialize()");
  {
    flatbuffers::FlatBufferBuilder b(points_.size() * 24 + 512);
    auto nm = b.CreateString(name_);
    auto u = proto::units(b, units_);
    auto p = proto::vec2s(b, points_);
    auto v = b.CreateVector(volumes_);
    auto body = wire::CreateHello(b, nm, wire::Role(int(role_)), opt_.schema_version, u, dt_, p, v, depth_m_);
    send(wire::Body::Hello, body.Union(), b);
  }
  mesh_pending_ = points_.empty();
  const auto t0 = Clock::now();
  const wire::Message* m = nullptr;
  transport::Frame f = receive(opt_.handshake_timeout_s, "the Welcome (the other participants' Hello)", m);
  wait_s_ += seconds_since(t0);
  if (m->body_type() != wire::Body::Welcome)
    fail(std::string("expected a Welcome from the coupler, got ") + proto::body_name(m->body_type()));
  const auto* w = m->body_as_Welcome();
  peer_name_ = w->peer_name() ? w->peer_name()->str() : "";
  auto pp = proto::as_span(w->peer_points());
  auto pv = proto::as_span(w->peer_volumes());
  if (pp.size() != pv.size()) fail("Welcome: peer mesh has " + std::to_string(pp.size()) + " points but " + std::to_string(pv.size()) + " volumes");
  peer_points_.assign(pp.begin(), pp.end());
  peer_volumes_.assign(pv.begin(), pv.end());
  window_length_ = w->window_length();
  substeps_ = w->substeps();
  windows_ = w->windows();
  scheme_ = SchemeKind(int(w->scheme()));
  if (w->window_timeout_s() > 0) window_timeout_s_ = w->window_timeout_s();
  if (!(window_length_ > 0) || !std::isfinite(window_length_) || substeps_ == 0)
    fail("Welcome: invalid window length " + std::to_string(window_length_) + " / substeps " + std::to_string(substeps_));
  auto names = [](const auto* v) {
    std::vector<std::string> r;
    if (v)
      for (const auto* s : *v) r.push_back(s ? s->str() : "");
    return r;
  };
  read_fields_ = names(w->read_fields());
  write_fields_ = names(w->write_fields());
  state_ = State::Initialized;
}

void Participant::resume_at(unsigned window) {
  if (state_ != State::Initialized || have_input_ || window_ != 0 || iteration_ != 0)
    fail("resume_at() must come right after initialize(), before the first input");
  if (windows_ > 0 && window >= windows_)
    fail("resume_at(" + std::to_string(window) + "): the run has only " + std::to_string(windows_) + " windows");
  window_ = window;
  window_start_ = double(window_) * window_length_;  // as complete_window() computes it
  time_in_window_ = 0.0;
}

bool Participant::peer_mesh_changed() {
  bool c = peer_changed_;
  peer_changed_ = false;
  return c;
}

void Participant::take_input(transport::Frame&& f, const wire::Message& m) {
  if (m.body_type() != wire::Body::WindowData)
    fail(std::string("expected window data from the coupler, got ") + proto::body_name(m.body_type()));
  const auto* d = m.body_as_WindowData();
  // message order: the first input is window 0; after a window w comes w+1, or w again with
  // a checkpoint restore (implicit iteration)
  if (d->checkpoint() == wire::Checkpoint::Read) {
    if (m.window() != window_)
      fail("out-of-order message from the coupler: a restore of window " + std::to_string(m.window()) +
           " while in window " + std::to_string(window_));
    ++iteration_;
    time_in_window_ = 0.0;
    read_ckpt_pending_ = true;
  } else {
    if (m.window() != window_)
      fail("out-of-order message from the coupler: input of window " + std::to_string(m.window()) +
           ", expected window " + std::to_string(window_));
    iteration_ = m.iteration();
    if (d->checkpoint() == wire::Checkpoint::Write) write_ckpt_pending_ = true;
  }
  if (d->end()) state_ = State::Ended;
  take_fields(*d);
  checkpoint_ = d->checkpoint();
  input_frame_ = std::move(f);
  have_input_ = true;
}

void Participant::take_fields(const wire::WindowData& dd) {
  const auto* d = &dd;
  if (d->peer_points()) {
    auto pp = proto::as_span(d->peer_points());
    auto pv = proto::as_span(d->peer_volumes());
    if (pp.size() != pv.size()) fail("window data: re-meshed peer has " + std::to_string(pp.size()) + " points but " + std::to_string(pv.size()) + " volumes");
    peer_points_.assign(pp.begin(), pp.end());
    peer_volumes_.assign(pv.begin(), pv.end());
    peer_changed_ = true;
  }
  std::size_t k = 0;  // the entries (and their name strings) are reused window after window
  if (d->fields())
    for (const auto* fld : *d->fields()) {
      if (!fld || !fld->name()) fail("window data: a field without a name");
      auto v = proto::as_span(fld->values());
      const std::string_view fname = fld->name()->string_view();
      // not rescanned for NaN/Inf: the coupler checks every value it sends in its conversion
      // pass and never sends a non-finite one (coupler/core/units.hpp, Coupler::require_sent_finite)
      if (!opt_.skip_local_checks) proto::require_length(v.size(), points_.size(), "coupler", fname);
      if (k == input_.size()) input_.emplace_back();
      input_[k].first.assign(fname);
      input_[k].second = v;
      ++k;
    }
  input_.resize(k);
}

void Participant::ensure_input() {
  if (state_ == State::Declared) fail("coupling_ongoing()/read()/advance() before initialize()");
  if (state_ == State::Finalized || state_ == State::Aborted) fail("the coupling is over");
  if (have_input_ || state_ == State::Ended) return;
  if (mesh_pending_) fail("this participant sent no mesh in its Hello: call set_mesh() after initialize()");
  const auto t0 = Clock::now();
  const wire::Message* m = nullptr;
  // waiting covers the peer's window and the coupler's: allow twice the coupler's deadline
  const double timeout = (window_ == 0 && iteration_ == 0) ? opt_.handshake_timeout_s + 2 * window_timeout_s_
                                                           : 2 * window_timeout_s_ + 5.0;
  transport::Frame f = receive(timeout, "the input of the next window", m);
  wait_s_ += seconds_since(t0);
  take_input(std::move(f), *m);
  trace::mark("p.input", window_, iteration_);
}

bool Participant::coupling_ongoing() {
  ensure_input();
  return state_ == State::Initialized;
}

double Participant::max_time_step() {
  ensure_input();
  return window_length_ - time_in_window_;
}

std::span<const Vec2> Participant::read(std::string_view field) {
  ensure_input();
  for (auto& [n, v] : input_)
    if (n == field) return v;
  std::string have;
  for (auto& [n, v] : input_) have += (have.empty() ? "" : ", ") + n;
  fail("read('" + std::string(field) + "'): not an input of this participant (inputs: " +
       (have.empty() ? std::string("none") : have) + ")");
}

void Participant::write(std::string_view field, std::span<const Vec2> values) {
  if (state_ != State::Initialized && state_ != State::Ended) fail("write() outside the coupling loop");
  if (!opt_.skip_local_checks) {
    bool known = false;
    for (auto& w : write_fields_) known |= (w == field);
    if (!known) {
      std::string list;
      for (auto& w : write_fields_) list += (list.empty() ? "" : ", ") + w;
      fail("write('" + std::string(field) + "'): the coupler expects only: " + list);
    }
    if (values.size() != points_.size())
      fail("write('" + std::string(field) + "'): " + std::to_string(values.size()) + " values for a mesh of " +
           std::to_string(points_.size()) + " points");
  }
  OutField* f = nullptr;
  for (auto& o : out_fields_)
    if (o.name == field) f = &o;
  if (!f) {
    out_fields_.emplace_back();
    f = &out_fields_.back();
    f->name = std::string(field);
  }
  std::span<Vec2> dst = out_slot(*f, values.size());
  if (opt_.skip_local_checks) {
    if (!values.empty()) std::memcpy(dst.data(), values.data(), values.size_bytes());
  } else if (!proto::copy_finite(values, dst)) {  // finiteness checked in the copy itself
    // the refused values are never sent: the field reverts to its previous window's values
    // (or to unwritten), also dropping what this window wrote before (it was overwritten)
    f->in_builder = false;
    f->ever_written = f->sent_before;
    proto::require_finite(values, name_, field);  // throws, naming the first bad value
  }
  f->ever_written = true;
}

// The field's vector in this window's builder: the one written before (same length) or a new one.
std::span<Vec2> Participant::out_slot(OutField& f, std::size_t n) {
  if (!out_) {
    const std::size_t fields = std::max(write_fields_.size(), out_fields_.size());
    out_.emplace(fields * (points_.size() * sizeof(Vec2) + 64) + 512, pool_.get());
  }
  if (f.in_builder && f.size == n) {
    // offsets count from the end of the buffer; the data follows the vector's length field
    std::uint8_t* end = out_->GetCurrentBufferPointer() + out_->GetSize();
    return {reinterpret_cast<Vec2*>(end - f.offset + sizeof(flatbuffers::uoffset_t)), n};
  }
  std::span<Vec2> s;
  f.offset = proto::vec2s_uninitialized(*out_, n, s).o;
  f.size = n;
  f.in_builder = true;
  return s;
}

void Participant::advance(double dt) {
  ensure_input();
  if (state_ != State::Initialized) fail("advance() after the end of the coupling");
  if (!(dt > 0) || !std::isfinite(dt)) fail("advance(" + std::to_string(dt) + "): the step must be positive and finite");
  const double left = window_length_ - time_in_window_;
  if (dt > left * (1 + window_tolerance) + window_tolerance * window_length_)
    fail("advance(" + std::to_string(dt) + ") overshoots the window: only " + std::to_string(left) +
         " is left (use max_time_step())");
  time_in_window_ += dt;
  ++steps_in_window_;
  write_ckpt_pending_ = false;
  read_ckpt_pending_ = false;
  if (std::abs(window_length_ - time_in_window_) <= window_tolerance * window_length_) complete_window();
}

void Participant::complete_window() {
  const auto t0 = Clock::now();
  trace::mark("p.send", window_, iteration_);
  if (!opt_.skip_local_checks)
    for (auto& w : write_fields_) {
      bool found = false;
      for (auto& o : out_fields_) found |= (o.name == w && o.ever_written);
      if (!found) fail("window " + std::to_string(window_) + " ended but '" + w + "' was never written");
    }
  if (!out_) out_.emplace(512, pool_.get());
  flatbuffers::FlatBufferBuilder& b = *out_;
  // fields written in an earlier window only: their last values, from the previous WindowDone
  const wire::WindowDone* prev = last_sent_.size() > 0 ? wire::GetMessage(last_sent_.data())->body_as_WindowDone() : nullptr;
  for (auto& o : out_fields_) {
    if (o.in_builder || !o.ever_written) continue;
    const auto* pf = prev ? proto::find_field(prev->fields(), o.name) : nullptr;
    if (!pf) continue;
    auto v = proto::as_span(pf->values());
    std::span<Vec2> dst = out_slot(o, v.size());
    if (!v.empty()) std::memcpy(dst.data(), v.data(), v.size_bytes());
  }
  out_offsets_.clear();
  for (auto& o : out_fields_) {
    if (!o.in_builder) continue;
    o.sent_before = true;
    auto nm = b.CreateString(o.name);
    out_offsets_.push_back(wire::CreateField(b, nm, flatbuffers::Offset<flatbuffers::Vector<const wire::Vec2*>>(o.offset)));
  }
  auto fv = b.CreateVector(out_offsets_);
  const double t_end = window_start_ + time_in_window_;
  auto body = wire::CreateWindowDone(b, t_end, steps_in_window_, fv);
  send(wire::Body::WindowDone, body.Union(), b);
  trace::mark("p.sent", window_, iteration_);
  out_.reset();  // released into the message; the next write starts the next window's builder
  for (auto& o : out_fields_) o.in_builder = false;
  exchange_s_ += seconds_since(t0);
  const unsigned done_window = window_;
  const double done_length = time_in_window_;
  have_input_ = false;
  steps_in_window_ = 0;
  // the next input decides: window + 1, or the same window again (checkpoint restore)
  const auto t1 = Clock::now();
  const wire::Message* m = nullptr;
  transport::Frame f = receive(2 * window_timeout_s_ + 5.0, "the input of the next window", m);
  wait_s_ += seconds_since(t1);
  if (m->body_type() == wire::Body::WindowData && m->body_as_WindowData()->checkpoint() == wire::Checkpoint::Read) {
    take_input(std::move(f), *m);
    trace::mark("p.input", window_, iteration_);
    return;
  }
  window_ = done_window + 1;
  // exactly k times the window (summing the steps drifted by ~k ulp: after 5e4 windows the
  // soak test's analytic dummies saw 1e-12 relative error in the structure's clock)
  window_start_ = double(window_) * window_length_;
  (void)done_length;
  time_in_window_ = 0.0;
  take_input(std::move(f), *m);
  trace::mark("p.input", window_, iteration_);
}

bool Participant::requires_writing_checkpoint() {
  ensure_input();
  return write_ckpt_pending_;
}
bool Participant::requires_reading_checkpoint() {
  return read_ckpt_pending_;
}

void Participant::finalize() {
  if (state_ == State::Finalized) return;
  if (state_ != State::Ended && state_ != State::Initialized) fail("finalize() before initialize() or after abort()");
  if (state_ == State::Initialized && have_input_)
    fail("finalize() while the coupling is still ongoing (window " + std::to_string(window_) + " of " +
         std::to_string(windows_) + ")");
  {
    flatbuffers::FlatBufferBuilder b(256);
    auto body = wire::CreateFinalize(b);
    send(wire::Body::Finalize, body.Union(), b);
  }
  const wire::Message* m = nullptr;
  transport::Frame f = receive(opt_.finalize_timeout_s, "the FinalizeAck", m);
  if (m->body_type() != wire::Body::FinalizeAck)
    fail(std::string("expected FinalizeAck, got ") + proto::body_name(m->body_type()));
  state_ = State::Finalized;
  dealer_->close(opt_.transport.linger_ms);
}

void Participant::abort(const std::string& reason) noexcept {
  if (state_ == State::Finalized || state_ == State::Aborted) return;
  state_ = State::Aborted;
  try {
    flatbuffers::FlatBufferBuilder b(reason.size() + 256);
    auto r = b.CreateString(reason);
    auto body = wire::CreateError(b, r, 0);
    send(wire::Body::Error, body.Union(), b);
    dealer_->close(std::min(opt_.transport.linger_ms, 1000));  // bounded: the coupler may be gone
  } catch (...) {
  }
}

}  // namespace fsi
