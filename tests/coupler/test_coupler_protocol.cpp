// The coupler against hand-written peers (a raw DEALER speaking the wire protocol): message
// order, window numbers, unknown and duplicate names, messages before the Hello.
#include <gtest/gtest.h>

#include <thread>

#include "core/coupler.hpp"
#include "transport/transport.hpp"

using namespace fsi;
using namespace fsi::coupler;

namespace {

struct RawPeer {
  zmq::context_t ctx{1};
  transport::Dealer dealer;
  std::string name;
  std::uint64_t seq = 0;
  RawPeer(const std::string& endpoint, std::string n)
      : dealer(ctx, endpoint, n + "/raw/" + std::to_string(reinterpret_cast<std::uintptr_t>(this)), transport::Options{}),
        name(std::move(n)) {}
  void hello(Role role, double dt, std::size_t n_points, const UnitSystem& u) {
    flatbuffers::FlatBufferBuilder b;
    std::vector<Vec2> pts(n_points);
    for (std::size_t i = 0; i < n_points; ++i) pts[i] = {double(i), 0};
    std::vector<double> vol(n_points, 1.0);
    auto nm = b.CreateString(name);
    auto uu = proto::units(b, u);
    auto p = proto::vec2s(b, pts);
    auto v = b.CreateVector(vol);
    auto body = wire::CreateHello(b, nm, wire::Role(int(role)), proto::schema_version, uu, dt, p, v, 1.0);
    dealer.send(proto::finish(b, {name, ++seq}, wire::Body::Hello, body.Union()));
  }
  void window_done(std::uint64_t use_seq, unsigned window, std::size_t n, double t, unsigned steps) {
    flatbuffers::FlatBufferBuilder b;
    auto vals = proto::vec2s(b, std::vector<Vec2>(n));
    auto nm = b.CreateString(fields::marker_forces);
    std::vector<flatbuffers::Offset<wire::Field>> fl{wire::CreateField(b, nm, vals)};
    auto fv = b.CreateVector(fl);
    auto body = wire::CreateWindowDone(b, t, steps, fv);
    dealer.send(proto::finish(b, {name, use_seq, window}, wire::Body::WindowDone, body.Union()));
  }
  // the next message's body type (skipping pings), or NONE after the timeout
  wire::Body next(int timeout_ms = 3000) {
    auto t0 = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(timeout_ms)) {
      auto r = dealer.wait(std::chrono::milliseconds(50));
      if (!r.message) continue;
      const auto& m = proto::decode(r.message->frame.bytes(), 1 << 26, "coupler");
      if (m.body_type() != wire::Body::Ping) return m.body_type();
    }
    return wire::Body::NONE;
  }
};

struct CouplerThread {
  CouplerConfig cfg;
  std::unique_ptr<Coupler> c;
  std::thread th;
  std::string culprit, error;
  explicit CouplerThread(double timeout_s = 5) {
    cfg.windows = 3;
    cfg.window_timeout_s = timeout_s;
    cfg.handshake_timeout_s = timeout_s;
    c = std::make_unique<Coupler>(cfg);
    th = std::thread([this] {
      try {
        c->run();
      } catch (const CouplingFailure& f) {
        culprit = f.culprit();
        error = f.what();
      }
    });
  }
  void join() { th.join(); }
  ~CouplerThread() {
    if (th.joinable()) th.join();
  }
};

const UnitSystem nd = UnitSystem::nondimensional(1e-2, 2e-2, 1000);

}  // namespace

TEST(CouplerProtocol, OutOfOrderSequenceIsRefused) {
  CouplerThread run;
  RawPeer f(run.c->endpoint(), "fluid"), s(run.c->endpoint(), "structure");
  f.hello(Role::Fluid, 3e-3, 4, nd);
  s.hello(Role::Structure, 1.5e-4, 4, UnitSystem::si());
  ASSERT_EQ(f.next(), wire::Body::Welcome);
  ASSERT_EQ(f.next(), wire::Body::WindowData);
  f.window_done(/*seq=*/3, 0, 4, 3e-3, 1);  // seq 2 skipped
  run.join();
  EXPECT_EQ(run.culprit, "fluid");
  EXPECT_NE(run.error.find("out-of-order message from participant 'fluid': sequence number 3 after 1"), std::string::npos) << run.error;
  EXPECT_EQ(f.next(), wire::Body::Error);  // the participant is told why
}

