#include "core/coupler.hpp"

#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "checkpoint/checkpoint.hpp"
#include "core/coupler_internal.hpp"
#include "core/units.hpp"
#include "transport/trace.hpp"

namespace fsi::coupler {

namespace {
std::atomic<bool> g_stop{false};
std::atomic<bool> g_checkpoint_stop{false};
}  // namespace

bool stop_requested() { return g_stop; }

void Coupler::request_stop() { g_stop = true; }
void Coupler::request_checkpoint_stop() { g_checkpoint_stop = true; }

Coupler::Coupler(CouplerConfig cfg, std::string out_dir) : cfg_(std::move(cfg)), out_dir_(std::move(out_dir)) {
  t_start_ = Clock::now();
  trace::set_process("coupler");
  ImplicitOptions io;
  io.tolerance = cfg_.tolerance;
  io.velocity_tolerance = cfg_.velocity_tolerance_m_s;
  io.extrapolation = cfg_.extrapolation;
  io.max_iterations = cfg_.max_iterations;
  io.acceleration = cfg_.acceleration;
  io.relaxation = cfg_.relaxation;
  io.reused_windows = cfg_.reused_windows;
  io.max_columns = cfg_.max_columns;
  io.filter = cfg_.filter;
  io.filter_limit = cfg_.filter_limit;
  scheme_ = make_scheme(cfg_.scheme, io);
  fluid_.name = cfg_.fluid;
  fluid_.role = Role::Fluid;
  structure_.name = cfg_.structure;
  structure_.role = Role::Structure;
  transport::Options o;
  o.heartbeat_interval_ms = std::max(20, int(cfg_.heartbeat_timeout_s * 1000 / 5));
  o.heartbeat_timeout_ms = int(cfg_.heartbeat_timeout_s * 1000);
  o.max_message_bytes = std::int64_t(cfg_.max_message_mb * 1024 * 1024);
  o.linger_ms = 2000;
  o.send_timeout_ms = int(cfg_.window_timeout_s * 1000);
  max_bytes_ = std::size_t(o.max_message_bytes);
  if (cfg_.security) o.curve_server = curve_server(*cfg_.security);  // CURVE + ZAP (docs/reliability.md)
  router_ = std::make_unique<transport::Router>(ctx_, cfg_.endpoint, o);
  endpoint_ = router_->endpoint();
  if (cfg_.checkpoint_every > 0 || cfg_.restart_window >= 0) scene_hash_ = checkpoint::scene_hash(cfg_.scene_file);
  if (cfg_.restart_window >= 0) read_checkpoint();  // coupling.csv is cut back to the checkpoint's length
  if (!out_dir_.empty()) {
    std::filesystem::create_directories(out_dir_);
    if (resume_) {
      csv_.open(out_dir_ + "/coupling.csv", std::ios::app);
    } else {
      csv_.open(out_dir_ + "/coupling.csv");
      csv_ << "window,time_s,iterations,max_force_N,max_displacement_m,wait_s,exchange_s,residual\n";
    }
  }
}

Coupler::~Coupler() = default;

void Coupler::publish_endpoint() const {
  if (out_dir_.empty()) return;
  const std::string tmp = out_dir_ + "/coupler.endpoint.tmp", dst = out_dir_ + "/coupler.endpoint";
  {
    std::ofstream f(tmp);
    f << endpoint_ << "\n";
  }
  std::filesystem::rename(tmp, dst);
}

void Coupler::failure(const std::string& culprit, const std::string& what, int code) {
  CouplingFailure f(culprit, what);
  f.exit_code = code;
  throw f;
}

PeerState* Coupler::by_identity(const std::string& id) {
  if (fluid_.identity == id) return &fluid_;
  if (structure_.identity == id) return &structure_;
  return nullptr;
}

void Coupler::send_to(PeerState& p, flatbuffers::FlatBufferBuilder& b, wire::Body type, flatbuffers::Offset<void> body) {
  proto::Header h{"coupler", ++p.seq_out, p.input_window, p.input_iteration};
  auto buf = proto::finish(b, h, type, body);
  bytes_out_ += buf.size();
  if (!router_->send(p.identity, transport::zero_copy(std::move(buf), pool_)))
    failure(p.name, "cannot reach participant '" + p.name + "' (its process died or disconnected)");
}

void Coupler::probe_peers() {
  for (PeerState* p : {&fluid_, &structure_}) {
    if (p->identity.empty() || p->finalized) continue;
    flatbuffers::FlatBufferBuilder b(128);
    auto body = wire::CreatePing(b);
    proto::Header h{"coupler", ++p->seq_out, p->input_window, p->input_iteration};
    if (!router_->send(p->identity, proto::finish(b, h, wire::Body::Ping, body.Union())))
      failure(p->name, "lost the connection to participant '" + p->name +
                           "': its connection closed (the process exited or was killed, or it answered no heartbeat for " +
                           fmt(cfg_.heartbeat_timeout_s) + " s); its log and exit status say which");
  }
}

const wire::Message& Coupler::check(PeerState& p, const transport::Frame& f) {
  const wire::Message* m = nullptr;
  try {
    m = &proto::decode(f.bytes(), max_bytes_, p.name);
  } catch (const proto::ProtocolError& e) {
    failure(p.name, e.what());
  }
  if (m->seq() != p.seq_in + 1)
    failure(p.name, "out-of-order message from participant '" + p.name + "': sequence number " + std::to_string(m->seq()) +
                        " after " + std::to_string(p.seq_in));
  p.seq_in = m->seq();
  if (m->sender()->string_view() != p.name)
    failure(p.name, "participant '" + p.name + "' sent a message signed '" + m->sender()->str() + "'");
  if (m->body_type() == wire::Body::Error) {
    const auto* e = m->body_as_Error();
    failure(p.name, "participant '" + p.name + "' failed: " + (e->reason() ? e->reason()->str() : "(no reason given)"));
  }
  return *m;
}

transport::Frame Coupler::next_from(PeerState& p, double timeout_s, const char* what, const wire::Message*& m) {
  const auto t0 = Clock::now();
  int probes_left = 0;
  for (;;) {
    if (!p.queue.empty()) {
      transport::Frame f = std::move(p.queue.front());
      p.queue.pop_front();
      m = &check(p, f);
      if (m->body_type() == wire::Body::MeshUpdate) {
        const bool pending = p.mesh_pending;
        handle_mesh_update(p, *m);
        if (!pending) continue;  // a re-mesh mid-run: keep waiting for the window output
      }
      win_wait_s_ += since(t0);
      return f;
    }
    if (g_stop) failure("coupler", "the coupler was interrupted by a signal");
    if (since(t0) > timeout_s)
      failure(p.name, "participant '" + p.name + "' sent nothing for " + fmt(timeout_s) + " s while the coupler waited for " +
                          what + " (stuck or too slow: raise [coupling] window_timeout_s if it is just slow)");
    auto r = router_->wait(std::chrono::milliseconds(50));
    if (r.disconnected) probes_left = 20;  // the pipe may be torn down just after the event
    if (probes_left > 0) {
      --probes_left;
      probe_peers();
    }
    if (!r.message) continue;
    bytes_in_ += r.message->frame.size();
    PeerState* from = by_identity(r.message->peer);
    trace::mark(from == &fluid_ ? "c.wake.fluid" : "c.wake.structure", 0, 0, r.message->frame.size());
    if (!from) {
      std::cerr << "coupler: ignoring a message from unknown connection '" << r.message->peer << "'\n";
      continue;
    }
    // an Error from anyone stops the run at once, whoever we are waiting for
    if (from != &p) {
      const auto& fr = r.message->frame;
      bool is_error = false;
      try {
        const auto& mm = proto::decode(fr.bytes(), max_bytes_, from->name);
        is_error = mm.body_type() == wire::Body::Error;
      } catch (const proto::ProtocolError&) {
        is_error = true;  // refused: check() below reports it
      }
      from->queue.push_back(std::move(r.message->frame));
      if (is_error) {
        transport::Frame f = std::move(from->queue.back());
        from->queue.pop_back();
        check(*from, f);  // throws
      }
      continue;
    }
    p.queue.push_back(std::move(r.message->frame));
  }
}

void Coupler::send(Side side, const WindowControl& c) {
  const auto t0 = Clock::now();
  trace::mark(side == Side::Fluid ? "c.send.fluid" : "c.send.structure");
  PeerState& p = peer(side);
  PeerState& other = peer(side == Side::Fluid ? Side::Structure : Side::Fluid);
  if (p.input_sent && !resending_) {
    if (c.checkpoint == wire::Checkpoint::Read) ++p.input_iteration;
    else ++p.input_window, p.input_iteration = 0;
  }
  p.input_sent = true;
  p.last_control = c;
  const std::size_t n = p.points.size();
  // The outgoing buffer comes from the pool (no fresh pages per window); the estimate is exact
  // enough that the builder never grows.
  const std::size_t bytes = n * (side == Side::Fluid ? 32 : 16) + 1024 + (other.remeshed ? other.points.size() * 24 : 0);
  flatbuffers::FlatBufferBuilder b(bytes, pool_.get());
  std::array<flatbuffers::Offset<wire::Field>, 2> fl;
  std::size_t nfl = 0;
  if (side == Side::Structure) {
    std::span<Vec2> bfd;
    auto v = proto::vec2s_uninitialized(b, n, bfd);
    if (other.has_output) forces_to_structure(other, p, bfd);  // interface_data.cpp
    else std::fill(bfd.begin(), bfd.end(), Vec2{});
    auto nm = b.CreateString(fields::body_force_density);
    fl[nfl++] = wire::CreateField(b, nm, v);
  } else {
    std::span<Vec2> disp, vel;
    auto vd = proto::vec2s_uninitialized(b, n, disp);
    Vec2Vector vv;
    if (other.has_output) {
      vv = motion_to_fluid(other, p, b, disp);  // interface_data.cpp
    } else {
      std::fill(disp.begin(), disp.end(), Vec2{});
      vv = proto::vec2s_uninitialized(b, n, vel);
      std::fill(vel.begin(), vel.end(), Vec2{});
    }
    auto n1 = b.CreateString(fields::displacements);
    fl[nfl++] = wire::CreateField(b, n1, vd);
    auto n2 = b.CreateString(fields::velocities);
    fl[nfl++] = wire::CreateField(b, n2, vv);
  }
  auto fv = b.CreateVector(fl.data(), nfl);
  flatbuffers::Offset<flatbuffers::Vector<const wire::Vec2*>> pp;
  flatbuffers::Offset<flatbuffers::Vector<double>> pv;
  if (other.remeshed) {  // the peer re-meshed: tell this side, in its units
    std::span<Vec2> pts;
    pp = proto::vec2s_uninitialized(b, other.points.size(), pts);
    units::convert_points(other.units, p.units, other.points, pts);
    std::vector<double> vol(other.volumes.size());
    units::convert_volumes(other.units, other.depth_m, p.units, p.depth_m, other.volumes, vol);
    pv = b.CreateVector(vol);
    other.remeshed = false;
  }
  wire::WindowDataBuilder wd(b);
  wd.add_fields(fv);
  wd.add_checkpoint(c.checkpoint);
  wd.add_converged(c.converged);
  wd.add_end(c.end);
  if (!pp.IsNull()) wd.add_peer_points(pp), wd.add_peer_volumes(pv);
  auto body = wd.Finish();
  send_to(p, b, wire::Body::WindowData, body.Union());
  win_exchange_s_ += since(t0);
  trace::mark(side == Side::Fluid ? "c.sent.fluid" : "c.sent.structure", p.input_window, p.input_iteration);
}

void Coupler::record_iteration(unsigned, double residual) { last_residual_ = residual; }

void Coupler::log_window(unsigned k, const WindowReport& r) {
  total_wait_s_ += win_wait_s_;
  total_exchange_s_ += win_exchange_s_;
  iterations_total_ += r.iterations;
  iterations_max_ = std::max(iterations_max_, r.iterations);
  if (!r.converged) ++unconverged_windows_;
  max_accepted_residual_ = std::max(max_accepted_residual_, last_residual_);
  if (csv_) {
    csv_.precision(12);
    csv_ << k << "," << double(k + 1) * window_s_ << "," << r.iterations << "," << max_force_N_ << "," << max_disp_m_ << ","
         << win_wait_s_ << "," << win_exchange_s_ << "," << last_residual_ << "\n";  // residual: the accepted iterate's (implicit)
  }
  win_wait_s_ = win_exchange_s_ = 0;
}

void Coupler::finalize_all() {
  for (PeerState* p : {&fluid_, &structure_}) {
    const wire::Message* m = nullptr;
    transport::Frame f = next_from(*p, cfg_.finalize_timeout_s, "its Finalize", m);
    if (m->body_type() != wire::Body::Finalize)
      failure(p->name, std::string("participant '") + p->name + "' sent " + proto::body_name(m->body_type()) + " instead of Finalize");
    flatbuffers::FlatBufferBuilder b(128);
    auto body = wire::CreateFinalizeAck(b);
    send_to(*p, b, wire::Body::FinalizeAck, body.Union());
    p->finalized = true;
  }
}

void Coupler::abort_all(const CouplingFailure& f) {
  // Participants whose Hello is still queued are told too: collect their identities.
  std::vector<PeerState> strangers;
  for (auto& id : strangers_) {
    PeerState s;
    s.identity = id;
    s.name = name_of_identity(id);
    strangers.push_back(std::move(s));
  }
  for (int i = 0; i < 4; ++i) {
    auto r = router_->wait(std::chrono::milliseconds(25));
    if (!r.message) continue;
    if (by_identity(r.message->peer)) continue;
    bool seen = false;
    for (auto& s : strangers) seen |= s.identity == r.message->peer;
    if (!seen) {
      PeerState s;
      s.identity = r.message->peer;
      s.name = name_of_identity(s.identity);
      strangers.push_back(std::move(s));
    }
  }
  std::vector<PeerState*> all{&fluid_, &structure_};
  for (auto& s : strangers) all.push_back(&s);
  for (PeerState* p : all) {
    if (p->identity.empty() || p->finalized) continue;
    try {
      flatbuffers::FlatBufferBuilder b(512);
      auto r = b.CreateString(f.what());
      auto c = b.CreateString(f.culprit());
      auto body = wire::CreateError(b, r, c);
      proto::Header h{"coupler", ++p->seq_out, p->input_window, p->input_iteration};
      router_->send(p->identity, proto::finish(b, h, wire::Body::Error, body.Union()));
    } catch (...) {
    }
  }
  router_->close(1000);  // bounded: a dead peer must not keep us here
}

void Coupler::run() {
  status_ = "running";
  try {
    handshake();
    if (resume_) apply_resume();
    scheme_->start(*this);
    const checkpoint::Policy policy{cfg_.checkpoint_every};
    for (unsigned k = first_window_; k < windows_; ++k) {
      // a checkpoint stop: this window is the last, its end is the common checkpoint
      const bool stop_here = policy.enabled() && g_checkpoint_stop && k + 1 < windows_;
      const WindowReport rep = scheme_->run_window(k, k + 1 == windows_ || stop_here, *this);
      log_window(k, rep);
      windows_done_ = k + 1;
      if (stop_here || policy.due(k + 1, windows_)) write_checkpoint(k + 1);
      if (stop_here) {
        finalize_all();
        router_->close(2000);
        status_ = "stopped";
        std::cerr << "coupler: stopped by a signal after window " << k << "; checkpoint " << (k + 1)
                  << " written (resume with --restart)\n";
        return;
      }
    }
    finalize_all();
    router_->close(2000);
    status_ = "ok";
  } catch (const CouplingFailure& f) {
    status_ = "failed";
    error_ = f.what();
    culprit_ = f.culprit();
    if (csv_) csv_.flush();
    abort_all(f);
    throw;
  }
}

nlohmann::json Coupler::summary() const {
  nlohmann::json j;
  j["status"] = status_;
  if (!error_.empty()) j["error"] = error_;
  if (!culprit_.empty()) j["culprit"] = culprit_;
  j["wall_time_s"] = since(t_start_);
  j["cpu_time_s"] = io::process_cpu_time_s();
  j["scheme"] = scheme_name(cfg_.scheme);
  j["endpoint"] = endpoint_;
  j["windows"] = windows_;
  j["windows_done"] = windows_done_;
  if (resume_) j["restarted_from_window"] = resume_->window;
  if (status_ == "stopped") j["checkpoint_window"] = windows_done_;
  j["steps"] = windows_done_;
  j["window_s"] = window_s_;
  j["substeps"] = structure_.substeps;
  j["mapping"] = cfg_.mapping;
  j["comm"] = {{"wait_s", total_wait_s_}, {"exchange_s", total_exchange_s_}, {"bytes_in", bytes_in_}, {"bytes_out", bytes_out_}};
  const double it_mean = windows_done_ > 0 ? double(iterations_total_) / windows_done_ : 0.0;
  j["remeshing"] = {{"fluid_mesh_updates", fluid_.mesh_updates},
                    {"structure_mesh_updates", structure_.mesh_updates},
                    {"mapping_rebuilds", mapping_rebuilds_}};
  j["coupling_iterations"] = {{"mean", it_mean}, {"max", iterations_max_}, {"unconverged_windows", unconverged_windows_}};
  j["headline"] = {{"windows_done", windows_done_},
                   {"coupling_iterations_mean", it_mean},
                   {"coupling_iterations_max", iterations_max_},
                   {"unconverged_windows", unconverged_windows_}};
  if (cfg_.scheme == SchemeKind::ImplicitSerial || cfg_.scheme == SchemeKind::ImplicitParallel)
    j["implicit"] = {{"tolerance", cfg_.tolerance},
                     {"velocity_tolerance_m_s", cfg_.velocity_tolerance_m_s},
                     {"extrapolation", cfg_.extrapolation},
                     {"max_iterations", cfg_.max_iterations},
                     {"acceleration", cfg_.acceleration},
                     {"max_accepted_residual", max_accepted_residual_}};
  return j;
}

}  // namespace fsi::coupler
