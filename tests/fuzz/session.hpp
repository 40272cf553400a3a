// One coupler session with a hostile fluid participant, shared by the libFuzzer harness
// (fuzz_coupler.cpp, clang) and the corpus replay test (g++). A real fsi::coupler::Coupler runs
// in a thread on tcp loopback; a well-behaved structure peer says Hello; the fluid peer either
// sends the untrusted bytes as its Hello (mode 0) or says a valid Hello and sends the bytes as
// its output of window 0 (mode 1). The coupler must refuse or accept the bytes without crashing,
// and every failure must name a culprit.
#pragma once
#include <atomic>
#include <chrono>
#include <span>
#include <string>
#include <thread>

#include "core/coupler.hpp"
#include "transport/transport.hpp"

namespace fsi::fuzz {

struct SessionResult {
  bool failed = false;
  std::string culprit, error;
};

namespace detail {
inline flatbuffers::DetachedBuffer hello(const std::string& name, Role role, const UnitSystem& u, double dt, std::uint64_t seq) {
  flatbuffers::FlatBufferBuilder b;
  const std::vector<Vec2> pts{{0, 0}, {1, 0}, {2, 0}};
  const std::vector<double> vol(3, 1.0);
  auto nm = b.CreateString(name);
  auto uu = proto::units(b, u);
  auto p = proto::vec2s(b, pts);
  auto v = b.CreateVector(vol);
  auto body = wire::CreateHello(b, nm, wire::Role(int(role)), proto::schema_version, uu, dt, p, v, 1.0);
  return proto::finish(b, {name, seq}, wire::Body::Hello, body.Union());
}
inline bool wait_for_body(transport::Dealer& d, wire::Body want, int timeout_ms) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(timeout_ms)) {
    auto r = d.wait(std::chrono::milliseconds(10));
    if (!r.message) continue;
    const auto& m = proto::decode(r.message->frame.bytes(), std::size_t(1) << 26, "coupler");
    if (m.body_type() == want) return true;
    if (m.body_type() == wire::Body::Error) return false;
  }
  return false;
}
}  // namespace detail

// The fluid speaks nondimensional units with L0 = U0 = 1 and dt = 1; the structure SI, dt = 0.5
// (two sub-steps per window); both meshes have three points.
inline SessionResult run_session(int mode, std::span<const std::byte> bytes) {
  using namespace fsi::coupler;
  CouplerConfig cfg;
  cfg.windows = 2;
  cfg.window_timeout_s = 0.25;
  cfg.handshake_timeout_s = 0.5;
  cfg.finalize_timeout_s = 0.2;
  SessionResult res;
  std::atomic<bool> done{false};
  auto c = std::make_unique<Coupler>(cfg);
  std::thread th([&] {
    try {
      c->run();
    } catch (const CouplingFailure& f) {
      res.failed = true;
      res.culprit = f.culprit();
      res.error = f.what();
    }
    done = true;
  });
  {
    zmq::context_t ctx{1};
    transport::Options o;
    o.linger_ms = 0;
    transport::Dealer structure(ctx, c->endpoint(), "structure/fuzz", o);
    transport::Dealer fluid(ctx, c->endpoint(), "fluid/fuzz", o);
    structure.send(detail::hello("structure", Role::Structure, UnitSystem::si(), 0.5, 1));
    zmq::message_t frame(bytes.data(), bytes.size());
    if (mode == 0) {
      fluid.send(std::move(frame));
    } else {
      fluid.send(detail::hello("fluid", Role::Fluid, UnitSystem::nondimensional(1, 1, 1), 1.0, 1));
      if (detail::wait_for_body(fluid, wire::Body::Welcome, 1000) && detail::wait_for_body(fluid, wire::Body::WindowData, 1000))
        fluid.send(std::move(frame));
    }
    // keep both peers reading until the coupler ends: a peer whose receive queue fills up while
    // a heartbeat times out trips libzmq 4.3.4's assertion !_io_error (zeromq/libzmq#4364)
    while (!done) {
      (void)structure.wait(std::chrono::milliseconds(5));
      (void)fluid.wait(std::chrono::milliseconds(5));
    }
    th.join();
    structure.close(0);
    fluid.close(0);
  }
  return res;
}

}  // namespace fsi::fuzz