TEST(CouplerProtocol, WrongWindowNumberIsRefused) {
  CouplerThread run;
  RawPeer f(run.c->endpoint(), "fluid"), s(run.c->endpoint(), "structure");
  f.hello(Role::Fluid, 3e-3, 4, nd);
  s.hello(Role::Structure, 1.5e-4, 4, UnitSystem::si());
  ASSERT_EQ(f.next(), wire::Body::Welcome);
  ASSERT_EQ(f.next(), wire::Body::WindowData);
  f.window_done(2, /*window=*/5, 4, 3e-3, 1);
  run.join();
  EXPECT_EQ(run.culprit, "fluid");
  EXPECT_NE(run.error.find("output of window 5"), std::string::npos) << run.error;
  EXPECT_EQ(s.next(), wire::Body::Welcome);
  EXPECT_EQ(s.next(), wire::Body::Error);  // the other participant is stopped too
}

TEST(CouplerProtocol, WrongStepCountIsRefused) {
  CouplerThread run;
  RawPeer f(run.c->endpoint(), "fluid"), s(run.c->endpoint(), "structure");
  f.hello(Role::Fluid, 3e-3, 4, nd);
  s.hello(Role::Structure, 1.5e-4, 4, UnitSystem::si());
  ASSERT_EQ(f.next(), wire::Body::Welcome);
  ASSERT_EQ(f.next(), wire::Body::WindowData);
  f.window_done(2, 0, 4, 1.5e-3, 2);  // two half steps: the window allows one step of 3e-3
  run.join();
  EXPECT_EQ(run.culprit, "fluid");
  EXPECT_NE(run.error.find("allows exactly 1 steps"), std::string::npos) << run.error;
}

TEST(CouplerProtocol, UnknownParticipantIsRefused) {
  CouplerThread run;
  RawPeer x(run.c->endpoint(), "flood");
  x.hello(Role::Fluid, 3e-3, 4, nd);
  run.join();
  EXPECT_EQ(run.culprit, "flood");
  EXPECT_NE(run.error.find("unknown participant 'flood'"), std::string::npos) << run.error;
  EXPECT_EQ(x.next(), wire::Body::Error);
}

TEST(CouplerProtocol, DuplicateParticipantIsRefused) {
  CouplerThread run;
  RawPeer a(run.c->endpoint(), "fluid"), b(run.c->endpoint(), "fluid");
  a.hello(Role::Fluid, 3e-3, 4, nd);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  b.hello(Role::Fluid, 3e-3, 4, nd);
  run.join();
  EXPECT_EQ(run.culprit, "fluid");
  EXPECT_NE(run.error.find("a second participant called 'fluid'"), std::string::npos) << run.error;
}

TEST(CouplerProtocol, DataBeforeHelloIsRefused) {
  CouplerThread run;
  RawPeer f(run.c->endpoint(), "fluid");
  f.window_done(1, 0, 4, 3e-3, 1);
  run.join();
  EXPECT_NE(run.error.find("before its Hello"), std::string::npos) << run.error;
}

TEST(CouplerProtocol, RoleMismatchIsRefused) {
  CouplerThread run;
  RawPeer f(run.c->endpoint(), "fluid");
  f.hello(Role::Structure, 3e-3, 4, nd);
  run.join();
  EXPECT_NE(run.error.find("declared role 'structure'"), std::string::npos) << run.error;
}

TEST(CouplerProtocol, MissingParticipantTimesOutNamingIt) {
  CouplerThread run(0.5);
  RawPeer f(run.c->endpoint(), "fluid");
  f.hello(Role::Fluid, 3e-3, 4, nd);
  run.join();
  EXPECT_EQ(run.culprit, "structure");
  EXPECT_NE(run.error.find("'structure' did not say Hello"), std::string::npos) << run.error;
}
